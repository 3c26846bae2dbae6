//! `clonk sweep MODEL --case NAME[,NAME…] --over PARAM=values… --metric M… [--shard i/N] --out FILE.h5`
//! and `clonk sweep merge FILES… --out FILE.h5`.
//!
//! Each grid point sets the swept parameters ([`clonk_model::params`]) on a
//! copy of the checked model, builds the load case, finds its initial state
//! and integrates it as `clonk simulate` does
//! ([`clonk_sim::run::run_until`]); the cases run in parallel (rayon,
//! through [`clonk_diagnose::sweep::run`]).
//!
//! Several load cases (`--case run8,run9,…`) make a first grid axis named
//! `case` whose values are the 0-based positions in that list; the file's
//! `load_case` attribute holds the list as given. This is how the runs of
//! seed 000 Table 4 (each run a released mass with its own measured initial
//! friction torque, i.e. two force laws per run) form one axis of one sweep.
//!
//! Metrics:
//!
//! - `impacts`: impacts in the run's contact-event log (all gear pairs)
//! - `impacts_single`, `impacts_double`, `pp_accel_max`,
//!   `effective_pp_accel`, `first_impact_time`, `solution_code`: the
//!   impact classification ([`clonk_diagnose::impact::classify`]) of the
//!   first mesh-force sensor, with the first angular-acceleration sensor for
//!   the peak-to-peak values; `solution_code` = 100·doubles + singles;
//!   `--rebound T` merges same-side bounces within T seconds into one impact
//! - `pp:S<k>`, `pp:D<k>.1`, `pp:D<k>.2` (k ≥ 1): the peak-to-peak
//!   acceleration after the k-th single-sided impact, after the first
//!   (opposite-side) and the second impact of the k-th double-sided impact
//!   (seed 000 Table 5 columns S1…, D1…); NaN when there is no such impact
//! - `impact_gap_min`: shortest time between two impacts (after merging
//!   rebounds); `rebound_gap_max`: longest time between a merged rebound and
//!   the impact before it (NaN without rebounds). A `--rebound` window
//!   between the two leaves the classification unchanged.
//! - `peak:<sensor>`: largest |value| of a sensor
//! - `final:<sensor>`: a sensor's last value

use crate::Outcome;
use clap::Parser;
use clonk_diagnose::impact::{classify, ImpactOptions, MeshSignal};
use clonk_diagnose::sweep::{self, Axis, CaseOutcome, Grid, Shard, SweepSpec};
use clonk_model::Model;
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "clonk sweep", about = "Parameter sweep of a load case")]
struct RunArgs {
    /// The model file (TOML).
    model: PathBuf,
    /// The load case to run, or several separated by commas (then a first
    /// grid axis `case` = 0-based position in this list).
    #[arg(long)]
    case: String,
    /// A swept parameter: `PATH=v1,v2,…` or `PATH=start:stop:n` (SI values;
    /// paths as `clonk_model::params`, e.g. `gear_pair.final_drive.backlash`).
    #[arg(long = "over", required = true, allow_hyphen_values = true)]
    over: Vec<String>,
    /// A metric (repeatable; see the module documentation).
    #[arg(long = "metric", required = true)]
    metric: Vec<String>,
    /// Run only shard i of N (0-based, round robin).
    #[arg(long)]
    shard: Option<String>,
    /// End time override (s), e.g. for a quick look.
    #[arg(long)]
    duration: Option<f64>,
    /// Impact classification: a same-side impact less than this many
    /// seconds after the previous one is a rebound of it (one clunk event;
    /// `clonk_diagnose::impact::ImpactOptions::rebound`). 0: none merged.
    #[arg(long, default_value_t = 0.0)]
    rebound: f64,
    /// The sweep file to write (HDF5).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Parser, Debug)]
#[command(name = "clonk sweep merge", about = "Join sweep shard files")]
struct MergeArgs {
    /// The shard files.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// The merged file to write.
    #[arg(long)]
    out: PathBuf,
    /// Accept missing cases.
    #[arg(long)]
    allow_partial: bool,
}

/// The grid axis of several load cases.
const CASE_AXIS: &str = "case";

const CLASSIFY: [(&str, &str); 6] = [
    ("impacts_single", "1"),
    ("impacts_double", "1"),
    ("pp_accel_max", "rad/s^2"),
    ("effective_pp_accel", "rad/s^2"),
    ("first_impact_time", "s"),
    ("solution_code", "1"),
];

/// `clonk sweep …` with the words after `sweep`.
pub fn main(args: &[String]) -> anyhow::Result<Outcome> {
    if args.first().map(String::as_str) == Some("merge") {
        let a = match MergeArgs::try_parse_from(args) {
            Ok(a) => a,
            Err(e) => {
                let _ = e.print();
                return Ok(bad(&e));
            }
        };
        return merge(&a);
    }
    let mut full = vec!["clonk sweep".to_string()];
    full.extend(args.iter().cloned());
    match RunArgs::try_parse_from(&full) {
        Ok(a) => run(&a),
        Err(e) => {
            let _ = e.print();
            Ok(bad(&e))
        }
    }
}

fn bad(e: &clap::Error) -> Outcome {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => Outcome::Ok,
        _ => Outcome::BadInput,
    }
}

fn merge(a: &MergeArgs) -> anyhow::Result<Outcome> {
    let table = match sweep::merge_files(&a.files, a.allow_partial) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
    };
    print!("{}", table.text_table());
    table.write(&a.out)?;
    println!(
        "merged {} files, {} cases into {}",
        a.files.len(),
        table.cases.len(),
        a.out.display()
    );
    Ok(Outcome::Ok)
}

/// What a metric name asks for.
enum Metric {
    Impacts,
    Classify(usize),
    /// Peak-to-peak after one impact: single k (0-based), or double k's
    /// first / second impact.
    Pp(PpOf),
    /// `impact_gap_min` (false) or `rebound_gap_max` (true).
    Gap(bool),
    Peak(usize),
    Final(usize),
}

#[derive(Clone, Copy)]
enum PpOf {
    Single(usize),
    DoubleFirst(usize),
    DoubleSecond(usize),
}

/// `S<k>`, `D<k>.1`, `D<k>.2` with k ≥ 1.
fn parse_pp(spec: &str) -> Option<PpOf> {
    let k1 = |s: &str| s.parse::<usize>().ok().filter(|&k| k >= 1).map(|k| k - 1);
    if let Some(k) = spec.strip_prefix('S') {
        return k1(k).map(PpOf::Single);
    }
    let d = spec.strip_prefix('D')?;
    if let Some(k) = d.strip_suffix(".1") {
        return k1(k).map(PpOf::DoubleFirst);
    }
    if let Some(k) = d.strip_suffix(".2") {
        return k1(k).map(PpOf::DoubleSecond);
    }
    None
}

fn parse_metric(name: &str, sensors: &[(String, String)]) -> Result<(Metric, String), String> {
    if name == "impacts" {
        return Ok((Metric::Impacts, "1".into()));
    }
    if let Some(k) = CLASSIFY.iter().position(|(n, _)| *n == name) {
        return Ok((Metric::Classify(k), CLASSIFY[k].1.into()));
    }
    if name == "impact_gap_min" || name == "rebound_gap_max" {
        return Ok((Metric::Gap(name == "rebound_gap_max"), "s".into()));
    }
    if let Some(spec) = name.strip_prefix("pp:") {
        return match parse_pp(spec) {
            Some(p) => Ok((Metric::Pp(p), "rad/s^2".into())),
            None => Err(format!(
                "metric `{name}`: expected pp:S<k>, pp:D<k>.1 or pp:D<k>.2 with k ≥ 1"
            )),
        };
    }
    for (prefix, make) in [
        ("peak:", Metric::Peak as fn(usize) -> Metric),
        ("final:", Metric::Final as fn(usize) -> Metric),
    ] {
        if let Some(s) = name.strip_prefix(prefix) {
            return match sensors.iter().position(|x| x.0 == s) {
                Some(k) => Ok((make(k), sensors[k].1.clone())),
                None => Err(format!(
                    "metric `{name}`: no sensor `{s}`; sensors: {}",
                    sensors
                        .iter()
                        .map(|x| x.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            };
        }
    }
    let mut valid: Vec<String> = vec!["impacts".into()];
    valid.extend(CLASSIFY.iter().map(|(n, _)| n.to_string()));
    valid.push("pp:S<k>, pp:D<k>.1, pp:D<k>.2".into());
    valid.push("impact_gap_min".into());
    valid.push("rebound_gap_max".into());
    valid.push("peak:<sensor>".into());
    valid.push("final:<sensor>".into());
    Err(format!(
        "unknown metric `{name}`; valid: {}",
        valid.join(", ")
    ))
}

fn run(a: &RunArgs) -> anyhow::Result<Outcome> {
    let model = match clonk_model::load(&a.model) {
        Ok(m) => m,
        Err(e) => {
            for d in &e.diagnostics() {
                eprintln!("error: {d}");
            }
            return Ok(Outcome::BadInput);
        }
    };
    let input = |msg: String| {
        eprintln!("error: {}: {msg}", a.model.display());
        Ok(Outcome::BadInput)
    };
    let cases: Vec<String> = a.case.split(',').map(|c| c.trim().to_string()).collect();
    for (i, c) in cases.iter().enumerate() {
        if model.load_case(c).is_none() {
            let names: Vec<&str> = model.load_cases.iter().map(|c| c.name.as_str()).collect();
            return input(format!(
                "--case: no load case `{c}`; load cases: {}",
                names.join(", ")
            ));
        }
        if cases[..i].contains(c) {
            return input(format!("--case: load case `{c}` given twice"));
        }
    }
    let mut axes = Vec::new();
    if cases.len() > 1 {
        axes.push(Axis {
            name: CASE_AXIS.to_string(),
            unit: "-".to_string(),
            values: (0..cases.len()).map(|i| i as f64).collect(),
        });
    }
    for o in &a.over {
        match Axis::parse(o) {
            Ok(x) if x.name == CASE_AXIS => {
                return input(format!(
                "--over {o}: `{CASE_AXIS}` is the load-case axis; give the cases as --case A,B,…"
            ))
            }
            Ok(x) => axes.push(x),
            Err(e) => return input(e.to_string()),
        }
    }
    let grid = match Grid::new(axes) {
        Ok(g) => g,
        Err(e) => return input(e.to_string()),
    };
    for n in grid.names().iter().filter(|n| *n != CASE_AXIS) {
        if let Err(e) = clonk_model::params::get(&model, n) {
            return input(e.to_string());
        }
    }
    if !(a.rebound >= 0.0 && a.rebound.is_finite()) {
        return input(format!("--rebound {}: must be a time ≥ 0 s", a.rebound));
    }
    let shard = match a.shard.as_deref().map(Shard::parse).transpose() {
        Ok(s) => s,
        Err(e) => return input(e.to_string()),
    };
    // Sensor names and units in channel order, from the unmodified model
    // (sensors are the model's, the same for every load case).
    let sensors: Vec<(String, String)> = match clonk_sim::build(&model, &cases[0]) {
        Ok(b) => b
            .sensors
            .iter()
            .map(|s| (s.name.clone(), s.unit.to_string()))
            .collect(),
        Err(e) => return input(e.to_string()),
    };
    let mut metrics = Vec::new();
    let mut units = Vec::new();
    for m in &a.metric {
        match parse_metric(m, &sensors) {
            Ok((k, u)) => {
                metrics.push(k);
                units.push(u);
            }
            Err(e) => return input(e),
        }
    }
    let spec = SweepSpec {
        base_model: a.model.display().to_string(),
        load_case: cases.join(","),
        grid: grid.clone(),
        metric_names: a.metric.clone(),
        metric_units: units,
    };
    let names = grid.names();
    let started = std::time::Instant::now();
    let table = sweep::run(&spec, shard, |_c, values| {
        let (case_name, params, vals) = if cases.len() > 1 {
            (&cases[values[0] as usize], &names[1..], &values[1..])
        } else {
            (&cases[0], &names[..], values)
        };
        case(
            &model, case_name, params, vals, &metrics, a.duration, a.rebound,
        )
    })?;
    print!("{}", table.text_table());
    table.write(&a.out)?;
    let failed = table.status.iter().filter(|s| *s != "ok").count();
    println!(
        "{} cases ({} failed) in {:.2} s wall; wrote {}",
        table.cases.len(),
        failed,
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(if failed > 0 {
        Outcome::Failed
    } else {
        Outcome::Ok
    })
}

/// One grid point: the modified model, its transient, its metrics.
fn case(
    model: &Model,
    case: &str,
    names: &[String],
    values: &[f64],
    metrics: &[Metric],
    duration: Option<f64>,
    rebound: f64,
) -> Result<CaseOutcome, String> {
    let mut m = model.clone();
    for (n, v) in names.iter().zip(values) {
        clonk_model::params::set(&mut m, n, *v).map_err(|e| e.to_string())?;
    }
    let mut built = clonk_sim::build(&m, case).map_err(|e| e.to_string())?;
    let init = built
        .initial_state()
        .map_err(|e| format!("initial state: {e}"))?;
    let t_end = duration.unwrap_or(built.duration).min(built.duration);
    let out = clonk_sim::run::run_until(&mut built, &init, t_end, &mut |_| {})
        .map_err(|e| e.to_string())?;
    if let Some(f) = &out.failure {
        return Err(format!("solver stopped at t = {:.6} s: {}", f.t, f.reason));
    }
    let needs_classify = metrics
        .iter()
        .any(|k| matches!(k, Metric::Classify(_) | Metric::Pp(_) | Metric::Gap(_)));
    let classified = if needs_classify {
        let force = built
            .sensors
            .iter()
            .position(|s| s.quantity == "force" && s.target.contains(gear_name(&m)))
            .ok_or("no mesh-force sensor for the impact classification")?;
        let f = &out.channels[force];
        let fmax = f.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let accel = built
            .sensors
            .iter()
            .position(|s| s.quantity == "angular_acceleration")
            .map(|k| out.channels[k].as_slice());
        let ia = classify(
            &out.time,
            MeshSignal::Force {
                force: f,
                threshold: 1e-6 * fmax.max(1e-300),
            },
            accel,
            &ImpactOptions {
                rebound,
                ..ImpactOptions::default()
            },
        )
        .map_err(|e| e.to_string())?;
        let mut v: Vec<f64> = ia.metrics().iter().map(|x| x.2).collect();
        v.push(100.0 * ia.doubles as f64 + ia.singles as f64);
        let gap_min = ia
            .impacts
            .windows(2)
            .map(|w| w[1].time - w[0].time)
            .fold(f64::NAN, f64::min);
        let rebound_max = if rebound > 0.0 {
            let raw = classify(
                &out.time,
                MeshSignal::Force {
                    force: f,
                    threshold: 1e-6 * fmax.max(1e-300),
                },
                None,
                &ImpactOptions::default(),
            )
            .map_err(|e| e.to_string())?;
            raw.impacts
                .windows(2)
                .filter(|w| w[1].side == w[0].side && w[1].time - w[0].time < rebound)
                .map(|w| w[1].time - w[0].time)
                .fold(f64::NAN, f64::max)
        } else {
            f64::NAN
        };
        Some((v, ia, [gap_min, rebound_max]))
    } else {
        None
    };
    let values = metrics
        .iter()
        .map(|k| match k {
            Metric::Impacts => out.impacts() as f64,
            Metric::Classify(i) => classified.as_ref().map_or(f64::NAN, |v| v.0[*i]),
            Metric::Gap(r) => classified.as_ref().map_or(f64::NAN, |v| v.2[*r as usize]),
            Metric::Pp(p) => classified.as_ref().map_or(f64::NAN, |(_, ia, _)| match *p {
                PpOf::Single(k) => ia.single_pp.get(k).copied().unwrap_or(f64::NAN),
                PpOf::DoubleFirst(k) => ia.double_pp.get(k).map_or(f64::NAN, |d| d.0),
                PpOf::DoubleSecond(k) => ia.double_pp.get(k).and_then(|d| d.1).unwrap_or(f64::NAN),
            }),
            Metric::Peak(s) => out.channels[*s].iter().fold(0.0f64, |a, x| a.max(x.abs())),
            Metric::Final(s) => out.channels[*s].last().copied().unwrap_or(f64::NAN),
        })
        .collect();
    Ok(CaseOutcome {
        metrics: values,
        case_file: None,
    })
}

fn gear_name(m: &Model) -> &str {
    m.gear_pairs.first().map_or("", |g| g.name.as_str())
}
