//! `clonk simulate MODEL --case NAME --out DIR` and `clonk eigen MODEL`.
//!
//! simulate: builds the load case, finds its initial state, integrates
//! with progress, and writes `DIR/run.h5` (docs/hdf5-schema.md) and
//! `DIR/run.png`. A run that stops early (solver failure, or a signal)
//! writes `DIR/run.failed.h5` or `DIR/run.interrupted.h5` (and the PNG)
//! with the samples so far and its `status`; the files of an earlier
//! complete run stay as they were. Exit 1 for a failed run, 130 for an
//! interrupted one.
//!
//! eigen: linearises about the initial state and prints the damped
//! frequencies, damping ratios and mode shapes in the joint coordinates.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clonk_model::Model;
use clonk_signal::recording::{Channel, Recording};
use clonk_sim::run::{Modes, RunOutput, RunStatus};
use clonk_sim::Simulation;

use crate::common::{build_case, load_model, output_dir};
use crate::Outcome;

/// `clonk simulate`.
pub fn run(path: &Path, case: &str, out_dir: &Path) -> anyhow::Result<Outcome> {
    let model = match load_model(path) {
        Ok(m) => m,
        Err(o) => return Ok(o),
    };
    let mut sim = match build_case(&model, path, Some(case)) {
        Ok(s) => s,
        Err(o) => return Ok(o),
    };
    if let Err(o) = output_dir(out_dir) {
        return Ok(o);
    }
    let init = match sim.initial_state() {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {}: initial state: {e}", path.display());
            return Ok(Outcome::Failed);
        }
    };
    crate::common::stop_on_signals();
    let started = clonk_h5::output::utc_timestamp();
    let out = transient_with_progress(&mut sim, &init)?;
    let (h5, png) = output_names(out_dir, out.status());
    clonk_sim::output::run_file(&model, path, &sim, &out, &started)?.write(&h5)?;
    let wrote_png = plot(&png, &model, &sim, &out, &h5)?;
    print_summary(&model, &sim, &out);
    if wrote_png {
        println!("  wrote {} and {}", h5.display(), png.display());
    } else {
        println!("  wrote {} (one sample: no plot)", h5.display());
    }
    match &out.failure {
        None => Ok(Outcome::Ok),
        Some(f) => {
            eprintln!(
                "error: {} / {}: the run stopped at t = {:.6} s: {}; the samples up to there are in {} (status {}); earlier complete results in {} are untouched",
                path.display(),
                sim.case,
                f.t,
                f.reason,
                h5.display(),
                f.status.as_str(),
                out_dir.join("run.h5").display()
            );
            Ok(if f.status == RunStatus::Interrupted {
                Outcome::Interrupted
            } else {
                Outcome::Failed
            })
        }
    }
}

/// `run.h5`/`run.png`, or `run.failed.*`/`run.interrupted.*` when the run
/// did not complete.
fn output_names(dir: &Path, status: RunStatus) -> (PathBuf, PathBuf) {
    let stem = match status {
        RunStatus::Complete => "run".to_string(),
        s => format!("run.{}", s.as_str()),
    };
    (
        dir.join(format!("{stem}.h5")),
        dir.join(format!("{stem}.png")),
    )
}

/// The transient with a progress bar on a terminal, and a line every 5 %
/// of the simulated time (or every half second of wall time at most)
/// otherwise.
fn transient_with_progress(
    sim: &mut Simulation,
    init: &clonk_sim::InitialValues,
) -> anyhow::Result<RunOutput> {
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% t = {msg} s  [{elapsed}]")
            .expect("a fixed template"),
    );
    let duration = sim.duration;
    let logged = !std::io::stderr().is_terminal();
    let wall0 = std::time::Instant::now();
    let mut next_line = 0.05;
    let mut last_line = 0.0;
    if logged {
        // From the start, so that a slow run is never silent.
        eprintln!("progress: t = 0 s of {duration} s, starting");
    }
    let out = clonk_sim::run::run_transient(sim, init, &mut |t| {
        bar.set_position((1000.0 * t / duration) as u64);
        bar.set_message(format!("{t:.4}"));
        let frac = t / duration;
        let w = wall0.elapsed().as_secs_f64();
        if logged && (frac >= next_line || w - last_line >= 30.0) {
            eprintln!(
                "progress: t = {t:.6} s ({:.1} %), {w:.1} s wall, about {:.0} s to go",
                100.0 * frac,
                w * (1.0 - frac) / frac.max(1e-9)
            );
            last_line = w;
            while next_line <= frac {
                next_line += 0.05;
            }
        }
    })?;
    bar.finish_and_clear();
    Ok(out)
}

/// The sensor time histories as a PNG; false when there is only one
/// sample.
fn plot(
    png: &Path,
    model: &Model,
    sim: &Simulation,
    out: &RunOutput,
    source: &Path,
) -> anyhow::Result<bool> {
    if out.time.len() < 2 {
        return Ok(false);
    }
    let rec = Recording {
        source: source.to_path_buf(),
        time: out.time.clone(),
        fs: sim.output_rate,
        channels: sim
            .sensors
            .iter()
            .zip(&out.channels)
            .map(|(s, v)| Channel {
                name: s.name.clone(),
                unit: s.unit.to_string(),
                values: v.clone(),
            })
            .collect(),
    };
    let names: Vec<&str> = sim.sensors.iter().map(|s| s.name.as_str()).collect();
    let title = format!("{} / {} ({})", model.name, sim.case, out.status().as_str());
    clonk_signal::plot::time_history_png(png, &rec, &names, &title)?;
    Ok(true)
}

fn print_summary(model: &Model, sim: &Simulation, out: &RunOutput) {
    let sizes = clonk_mbd::Dae::sizes(&sim.system);
    println!(
        "{} / {}: {} degrees of freedom; {:.4} s simulated in {:.2} s wall; {} steps ({} rejected), {} Newton iterations, {} factorisations",
        model.name,
        sim.case,
        sizes.n_v as i64 - sizes.n_c as i64,
        out.time.last().copied().unwrap_or(0.0),
        out.wall_time,
        out.stats.steps,
        out.stats.rejected_error + out.stats.rejected_newton,
        out.stats.newton_iterations,
        out.stats.factorizations
    );
    for (s, v) in sim.sensors.iter().zip(&out.channels) {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        println!("  {:<32} [{lo:>12.5e}, {hi:>12.5e}] {}", s.name, s.unit);
    }
    let impacts: Vec<_> = out.events.iter().filter(|e| e.kind == "impact").collect();
    println!("  impacts: {}", impacts.len());
    for e in &impacts {
        println!(
            "    t = {:.4} s  {} ({} flank), approach speed {:.4e} {}",
            e.t, e.element, e.flank, e.value, e.unit
        );
    }
}

/// `clonk eigen`.
pub fn eigen(path: &Path, case: Option<&str>, json: bool) -> anyhow::Result<Outcome> {
    let model = match load_model(path) {
        Ok(m) => m,
        Err(o) => return Ok(o),
    };
    let sim = match build_case(&model, path, case) {
        Ok(s) => s,
        Err(o) => return Ok(o),
    };
    let init = match sim.initial_state() {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {}: initial state: {e}", path.display());
            return Ok(Outcome::Failed);
        }
    };
    let modes: Modes = match clonk_sim::run::eigen(&sim, &init) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            return Ok(Outcome::Failed);
        }
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&modes)?);
        return Ok(Outcome::Ok);
    }
    println!(
        "{} / {}: {} degrees of freedom, linearised about the initial state",
        model.name, sim.case, modes.n_dof
    );
    print!("{:>4} {:>12} {:>10}", "mode", "f_d [Hz]", "zeta [%]");
    for c in &modes.coordinates {
        print!(" {c:>22}");
    }
    println!();
    for (k, m) in modes.modes.iter().enumerate() {
        print!(
            "{:>4} {:>12.4} {:>10.3}",
            k + 1,
            m.frequency,
            100.0 * m.damping_ratio
        );
        for (a, p) in m.magnitude.iter().zip(&m.phase) {
            print!(" {:>12.3} ∠{:>7.1}°", a, p.to_degrees());
        }
        println!();
    }
    println!("shapes: magnitudes with unit Euclidean norm over the joint coordinates, phase relative to the largest");
    Ok(Outcome::Ok)
}
