//! What every command does the same way: load and report a model, build a
//! load case, check the output place, and stop long runs on a signal.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use clonk_model::Model;
use clonk_sim::Simulation;

use crate::Outcome;

/// Loads and checks a model, printing every diagnostic; `Err` is the
/// command's outcome (bad input).
pub fn load_model(path: &Path) -> Result<Model, Outcome> {
    match clonk_model::load_with_warnings(path) {
        Ok((m, warnings)) => {
            for w in &warnings {
                eprintln!("warning: {w}");
            }
            Ok(m)
        }
        Err(e) => {
            for d in &e.diagnostics() {
                eprintln!("error: {d}");
            }
            Err(Outcome::BadInput)
        }
    }
}

/// Builds load case `case` (the model's first when `None`).
pub fn build_case(model: &Model, path: &Path, case: Option<&str>) -> Result<Simulation, Outcome> {
    let case = match case {
        Some(c) => c.to_string(),
        None => match model.load_cases.first() {
            Some(c) => c.name.clone(),
            None => {
                eprintln!("error: {}: the model has no load case", path.display());
                return Err(Outcome::BadInput);
            }
        },
    };
    // Superelements missing or reduced from other sources are made first.
    let made = clonk_sim::component::ensure_superelements(model, &mut |name, why| {
        eprintln!("superelement of component `{name}`: {why}; reducing it now …");
    });
    if let Err(e) = made {
        eprintln!("error: {}: {e}", path.display());
        return Err(Outcome::BadInput);
    }
    clonk_sim::build(model, &case).map_err(|e| {
        eprintln!("error: {}: {e}", path.display());
        Outcome::BadInput
    })
}

/// Prints `error: …` and returns bad input.
pub fn bad_input(message: impl std::fmt::Display) -> Outcome {
    eprintln!("error: {message}");
    Outcome::BadInput
}

/// Creates the output directory and checks that it is writable, before
/// any computation whose results go there.
pub fn output_dir(dir: &Path) -> Result<(), Outcome> {
    clonk_h5::prepare_output_dir(dir).map_err(bad_input)
}

/// The same for one output file (its directory created if missing).
pub fn output_file(path: &Path) -> Result<(), Outcome> {
    clonk_h5::prepare_output_file(path).map_err(bad_input)
}

static SIGNALS: AtomicUsize = AtomicUsize::new(0);

/// SIGINT and SIGTERM: the first asks running transients to stop and keep
/// their results (marked interrupted); a second removes the temporary
/// files of writes in progress and exits at once with 130.
pub fn stop_on_signals() {
    let _ = ctrlc::set_handler(|| {
        if SIGNALS.fetch_add(1, Ordering::SeqCst) == 0 {
            eprintln!("\ninterrupt: stopping after the current step and keeping the results so far (again to quit at once)");
            clonk_sim::run::request_interrupt();
        } else {
            clonk_h5::output::remove_temporaries();
            std::process::exit(130);
        }
    });
}
