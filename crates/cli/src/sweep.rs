//! `clonk sweep MODEL --case NAME[,NAME…] --over PARAM=values… --metric M… [--shard i/N] --out FILE.h5`
//! and `clonk sweep merge FILES… --out FILE.h5`: argument parsing and
//! printing around [`clonk_diagnose::study::ModelSweep`] (the metrics are
//! documented in [`clonk_diagnose::metric`]).

use crate::common::{bad_input, load_model, output_file};
use crate::Outcome;
use clap::Parser;
use clonk_diagnose::study::{ModelSweep, SweepRequest};
use clonk_diagnose::sweep::{self, Shard};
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
    /// A metric (repeatable; `impacts`, `impacts_single`, `pp:S1`,
    /// `peak:<sensor>`, … as in clonk_diagnose::metric).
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

/// The most cells a sweep may have (each cell is one transient run).
const MAX_SWEEP_CELLS: f64 = 1e6;

/// The number of values of one `--over` axis, read from its text without
/// making them (`PATH=a:b:n` has n, `PATH=v1,v2,…` as many as commas + 1);
/// `None` when the text is malformed (the sweep itself reports that).
fn axis_len(spec: &str) -> Option<f64> {
    let (_, rhs) = spec.split_once('=')?;
    let rhs = rhs.trim();
    if rhs.contains(':') {
        let n = rhs.rsplit(':').next()?.trim();
        // As a float, so that a count beyond usize is still estimated.
        n.parse::<f64>().ok().filter(|n| n.is_finite() && *n >= 0.0)
    } else {
        Some((rhs.matches(',').count() + 1) as f64)
    }
}

/// Refuses a grid of more than [`MAX_SWEEP_CELLS`] cells before any of
/// its values is made: the estimate and the limit.
fn check_grid_size(a: &RunArgs) -> Result<(), String> {
    let cases = a.case.split(',').count() as f64;
    let mut cells = cases;
    let mut factors = vec![format!(
        "{cases} case{}",
        if cases == 1.0 { "" } else { "s" }
    )];
    for o in &a.over {
        let Some(n) = axis_len(o) else { continue };
        if n > MAX_SWEEP_CELLS {
            return Err(format!(
                "--over {o}: {n:e} values on one axis, more than the limit of {MAX_SWEEP_CELLS:.0e} cells of a sweep"
            ));
        }
        cells *= n;
        factors.push(format!("{n}"));
    }
    if cells > MAX_SWEEP_CELLS {
        return Err(format!(
            "the sweep grid has {cells:e} cells ({}), more than the limit of {MAX_SWEEP_CELLS:.0e}; each cell is a run: use fewer values, or shards of a smaller grid",
            factors.join(" × ")
        ));
    }
    Ok(())
}

fn run(a: &RunArgs) -> anyhow::Result<Outcome> {
    if let Err(e) = check_grid_size(a) {
        return Ok(bad_input(e));
    }
    let model = match load_model(&a.model) {
        Ok(m) => m,
        Err(o) => return Ok(o),
    };
    let input = |msg: String| Ok(bad_input(format!("{}: {msg}", a.model.display())));
    let req = SweepRequest {
        cases: a.case.split(',').map(|c| c.trim().to_string()).collect(),
        over: a.over.clone(),
        metrics: a.metric.clone(),
        duration: a.duration,
        rebound: a.rebound,
    };
    let sweep = match ModelSweep::new(&model, &a.model.display().to_string(), &req) {
        Ok(s) => s,
        Err(e) => return input(e),
    };
    let shard = match a.shard.as_deref().map(Shard::parse).transpose() {
        Ok(s) => s,
        Err(e) => return input(e.to_string()),
    };
    // Checked before hours of computing, not after.
    if let Err(o) = output_file(&a.out) {
        return Ok(o);
    }
    let started = std::time::Instant::now();
    let table = sweep.run(shard)?;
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
