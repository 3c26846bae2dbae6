//! `clonk simulate MODEL --case NAME --out DIR` and `clonk eigen MODEL`.
//!
//! simulate: builds the load case, finds its initial state (static
//! equilibrium for `initial = "static"`), integrates with a progress bar,
//! and writes `DIR/run.h5` (docs/hdf5-schema.md, run file; atomic) and
//! `DIR/run.png` (sensor time histories). A solver failure prints its time
//! and reason, keeps the samples so far in the files, and exits with 1.
//!
//! eigen: linearises about the initial state and prints the damped
//! frequencies, damping ratios and mode shapes in the joint coordinates.

use crate::Outcome;
use anyhow::Context;
use clonk_h5::{Attr, FileKind, H5File};
use clonk_model::Model;
use clonk_signal::recording::{Channel, Recording};
use clonk_sim::build::Simulation;
use clonk_sim::run::{Modes, RunOutput};
use std::path::Path;

fn load(path: &Path) -> Option<Model> {
    match clonk_model::load(path) {
        Ok(m) => Some(m),
        Err(e) => {
            for d in &e.diagnostics() {
                eprintln!("error: {d}");
            }
            None
        }
    }
}

fn build(model: &Model, path: &Path, case: Option<&str>) -> Option<Simulation> {
    let case = match case {
        Some(c) => c.to_string(),
        None => match model.load_cases.first() {
            Some(c) => c.name.clone(),
            None => {
                eprintln!("error: {}: the model has no load case", path.display());
                return None;
            }
        },
    };
    match clonk_sim::build(model, &case) {
        Ok(b) => Some(b),
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            None
        }
    }
}

/// `clonk simulate`.
pub fn run(path: &Path, case: &str, out_dir: &Path) -> anyhow::Result<Outcome> {
    let Some(model) = load(path) else {
        return Ok(Outcome::BadInput);
    };
    let Some(mut built) = build(&model, path, Some(case)) else {
        return Ok(Outcome::BadInput);
    };
    let init = match built.initial_state() {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {}: initial state: {e}", path.display());
            return Ok(Outcome::Failed);
        }
    };
    let started = iso_now();
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% t = {msg} s  [{elapsed}]")
            .unwrap(),
    );
    let duration = built.duration;
    // Without a terminal (a log file, a batch job) the bar is hidden: a
    // line every 5 % of the simulated time says how far the run is.
    let logged = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let wall0 = std::time::Instant::now();
    let mut next_line = 0.05;
    let out = clonk_sim::run::run_transient(&mut built, &init, &mut |t| {
        bar.set_position((1000.0 * t / duration) as u64);
        bar.set_message(format!("{t:.4}"));
        let frac = t / duration;
        if logged && frac >= next_line {
            let w = wall0.elapsed().as_secs_f64();
            eprintln!(
                "progress: t = {t:.5} s ({:.0} %), {w:.1} s wall, about {:.0} s to go",
                100.0 * frac,
                w * (1.0 - frac) / frac.max(1e-9)
            );
            while next_line <= frac {
                next_line += 0.05;
            }
        }
    })?;
    bar.finish_and_clear();
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let h5 = out_dir.join("run.h5");
    write_h5(&h5, &model, path, &built, &out, &started)?;
    let png = out_dir.join("run.png");
    if out.time.len() > 1 {
        let rec = Recording {
            source: h5.clone(),
            time: out.time.clone(),
            fs: built.output_rate,
            channels: built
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
        let names: Vec<&str> = built.sensors.iter().map(|s| s.name.as_str()).collect();
        clonk_signal::plot::time_history_png(
            &png,
            &rec,
            &names,
            &format!("{} / {}", model.name, built.case),
        )?;
    }
    println!(
        "{} / {}: {:.4} s simulated in {:.2} s wall; {} steps ({} rejected), {} Newton iterations, {} factorisations",
        model.name,
        built.case,
        out.time.last().copied().unwrap_or(0.0),
        out.wall_time,
        out.stats.steps,
        out.stats.rejected_error + out.stats.rejected_newton,
        out.stats.newton_iterations,
        out.stats.factorizations
    );
    for (s, v) in built.sensors.iter().zip(&out.channels) {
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
    println!("  wrote {} and {}", h5.display(), png.display());
    if let Some(f) = &out.failure {
        eprintln!(
            "error: {} / {}: the solver stopped at t = {:.6} s: {}; results up to there are kept",
            path.display(),
            built.case,
            f.t,
            f.reason
        );
        return Ok(Outcome::Failed);
    }
    Ok(Outcome::Ok)
}

fn iso_now() -> String {
    let s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (s / 86_400, s % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

fn write_h5(
    h5: &Path,
    model: &Model,
    path: &Path,
    built: &Simulation,
    out: &RunOutput,
    started: &str,
) -> anyhow::Result<()> {
    let mut f = H5File::of_kind(FileKind::Run);
    let s = |x: &str| Attr::Str(x.to_string());
    f.set_attr("model", "name", s(&model.name))?;
    f.set_attr("model", "file", s(&path.display().to_string()))?;
    f.set_attr("model", "load_case", s(&built.case))?;
    let sizes = clonk_mbd::Dae::sizes(&built.system);
    let (nv, nc) = (sizes.n_v, sizes.n_c);
    f.set_attr("model", "n_parts", Attr::I64(model.parts.len() as i64))?;
    f.set_attr("model", "n_joints", Attr::I64(model.joints.len() as i64))?;
    f.set_attr("model", "n_constraints", Attr::I64(nc as i64))?;
    f.set_attr("model", "n_coordinates", Attr::I64(nv as i64))?;
    f.set_attr("model", "dof", Attr::I64(nv as i64 - nc as i64))?;
    let pn: Vec<&str> = model.parts.iter().map(|p| p.name.as_str()).collect();
    f.add_strings("model/part_names", &pn, "part names, in model order")?;
    let pm: Vec<f64> = model.parts.iter().map(|p| p.mass).collect();
    f.add_f64("model/part_mass", &pm, &[pm.len()], "kg", "part masses")?;
    let jn: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    f.add_strings("model/joint_names", &jn, "joint names")?;
    let jk: Vec<&str> = model.joints.iter().map(|j| j.kind.as_str()).collect();
    f.add_strings("model/joint_kind", &jk, "joint kinds")?;
    f.set_attr(
        "run",
        "integrator",
        s(&format!(
            "generalized-alpha rho_inf = {}",
            built.integrator.rho_inf
        )),
    )?;
    f.set_attr("run", "started", s(started))?;
    let n = out.time.len();
    f.add_f64("run/time", &out.time, &[n], "s", "output instants")?;
    for (sc, v) in built.sensors.iter().zip(&out.channels) {
        let p = format!("run/sensors/{}", sc.name);
        f.add_f64(
            &p,
            v,
            &[n],
            sc.unit,
            &format!("sensor {} ({})", sc.name, sc.quantity),
        )?;
        f.set_attr(&p, "quantity", s(sc.quantity))?;
        f.set_attr(&p, "where", s(&sc.target))?;
    }
    f.set_attr(
        "run/sensors",
        "order",
        Attr::Strs(built.sensors.iter().map(|s| s.name.clone()).collect()),
    )?;
    let ne = out.events.len();
    let et: Vec<f64> = out.events.iter().map(|e| e.t).collect();
    f.add_f64("run/events/time", &et, &[ne], "s", "event instants")?;
    // An empty string dataset cannot be stored; a run without events
    // (no contact change, e.g. a release that never crosses the lash)
    // has the numeric datasets with e = 0 and no string datasets.
    let ek: Vec<&str> = out.events.iter().map(|e| e.kind).collect();
    let el: Vec<&str> = out.events.iter().map(|e| e.element.as_str()).collect();
    if ne > 0 {
        f.add_strings("run/events/kind", &ek, "event kinds")?;
        f.add_strings("run/events/element", &el, "model element of each event")?;
    }
    let ev: Vec<f64> = out.events.iter().map(|e| e.value).collect();
    f.add_f64(
        "run/events/value",
        &ev,
        &[ne],
        "mixed",
        "event magnitude (impact: approach speed)",
    )?;
    let eu: Vec<&str> = out.events.iter().map(|e| e.unit).collect();
    if ne > 0 {
        f.add_strings("run/events/value_unit", &eu, "unit of each event value")?;
    }
    let st = &out.stats;
    for (name, v, d) in [
        ("steps", st.steps, "accepted steps"),
        (
            "rejected_steps",
            st.rejected_error + st.rejected_newton,
            "rejected steps",
        ),
        (
            "newton_iterations",
            st.newton_iterations,
            "total Newton iterations",
        ),
        ("jacobians", st.jacobian_evaluations, "Jacobian evaluations"),
        ("factorisations", st.factorizations, "LU factorisations"),
    ] {
        f.add_i64(&format!("run/statistics/{name}"), &[v as i64], &[1], "1", d)?;
    }
    f.add_f64(
        "run/statistics/wall_time",
        &[out.wall_time],
        &[1],
        "s",
        "wall-clock time of the run",
    )?;
    f.add_f64(
        "run/statistics/max_constraint_residual",
        &[out.max_constraint_residual],
        &[1],
        "1",
        "largest position-constraint residual at the samples",
    )?;
    f.write(h5)?;
    Ok(())
}

/// `clonk eigen`.
pub fn eigen(path: &Path, case: Option<&str>, json: bool) -> anyhow::Result<Outcome> {
    let Some(model) = load(path) else {
        return Ok(Outcome::BadInput);
    };
    let Some(built) = build(&model, path, case) else {
        return Ok(Outcome::BadInput);
    };
    let init = match built.initial_state() {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {}: initial state: {e}", path.display());
            return Ok(Outcome::Failed);
        }
    };
    let modes: Modes = match clonk_sim::run::eigen(&built, &init) {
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
        model.name, built.case, modes.n_dof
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
