//! Named scalar parameters of a checked [`Model`], for sweeps and fits.
//!
//! A parameter path names one SI scalar the model holds:
//!
//! - `part.<name>.mass`, `part.<name>.inertia.{xx,yy,zz,xy,xz,yz}`
//! - `gear_pair.<name>.{backlash,stiffness,mesh_damping,restitution}`
//!   (the optional ones only when the gear pair gives them)
//! - `force.<name>.<field>`: `stiffness`, `damping`, `preload` of spring
//!   dampers, and `lash` (rad), `cubic` (N m/rad³) of rotational ones;
//!   `stiffness.<k>` / `damping.<k>` (k = 0..5) of bushings;
//!   `torque`, `coefficient`, `static_ratio`, `smoothing` of friction, and
//!   `stribeck_speed` when the friction gives it;
//!   `coefficient`, `mass`, `radius` of road loads; `value` of a torque or
//!   force with a constant law, `from`/`to` of ramp, step and release laws,
//!   `amplitude`/`frequency` of harmonic laws
//! - `coupler.<name>.ratio`
//! - `gravity.{x,y,z}`
//!
//! Joints hold only geometry (location and axes), which is not offered:
//! changing it would break the assembled configuration.
//!
//! ```
//! # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/clunk_rig_case1.toml");
//! let mut m = clonk_model::load(std::path::Path::new(path)).unwrap();
//! let k = clonk_model::params::get(&m, "force.driveshaft.stiffness").unwrap();
//! clonk_model::params::set(&mut m, "force.driveshaft.stiffness", 1.2 * k).unwrap();
//! assert_eq!(clonk_model::params::get(&m, "force.driveshaft.stiffness").unwrap(), 1.2 * k);
//! ```

use crate::model::{ForceKind, Law, Model};

/// A parameter path that the model does not hold, or a value it cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("model `{model}`: no parameter `{path}`{}; valid parameters: {}", .suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default(), .valid.join(", "))]
    Unknown {
        model: String,
        path: String,
        suggestion: Option<String>,
        valid: Vec<String>,
    },
    #[error("model `{model}`: parameter `{path}` = {value}: {reason}")]
    BadValue {
        model: String,
        path: String,
        value: f64,
        reason: &'static str,
    },
}

const INERTIA: [(&str, usize, usize); 6] = [
    ("xx", 0, 0),
    ("yy", 1, 1),
    ("zz", 2, 2),
    ("xy", 0, 1),
    ("xz", 0, 2),
    ("yz", 1, 2),
];

/// Every parameter of the model, with a mutable reference to its value.
/// Off-diagonal inertia entries are reported by their upper element; [`set`]
/// keeps the tensor symmetric.
fn entries(model: &mut Model) -> Vec<(String, &mut f64)> {
    let mut out: Vec<(String, &mut f64)> = Vec::new();
    let [gx, gy, gz] = &mut model.gravity;
    out.push(("gravity.x".into(), gx));
    out.push(("gravity.y".into(), gy));
    out.push(("gravity.z".into(), gz));
    for p in model.parts.iter_mut().filter(|p| !p.ground) {
        out.push((format!("part.{}.mass", p.name), &mut p.mass));
        let [r0, r1, r2] = &mut p.inertia;
        let [xx, xy, xz] = r0;
        let [_, yy, yz] = r1;
        let [_, _, zz] = r2;
        for (s, v) in [("xx", xx), ("yy", yy), ("zz", zz), ("xy", xy), ("xz", xz)]
            .into_iter()
            .chain([("yz", yz)])
        {
            out.push((format!("part.{}.inertia.{s}", p.name), v));
        }
    }
    for g in &mut model.gear_pairs {
        let d = &mut g.data;
        out.push((format!("gear_pair.{}.backlash", g.name), &mut d.backlash));
        for (s, v) in [
            ("stiffness", d.stiffness.as_mut()),
            ("mesh_damping", d.mesh_damping.as_mut()),
            ("restitution", d.restitution.as_mut()),
        ] {
            if let Some(v) = v {
                out.push((format!("gear_pair.{}.{s}", g.name), v));
            }
        }
    }
    for c in &mut model.couplers {
        out.push((format!("coupler.{}.ratio", c.name), &mut c.ratio));
    }
    for f in &mut model.forces {
        let n = &f.name;
        let push = |s: &str, x| (format!("force.{n}.{s}"), x);
        match &mut f.kind {
            ForceKind::Torque { law, .. } | ForceKind::Force { law, .. } => match law {
                Law::Constant(v) => out.push(push("value", v)),
                Law::Ramp { from, to, .. }
                | Law::Step { from, to, .. }
                | Law::Release { from, to, .. } => {
                    out.push(push("from", from));
                    out.push(push("to", to));
                }
                Law::Harmonic {
                    amplitude,
                    frequency,
                } => {
                    out.push(push("amplitude", amplitude));
                    out.push(push("frequency", frequency));
                }
                Law::Table { .. } => {}
            },
            ForceKind::RotationalSpringDamper {
                stiffness,
                damping,
                preload,
                lash,
                cubic,
                ..
            }
            | ForceKind::TorsionalSpringDamper {
                stiffness,
                damping,
                preload,
                lash,
                cubic,
                ..
            } => {
                out.push(push("stiffness", stiffness));
                out.push(push("damping", damping));
                out.push(push("preload", preload));
                out.push(push("lash", lash));
                out.push(push("cubic", cubic));
            }
            ForceKind::SpringDamper {
                stiffness, damping, ..
            } => {
                out.push(push("stiffness", stiffness));
                out.push(push("damping", damping));
            }
            ForceKind::Bushing {
                stiffness, damping, ..
            } => {
                for (k, v) in stiffness.iter_mut().enumerate() {
                    out.push(push(&format!("stiffness.{k}"), v));
                }
                for (k, v) in damping.iter_mut().enumerate() {
                    out.push(push(&format!("damping.{k}"), v));
                }
            }
            ForceKind::Friction {
                torque,
                coefficient,
                static_ratio,
                stribeck_speed,
                smoothing,
                ..
            } => {
                if let Some(t) = torque.as_mut() {
                    out.push(push("torque", t));
                }
                if let Some(c) = coefficient.as_mut() {
                    out.push(push("coefficient", c));
                }
                out.push(push("static_ratio", static_ratio));
                if let Some(w) = stribeck_speed.as_mut() {
                    out.push(push("stribeck_speed", w));
                }
                out.push(push("smoothing", smoothing));
            }
            ForceKind::RoadLoad {
                coefficient,
                mass,
                radius,
                ..
            } => {
                out.push(push("coefficient", coefficient));
                out.push(push("mass", mass));
                out.push(push("radius", radius));
            }
        }
    }
    out
}

/// Every parameter path of the model, in model order.
pub fn names(model: &Model) -> Vec<String> {
    let mut m = model.clone();
    entries(&mut m).into_iter().map(|(n, _)| n).collect()
}

fn unknown(model: &Model, path: &str, valid: Vec<String>) -> ParamError {
    let suggestion =
        crate::diag::did_you_mean(path, valid.iter().map(|s| s.as_str())).map(str::to_string);
    ParamError::Unknown {
        model: model.name.clone(),
        path: path.to_string(),
        suggestion,
        valid,
    }
}

/// The SI value of parameter `path`.
pub fn get(model: &Model, path: &str) -> Result<f64, ParamError> {
    let mut m = model.clone();
    let found = entries(&mut m)
        .into_iter()
        .find(|(n, _)| n == path)
        .map(|(_, v)| *v);
    found.ok_or_else(|| unknown(model, path, names(model)))
}

/// Whether a parameter must not be negative (masses, stiffnesses, …).
fn non_negative(path: &str) -> bool {
    let last = path
        .rsplit('.')
        .find(|s| s.parse::<usize>().is_err())
        .unwrap_or("");
    matches!(
        last,
        "mass"
            | "stiffness"
            | "damping"
            | "mesh_damping"
            | "backlash"
            | "restitution"
            | "coefficient"
            | "radius"
            | "smoothing"
            | "static_ratio"
            | "stribeck_speed"
            | "lash"
            | "cubic"
    ) || (path.starts_with("part.") && matches!(last, "xx" | "yy" | "zz"))
}

/// Sets parameter `path` to `value` (SI). Rejects non-finite values and
/// negative masses, stiffnesses (linear and cubic), dampings, backlash,
/// lash and principal inertias.
pub fn set(model: &mut Model, path: &str, value: f64) -> Result<(), ParamError> {
    let bad = |reason| ParamError::BadValue {
        model: model.name.clone(),
        path: path.to_string(),
        value,
        reason,
    };
    if !value.is_finite() {
        return Err(bad("not a finite number"));
    }
    if value < 0.0 && non_negative(path) {
        return Err(bad("must not be negative"));
    }
    let err = {
        let found = entries(model).into_iter().find(|(n, _)| n == path);
        match found {
            Some((_, v)) => {
                *v = value;
                None
            }
            None => Some(()),
        }
    };
    if err.is_some() {
        return Err(unknown(model, path, names(model)));
    }
    // Keep the inertia tensor symmetric.
    if let Some(rest) = path.strip_prefix("part.") {
        for (s, i, j) in INERTIA {
            if i != j && rest.ends_with(&format!(".inertia.{s}")) {
                let name = &rest[..rest.len() - ".inertia.".len() - 2];
                if let Some(k) = model.part(name) {
                    model.parts[k].inertia[j][i] = value;
                }
            }
        }
    }
    Ok(())
}

/// Sets several parameters; the first failure stops.
pub fn set_all(model: &mut Model, values: &[(String, f64)]) -> Result<(), ParamError> {
    for (p, v) in values {
        set(model, p, *v)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn rig() -> Model {
        let p = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/clunk_rig_case1.toml"
        );
        crate::load(Path::new(p)).unwrap()
    }

    // Reference: models/clunk_rig_case1.toml (seed 000 rig, case 1):
    // k23 = 21088.2 N m/rad, backlash 1.13658 mm, J3 = 0.00856736 kg m².
    #[test]
    fn reads_the_rig_file_values_in_si() {
        let m = rig();
        assert_eq!(get(&m, "force.driveshaft.stiffness").unwrap(), 21088.2);
        assert!((get(&m, "gear_pair.final_drive.backlash").unwrap() - 1.13658e-3).abs() < 1e-15);
        assert_eq!(get(&m, "part.pinion.inertia.zz").unwrap(), 0.00856736);
        assert_eq!(
            get(&m, "gear_pair.final_drive.stiffness").unwrap(),
            1.84175e7
        );
        assert_eq!(
            get(&m, "force.final_drive_friction.coefficient").unwrap(),
            0.114
        );
        assert_eq!(get(&m, "force.static_torque.value").unwrap(), -101.0);
    }

    // Reference: set then get returns the value written (identity), and the
    // other entries are untouched (k12 = 41994.3 N m/rad in the file).
    #[test]
    fn set_changes_only_the_named_value() {
        let mut m = rig();
        set(&mut m, "force.driveshaft.stiffness", 25305.84).unwrap();
        assert_eq!(get(&m, "force.driveshaft.stiffness").unwrap(), 25305.84);
        assert_eq!(
            get(&m, "force.torsion_bar_shaft.stiffness").unwrap(),
            41994.3
        );
        set(&mut m, "part.pinion.inertia.xy", 1e-4).unwrap();
        assert_eq!(m.parts[m.part("pinion").unwrap()].inertia[1][0], 1e-4);
        set(&mut m, "gear_pair.final_drive.backlash", 0.0).unwrap();
        assert_eq!(m.gear_pairs[0].data.backlash, 0.0);
    }

    // Reference: the rig has no part `pinon`; the closest valid path is
    // `part.pinion.mass` (Damerau–Levenshtein), and negative stiffness is refused.
    #[test]
    fn unknown_names_suggest_and_bad_values_refused() {
        let mut m = rig();
        let e = get(&m, "part.pinon.mass").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("did you mean `part.pinion.mass`"), "{msg}");
        assert!(msg.contains("force.driveshaft.stiffness"), "{msg}");
        let e = set(&mut m, "force.driveshaft.stiffness", -1.0).unwrap_err();
        assert!(matches!(e, ParamError::BadValue { .. }), "{e}");
        let e = set(&mut m, "force.driveshaft.stiffness", f64::NAN).unwrap_err();
        assert!(matches!(e, ParamError::BadValue { .. }), "{e}");
        assert!(set(&mut m, "force.static_torque.value", -150.0).is_ok());
        assert_eq!(names(&m).len(), names(&rig()).len());
    }

    // Reference: a rotational spring damper offers `lash` and `cubic`
    // (default 0: the file gives neither), set writes them, negative ones
    // are refused; a friction offers `stribeck_speed` only when given.
    #[test]
    fn lash_and_cubic_are_parameters() {
        let mut m = rig();
        assert_eq!(get(&m, "force.driveshaft.lash").unwrap(), 0.0);
        assert_eq!(get(&m, "force.driveshaft.cubic").unwrap(), 0.0);
        set(&mut m, "force.driveshaft.lash", 0.01).unwrap();
        set(&mut m, "force.driveshaft.cubic", 1e6).unwrap();
        assert_eq!(get(&m, "force.driveshaft.lash").unwrap(), 0.01);
        assert_eq!(get(&m, "force.driveshaft.cubic").unwrap(), 1e6);
        for p in ["force.driveshaft.lash", "force.driveshaft.cubic"] {
            let e = set(&mut m, p, -1.0).unwrap_err();
            assert!(matches!(e, ParamError::BadValue { .. }), "{e}");
        }
        assert!(get(&m, "force.final_drive_friction.stribeck_speed").is_err());
    }
}
