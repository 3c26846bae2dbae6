//! Model updating of a clonk model: the targets file, the simulated
//! response of a model with its parameters set, the Levenberg–Marquardt
//! fit ([`crate::target::fit`]) and the updated model file.
//!
//! # Targets file
//! A modal `[target]` with `[[target.mode]]` entries (frequency in Hz,
//! optional damping ratio and shape magnitudes; `frequency_rel_sigma`,
//! `damping_rel_sigma`, `shape_sigma`), and any number of
//! `[[time_history]]` tables (`name`, `recording` relative to the targets
//! file, `channel` = a model sensor and recording channel, `sigma` in the
//! channel's unit, optional `window = [t0, t1]` in s). Every error names
//! the file, line and entry.

use std::path::{Path, PathBuf};

use clonk_model::diag::{Diagnostic, Source};
use clonk_model::edit::ModelText;
use clonk_model::Model;
use serde::Deserialize;
use toml::Spanned;

use crate::lsq::{LmOptions, Parameter};
use crate::target::{
    Channel, FitOutcome, MeasuredMode, ModalTarget, Mode, Objective, Response, TimeHistoryTarget,
};

/// The targets of a targets file.
pub struct Targets {
    pub modal: Option<ModalTarget>,
    pub time_histories: Vec<TimeHistoryTarget>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetsFile {
    #[serde(default)]
    target: Option<Spanned<ModalSpec>>,
    #[serde(default)]
    time_history: Vec<Spanned<TimeHistorySpec>>,
    #[serde(default)]
    #[allow(dead_code)] // read so that it is allowed; the file documents itself
    provenance: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModalSpec {
    name: String,
    #[serde(default)]
    kind: Option<Spanned<String>>,
    #[serde(default)]
    #[allow(dead_code)]
    provenance: Option<String>,
    #[serde(default)]
    frequency_rel_sigma: Option<f64>,
    #[serde(default)]
    damping_rel_sigma: Option<f64>,
    #[serde(default)]
    shape_sigma: Option<f64>,
    #[serde(default)]
    mode: Vec<Spanned<ModeSpec>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModeSpec {
    frequency: f64,
    #[serde(default)]
    damping_ratio: Option<f64>,
    #[serde(default)]
    shape: Option<Vec<f64>>,
    #[serde(default)]
    #[allow(dead_code)]
    provenance: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TimeHistorySpec {
    name: String,
    recording: String,
    channel: String,
    sigma: f64,
    #[serde(default)]
    window: Option<[f64; 2]>,
    #[serde(default)]
    #[allow(dead_code)]
    provenance: Option<String>,
}

/// Reads a targets file. Errors are file:line:column diagnostics.
pub fn read_targets(path: &Path) -> Result<Targets, Diagnostic> {
    let text = std::fs::read_to_string(path).map_err(|e| Diagnostic {
        file: path.to_path_buf(),
        line: 0,
        col: 0,
        item: String::new(),
        message: format!("cannot read: {e}"),
    })?;
    let src = Source::new(path, text);
    let file: TargetsFile = toml::from_str(&src.text).map_err(|e| {
        src.at(
            &e.span().unwrap_or(0..0),
            "",
            e.message().trim().to_string(),
        )
    })?;
    let mut time_histories = Vec::new();
    for th in &file.time_history {
        let span = th.span();
        let th = th.get_ref();
        let item = format!("time_history `{}`", th.name);
        let at = |m: String| src.at(&span, item.clone(), m);
        let rec_path: PathBuf = path.parent().unwrap_or(Path::new(".")).join(&th.recording);
        let rec =
            clonk_signal::recording::Recording::read(&rec_path).map_err(|e| at(e.to_string()))?;
        let ch = rec.channel(&th.channel).map_err(|e| at(e.to_string()))?;
        let mut t = TimeHistoryTarget::new(
            &th.name,
            &th.channel,
            rec.time.clone(),
            ch.values.clone(),
            th.sigma,
        )
        .map_err(|e| at(e.to_string()))?;
        if let Some([t0, t1]) = th.window {
            t = t.with_window(t0, t1).map_err(|e| at(e.to_string()))?;
        }
        time_histories.push(t);
    }
    let modal = match &file.target {
        None if time_histories.is_empty() => {
            return Err(src.at(&(0..0), "", "no [target] table and no [[time_history]]"));
        }
        None => None,
        Some(t) => Some(modal_target(&src, t)?),
    };
    Ok(Targets {
        modal,
        time_histories,
    })
}

fn modal_target(src: &Source, t: &Spanned<ModalSpec>) -> Result<ModalTarget, Diagnostic> {
    let span = t.span();
    let t = t.get_ref();
    let item = format!("target `{}`", t.name);
    if let Some(k) = &t.kind {
        if k.get_ref() != "modal" {
            return Err(src.at(
                &k.span(),
                item,
                format!(
                    "target kind `{}`: only `modal` targets are read",
                    k.get_ref()
                ),
            ));
        }
    }
    if t.mode.is_empty() {
        return Err(src.at(&span, item, "no [[target.mode]] entries"));
    }
    let modes = t
        .mode
        .iter()
        .map(|m| {
            let m = m.get_ref();
            MeasuredMode {
                frequency: m.frequency,
                damping_ratio: m.damping_ratio,
                shape: m.shape.clone(),
            }
        })
        .collect();
    let mut target =
        ModalTarget::new(&t.name, modes).map_err(|e| src.at(&span, item.clone(), e.to_string()))?;
    if let Some(x) = t.frequency_rel_sigma {
        target.frequency_rel_sigma = x;
    }
    if let Some(x) = t.damping_rel_sigma {
        target.damping_rel_sigma = x;
    }
    if let Some(x) = t.shape_sigma {
        target.shape_sigma = x;
    }
    target
        .validate()
        .map_err(|e| src.at(&span, item, e.to_string()))?;
    Ok(target)
}

/// The linearised modes (when `modal`) and the transient's sensor channels
/// (when `transient`) of `model` under load case `case` with parameters
/// `names` set to `values`, as a [`Response`].
pub fn response(
    model: &Model,
    case: &str,
    names: &[String],
    values: &[f64],
    modal: bool,
    transient: bool,
) -> Result<Response, String> {
    let mut m = model.clone();
    for (n, v) in names.iter().zip(values) {
        clonk_model::params::set(&mut m, n, *v).map_err(|e| e.to_string())?;
    }
    let mut sim = clonk_sim::build(&m, case).map_err(|e| e.to_string())?;
    let init = sim
        .initial_state()
        .map_err(|e| format!("initial state: {e}"))?;
    let mut r = Response::default();
    if modal {
        let modes = clonk_sim::run::eigen(&sim, &init).map_err(|e| e.to_string())?;
        r.modes = modes
            .modes
            .iter()
            .map(|md| Mode {
                frequency: md.frequency,
                damping_ratio: md.damping_ratio,
                shape: md.magnitude.clone(),
            })
            .collect();
    }
    if transient {
        let out =
            clonk_sim::run_transient(&mut sim, &init, &mut |_| {}).map_err(|e| e.to_string())?;
        if let Some(f) = &out.failure {
            return Err(format!("solver stopped at t = {:.6} s: {}", f.t, f.reason));
        }
        r.channels = sim
            .sensors
            .iter()
            .zip(out.channels)
            .map(|(s, values)| Channel {
                name: s.name.clone(),
                time: out.time.clone(),
                values,
            })
            .collect();
    }
    Ok(r)
}

/// Fits `params` of `model` (load case `case`) to `targets`.
pub fn fit_model(
    model: &Model,
    case: &str,
    targets: Targets,
    params: Vec<Parameter>,
    opts: &LmOptions,
) -> crate::Result<FitOutcome> {
    let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
    let modal = targets.modal.is_some();
    let transient = !targets.time_histories.is_empty();
    let mut objective = Objective::new();
    if let Some(t) = targets.modal {
        objective.push(t);
    }
    for t in targets.time_histories {
        objective.push(t);
    }
    crate::target::fit(
        &objective,
        params,
        |v: &[f64]| response(model, case, &names, v, modal, transient),
        opts,
    )
}

/// The model file's text with the fitted values written back (each in its
/// unit, with `provenance` saying they were fitted and what they were).
pub fn updated_model_text(
    model_text: &str,
    names: &[String],
    values: &[f64],
    sigmas: &[f64],
    note: &str,
) -> Result<String, clonk_model::edit::EditError> {
    let mut doc = ModelText::parse(model_text)?;
    for ((n, v), s) in names.iter().zip(values).zip(sigmas) {
        doc.set(n, *v, &format!("{note}, ± {s:.2e} (1σ)"))?;
    }
    Ok(doc.to_string())
}
