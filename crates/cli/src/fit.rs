//! `clonk fit MODEL --case NAME --targets TARGETS.toml --param PATH=init[:bound]… --out UPDATED.toml`:
//! argument parsing and printing around [`clonk_diagnose::fit`]. The
//! updated model is the input file with the fitted values written back in
//! their units, each with its provenance (`clonk_model::edit`).

use std::path::Path;

use clonk_diagnose::fit::{fit_model, read_targets, updated_model_text};
use clonk_diagnose::lsq::{LmOptions, Parameter};

use crate::common::{bad_input, load_model, output_file};
use crate::Outcome;

pub struct FitArgs<'a> {
    pub model: &'a Path,
    pub case: &'a str,
    pub targets: &'a Path,
    pub params: &'a [String],
    pub out: &'a Path,
}

/// `clonk fit`.
pub fn run(a: &FitArgs) -> anyhow::Result<Outcome> {
    let model = match load_model(a.model) {
        Ok(m) => m,
        Err(o) => return Ok(o),
    };
    let targets = match read_targets(a.targets) {
        Ok(t) => t,
        Err(d) => return Ok(bad_input(d)),
    };
    let mut params = Vec::new();
    for p in a.params {
        let p = match Parameter::parse(p) {
            Ok(p) => p,
            Err(e) => return Ok(bad_input(format!("--param {p}: {e}"))),
        };
        if let Err(e) = clonk_model::params::get(&model, &p.name) {
            return Ok(bad_input(format!("--param: {e}")));
        }
        params.push(p);
    }
    if params.is_empty() {
        return Ok(bad_input("no --param given"));
    }
    let text = std::fs::read_to_string(a.model)?;
    // Every parameter must be writable back before the fit runs.
    let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
    let initial: Vec<f64> = params.iter().map(|p| p.initial).collect();
    let zeros = vec![0.0; names.len()];
    if let Err(e) = updated_model_text(&text, &names, &initial, &zeros, "check") {
        return Ok(bad_input(format!("{}: {e}", a.model.display())));
    }
    if let Err(o) = output_file(a.out) {
        return Ok(o);
    }
    let started = std::time::Instant::now();
    let outcome = match fit_model(&model, a.case, targets, params, &LmOptions::default()) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {}: fit: {e}", a.model.display());
            return Ok(Outcome::Failed);
        }
    };
    println!("{}", outcome.report);
    for (b, f) in outcome.before.iter().zip(&outcome.after) {
        println!(
            "target {}: {} residuals, rms {:.4} before, {:.4} after",
            b.target, b.residuals, b.rms, f.rms
        );
    }
    let note = format!(
        "fitted by clonk fit {} to {}",
        &clonk_h5::output::utc_timestamp()[..10],
        a.targets.display()
    );
    let new_text = updated_model_text(
        &text,
        &names,
        &outcome.report.values,
        &outcome.report.std_errors,
        &note,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", a.model.display()))?;
    clonk_h5::write_atomic(a.out, new_text.as_bytes())?;
    println!(
        "fitted in {:.2} s wall; wrote {}",
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(Outcome::Ok)
}
