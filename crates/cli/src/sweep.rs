//! `clonk sweep MODEL --case NAME --over PARAM=values… --metric M… [--shard i/N] --out FILE.h5`
//! and `clonk sweep merge FILES… --out FILE.h5`.
//!
//! Each grid point sets the swept parameters ([`clonk_model::params`]) on a
//! copy of the checked model, builds the load case, finds its initial state
//! and integrates it as `clonk simulate` does
//! ([`clonk_model::run::run_until`]); the cases run in parallel (rayon,
//! through [`clonk_diagnose::sweep::run`]). Metrics:
//!
//! - `impacts`: impacts in the run's contact-event log (all gear pairs)
//! - `impacts_single`, `impacts_double`, `pp_accel_max`,
//!   `effective_pp_accel`, `first_impact_time`, `solution_code`: the
//!   impact classification ([`clonk_diagnose::impact::classify`]) of the
//!   first mesh-force sensor, with the first angular-acceleration sensor for
//!   the peak-to-peak values; `solution_code` = 100·doubles + singles
//! - `peak:<sensor>`: largest |value| of a sensor
//! - `final:<sensor>`: a sensor's last value

use crate::Outcome;
use clap::Parser;
use clonk_diagnose::impact::{classify, ImpactOptions, MeshSignal};
use clonk_diagnose::sweep::{self, CaseOutcome, Grid, Shard, SweepSpec};
use clonk_model::Model;
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "clonk sweep", about = "Parameter sweep of a load case")]
struct RunArgs {
    /// The model file (TOML).
    model: PathBuf,
    /// The load case to run.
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
    Peak(usize),
    Final(usize),
}

fn parse_metric(name: &str, sensors: &[(String, String)]) -> Result<(Metric, String), String> {
    if name == "impacts" {
        return Ok((Metric::Impacts, "1".into()));
    }
    if let Some(k) = CLASSIFY.iter().position(|(n, _)| *n == name) {
        return Ok((Metric::Classify(k), CLASSIFY[k].1.into()));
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
    if model.load_case(&a.case).is_none() {
        let names: Vec<&str> = model.load_cases.iter().map(|c| c.name.as_str()).collect();
        return input(format!(
            "no load case `{}`; load cases: {}",
            a.case,
            names.join(", ")
        ));
    }
    let grid = match Grid::parse(&a.over) {
        Ok(g) => g,
        Err(e) => return input(e.to_string()),
    };
    for n in grid.names() {
        if let Err(e) = clonk_model::params::get(&model, &n) {
            return input(e.to_string());
        }
    }
    let shard = match a.shard.as_deref().map(Shard::parse).transpose() {
        Ok(s) => s,
        Err(e) => return input(e.to_string()),
    };
    // Sensor names and units in channel order, from the unmodified model.
    let sensors: Vec<(String, String)> = match clonk_model::build(&model, &a.case) {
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
        load_case: a.case.clone(),
        grid: grid.clone(),
        metric_names: a.metric.clone(),
        metric_units: units,
    };
    let names = grid.names();
    let started = std::time::Instant::now();
    let table = sweep::run(&spec, shard, |_c, values| {
        case(&model, &a.case, &names, values, &metrics, a.duration)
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
) -> Result<CaseOutcome, String> {
    let mut m = model.clone();
    for (n, v) in names.iter().zip(values) {
        clonk_model::params::set(&mut m, n, *v).map_err(|e| e.to_string())?;
    }
    let mut built = clonk_model::build(&m, case).map_err(|e| e.to_string())?;
    let init = built
        .initial_state()
        .map_err(|e| format!("initial state: {e}"))?;
    let t_end = duration.unwrap_or(built.duration).min(built.duration);
    let out = clonk_model::run::run_until(&mut built, &init, t_end, &mut |_| {})
        .map_err(|e| e.to_string())?;
    if let Some(f) = &out.failure {
        return Err(format!("solver stopped at t = {:.6} s: {}", f.t, f.reason));
    }
    let needs_classify = metrics.iter().any(|k| matches!(k, Metric::Classify(_)));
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
            &ImpactOptions::default(),
        )
        .map_err(|e| e.to_string())?;
        let mut v: Vec<f64> = ia.metrics().iter().map(|x| x.2).collect();
        v.push(100.0 * ia.doubles as f64 + ia.singles as f64);
        Some(v)
    } else {
        None
    };
    let values = metrics
        .iter()
        .map(|k| match k {
            Metric::Impacts => out.impacts() as f64,
            Metric::Classify(i) => classified.as_ref().map_or(f64::NAN, |v| v[*i]),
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
