//! Targets: what a fitted model must reproduce, each turning a simulated
//! [`Response`] into weighted residuals; the [`Objective`] stacks them and
//! hands the least-squares solver one closure.
//!
//! The model side supplies `simulate: params → Response` (modes from a
//! linearisation, channels from a transient); this module knows nothing of
//! how it is computed.
//!
//! Residuals are differences divided by the standard deviation the user
//! gives for that kind of quantity, so that the sum of squares is a χ² and
//! targets of different units can be stacked:
//! - frequency: `(f_sim − f_meas) / (σ_f,rel · f_meas)`;
//! - damping ratio: `(ζ_sim − ζ_meas) / (σ_ζ,rel · ζ_meas)`;
//! - mode-shape magnitude: both shapes as magnitudes normalised to unit
//!   Euclidean norm over the measured coordinates,
//!   `(|φ_sim,i| − |φ_meas,i|) / σ_φ`;
//! - time history: the simulated channel linearly interpolated at the
//!   measured sample times inside the window, `(y_sim − y_meas) / σ_y`.
//!
//! Modes are paired by the modal assurance criterion of the magnitudes,
//! `MAC = (Σ|a_i||b_i|)² / (Σa_i² Σb_i²)` (Allemang & Brown 1982), greedily
//! by decreasing score, each simulated mode used once; see [`Pairing`].

use serde::{Deserialize, Serialize};

use crate::error::{DiagnoseError, Result};
use crate::lsq::{solve, FitReport, LmOptions, Parameter, Problem};

/// One simulated mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// Damped natural frequency (Hz).
    pub frequency: f64,
    /// Damping ratio (fraction).
    pub damping_ratio: f64,
    /// Shape at the coordinates the targets refer to (any scaling, any
    /// sign; magnitudes are compared).
    pub shape: Vec<f64>,
}

/// One simulated time history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Channel {
    pub name: String,
    /// Sample times (s), strictly increasing.
    pub time: Vec<f64>,
    pub values: Vec<f64>,
}

/// Modes of another configuration or load case (e.g. seed 000 Case 2),
/// selected by [`ModalTarget::mode_set`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeSet {
    pub name: String,
    pub modes: Vec<Mode>,
}

/// What the model side returns for one parameter vector.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Response {
    /// Modes of the (first) configuration.
    pub modes: Vec<Mode>,
    pub channels: Vec<Channel>,
    /// Modes of further configurations, by name.
    #[serde(default)]
    pub mode_sets: Vec<ModeSet>,
}

impl Response {
    /// The modes a target refers to: `None` for [`Response::modes`], else
    /// the mode set of that name.
    pub fn modes_of(&self, set: Option<&str>) -> Option<&[Mode]> {
        match set {
            None => Some(&self.modes),
            Some(name) => self
                .mode_sets
                .iter()
                .find(|s| s.name == name)
                .map(|s| s.modes.as_slice()),
        }
    }
    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }
}

/// A quantity the model must reproduce.
pub trait Target: Send + Sync {
    /// Name used in reports and errors.
    fn name(&self) -> &str;
    /// Number of residuals (fixed for the life of the target).
    fn len(&self) -> usize;
    /// True if the target has no residuals.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// One label per residual (`mode 1 frequency`, `torque @ 0.125 s`).
    fn labels(&self) -> Vec<String>;
    /// Append the weighted residuals for `response` to `out`.
    fn residuals_into(&self, response: &Response, out: &mut Vec<f64>) -> Result<()>;
}

/// A measured mode: frequency, and optionally damping and shape magnitudes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredMode {
    /// Hz.
    pub frequency: f64,
    /// Fraction; `None` leaves damping out of the fit.
    pub damping_ratio: Option<f64>,
    /// Magnitudes at the coordinates of [`Mode::shape`]; `None` leaves the
    /// shape out.
    pub shape: Option<Vec<f64>>,
}

/// How measured modes find their simulated partners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Pairing {
    /// Greedy by score `MAC − 0.1 |ln(f_sim/f_meas)|` (frequency closeness
    /// only, `−|ln(f_sim/f_meas)|`, for a mode without shape).
    Mac,
    /// Greedy by `−|ln(f_sim/f_meas)|`.
    Frequency,
    /// The i-th measured mode with the i-th simulated mode in ascending
    /// frequency.
    Order,
}

/// Frequencies, damping ratios and mode-shape magnitudes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalTarget {
    pub name: String,
    pub modes: Vec<MeasuredMode>,
    /// Relative standard deviation of a frequency (default 0.01).
    pub frequency_rel_sigma: f64,
    /// Relative standard deviation of a damping ratio (default 0.1).
    pub damping_rel_sigma: f64,
    /// Standard deviation of a normalised shape magnitude (default 0.05).
    pub shape_sigma: f64,
    pub pairing: Pairing,
    /// Compare with the mode set of this name instead of
    /// [`Response::modes`].
    #[serde(default)]
    pub mode_set: Option<String>,
}

/// Modal assurance criterion of the magnitudes of two shapes.
pub fn mac_magnitude(a: &[f64], b: &[f64]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| x.abs() * y.abs()).sum();
    let aa: f64 = a.iter().map(|x| x * x).sum();
    let bb: f64 = b.iter().map(|x| x * x).sum();
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        ab * ab / (aa * bb)
    }
}

fn unit_magnitudes(a: &[f64]) -> Vec<f64> {
    let n = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    a.iter()
        .map(|x| if n > 0.0 { x.abs() / n } else { 0.0 })
        .collect()
}

impl ModalTarget {
    /// A modal target with the default standard deviations and MAC pairing.
    pub fn new(name: &str, modes: Vec<MeasuredMode>) -> Result<Self> {
        let t = Self {
            name: name.to_string(),
            modes,
            frequency_rel_sigma: 0.01,
            damping_rel_sigma: 0.1,
            shape_sigma: 0.05,
            pairing: Pairing::Mac,
            mode_set: None,
        };
        t.validate()?;
        Ok(t)
    }

    fn err(&self, reason: String) -> DiagnoseError {
        DiagnoseError::Target {
            target: self.name.clone(),
            reason,
        }
    }

    /// Check a target built by hand or deserialised (`new` calls this).
    pub fn validate(&self) -> Result<()> {
        if self.modes.is_empty() {
            return Err(self.err("no measured modes".into()));
        }
        for (i, m) in self.modes.iter().enumerate() {
            if !(m.frequency > 0.0 && m.frequency.is_finite()) {
                return Err(self.err(format!(
                    "mode {}: frequency {} must be > 0",
                    i + 1,
                    m.frequency
                )));
            }
            if let Some(z) = m.damping_ratio {
                if !(z > 0.0 && z.is_finite()) {
                    return Err(self.err(format!(
                        "mode {}: damping ratio {z} must be > 0 (residuals are relative)",
                        i + 1
                    )));
                }
            }
            if let Some(s) = &m.shape {
                if s.iter().all(|x| *x == 0.0) {
                    return Err(self.err(format!("mode {}: shape is all zeros", i + 1)));
                }
            }
        }
        for (what, v) in [
            ("frequency_rel_sigma", self.frequency_rel_sigma),
            ("damping_rel_sigma", self.damping_rel_sigma),
            ("shape_sigma", self.shape_sigma),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(self.err(format!("{what} = {v} must be > 0")));
            }
        }
        Ok(())
    }

    /// For each measured mode, the index of its simulated partner and the
    /// MAC of the pair (NaN without a measured shape).
    pub fn pair(&self, simulated: &[Mode]) -> Result<Vec<(usize, f64)>> {
        let nm = self.modes.len();
        if simulated.len() < nm {
            return Err(self.err(format!(
                "{nm} measured modes but the model gave {}",
                simulated.len()
            )));
        }
        let mac = |j: usize, k: usize| -> f64 {
            match &self.modes[j].shape {
                Some(s) if s.len() == simulated[k].shape.len() => {
                    mac_magnitude(s, &simulated[k].shape)
                }
                _ => f64::NAN,
            }
        };
        for (j, m) in self.modes.iter().enumerate() {
            if let Some(s) = &m.shape {
                if let Some(k) = simulated.iter().position(|x| x.shape.len() != s.len()) {
                    return Err(self.err(format!(
                        "mode {}: shape has {} coordinates, simulated mode {} has {}",
                        j + 1,
                        s.len(),
                        k + 1,
                        simulated[k].shape.len()
                    )));
                }
            }
        }
        let mut out = vec![(usize::MAX, f64::NAN); nm];
        if self.pairing == Pairing::Order {
            let mut idx: Vec<usize> = (0..simulated.len()).collect();
            idx.sort_by(|&a, &b| simulated[a].frequency.total_cmp(&simulated[b].frequency));
            for j in 0..nm {
                out[j] = (idx[j], mac(j, idx[j]));
            }
            return Ok(out);
        }
        let mut cand = Vec::with_capacity(nm * simulated.len());
        for j in 0..nm {
            for (k, s) in simulated.iter().enumerate() {
                let df = (s.frequency / self.modes[j].frequency).ln().abs();
                let df = if df.is_finite() { df } else { f64::INFINITY };
                let m = mac(j, k);
                let score = match self.pairing {
                    Pairing::Mac if m.is_finite() => m - 0.1 * df,
                    _ => -df,
                };
                cand.push((score, j, k));
            }
        }
        cand.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut used = vec![false; simulated.len()];
        for (_, j, k) in cand {
            if out[j].0 == usize::MAX && !used[k] {
                used[k] = true;
                out[j] = (k, mac(j, k));
            }
        }
        Ok(out)
    }
}

impl Target for ModalTarget {
    fn name(&self) -> &str {
        &self.name
    }
    fn len(&self) -> usize {
        self.modes
            .iter()
            .map(|m| {
                1 + usize::from(m.damping_ratio.is_some()) + m.shape.as_ref().map_or(0, Vec::len)
            })
            .sum()
    }
    fn labels(&self) -> Vec<String> {
        let mut v = Vec::new();
        for (j, m) in self.modes.iter().enumerate() {
            v.push(format!("{} mode {} frequency", self.name, j + 1));
            if m.damping_ratio.is_some() {
                v.push(format!("{} mode {} damping", self.name, j + 1));
            }
            if let Some(s) = &m.shape {
                for i in 0..s.len() {
                    v.push(format!("{} mode {} shape {}", self.name, j + 1, i + 1));
                }
            }
        }
        v
    }
    fn residuals_into(&self, response: &Response, out: &mut Vec<f64>) -> Result<()> {
        let sim = response.modes_of(self.mode_set.as_deref()).ok_or_else(|| {
            self.err(format!(
                "the model gave no mode set {:?}",
                self.mode_set.as_deref().unwrap_or_default()
            ))
        })?;
        let pairs = self.pair(sim)?;
        for (j, m) in self.modes.iter().enumerate() {
            let s = &sim[pairs[j].0];
            out.push((s.frequency - m.frequency) / (self.frequency_rel_sigma * m.frequency));
            if let Some(z) = m.damping_ratio {
                out.push((s.damping_ratio - z) / (self.damping_rel_sigma * z));
            }
            if let Some(shape) = &m.shape {
                let a = unit_magnitudes(shape);
                let b = unit_magnitudes(&s.shape);
                out.extend(a.iter().zip(&b).map(|(x, y)| (y - x) / self.shape_sigma));
            }
        }
        Ok(())
    }
}

/// A recorded channel compared sample by sample with a simulated one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeHistoryTarget {
    pub name: String,
    /// Name of the simulated channel in [`Response::channels`].
    pub channel: String,
    /// Measured sample times (s), strictly increasing.
    pub time: Vec<f64>,
    pub values: Vec<f64>,
    /// Standard deviation of the measurement noise (channel unit).
    pub sigma: f64,
    /// Compare only `t0 ≤ t ≤ t1`.
    pub window: Option<(f64, f64)>,
}

impl TimeHistoryTarget {
    /// A target over the whole record.
    pub fn new(
        name: &str,
        channel: &str,
        time: Vec<f64>,
        values: Vec<f64>,
        sigma: f64,
    ) -> Result<Self> {
        let err = |reason: String| DiagnoseError::Target {
            target: name.to_string(),
            reason,
        };
        if time.len() != values.len() {
            return Err(err(format!(
                "{} times but {} values",
                time.len(),
                values.len()
            )));
        }
        if let Some(i) = time
            .windows(2)
            .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(err(format!(
                "sample times not strictly increasing at sample {} ({} then {})",
                i + 1,
                time[i],
                time[i + 1]
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(err(format!("value {i} is not finite")));
        }
        if !(sigma > 0.0 && sigma.is_finite()) {
            return Err(err(format!("sigma = {sigma} must be > 0")));
        }
        if time.is_empty() {
            return Err(err("no samples".into()));
        }
        Ok(Self {
            name: name.to_string(),
            channel: channel.to_string(),
            time,
            values,
            sigma,
            window: None,
        })
    }

    /// Restrict the comparison to `t0 ≤ t ≤ t1`.
    pub fn with_window(mut self, t0: f64, t1: f64) -> Result<Self> {
        self.window = Some((t0, t1));
        if self.selected().next().is_none() {
            return Err(DiagnoseError::Target {
                target: self.name.clone(),
                reason: format!("no samples in the window [{t0}, {t1}] s"),
            });
        }
        Ok(self)
    }
}

impl TimeHistoryTarget {
    /// Indices of the samples inside the window.
    fn selected(&self) -> impl Iterator<Item = usize> + '_ {
        let (t0, t1) = self.window.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        (0..self.time.len()).filter(move |&i| self.time[i] >= t0 && self.time[i] <= t1)
    }
}

/// Linear interpolation of `(t, y)` at `x`, `t` increasing; `None` outside.
fn interp(t: &[f64], y: &[f64], x: f64) -> Option<f64> {
    let n = t.len();
    if n == 0 || x < t[0] || x > t[n - 1] {
        return None;
    }
    let i = t.partition_point(|&v| v <= x);
    if i == n {
        return Some(y[n - 1]);
    }
    let (t0, t1) = (t[i - 1], t[i]);
    let w = (x - t0) / (t1 - t0);
    Some(y[i - 1] + w * (y[i] - y[i - 1]))
}

impl Target for TimeHistoryTarget {
    fn name(&self) -> &str {
        &self.name
    }
    fn len(&self) -> usize {
        self.selected().count()
    }
    fn labels(&self) -> Vec<String> {
        self.selected()
            .map(|i| format!("{} @ {} s", self.name, self.time[i]))
            .collect()
    }
    fn residuals_into(&self, response: &Response, out: &mut Vec<f64>) -> Result<()> {
        let err = |reason: String| DiagnoseError::Target {
            target: self.name.clone(),
            reason,
        };
        let c = response.channel(&self.channel).ok_or_else(|| {
            let names: Vec<&str> = response.channels.iter().map(|c| c.name.as_str()).collect();
            err(format!(
                "the model gave no channel {:?} (channels: {})",
                self.channel,
                names.join(", ")
            ))
        })?;
        if c.time.len() != c.values.len() || c.time.is_empty() {
            return Err(err(format!(
                "simulated channel {:?} has {} times and {} values",
                c.name,
                c.time.len(),
                c.values.len()
            )));
        }
        for i in self.selected() {
            let t = self.time[i];
            let y = interp(&c.time, &c.values, t).ok_or_else(|| {
                err(format!(
                    "simulated channel {:?} covers [{}, {}] s, the target needs {t} s",
                    c.name,
                    c.time[0],
                    c.time[c.time.len() - 1]
                ))
            })?;
            out.push((y - self.values[i]) / self.sigma);
        }
        Ok(())
    }
}

/// Fit quality of one target: RMS of its weighted residuals (≈ 1 when the
/// model explains the data to the stated noise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetFit {
    pub target: String,
    pub residuals: usize,
    pub rms: f64,
}

/// The stacked targets of a fit.
#[derive(Default)]
pub struct Objective {
    targets: Vec<Box<dyn Target>>,
}

/// The result of [`fit`]: the solver's report and each target's fit before
/// and after.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitOutcome {
    pub report: FitReport,
    pub before: Vec<TargetFit>,
    pub after: Vec<TargetFit>,
}

impl Objective {
    /// An objective without targets.
    pub fn new() -> Self {
        Self::default()
    }
    /// Add a target.
    pub fn push(&mut self, target: impl Target + 'static) {
        self.targets.push(Box::new(target));
    }
    /// Add a target (builder form).
    #[must_use]
    pub fn with(mut self, target: impl Target + 'static) -> Self {
        self.push(target);
        self
    }
    /// The targets.
    pub fn targets(&self) -> &[Box<dyn Target>] {
        &self.targets
    }
    /// Total number of residuals.
    pub fn len(&self) -> usize {
        self.targets.iter().map(|t| t.len()).sum()
    }
    /// True without residuals.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Labels of all residuals, in order.
    pub fn labels(&self) -> Vec<String> {
        self.targets.iter().flat_map(|t| t.labels()).collect()
    }
    /// All weighted residuals for `response`.
    pub fn residuals(&self, response: &Response) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(self.len());
        for t in &self.targets {
            let before = out.len();
            t.residuals_into(response, &mut out)?;
            if out.len() - before != t.len() {
                return Err(DiagnoseError::Target {
                    target: t.name().to_string(),
                    reason: format!(
                        "gave {} residuals, declared {}",
                        out.len() - before,
                        t.len()
                    ),
                });
            }
        }
        Ok(out)
    }
    /// Each target's RMS weighted residual for `response`.
    pub fn breakdown(&self, response: &Response) -> Result<Vec<TargetFit>> {
        let mut v = Vec::new();
        for t in &self.targets {
            let mut out = Vec::new();
            t.residuals_into(response, &mut out)?;
            let rms = (out.iter().map(|x| x * x).sum::<f64>() / out.len().max(1) as f64).sqrt();
            v.push(TargetFit {
                target: t.name().to_string(),
                residuals: out.len(),
                rms,
            });
        }
        Ok(v)
    }
    /// The least-squares problem `params → residuals(simulate(params))`.
    pub fn problem<'a, S>(&'a self, params: Vec<Parameter>, simulate: S) -> Problem<'a>
    where
        S: Fn(&[f64]) -> std::result::Result<Response, String> + Sync + 'a,
    {
        Problem::new(params, move |p: &[f64]| {
            let r = simulate(p)?;
            self.residuals(&r).map_err(|e| e.to_string())
        })
    }
}

/// Each target's fit for one parameter vector: for held-out data (a second
/// objective built from the part of the recording not fitted), before and
/// after a fit.
pub fn evaluate<S>(objective: &Objective, simulate: S, params: &[f64]) -> Result<Vec<TargetFit>>
where
    S: Fn(&[f64]) -> std::result::Result<Response, String>,
{
    let r = simulate(params).map_err(|reason| DiagnoseError::Residual {
        reason: format!("model run for evaluation: {reason}"),
    })?;
    objective.breakdown(&r)
}

/// Fit `params` so that `simulate` reproduces the objective's targets;
/// reports each target's fit before and after (two extra model runs).
pub fn fit<S>(
    objective: &Objective,
    params: Vec<Parameter>,
    simulate: S,
    options: &LmOptions,
) -> Result<FitOutcome>
where
    S: Fn(&[f64]) -> std::result::Result<Response, String> + Sync,
{
    if objective.is_empty() {
        return Err(DiagnoseError::Residual {
            reason: "the objective has no targets".into(),
        });
    }
    let initial: Vec<f64> = params.iter().map(|p| p.initial).collect();
    let problem = objective.problem(params, &simulate);
    let report = solve(&problem, options)?;
    let run = |p: &[f64]| {
        simulate(p).map_err(|reason| DiagnoseError::Residual {
            reason: format!("model run for the before/after breakdown: {reason}"),
        })
    };
    let before = objective.breakdown(&run(&initial)?)?;
    let after = objective.breakdown(&run(&report.values)?)?;
    Ok(FitOutcome {
        report,
        before,
        after,
    })
}
