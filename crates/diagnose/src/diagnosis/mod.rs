//! `clonk diagnose`: when a simulation and a recording disagree, locate the
//! mismatch, name the physics that was left out, add it to the model, fit
//! it, and show the fit improve on a held-out part of the recording.
//!
//! # Stages
//! 1. **Align** ([`record::align`]): the recording's channels that name a
//!    model sensor, inside the load case's span; `held_out × 10` of ten
//!    equal time windows, spread over the span, are held out; each
//!    channel's noise level from the scatter of its fourth differences.
//! 2. **Recalibrate**: the model's own stiffness, damping and inertia
//!    entries that the recording is sensitive to are fitted (bounded
//!    Levenberg–Marquardt, [`crate::lsq`]). A parameter error is thereby
//!    reported as a recalibration (`none`), not as new physics.
//! 3. **Locate**: the residual by channel and time window, and, for every
//!    candidate of the [`catalogue`], the change a plausible amount of it
//!    makes to the record (its sensitivity, in noise units) and the part of
//!    the residual it can remove to first order (a score test).
//! 4. **Evidence**: bias, gain, lag and envelope decay law of each channel,
//!    in words.
//! 5. **Candidates**: the best-scoring ones are fitted together with the
//!    recalibrated parameters on the fitting part and compared on the
//!    held-out part with a BIC penalty; up to `max_effects` are combined.
//! 6. **Verdict**: `none` when the recalibrated model fits to the noise;
//!    the accepted effects otherwise; `unexplained` when none is accepted
//!    or a mismatch above the noise remains; `not_identifiable` for the
//!    candidates the record cannot see.

pub mod catalogue;
pub mod record;
pub mod report;

use std::collections::BTreeMap;

use clonk_model::Model;
use clonk_signal::recording::Recording;
use rayon::prelude::*;
use serde::Serialize;

use crate::lsq::{self, Difference, LmOptions, Parameter, Problem};
use crate::{DiagnoseError, Result};

use catalogue::{Candidate, Effect, SensorEffect};
use record::Record;

/// Root-mean-square residual, in noise units, below which a model fits a
/// record to its noise (1.0 for a perfect model; the margin takes the
/// noise estimate's own scatter and small integration differences).
pub const FITS_TO_NOISE: f64 = 1.5;

/// A candidate is accepted when it removes at least this fraction of the
/// held-out residual excess above the noise.
pub const EXCESS_EXPLAINED: f64 = 0.5;

/// A candidate whose plausible size changes the whole record by less than
/// this norm, in noise units, is not identifiable from the record.
pub const SENSITIVITY_FLOOR: f64 = 3.0;

/// How a diagnosis runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Held-out fraction of the recording's time span (in windows spread
    /// over it, see [`record::align`]).
    pub held_out: f64,
    /// Largest number of effects combined.
    pub max_effects: usize,
    /// Candidates fitted in full after the score test.
    pub shortlist: usize,
    /// Iteration limit of each least-squares fit.
    pub max_iterations: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            held_out: 0.3,
            max_effects: 2,
            shortlist: 2,
            max_iterations: 12,
        }
    }
}

/// One finding of the verdict.
#[derive(Debug, Clone, Serialize)]
pub struct Finding {
    /// Physics id of the vocabulary (`coulomb_friction`, `none`, …).
    pub physics: String,
    /// The model element or sensor where it acts (empty for `none`).
    pub location: String,
    pub parameters: BTreeMap<String, f64>,
    pub uncertainty: BTreeMap<String, f64>,
    /// For `not_identifiable`: the suspected physics; for the others, a
    /// sentence.
    pub note: String,
}

/// A recalibrated model parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Recalibrated {
    pub name: String,
    pub nominal: f64,
    pub value: f64,
    pub sigma: f64,
}

/// A candidate's scores.
#[derive(Debug, Clone, Serialize)]
pub struct Scored {
    pub physics: String,
    pub location: String,
    /// Norm of the record's change for the candidate's plausible size, in
    /// noise units.
    pub sensitivity: f64,
    /// First-order share of the fitting residual's sum of squares it can
    /// remove (0 to 1).
    pub score: f64,
    /// Fitted in full: parameter values, and the held-out BIC change
    /// against the model without it (negative = better).
    pub fitted: Option<BTreeMap<String, f64>>,
    pub delta_bic: Option<f64>,
    pub held_out_rms: Option<f64>,
    pub accepted: bool,
    /// Why the candidate could not be simulated or fitted, if so.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// One compared channel in the report.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelReport {
    pub name: String,
    pub unit: String,
    pub noise: f64,
    pub nrmse_before: f64,
    pub nrmse_after: f64,
}

/// The residual of one channel over one time window, in noise units.
#[derive(Debug, Clone, Serialize)]
pub struct MapCell {
    pub channel: String,
    pub t0: f64,
    pub t1: f64,
    pub rms: f64,
}

/// What a diagnosis found, as `report.json` writes it.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub model: String,
    pub case: String,
    pub recording: String,
    pub verdict: Vec<Finding>,
    /// Held-out NRMSE (residual rms / channel spread, mean over channels)
    /// of the recalibrated nominal model.
    pub nrmse_before: f64,
    /// Held-out NRMSE of the model with the accepted effects.
    pub nrmse_after: f64,
    /// Held-out NRMSE of the model as the user gave it.
    pub nrmse_nominal: f64,
    /// Held-out residual rms in noise units, before and after.
    pub noise_ratio_before: f64,
    pub noise_ratio_after: f64,
    /// Noise standard deviation of each compared channel.
    pub noise_level: BTreeMap<String, f64>,
    pub channels: Vec<ChannelReport>,
    pub recalibration: Vec<Recalibrated>,
    pub candidates: Vec<Scored>,
    pub evidence: Vec<String>,
    pub residual_map: Vec<MapCell>,
    pub ignored_channels: Vec<String>,
    pub unrecorded_sensors: Vec<String>,
    /// Time span compared (s) and its held-out windows.
    pub span: [f64; 2],
    pub held_out_windows: Vec<[f64; 2]>,
    pub model_runs: usize,
}

/// The result of a diagnosis: the report, the updated model text and the
/// curves for the page.
pub struct Diagnosis {
    pub report: Report,
    /// The input model's text with recalibrated values and the accepted
    /// elements written in.
    pub updated_model: String,
    pub curves: Vec<report::Curves>,
    /// The accepted sensor effects (channel, kind, value): properties of
    /// the recording, applied to the simulated channels.
    pub sensor_effects: Vec<(usize, SensorEffect, f64)>,
}

/// What the diagnosis is given.
pub struct Input<'a> {
    pub model: &'a Model,
    /// The model file's text (for the updated model).
    pub model_text: &'a str,
    pub case: &'a str,
    pub recording: &'a Recording,
}

/// Simulated sensor channels of one run.
#[derive(Debug, Clone)]
struct Sim {
    time: Vec<f64>,
    channels: Vec<Vec<f64>>,
}

fn simulate(model: &Model, case: &str) -> std::result::Result<Sim, String> {
    let r = crate::fit::response(model, case, &[], &[], false, true)?;
    let time = r
        .channels
        .first()
        .map(|c| c.time.clone())
        .unwrap_or_default();
    Ok(Sim {
        time,
        channels: r.channels.into_iter().map(|c| c.values).collect(),
    })
}

/// Linear interpolation of `(t, x)` at `s`, holding the end values.
fn interp(t: &[f64], x: &[f64], s: f64) -> f64 {
    if s <= t[0] {
        return x[0];
    }
    let k = t.partition_point(|&v| v < s);
    if k >= t.len() {
        return x[x.len() - 1];
    }
    let (t0, t1) = (t[k - 1], t[k]);
    let w = if t1 > t0 { (s - t0) / (t1 - t0) } else { 1.0 };
    x[k - 1] + w * (x[k] - x[k - 1])
}

/// A model with some parameters free, some sensor effects free and some
/// fixed: the residual closure of one fit.
struct Setup<'a> {
    model: Model,
    case: &'a str,
    record: &'a Record,
    /// Model parameter paths, the first entries of the parameter vector.
    model_params: Vec<String>,
    /// Free sensor effects, after the model parameters.
    sensor_params: Vec<(usize, SensorEffect)>,
    /// Sensor effects held at their values.
    fixed_sensor: Vec<(usize, SensorEffect, f64)>,
    /// The run of `model` when no model parameter is free.
    cached: Option<Sim>,
}

impl<'a> Setup<'a> {
    fn new(model: Model, case: &'a str, record: &'a Record) -> Self {
        Self {
            model,
            case,
            record,
            model_params: Vec::new(),
            sensor_params: Vec::new(),
            fixed_sensor: Vec::new(),
            cached: None,
        }
    }

    fn cache(mut self) -> std::result::Result<Self, String> {
        if self.model_params.is_empty() {
            self.cached = Some(simulate(&self.model, self.case)?);
        }
        Ok(self)
    }

    /// The predicted channels (one per compared channel, at the record's
    /// instants) for parameter values `v`.
    fn predict(&self, v: &[f64]) -> std::result::Result<Vec<Vec<f64>>, String> {
        let owned;
        let sim = match &self.cached {
            Some(s) if self.model_params.is_empty() => s,
            _ => {
                let mut m = self.model.clone();
                for (p, x) in self.model_params.iter().zip(v) {
                    clonk_model::params::set(&mut m, p, *x).map_err(|e| e.to_string())?;
                }
                owned = simulate(&m, self.case)?;
                &owned
            }
        };
        let free = self
            .sensor_params
            .iter()
            .zip(&v[self.model_params.len()..])
            .map(|(&(c, k), &x)| (c, k, x));
        let effects: Vec<(usize, SensorEffect, f64)> =
            self.fixed_sensor.iter().copied().chain(free).collect();
        Ok(predict_channels(sim, self.record, &effects))
    }

    /// Weighted residuals over sample range `r` of every channel.
    fn residual(&self, v: &[f64], r: &[usize]) -> std::result::Result<Vec<f64>, String> {
        let p = self.predict(v)?;
        Ok(weighted(self.record, &p, r))
    }
}

fn predict_channels(
    sim: &Sim,
    record: &Record,
    effects: &[(usize, SensorEffect, f64)],
) -> Vec<Vec<f64>> {
    record
        .channels
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let (mut gain, mut offset, mut delay) = (1.0, 0.0, 0.0);
            for &(_, kind, x) in effects.iter().filter(|e| e.0 == k) {
                match kind {
                    SensorEffect::Offset => offset += x,
                    SensorEffect::Gain => gain *= x,
                    SensorEffect::Delay => delay += x,
                }
            }
            let x = &sim.channels[c.sensor];
            record
                .time
                .iter()
                .map(|&t| gain * interp(&sim.time, x, t - delay) + offset)
                .collect()
        })
        .collect()
}

fn weighted(record: &Record, pred: &[Vec<f64>], r: &[usize]) -> Vec<f64> {
    let mut out = Vec::with_capacity(r.len() * pred.len());
    for (c, p) in record.channels.iter().zip(pred) {
        for &i in r {
            out.push((p[i] - c.measured[i]) / c.sigma);
        }
    }
    out
}

fn ssr(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// Held-out NRMSE: residual rms over the channel's spread, mean over the
/// compared channels.
fn nrmse(record: &Record, pred: &[Vec<f64>]) -> f64 {
    let per = per_channel_nrmse(record, pred);
    per.iter().sum::<f64>() / per.len().max(1) as f64
}

fn per_channel_nrmse(record: &Record, pred: &[Vec<f64>]) -> Vec<f64> {
    let r = &record.held;
    let n = r.len().max(1) as f64;
    record
        .channels
        .iter()
        .zip(pred)
        .map(|(c, p)| {
            let s: f64 = r.iter().map(|&i| (p[i] - c.measured[i]).powi(2)).sum();
            (s / n).sqrt() / c.spread.max(f64::MIN_POSITIVE)
        })
        .collect()
}

fn noise_ratio(res: &[f64]) -> f64 {
    (ssr(res) / res.len().max(1) as f64).sqrt()
}

/// The model's own entries that recalibration may change: stiffness,
/// damping and inertia values that are non-zero and belong to parts or to
/// force elements active in the load case.
fn recalibration_params(model: &Model, case: &str) -> Vec<(String, f64)> {
    let active: Vec<&str> = model
        .load_case(case)
        .map(|lc| {
            lc.forces
                .iter()
                .map(|&f| model.forces[f].name.as_str())
                .collect()
        })
        .unwrap_or_default();
    clonk_model::params::names(model)
        .into_iter()
        .filter(|n| {
            let kind_ok = n.ends_with(".stiffness")
                || n.ends_with(".damping")
                || n.ends_with(".mesh_damping")
                || n.ends_with(".inertia.xx")
                || n.ends_with(".inertia.yy")
                || n.ends_with(".inertia.zz");
            let active_ok = match n.strip_prefix("force.") {
                Some(rest) => active.iter().any(|a| rest.starts_with(&format!("{a}."))),
                None => true,
            };
            kind_ok && active_ok
        })
        .filter_map(|n| {
            let v = clonk_model::params::get(model, &n).ok()?;
            (v > 0.0 && v.is_finite()).then_some((n, v))
        })
        .collect()
}

/// Recalibration moves a model's own entry within a plausible factor of
/// its nominal value: stiffness and inertia within ×0.5 to ×2, damping
/// within ×0.2 to ×5 (damping is the least known entry of a driveline
/// model). Unbounded, a damping grows without limit to imitate a friction
/// that locks a joint, and the left-out physics is hidden in it.
fn recal_parameter(model: &Model, name: &str, nominal: f64) -> Parameter {
    let (lo, mut hi) = recal_range(name);
    // A principal moment may not exceed the sum of the other two.
    if let Some(part) = name.strip_prefix("part.").and_then(|r| {
        r.strip_suffix(".inertia.zz")
            .or_else(|| r.strip_suffix(".inertia.xx"))
            .or_else(|| r.strip_suffix(".inertia.yy"))
    }) {
        let others: f64 = ["xx", "yy", "zz"]
            .iter()
            .filter(|c| !name.ends_with(*c))
            .filter_map(|c| {
                clonk_model::params::get(model, &format!("part.{part}.inertia.{c}")).ok()
            })
            .sum();
        if others > 0.0 {
            hi = hi.min(others / nominal * (1.0 - 1e-6));
        }
    }
    if hi <= 1.0 {
        hi = 1.0 + 1e-6;
    }
    Parameter::interval(name, nominal, lo * nominal, hi * nominal)
}

/// `model` with load case `case` sampled at the record's rate and run
/// just past its last sample (two samples, for the delay candidates).
fn on_record_grid(model: &Model, case: &str, record: &Record) -> Model {
    let mut m = model.clone();
    if let Some(lc) = m.load_cases.iter_mut().find(|l| l.name == case) {
        lc.output_rate = Some(record.fs);
        lc.duration = lc
            .duration
            .min(record.time[record.time.len() - 1] + 2.0 / record.fs);
    }
    m
}

fn recal_range(name: &str) -> (f64, f64) {
    if name.ends_with("damping") {
        (0.2, 5.0)
    } else {
        (0.5, 2.0)
    }
}

fn lm_options(opts: &Options) -> LmOptions {
    LmOptions {
        max_iterations: opts.max_iterations,
        ftol: 1e-6,
        xtol: 1e-6,
        gtol: 1e-8,
        difference: Difference::Forward,
        ..LmOptions::default()
    }
}

/// Progress messages, one per stage.
pub type Progress<'a> = dyn FnMut(&str) + 'a;

/// Runs the diagnosis.
pub fn diagnose(
    input: &Input<'_>,
    opts: &Options,
    progress: &mut Progress<'_>,
) -> Result<Diagnosis> {
    let model_err = |reason: String| DiagnoseError::Spec {
        item: format!("model `{}`, load case `{}`", input.model.name, input.case),
        reason,
    };
    let record = record::align(input.model, input.case, input.recording, opts.held_out)?;
    let mut runs = 0usize;
    progress(&format!(
        "aligned {} channel(s) ({} ignored, {} sensor(s) unrecorded), {} samples at {:.0} Hz, {} held out in {} windows",
        record.channels.len(),
        record.ignored.len(),
        record.unrecorded.len(),
        record.time.len(),
        record.fs,
        record.held.len(),
        record.held_windows.len()
    ));
    // The nominal model, with its output on the recording's sample grid.
    let mut model = on_record_grid(input.model, input.case, &record);
    progress("simulating the nominal model");
    let nominal_sim = simulate(&model, input.case).map_err(model_err)?;
    runs += 1;
    let nominal_pred = predict_channels(&nominal_sim, &record, &[]);
    let nrmse_nominal = nrmse(&record, &nominal_pred);

    let nominal_model = model.clone();
    // Recalibration.
    let recal = recalibrate(&model, input.case, &record, opts, progress, &mut runs)?;
    for r in &recal {
        clonk_model::params::set(&mut model, &r.name, r.value)
            .map_err(|e| model_err(e.to_string()))?;
    }
    let base_sim = simulate(&model, input.case).map_err(model_err)?;
    runs += 1;
    let before_pred = predict_channels(&base_sim, &record, &[]);
    let before_hold = weighted(&record, &before_pred, &record.held);
    let before_fit = weighted(&record, &before_pred, &record.fit);
    let q_before = noise_ratio(&before_hold);
    let nrmse_before = nrmse(&record, &before_pred);
    progress(&format!(
        "recalibrated {} parameter(s): held-out NRMSE {:.4} (nominal {:.4}), residual {:.2}× noise",
        recal.len(),
        nrmse_before,
        nrmse_nominal,
        q_before
    ));

    let mut evidence = report::evidence(&record, &before_pred);
    let residual_map = report::residual_map(&record, &before_pred, 16);
    if let Some(worst) = residual_map.iter().max_by(|a, b| a.rms.total_cmp(&b.rms)) {
        if worst.rms > FITS_TO_NOISE {
            evidence.insert(
                0,
                format!(
                    "largest mismatch: channel `{}` between {:.3} s and {:.3} s ({:.1}× noise)",
                    worst.channel, worst.t0, worst.t1, worst.rms
                ),
            );
        }
    }

    // Candidates: sensitivity and score test at the recalibrated model.
    progress("scoring the catalogue (sensitivities at the recalibrated model)");
    let cands = catalogue::candidates(&model, input.case, &record);
    // The score test at the recalibrated model, and at the nominal one:
    // recalibration alone can move the model away from where a left-out
    // effect helps (a damping at its bound imitating a friction), so a
    // candidate is shortlisted on the better of the two.
    let mut scored = score(
        &model,
        input.case,
        &record,
        &cands,
        &base_sim,
        &before_fit,
        &mut runs,
    );
    let nominal_fit = weighted(&record, &nominal_pred, &record.fit);
    let at_nominal = score(
        &nominal_model,
        input.case,
        &record,
        &cands,
        &nominal_sim,
        &nominal_fit,
        &mut runs,
    );
    for (s, n) in scored.iter_mut().zip(at_nominal) {
        s.score = s.score.max(n.score);
        s.sensitivity = s.sensitivity.max(n.sensitivity);
    }

    let mut verdict = Vec::new();
    let mut accepted: Vec<usize> = Vec::new();
    // Candidates are fitted together with the recalibrated entries from the
    // nominal values (the first effect) or from the model with the effects
    // accepted so far.
    let mut current = nominal_model.clone();
    let mut sensor_effects: Vec<(usize, SensorEffect, f64)> = Vec::new();
    let mut current_pred = before_pred.clone();
    let mut current_fitted: Vec<(String, f64, f64)> = Vec::new();
    let mut q_now = noise_ratio(&weighted(&record, &current_pred, &record.all()));
    let mut q_hold = q_before;
    let mut effect_values: BTreeMap<usize, (Vec<f64>, Vec<f64>)> = BTreeMap::new();

    while q_now > FITS_TO_NOISE && accepted.len() < opts.max_effects {
        let round = accepted.len() + 1;
        progress(&format!(
            "effect {round}: residual {q_now:.2}× noise; fitting the shortlist"
        ));
        let hold_now = weighted(&record, &current_pred, &record.held);
        let ssr0 = ssr(&hold_now);
        let n_h = hold_now.len() as f64;
        // Screening: each element candidate alone, its own parameters
        // fitted on the current model, ranked by the share of the fitting
        // residual it removes (the score test is first order; a friction
        // that locks a joint is not).
        let screen: Vec<usize> = (0..cands.len())
            .filter(|&i| {
                cands[i].effect.is_physical()
                    && !accepted.contains(&i)
                    && scored[i].sensitivity >= SENSITIVITY_FLOOR
            })
            .collect();
        progress(&format!(
            "  screening {} element candidate(s) one by one",
            screen.len()
        ));
        let fit_now = ssr(&weighted(
            &record,
            &current_pred_screen(&current, input.case, &record, &sensor_effects, &mut runs)
                .unwrap_or_else(|| current_pred.clone()),
            &record.fit,
        ))
        .max(f64::MIN_POSITIVE);
        let screened: Vec<Screened> = screen
            .par_iter()
            .map(|&ci| {
                let quick = Options {
                    max_iterations: 6,
                    ..opts.clone()
                };
                // A coarse grid of sizes first (a lash or a cubic term moves
                // the period, and the fitting residual has a minimum per
                // wrapped phase), then the local fit from the best one.
                let c0 = &cands[ci];
                let mut best: Screened = (ci, None, 0);
                let mut start = None::<(f64, f64)>;
                if c0.params.len() == 1 {
                    let grid: Vec<(f64, f64)> = GRID
                        .par_iter()
                        .filter_map(|&g| {
                            let x = c0.absent[0] + g * c0.scale[0];
                            let mut m = current.clone();
                            catalogue::install(&mut m, input.case, c0);
                            clonk_model::params::set(&mut m, &c0.params[0].name, x).ok()?;
                            let sim = simulate(&m, input.case).ok()?;
                            let p = predict_channels(&sim, &record, &sensor_effects);
                            Some((x, ssr(&weighted(&record, &p, &record.fit))))
                        })
                        .collect();
                    best.2 += GRID.len();
                    start = grid.into_iter().min_by(|a, b| a.1.total_cmp(&b.1));
                }
                let mut c = c0.clone();
                if let Some((x, _)) = start {
                    c.params[0] = c.params[0].clone().starting_at(x);
                }
                if let Ok(f) = fit_candidate(
                    &current,
                    input.case,
                    &record,
                    &c,
                    &[],
                    &sensor_effects,
                    &quick,
                ) {
                    let share = 1.0 - ssr(&weighted(&record, &f.pred, &record.fit)) / fit_now;
                    best.2 += f.runs;
                    best.1 = Some((share, f.values.clone()));
                }
                best
            })
            .collect();
        let mut starts: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
        for (ci, share, r) in screened {
            runs += r;
            if let Some((x, v)) = share {
                scored[ci].score = x.clamp(0.0, 1.0);
                starts.insert(ci, v);
            }
        }
        let shortlist = shortlist(&scored, &cands, &accepted, opts.shortlist);
        let fits: Vec<(usize, std::result::Result<CandidateFit, String>)> = shortlist
            .iter()
            .map(|&ci| {
                progress(&format!("  fitting {}", cands[ci].label()));
                // The joint fit starts from the screened effect size.
                let mut c = cands[ci].clone();
                if let Some(v) = starts.get(&ci) {
                    for (p, x) in c.params.iter_mut().zip(v) {
                        *p = p.clone().starting_at(*x);
                    }
                }
                // A sensor effect is fitted on the recalibrated model until
                // an element is accepted (then on the current one).
                let base = if c.effect.is_physical() || !current_fitted.is_empty() {
                    &current
                } else {
                    &model
                };
                let f = fit_candidate(base, input.case, &record, &c, &recal, &sensor_effects, opts);
                (ci, f)
            })
            .collect();
        let mut best: Option<(usize, CandidateFit, f64)> = None;
        for (ci, f) in fits {
            let f = match f {
                Ok(f) => f,
                Err(e) => {
                    scored[ci].error = Some(e);
                    continue;
                }
            };
            runs += f.runs;
            let ssr1 = ssr(&f.hold);
            let k = cands[ci].params.len() as f64;
            let dbic = n_h * (ssr1 / ssr0).ln() + k * n_h.ln();
            let s = &mut scored[ci];
            s.fitted = Some(
                f.names
                    .iter()
                    .zip(&f.values)
                    .skip(f.n_recal)
                    .map(|(n, v)| (n.clone(), *v))
                    .collect(),
            );
            s.delta_bic = Some(dbic);
            s.held_out_rms = Some(noise_ratio(&f.hold));
            let explains = ssr0 - ssr1 >= EXCESS_EXPLAINED * (ssr0 - n_h).max(0.0)
                && constant_where_claimed(&record, &current_pred, &cands[ci])
                && present(&cands[ci], &f);
            if dbic < -10.0 && explains && best.as_ref().is_none_or(|b| dbic < b.2) {
                best = Some((ci, f, dbic));
            }
        }
        let Some((ci, f, _)) = best else {
            break;
        };
        scored[ci].accepted = true;
        accepted.push(ci);
        let c = &cands[ci];
        // Fold the accepted effect into the current model.
        match &c.effect {
            Effect::Element(_) | Effect::Property => {
                catalogue::install(&mut current, input.case, c);
                for (n, v) in f.names.iter().zip(&f.values) {
                    if !n.starts_with("sensor.") {
                        clonk_model::params::set(&mut current, n, *v)
                            .map_err(|e| model_err(e.to_string()))?;
                    }
                }
            }
            Effect::Sensor { channel, kind } => {
                sensor_effects.push((*channel, *kind, f.values[f.values.len() - 1]));
            }
        }
        if c.effect.is_physical() {
            current_fitted = f
                .names
                .iter()
                .zip(&f.values)
                .zip(&f.sigmas)
                .take(f.n_recal)
                .map(|((n, v), s)| (n.clone(), *v, *s))
                .collect();
        }
        effect_values.insert(
            ci,
            (
                f.values[f.n_recal..].to_vec(),
                f.sigmas[f.n_recal..].to_vec(),
            ),
        );
        current_pred = f.pred;
        q_now = noise_ratio(&weighted(&record, &current_pred, &record.all()));
        q_hold = noise_ratio(&weighted(&record, &current_pred, &record.held));
    }

    for &ci in &accepted {
        let c = &cands[ci];
        let (v, s) = &effect_values[&ci];
        verdict.push(Finding {
            physics: c.physics.to_string(),
            location: c.location.clone(),
            parameters: c
                .params
                .iter()
                .zip(v)
                .map(|(p, x)| (short(&p.name), *x))
                .collect(),
            uncertainty: c
                .params
                .iter()
                .zip(s)
                .map(|(p, x)| (short(&p.name), *x))
                .collect(),
            note: format!("{} fitted", c.label()),
        });
    }
    let q_all_before = noise_ratio(&weighted(&record, &before_pred, &record.all()));
    if accepted.is_empty() && q_all_before <= FITS_TO_NOISE {
        verdict.push(Finding {
            physics: "none".into(),
            location: String::new(),
            parameters: recal.iter().map(|r| (r.name.clone(), r.value)).collect(),
            uncertainty: recal.iter().map(|r| (r.name.clone(), r.sigma)).collect(),
            note: format!(
                "the recalibrated model fits the record to its noise ({q_all_before:.2}× noise over the record, {q_before:.2}× on the held-out part)"
            ),
        });
    } else if q_hold > FITS_TO_NOISE * 1.4 || accepted.is_empty() {
        verdict.push(Finding {
            physics: "unexplained".into(),
            location: report::worst_channel(&record, &current_pred),
            parameters: BTreeMap::new(),
            uncertainty: BTreeMap::new(),
            note: format!(
                "a mismatch of {q_hold:.2}× the noise remains on the held-out part that no candidate of the catalogue removes"
            ),
        });
    }
    for s in &scored {
        let c = cands
            .iter()
            .find(|c| c.physics == s.physics && c.location == s.location);
        let physical = c.is_some_and(|c| c.effect.is_physical());
        let listed = verdict.iter().any(|f| {
            f.location == s.location
                && (f.physics == s.physics
                    || (f.physics == "not_identifiable"
                        && f.note.starts_with(&format!("{}:", s.physics))))
        });
        if physical && s.error.is_none() && s.sensitivity < SENSITIVITY_FLOOR && !listed {
            verdict.push(Finding {
                physics: "not_identifiable".into(),
                location: s.location.clone(),
                parameters: BTreeMap::new(),
                uncertainty: BTreeMap::new(),
                note: format!(
                    "{}: a plausible amount changes the record by {:.2} noise units in norm; this record cannot show it",
                    s.physics, s.sensitivity
                ),
            });
        }
    }

    // The updated model.
    let provenance = format!(
        "fitted by clonk diagnose from {}",
        input.recording.source.display()
    );
    let mut doc = clonk_model::edit::ModelText::parse(input.model_text)
        .map_err(|e| model_err(e.to_string()))?;
    let recal_final: Vec<(String, f64, f64)> = if current_fitted.is_empty() {
        recal
            .iter()
            .map(|r| (r.name.clone(), r.value, r.sigma))
            .collect()
    } else {
        current_fitted.clone()
    };
    for (n, v, s) in &recal_final {
        doc.set(
            n,
            *v,
            &format!(
                "recalibrated by clonk diagnose from {}, ± {s:.2e} (1σ)",
                input.recording.source.display()
            ),
        )
        .map_err(|e| model_err(e.to_string()))?;
    }
    for &ci in &accepted {
        let (v, sd) = &effect_values[&ci];
        if let Some(t) = catalogue::force_toml(&current, &cands[ci], v, &provenance) {
            doc.add_force(input.case, &t)
                .map_err(|e| model_err(e.to_string()))?;
        }
        if matches!(cands[ci].effect, Effect::Property) {
            for ((p, x), s) in cands[ci].params.iter().zip(v).zip(sd) {
                doc.set(&p.name, *x, &format!("{provenance}, ± {s:.2e} (1σ)"))
                    .map_err(|e| model_err(e.to_string()))?;
            }
        }
    }
    let recalibration = recal
        .iter()
        .map(|r| {
            let f = recal_final.iter().find(|x| x.0 == r.name);
            Recalibrated {
                name: r.name.clone(),
                nominal: r.nominal,
                value: f.map_or(r.value, |x| x.1),
                sigma: f.map_or(r.sigma, |x| x.2),
            }
        })
        .collect();
    let before_ch = per_channel_nrmse(&record, &before_pred);
    let after_ch = per_channel_nrmse(&record, &current_pred);
    let channels = record
        .channels
        .iter()
        .enumerate()
        .map(|(k, c)| ChannelReport {
            name: c.name.clone(),
            unit: c.unit.clone(),
            noise: c.sigma,
            nrmse_before: before_ch[k],
            nrmse_after: after_ch[k],
        })
        .collect();
    let curves = report::curves(&record, &nominal_pred, &before_pred, &current_pred);
    let t = &record.time;
    let report = Report {
        model: input.model.name.clone(),
        case: input.case.to_string(),
        recording: input.recording.source.display().to_string(),
        verdict,
        nrmse_before,
        nrmse_after: nrmse(&record, &current_pred),
        nrmse_nominal,
        noise_ratio_before: q_before,
        noise_ratio_after: q_hold,
        noise_level: record
            .channels
            .iter()
            .map(|c| (c.name.clone(), c.sigma))
            .collect(),
        channels,
        recalibration,
        candidates: scored,
        evidence,
        residual_map,
        ignored_channels: record.ignored.clone(),
        unrecorded_sensors: record.unrecorded.clone(),
        span: [t[0], t[t.len() - 1]],
        held_out_windows: record.held_windows.clone(),
        model_runs: runs,
    };
    progress(&format!(
        "verdict: {} (held-out NRMSE {:.4} -> {:.4})",
        report
            .verdict
            .iter()
            .map(|f| if f.location.is_empty() {
                f.physics.clone()
            } else {
                format!("{} at {}", f.physics, f.location)
            })
            .collect::<Vec<_>>()
            .join("; "),
        report.nrmse_before,
        report.nrmse_after
    ));
    Ok(Diagnosis {
        report,
        updated_model: doc.to_string(),
        curves,
        sensor_effects,
    })
}

/// `force.diagnosed_friction_x.torque` → `torque`; `sensor.a.offset` → `offset`.
fn short(path: &str) -> String {
    path.rsplit('.').next().unwrap_or(path).to_string()
}

/// The held-out NRMSE of `model` against `record` with sensor effects
/// applied: what a re-simulation of the updated model gives.
pub fn held_out_nrmse(
    model: &Model,
    case: &str,
    recording: &Recording,
    held_out: f64,
    sensor_effects: &[(usize, SensorEffect, f64)],
) -> Result<f64> {
    let record = record::align(model, case, recording, held_out)?;
    let m = on_record_grid(model, case, &record);
    let sim = simulate(&m, case).map_err(|reason| DiagnoseError::Spec {
        item: format!("model `{}`", model.name),
        reason,
    })?;
    Ok(nrmse(
        &record,
        &predict_channels(&sim, &record, sensor_effects),
    ))
}

fn recalibrate(
    model: &Model,
    case: &str,
    record: &Record,
    opts: &Options,
    progress: &mut Progress<'_>,
    runs: &mut usize,
) -> Result<Vec<Recalibrated>> {
    let all = recalibration_params(model, case);
    // Screening: drop the entries the record does not see (a 1 % change
    // moves the fitting residual by less than 0.1 noise units in norm).
    let base = Setup::new(model.clone(), case, record);
    let r0 =
        base.residual(&[], &record.fit)
            .map_err(|reason| DiagnoseError::InitialEvaluation {
                params: "nominal".into(),
                reason,
            })?;
    let sens: Vec<f64> = all
        .par_iter()
        .map(|(n, v)| {
            let mut m = model.clone();
            if clonk_model::params::set(&mut m, n, v * 1.01).is_err() {
                return 0.0;
            }
            let s = Setup::new(m, case, record);
            s.residual(&[], &record.fit)
                .map(|r| {
                    r.iter()
                        .zip(&r0)
                        .map(|(a, b)| (a - b).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .unwrap_or(0.0)
        })
        .collect();
    *runs += all.len() + 1;
    let keep: Vec<(String, f64)> = all
        .into_iter()
        .zip(&sens)
        .filter(|(_, s)| **s > 0.1)
        .map(|(p, _)| p)
        .collect();
    if keep.is_empty() {
        return Ok(Vec::new());
    }
    progress(&format!(
        "recalibrating {} of the model's own entries: {}",
        keep.len(),
        keep.iter()
            .map(|k| k.0.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let mut setup = Setup::new(model.clone(), case, record);
    setup.model_params = keep.iter().map(|k| k.0.clone()).collect();
    let params: Vec<Parameter> = keep
        .iter()
        .map(|(n, v)| recal_parameter(model, n, *v))
        .collect();
    let problem = Problem::new(params, |v: &[f64]| setup.residual(v, &record.fit));
    let fit = lsq::solve(&problem, &lm_options(opts))?;
    *runs += fit.evaluations;
    Ok(keep
        .iter()
        .enumerate()
        .map(|(i, (n, v))| Recalibrated {
            name: n.clone(),
            nominal: *v,
            value: fit.values[i],
            sigma: fit.std_errors[i],
        })
        .collect())
}

/// Sensitivity and score of every candidate at the recalibrated model.
fn score(
    model: &Model,
    case: &str,
    record: &Record,
    cands: &[Candidate],
    base: &Sim,
    r_fit: &[f64],
    runs: &mut usize,
) -> Vec<Scored> {
    let base_pred = predict_channels(base, record, &[]);
    let base_all = weighted(record, &base_pred, &record.all());
    let base_fit = weighted(record, &base_pred, &record.fit);
    let r0_ssr = ssr(r_fit).max(f64::MIN_POSITIVE);
    let out: Vec<Scored> = cands
        .par_iter()
        .map(|c| {
            let changed: std::result::Result<Vec<Vec<f64>>, String> = match &c.effect {
                Effect::Element(_) => {
                    let mut m = model.clone();
                    catalogue::install(&mut m, case, c);
                    simulate(&m, case).map(|s| predict_channels(&s, record, &[]))
                }
                Effect::Property => {
                    let mut m = model.clone();
                    let set = c
                        .params
                        .iter()
                        .zip(c.absent.iter().zip(&c.scale))
                        .try_for_each(|(p, (a, d))| {
                            clonk_model::params::set(&mut m, &p.name, a + d)
                                .map_err(|e| e.to_string())
                        });
                    set.and_then(|()| simulate(&m, case).map(|s| predict_channels(&s, record, &[])))
                }
                Effect::Sensor { channel, kind } => Ok(predict_channels(
                    base,
                    record,
                    &[(*channel, *kind, c.absent[0] + c.scale[0])],
                )),
            };
            let error = changed.as_ref().err().cloned();
            let (sensitivity, score) = match changed {
                Err(_) => (0.0, 0.0),
                Ok(p) => {
                    let all = weighted(record, &p, &record.all());
                    let d: Vec<f64> = all.iter().zip(&base_all).map(|(a, b)| a - b).collect();
                    let sens = ssr(&d).sqrt();
                    let d_fit: Vec<f64> = weighted(record, &p, &record.fit)
                        .iter()
                        .zip(&base_fit)
                        .map(|(a, b)| a - b)
                        .collect();
                    let jr: f64 = d_fit.iter().zip(r_fit).map(|(a, b)| a * b).sum();
                    let jj: f64 = d_fit.iter().map(|a| a * a).sum();
                    // The step along d that minimises the fitting SSR, and
                    // its gain; a step that must be negative (against the
                    // parameter's sign) removes nothing for a positive
                    // parameter.
                    let alpha = if jj > 0.0 { -jr / jj } else { 0.0 };
                    let signed_ok = alpha > 0.0
                        || matches!(
                            c.effect,
                            Effect::Sensor {
                                kind: SensorEffect::Offset | SensorEffect::Gain,
                                ..
                            }
                        );
                    let gain = if signed_ok && jj > 0.0 {
                        jr * jr / jj
                    } else {
                        0.0
                    };
                    (sens, (gain / r0_ssr).min(1.0))
                }
            };
            Scored {
                physics: c.physics.to_string(),
                location: c.location.clone(),
                sensitivity,
                score,
                fitted: None,
                delta_bic: None,
                held_out_rms: None,
                accepted: false,
                error,
            }
        })
        .collect();
    *runs += cands.iter().filter(|c| c.effect.is_physical()).count();
    out
}

/// A sensor offset is a bias of the whole record: the channel's mean
/// residual has the same sign, and is above its own scatter, in at least 8
/// of the 10 time windows. A bias that appears only where the motion stops
/// (a joint that sticks) is physics, not the sensor. Other candidates pass.
fn constant_where_claimed(record: &Record, pred: &[Vec<f64>], c: &Candidate) -> bool {
    let Effect::Sensor {
        channel,
        kind: SensorEffect::Offset,
    } = c.effect
    else {
        return true;
    };
    let ch = &record.channels[channel];
    let n = record.time.len();
    let means: Vec<(f64, f64)> = (0..record::BLOCKS)
        .map(|b| {
            let (a, z) = (b * n / record::BLOCKS, (b + 1) * n / record::BLOCKS);
            let m = (a..z)
                .map(|i| ch.measured[i] - pred[channel][i])
                .sum::<f64>()
                / (z - a).max(1) as f64;
            (m, ch.sigma / ((z - a).max(1) as f64).sqrt())
        })
        .collect();
    let total: f64 = means.iter().map(|m| m.0).sum();
    means
        .iter()
        .filter(|(m, e)| m.signum() == total.signum() && m.abs() > 3.0 * e)
        .count()
        >= 8
}

/// Whether the fitted effect is there at all: some parameter departs from
/// its "absent" value by more than 5 % of the plausible size and by more
/// than twice its standard error. (A joint fit that improves only by moving
/// the recalibrated entries, with the effect at nothing, names no physics.)
fn present(c: &Candidate, f: &CandidateFit) -> bool {
    c.absent
        .iter()
        .zip(&c.scale)
        .zip(f.values[f.n_recal..].iter().zip(&f.sigmas[f.n_recal..]))
        .any(|((a, d), (v, s))| {
            let dep = (v - a).abs();
            dep > 0.05 * d.abs() && s.is_finite() && dep > 2.0 * s
        })
}

/// Sizes tried by the screening grid, in units of the plausible size.
const GRID: [f64; 8] = [0.1, 0.2, 0.35, 0.6, 1.0, 1.7, 3.0, 5.0];

/// A screened candidate: index, (share of the fitting residual removed,
/// fitted values) when its fit ran, model runs.
type Screened = (usize, Option<(f64, Vec<f64>)>, usize);

/// The prediction of the current model (the screening's reference).
fn current_pred_screen(
    current: &Model,
    case: &str,
    record: &Record,
    sensor_effects: &[(usize, SensorEffect, f64)],
    runs: &mut usize,
) -> Option<Vec<Vec<f64>>> {
    *runs += 1;
    simulate(current, case)
        .ok()
        .map(|s| predict_channels(&s, record, sensor_effects))
}

/// The candidates fitted in full: the best `n` element candidates and the
/// best `n` sensor candidates by score, sensitive ones only, not yet
/// accepted, at most one per (physics, location).
fn shortlist(scored: &[Scored], cands: &[Candidate], accepted: &[usize], n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..cands.len())
        .filter(|i| {
            !accepted.contains(i)
                && scored[*i].sensitivity >= SENSITIVITY_FLOOR
                && scored[*i].score > 0.01
        })
        .filter(|i| {
            !accepted.iter().any(|a| {
                cands[*a].location == cands[*i].location && cands[*a].physics == cands[*i].physics
            })
        })
        .collect();
    order.sort_by(|a, b| scored[*b].score.total_cmp(&scored[*a].score));
    let elements = order
        .iter()
        .copied()
        .filter(|i| cands[*i].effect.is_physical())
        .take(n);
    let sensors = order
        .iter()
        .copied()
        .filter(|i| matches!(cands[*i].effect, Effect::Sensor { .. }))
        .take(n);
    elements.chain(sensors).collect()
}

struct CandidateFit {
    names: Vec<String>,
    values: Vec<f64>,
    sigmas: Vec<f64>,
    /// Leading entries that are recalibrated model parameters.
    n_recal: usize,
    pred: Vec<Vec<f64>>,
    hold: Vec<f64>,
    runs: usize,
}

/// Fits candidate `c` on the fitting part: an element together with the
/// recalibrated parameters, a sensor effect alone on the current run.
fn fit_candidate(
    current: &Model,
    case: &str,
    record: &Record,
    c: &Candidate,
    recal: &[Recalibrated],
    sensor_effects: &[(usize, SensorEffect, f64)],
    opts: &Options,
) -> std::result::Result<CandidateFit, String> {
    let mut m = current.clone();
    catalogue::install(&mut m, case, c);
    let mut setup = Setup::new(m, case, record);
    setup.fixed_sensor = sensor_effects.to_vec();
    let mut params: Vec<Parameter> = Vec::new();
    let mut n_recal = 0;
    match &c.effect {
        Effect::Element(_) | Effect::Property => {
            for r in recal {
                let v = clonk_model::params::get(current, &r.name).map_err(|e| e.to_string())?;
                params.push(recal_parameter(current, &r.name, r.nominal).starting_at(v));
                setup.model_params.push(r.name.clone());
            }
            n_recal = params.len();
            for p in &c.params {
                params.push(p.clone());
                setup.model_params.push(p.name.clone());
            }
        }
        Effect::Sensor { channel, kind } => {
            params.extend(c.params.iter().cloned());
            setup.sensor_params.push((*channel, *kind));
        }
    }
    let setup = setup.cache()?;
    let problem = Problem::new(params.clone(), |v: &[f64]| setup.residual(v, &record.fit));
    let fit = lsq::solve(&problem, &lm_options(opts)).map_err(|e| e.to_string())?;
    let pred = setup.predict(&fit.values)?;
    let hold = weighted(record, &pred, &record.held);
    Ok(CandidateFit {
        names: params.iter().map(|p| p.name.clone()).collect(),
        values: fit.values,
        sigmas: fit.std_errors,
        n_recal,
        pred,
        hold,
        runs: fit.evaluations + 1,
    })
}
