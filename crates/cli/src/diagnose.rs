//! `clonk diagnose MODEL --case NAME --recording REC --out DIR
//! [--held-out 0.3] [--max-effects 2]`: argument checking, progress and the
//! three output files around [`clonk_diagnose::diagnosis`].
//!
//! Writes `DIR/report.json`, `DIR/report.html` and `DIR/updated_model.toml`
//! (each atomically), then loads the updated model from `DIR` and
//! re-simulates it, so the report carries the held-out NRMSE of the file
//! itself (`nrmse_after_resimulated`). Exit 0 whenever the diagnosis ran,
//! whatever its verdict; 2 for bad input.

use std::path::Path;

use clonk_diagnose::diagnosis::{self, Input, Options};
use clonk_signal::recording::Recording;

use crate::common::{bad_input, build_case, load_model, output_dir};
use crate::Outcome;

pub struct DiagnoseArgs<'a> {
    pub model: &'a Path,
    pub case: &'a str,
    pub recording: &'a Path,
    pub out: &'a Path,
    pub held_out: f64,
    pub max_effects: usize,
}

/// `clonk diagnose`.
pub fn run(a: &DiagnoseArgs) -> anyhow::Result<Outcome> {
    let model = match load_model(a.model) {
        Ok(m) => m,
        Err(o) => return Ok(o),
    };
    if let Err(o) = build_case(&model, a.model, Some(a.case)) {
        return Ok(o);
    }
    if !(0.05..=0.8).contains(&a.held_out) {
        return Ok(bad_input(format!(
            "--held-out {}: give a fraction between 0.05 and 0.8",
            a.held_out
        )));
    }
    if a.max_effects == 0 || a.max_effects > 4 {
        return Ok(bad_input(format!(
            "--max-effects {}: give 1 to 4",
            a.max_effects
        )));
    }
    let recording = match Recording::read(a.recording) {
        Ok(r) => r,
        Err(e) => return Ok(bad_input(e)),
    };
    if let Err(o) = output_dir(a.out) {
        return Ok(o);
    }
    let text = std::fs::read_to_string(a.model)?;
    let opts = Options {
        held_out: a.held_out,
        max_effects: a.max_effects,
        ..Options::default()
    };
    let started = std::time::Instant::now();
    let input = Input {
        model: &model,
        model_text: &text,
        case: a.case,
        recording: &recording,
    };
    let mut progress = |m: &str| eprintln!("[{:6.1} s] {m}", started.elapsed().as_secs_f64());
    let d = match diagnosis::diagnose(&input, &opts, &mut progress) {
        Ok(d) => d,
        Err(e @ clonk_diagnose::DiagnoseError::Spec { .. }) => return Ok(bad_input(e)),
        Err(e) => return Err(e.into()),
    };
    let updated = a.out.join("updated_model.toml");
    clonk_h5::write_atomic(&updated, d.updated_model.as_bytes())?;
    let mut json = serde_json::to_value(&d.report)?;
    // The updated file, loaded and run as `clonk simulate` would.
    let resim = clonk_model::load(&updated)
        .map_err(|e| e.to_string())
        .and_then(|m| {
            diagnosis::held_out_nrmse(&m, a.case, &recording, a.held_out, &d.sensor_effects)
                .map_err(|e| e.to_string())
        });
    match &resim {
        Ok(x) => json["nrmse_after_resimulated"] = (*x).into(),
        Err(e) => {
            json["nrmse_after_resimulated"] = serde_json::Value::Null;
            json["resimulation_error"] = e.clone().into();
        }
    }
    json["seconds"] = started.elapsed().as_secs_f64().into();
    clonk_h5::write_atomic(
        &a.out.join("report.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    clonk_h5::write_atomic(
        &a.out.join("report.html"),
        diagnosis::report::html(&d.report, &d.curves).as_bytes(),
    )?;
    println!("verdict:");
    for f in &d.report.verdict {
        let params: Vec<String> = f
            .parameters
            .iter()
            .map(|(k, v)| {
                let s = f.uncertainty.get(k).copied().unwrap_or(f64::NAN);
                format!("{k} = {v:.4e} ± {s:.1e}")
            })
            .collect();
        if f.location.is_empty() {
            println!("  {:<18} {}", f.physics, f.note);
        } else {
            println!(
                "  {:<18} at {:<24} {}",
                f.physics,
                f.location,
                if params.is_empty() {
                    f.note.clone()
                } else {
                    params.join(", ")
                }
            );
        }
    }
    println!(
        "held-out NRMSE: nominal {:.4}, recalibrated {:.4}, diagnosed {:.4}{}",
        d.report.nrmse_nominal,
        d.report.nrmse_before,
        d.report.nrmse_after,
        match resim {
            Ok(x) => format!(" (updated_model.toml re-simulated: {x:.4})"),
            Err(e) => format!(" (updated_model.toml could not be re-run: {e})"),
        }
    );
    println!(
        "wrote {}, {} and {} in {:.1} s",
        a.out.join("report.json").display(),
        a.out.join("report.html").display(),
        updated.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(Outcome::Ok)
}
