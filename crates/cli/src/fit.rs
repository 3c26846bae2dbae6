//! `clonk fit MODEL --case NAME --targets TARGETS.toml --param PATH=init[:bound]… --out UPDATED.toml`.
//!
//! Modal targets: each evaluation sets the parameters on a copy of the
//! checked model ([`clonk_model::params`]), builds the case, finds its
//! initial state and linearises as `clonk eigen` does
//! ([`clonk_sim::run::eigen`]); damped frequencies, damping ratios and
//! shape magnitudes (joint coordinates, unit norm) are the simulated
//! [`Response`]. Levenberg–Marquardt ([`clonk_diagnose::target::fit`]).
//! The updated model is the input text with the fitted values replaced in
//! their lines (in the line's unit) and a provenance note appended.

use crate::Outcome;
use clonk_diagnose::lsq::{LmOptions, Parameter};
use clonk_diagnose::target::{
    fit, Channel, MeasuredMode, ModalTarget, Mode, Objective, Response, TimeHistoryTarget,
};
use clonk_model::Model;
use std::path::Path;

pub struct FitArgs<'a> {
    pub model: &'a Path,
    pub case: &'a str,
    pub targets: &'a Path,
    pub params: &'a [String],
    pub out: &'a Path,
}

/// The targets of a targets file.
pub struct Targets {
    pub modal: Option<ModalTarget>,
    pub time_histories: Vec<TimeHistoryTarget>,
}

/// Reads a targets file: an optional modal `[target]` with
/// `[[target.mode]]` (models/targets/rig_table3.toml) and any number of
/// `[[time_history]]` tables (`name`, `recording` relative to the targets
/// file, `channel` = a model sensor and recording channel, `sigma` in the
/// channel's unit, optional `window = [t0, t1]` in s).
pub fn read_targets(path: &Path) -> Result<Targets, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let v: toml::Value = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let e = |m: &str| format!("{}: {m}", path.display());
    let num = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
    let mut time_histories = Vec::new();
    if let Some(list) = v.get("time_history").and_then(|x| x.as_array()) {
        for (i, th) in list.iter().enumerate() {
            let item = |k: &str| {
                th.get(k)
                    .ok_or_else(|| e(&format!("time_history {}: `{k}` missing", i + 1)))
            };
            let name = item("name")?.as_str().unwrap_or("time_history").to_string();
            let rec = item("recording")?
                .as_str()
                .ok_or_else(|| e(&format!("time_history `{name}`: recording is a path")))?;
            let rec = path.parent().unwrap_or(Path::new(".")).join(rec);
            let channel = item("channel")?
                .as_str()
                .ok_or_else(|| e(&format!("time_history `{name}`: channel is a name")))?;
            let sigma = num(item("sigma")?)
                .ok_or_else(|| e(&format!("time_history `{name}`: sigma is a number")))?;
            let r =
                clonk_signal::recording::Recording::read(&rec).map_err(|x| e(&x.to_string()))?;
            let ch = r
                .channels
                .iter()
                .find(|c| c.name == channel)
                .ok_or_else(|| {
                    e(&format!(
                        "time_history `{name}`: {} has no channel `{channel}`",
                        rec.display()
                    ))
                })?;
            let mut t =
                TimeHistoryTarget::new(&name, channel, r.time.clone(), ch.values.clone(), sigma)
                    .map_err(|x| e(&x.to_string()))?;
            if let Some(w) = th.get("window").and_then(|x| x.as_array()) {
                let w: Vec<f64> = w.iter().filter_map(num).collect();
                if w.len() != 2 {
                    return Err(e(&format!("time_history `{name}`: window = [t0, t1]")));
                }
                t = t.with_window(w[0], w[1]).map_err(|x| e(&x.to_string()))?;
            }
            time_histories.push(t);
        }
    }
    let Some(t) = v.get("target") else {
        if time_histories.is_empty() {
            return Err(e("no [target] table and no [[time_history]]"));
        }
        return Ok(Targets {
            modal: None,
            time_histories,
        });
    };
    let name = t
        .get("name")
        .and_then(|x| x.as_str())
        .ok_or_else(|| e("target.name missing"))?;
    if let Some(k) = t.get("kind").and_then(|x| x.as_str()) {
        if k != "modal" {
            return Err(e(&format!(
                "target kind `{k}`: only `modal` targets are read by clonk fit"
            )));
        }
    }
    let modes = t
        .get("mode")
        .and_then(|x| x.as_array())
        .ok_or_else(|| e("no [[target.mode]] entries"))?;
    let mut mm = Vec::new();
    for (i, m) in modes.iter().enumerate() {
        let frequency = m
            .get("frequency")
            .and_then(num)
            .ok_or_else(|| e(&format!("target.mode {}: frequency missing", i + 1)))?;
        let damping_ratio = m.get("damping_ratio").and_then(num);
        let shape = match m.get("shape").and_then(|x| x.as_array()) {
            Some(a) => Some(
                a.iter()
                    .map(|x| num(x).ok_or_else(|| e(&format!("target.mode {}: shape", i + 1))))
                    .collect::<Result<Vec<f64>, String>>()?,
            ),
            None => None,
        };
        mm.push(MeasuredMode {
            frequency,
            damping_ratio,
            shape,
        });
    }
    let mut target = ModalTarget::new(name, mm).map_err(|x| e(&x.to_string()))?;
    for (key, slot) in [
        ("frequency_rel_sigma", &mut target.frequency_rel_sigma),
        ("damping_rel_sigma", &mut target.damping_rel_sigma),
        ("shape_sigma", &mut target.shape_sigma),
    ] {
        if let Some(x) = t.get(key).and_then(num) {
            *slot = x;
        }
    }
    target.validate().map_err(|x| e(&x.to_string()))?;
    Ok(Targets {
        modal: Some(target),
        time_histories,
    })
}

/// The linearised modes (when `modal`) and the transient's sensor channels
/// (when `transient`) of `model` with `params` set, as a [`Response`].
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
    let built = clonk_sim::build(&m, case).map_err(|e| e.to_string())?;
    let init = built
        .initial_state()
        .map_err(|e| format!("initial state: {e}"))?;
    let mut r = Response::default();
    if modal {
        let modes = clonk_sim::run::eigen(&built, &init).map_err(|e| e.to_string())?;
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
        let mut built = built;
        let out = clonk_sim::run::run_transient(&mut built, &init, &mut |_| {})
            .map_err(|e| e.to_string())?;
        if let Some(f) = &out.failure {
            return Err(format!("solver stopped at t = {:.6} s: {}", f.t, f.reason));
        }
        r.channels = built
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

/// Where a parameter sits in the model file: `[[kind]]` block with
/// `name = "<name>"`, key `field`.
fn locate(path: &str) -> Option<(&str, &str, &str)> {
    let mut it = path.splitn(3, '.');
    let kind = it.next()?;
    let name = it.next()?;
    let field = it.next()?;
    let table = match kind {
        "part" | "force" | "gear_pair" | "coupler" => kind,
        _ => return None,
    };
    if field.contains('.') {
        return None;
    }
    Some((table, name, field))
}

/// The number and unit of a quantity string (`"21088.2 N m/rad"`).
fn split_quantity(s: &str) -> Option<(f64, &str)> {
    let s = s.trim();
    let end = s
        .find(|c: char| c.is_whitespace() || c.is_alphabetic() && c != 'e' && c != 'E')
        .unwrap_or(s.len());
    let x: f64 = s[..end].trim().parse().ok()?;
    Some((x, s[end..].trim()))
}

/// Replaces the value of `path` by `si` in the model text, in the unit of
/// the line. Errors when the line is not found.
pub fn replace_value(text: &str, path: &str, si: f64) -> Result<String, String> {
    let (table, name, field) = locate(path).ok_or_else(|| {
        format!("`{path}`: only part/force/gear_pair/coupler fields can be written back")
    })?;
    let lines: Vec<&str> = text.lines().collect();
    let header = format!("[[{table}]]");
    let mut in_block = false;
    let mut named = false;
    let mut target_line = None;
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            if t.starts_with("[[") && !t.starts_with(&format!("[[{table}.")) {
                in_block = t == header;
                named = false;
            }
            continue;
        }
        if !in_block {
            continue;
        }
        if let Some((k, v)) = t.split_once('=') {
            let (k, v) = (k.trim(), v.trim());
            if k == "name" && v.trim_matches('"') == name {
                named = true;
            }
            if k == field && named {
                target_line = Some(i);
                break;
            }
        }
    }
    let i = target_line
        .ok_or_else(|| format!("`{path}`: no `{field} =` line in [[{table}]] `{name}`"))?;
    let line = lines[i];
    // The first quoted string after '=' (`value = "…"` or `field = "…"`).
    let eq = line.find('=').unwrap();
    let rest = &line[eq..];
    let new_line = if let Some(q0) = rest.find('"') {
        let q1 = rest[q0 + 1..]
            .find('"')
            .ok_or_else(|| format!("`{path}`: unterminated string on line {}", i + 1))?;
        let old = &rest[q0 + 1..q0 + 1 + q1];
        let (x, unit) = split_quantity(old)
            .ok_or_else(|| format!("`{path}`: line {}: cannot read {old:?}", i + 1))?;
        let factor = if unit.is_empty() {
            1.0
        } else {
            clonk_model::units::parse_quantity(old)
                .map(|(s, _)| s / x)
                .map_err(|e| format!("`{path}`: line {}: {e}", i + 1))?
        };
        let v = si / factor;
        let new = if unit.is_empty() {
            format!("{v}")
        } else {
            format!("{} {unit}", fmt6(v))
        };
        format!("{}{}{}", &line[..eq + q0 + 1], new, &rest[q0 + 1 + q1..])
    } else {
        // `field = { value = 0.114, … }` or `field = 0.114`.
        let start = rest
            .find("value =")
            .map(|p| p + "value =".len())
            .unwrap_or(1);
        let s = &rest[start..];
        let lead = s.len() - s.trim_start().len();
        let num_end = s[lead..]
            .find([',', ' ', '}', '#'])
            .map_or(s.len(), |p| p + lead);
        format!("{} {}{}", &line[..eq + start], fmt6(si), &s[num_end..])
    };
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    out[i] = new_line;
    let mut s = out.join("\n");
    s.push('\n');
    Ok(s)
}

fn fmt6(v: f64) -> String {
    format!("{}", format!("{v:.6e}").parse::<f64>().unwrap_or(v))
}

/// `clonk fit`.
pub fn run(a: &FitArgs) -> anyhow::Result<Outcome> {
    let model = match clonk_model::load(a.model) {
        Ok(m) => m,
        Err(e) => {
            for d in &e.diagnostics() {
                eprintln!("error: {d}");
            }
            return Ok(Outcome::BadInput);
        }
    };
    let bad = |m: String| {
        eprintln!("error: {m}");
        Ok(Outcome::BadInput)
    };
    let targets = match read_targets(a.targets) {
        Ok(t) => t,
        Err(e) => return bad(e),
    };
    let mut params = Vec::new();
    for p in a.params {
        let p = match Parameter::parse(p) {
            Ok(p) => p,
            Err(e) => return bad(format!("--param {p}: {e}")),
        };
        if let Err(e) = clonk_model::params::get(&model, &p.name) {
            return bad(format!("--param: {e}"));
        }
        params.push(p);
    }
    if params.is_empty() {
        return bad("no --param given".into());
    }
    let text = std::fs::read_to_string(a.model)?;
    for p in &params {
        if let Err(e) = replace_value(&text, &p.name, p.initial) {
            return bad(format!("{}: {e}", a.model.display()));
        }
    }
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
    let started = std::time::Instant::now();
    let outcome = match fit(
        &objective,
        params,
        |v: &[f64]| response(&model, a.case, &names, v, modal, transient),
        &LmOptions::default(),
    ) {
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
    let mut new_text = text.clone();
    for (n, v) in names.iter().zip(&outcome.report.values) {
        new_text = match replace_value(&new_text, n, *v) {
            Ok(t) => t,
            Err(e) => return bad(e),
        };
    }
    let date = today();
    new_text.push_str(&format!(
        "\n# fitted by clonk fit {date} to {}: {}\n",
        a.targets.display(),
        names
            .iter()
            .zip(&outcome.report.values)
            .zip(&outcome.report.std_errors)
            .map(|((n, v), s)| format!("{n} = {v:.6e} ± {s:.2e}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let tmp = a.out.with_extension("toml.tmp");
    std::fs::write(&tmp, &new_text)?;
    std::fs::rename(&tmp, a.out)?;
    println!(
        "fitted in {:.2} s wall; wrote {}",
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(Outcome::Ok)
}

/// Today's UTC date, `YYYY-MM-DD` (civil date from days since 1970-01-01).
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}
