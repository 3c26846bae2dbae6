//! The catalogue of left-out physics: candidate effects at the places of a
//! model where they can act, each a real model element (or a property of
//! the recording) with its parameters and a plausible size.
//!
//! Physics ids are those of the project's diagnosis vocabulary
//! (`coulomb_friction`, `viscous_damping`, `sensor_offset`, `sensor_gain`,
//! `sensor_delay`, …).

use clonk_model::model::{Force, ForceKind, Law};
use clonk_model::spec::JointKind;
use clonk_model::Model;

use crate::lsq::Parameter;

use super::record::Record;

/// What a candidate adds.
#[derive(Debug, Clone)]
pub enum Effect {
    /// A force element added to the model and to the load case.
    Element(Force),
    /// A property of an existing force element that the nominal model has
    /// at its "absent" value (a lash of 0, a cubic term of 0).
    Property,
    /// A property of the acquisition of one compared channel (index into
    /// [`Record::channels`]).
    Sensor { channel: usize, kind: SensorEffect },
}

impl Effect {
    /// Whether the effect is physics of the model (not of the recording).
    pub fn is_physical(&self) -> bool {
        !matches!(self, Effect::Sensor { .. })
    }
}

/// How a recorded channel departs from the sensed quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorEffect {
    /// `y = x + b`.
    Offset,
    /// `y = g x`.
    Gain,
    /// `y(t) = x(t − d)`.
    Delay,
}

/// One candidate: an effect at a location with its parameters.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// Physics id of the vocabulary.
    pub physics: &'static str,
    /// The model element (joint, gear pair, sensor) where it acts.
    pub location: String,
    pub effect: Effect,
    /// Its parameters: model parameter paths (`force.NAME.torque`) for
    /// elements, `sensor.NAME.offset|gain|delay` for the recording.
    pub params: Vec<Parameter>,
    /// A plausible size of each parameter's departure from "no effect",
    /// for the sensitivity (identifiability) test.
    pub scale: Vec<f64>,
    /// The parameter values at which the effect is absent.
    pub absent: Vec<f64>,
}

impl Candidate {
    /// A short label: `coulomb_friction at ring_bearing`.
    pub fn label(&self) -> String {
        format!("{} at {}", self.physics, self.location)
    }
}

/// The largest applied torque magnitude of the load case (from the laws
/// of its active torques), a scale for friction torques.
fn torque_scale(model: &Model, case: &str) -> f64 {
    let Some(lc) = model.load_case(case) else {
        return 1.0;
    };
    let mut t: f64 = 0.0;
    for &fi in &lc.forces {
        if let ForceKind::Torque { law, .. } = &model.forces[fi].kind {
            let v = match law {
                Law::Constant(v) => v.abs(),
                Law::Ramp { from, to, .. }
                | Law::Step { from, to, .. }
                | Law::Release { from, to, .. } => from.abs().max(to.abs()),
                Law::Harmonic { amplitude, .. } => amplitude.abs(),
                Law::Table { .. } => 0.0,
            };
            t = t.max(v);
        }
    }
    if t > 0.0 {
        t
    } else {
        1.0
    }
}

/// The regularisation speed of the model's own friction elements (the
/// modeller's choice), else 0.01 rad/s.
fn friction_smoothing(model: &Model) -> f64 {
    model
        .forces
        .iter()
        .find_map(|f| match f.kind {
            ForceKind::Friction { smoothing, .. } => Some(smoothing),
            _ => None,
        })
        .unwrap_or(0.01)
}

/// Typical damping of the model's torsional elements (N m s/rad).
fn damping_scale(model: &Model) -> f64 {
    let c: Vec<f64> = model
        .forces
        .iter()
        .filter_map(|f| match f.kind {
            ForceKind::RotationalSpringDamper { damping, .. }
            | ForceKind::TorsionalSpringDamper { damping, .. } => Some(damping),
            _ => None,
        })
        .filter(|c| *c > 0.0)
        .collect();
    if c.is_empty() {
        0.1
    } else {
        c.iter().sum::<f64>() / c.len() as f64
    }
}

/// Whether friction already acts on this joint in the load case.
fn has_friction(model: &Model, case: &str, joint: usize) -> bool {
    model.load_case(case).is_some_and(|lc| {
        lc.forces.iter().any(|&fi| {
            matches!(model.forces[fi].kind, ForceKind::Friction { joint: j, .. } if j == joint)
        })
    })
}

/// Every candidate of the catalogue at every place of `model` (load case
/// `case`) where it can act, and the recording's own candidates for every
/// compared channel of `record`.
pub fn candidates(model: &Model, case: &str, record: &Record) -> Vec<Candidate> {
    let mut out = Vec::new();
    let t_ref = torque_scale(model, case);
    let smoothing = friction_smoothing(model);
    let c_ref = damping_scale(model);
    for (ji, j) in model.joints.iter().enumerate() {
        if j.kind != JointKind::Revolute || has_friction(model, case, ji) {
            continue;
        }
        let taken = |n: &str| model.forces.iter().any(|f| f.name == n);
        if taken(&format!("diagnosed_friction_{}", j.name))
            || taken(&format!("diagnosed_damping_{}", j.name))
        {
            // A model diagnosed before: its added elements are its own now.
            continue;
        }
        // Dry friction of constant level at the joint.
        let name = format!("diagnosed_friction_{}", j.name);
        out.push(Candidate {
            physics: "coulomb_friction",
            location: j.name.clone(),
            effect: Effect::Element(Force {
                name: name.clone(),
                kind: ForceKind::Friction {
                    joint: ji,
                    torque: Some(0.02 * t_ref),
                    coefficient: None,
                    normal_from: None,
                    static_ratio: 1.0,
                    stribeck_speed: None,
                    smoothing,
                },
            }),
            params: vec![Parameter::positive(
                &format!("force.{name}.torque"),
                0.02 * t_ref,
            )],
            scale: vec![0.02 * t_ref],
            absent: vec![0.0],
        });
        // Dry friction proportional to the load of a gear mesh whose
        // wheel or pinion this joint carries (seed 000 eq. 3).
        for (gi, g) in model.gear_pairs.iter().enumerate() {
            let on_gear = [g.pinion, g.wheel]
                .into_iter()
                .flatten()
                .any(|p| j.i.part == p || j.j.part == p);
            if !on_gear {
                continue;
            }
            let name = format!("diagnosed_mesh_friction_{}", j.name);
            out.push(Candidate {
                physics: "coulomb_friction",
                location: j.name.clone(),
                effect: Effect::Element(Force {
                    name: name.clone(),
                    kind: ForceKind::Friction {
                        joint: ji,
                        torque: None,
                        coefficient: Some(0.02),
                        normal_from: Some(gi),
                        static_ratio: 1.0,
                        stribeck_speed: None,
                        smoothing,
                    },
                }),
                params: vec![Parameter::positive(
                    &format!("force.{name}.coefficient"),
                    0.02,
                )],
                scale: vec![0.02],
                absent: vec![0.0],
            });
        }
        // Viscous damping at the joint.
        let name = format!("diagnosed_damping_{}", j.name);
        out.push(Candidate {
            physics: "viscous_damping",
            location: j.name.clone(),
            effect: Effect::Element(Force {
                name: name.clone(),
                kind: ForceKind::RotationalSpringDamper {
                    joint: ji,
                    stiffness: 0.0,
                    damping: 0.1 * c_ref,
                    preload: 0.0,
                    lash: 0.0,
                    cubic: 0.0,
                },
            }),
            params: vec![Parameter::positive(
                &format!("force.{name}.damping"),
                0.1 * c_ref,
            )],
            scale: vec![0.1 * c_ref],
            absent: vec![0.0],
        });
    }
    springs(model, case, &mut out);
    let dt = 1.0 / record.fs;
    for (k, c) in record.channels.iter().enumerate() {
        let sensor = |kind, param: Parameter, scale: f64, absent: f64| Candidate {
            physics: match kind {
                SensorEffect::Offset => "sensor_offset",
                SensorEffect::Gain => "sensor_gain",
                SensorEffect::Delay => "sensor_delay",
            },
            location: c.name.clone(),
            effect: Effect::Sensor { channel: k, kind },
            params: vec![param],
            scale: vec![scale],
            absent: vec![absent],
        };
        out.push(sensor(
            SensorEffect::Offset,
            Parameter::free(&format!("sensor.{}.offset", c.name), 0.0)
                .with_typical(c.spread.max(c.sigma)),
            3.0 * c.sigma,
            0.0,
        ));
        out.push(sensor(
            SensorEffect::Gain,
            Parameter::interval(&format!("sensor.{}.gain", c.name), 1.0, 0.2, 5.0),
            0.01,
            1.0,
        ));
        out.push(sensor(
            SensorEffect::Delay,
            Parameter::interval(&format!("sensor.{}.delay", c.name), dt, 0.0, 2000.0 * dt)
                .with_typical(10.0 * dt),
            dt,
            0.0,
        ));
    }
    out
}

/// Backlash (a dead zone) and a hardening cubic term on each torsional
/// spring of the load case that has neither: its `lash` (plausible size
/// 0.5°) and `cubic` (plausible size: the cubic torque equals 10 % of the
/// linear one at 1° of deflection, k3 = 0.1 k / (1°)²).
fn springs(model: &Model, case: &str, out: &mut Vec<Candidate>) {
    let Some(lc) = model.load_case(case) else {
        return;
    };
    for &fi in &lc.forces {
        let f = &model.forces[fi];
        let (k, lash, cubic) = match f.kind {
            ForceKind::RotationalSpringDamper {
                stiffness,
                lash,
                cubic,
                ..
            }
            | ForceKind::TorsionalSpringDamper {
                stiffness,
                lash,
                cubic,
                ..
            } => (stiffness, lash, cubic),
            _ => continue,
        };
        if k <= 0.0 {
            continue;
        }
        let deg = std::f64::consts::PI / 180.0;
        if lash == 0.0 {
            out.push(Candidate {
                physics: "backlash",
                location: f.name.clone(),
                effect: Effect::Property,
                params: vec![
                    Parameter::positive(&format!("force.{}.lash", f.name), 0.5 * deg)
                        .with_typical(0.5 * deg),
                ],
                scale: vec![0.5 * deg],
                absent: vec![0.0],
            });
        }
        if cubic == 0.0 {
            let k3 = 0.1 * k / (deg * deg);
            out.push(Candidate {
                physics: "cubic_stiffness",
                location: f.name.clone(),
                effect: Effect::Property,
                params: vec![
                    Parameter::positive(&format!("force.{}.cubic", f.name), k3).with_typical(k3)
                ],
                scale: vec![k3],
                absent: vec![0.0],
            });
        }
    }
}

/// Adds an element candidate's force to `model` and to load case `case`.
pub fn install(model: &mut Model, case: &str, c: &Candidate) {
    if let Effect::Element(force) = &c.effect {
        model.forces.push(force.clone());
        let fi = model.forces.len() - 1;
        if let Some(lc) = model.load_cases.iter_mut().find(|l| l.name == case) {
            lc.forces.push(fi);
        }
    }
}

/// A TOML basic string: `"` and `\` escaped, control characters as `\u` and four hex digits.
fn q(s: &str) -> String {
    let mut out = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The `[[force]]` table of an element candidate with fitted `values`, as
/// TOML keys for [`clonk_model::edit::ModelText::add_force`].
pub fn force_toml(
    model: &Model,
    c: &Candidate,
    values: &[f64],
    provenance: &str,
) -> Option<String> {
    let Effect::Element(f) = &c.effect else {
        return None;
    };
    let joint = |j: usize| q(&model.joints[j].name);
    let prov = q(provenance);
    let body = match &f.kind {
        ForceKind::Friction {
            joint: j,
            torque,
            normal_from,
            smoothing,
            ..
        } => {
            let level = match (torque, normal_from) {
                (Some(_), _) => format!(
                    "torque = {{ value = \"{:.6e} N m\", provenance = {prov} }}",
                    values[0]
                ),
                (None, Some(g)) => format!(
                    "coefficient = {{ value = {:.6e}, provenance = {prov} }}\nnormal_from = {}",
                    values[0],
                    q(&model.gear_pairs[*g].name)
                ),
                (None, None) => return None,
            };
            format!(
                "kind = \"friction\"\njoint = {}\n{level}\nsmoothing = {{ value = \"{smoothing} rad/s\", provenance = \"the model's own friction regularisation, or 0.01 rad/s: assumption of clonk diagnose\" }}",
                joint(*j)
            )
        }
        ForceKind::RotationalSpringDamper { joint: j, .. } => format!(
            "kind = \"rotational_spring_damper\"\njoint = {}\ndamping = {{ value = \"{:.6e} N m s/rad\", provenance = {prov} }}",
            joint(*j),
            values[0]
        ),
        _ => return None,
    };
    Some(format!(
        "name = {}\ndescription = {}\n{body}\n",
        q(&f.name),
        q(&format!("{} added by clonk diagnose", c.label()))
    ))
}
