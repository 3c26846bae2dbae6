//! Force elements of a load case: applied torques and forces (time laws),
//! spring-dampers, bushings, friction (a torque, or seed 000 eq. 3 with the
//! normal load of a gear mesh), road loads.

use std::sync::Arc;

use clonk_gear::{GearSide, MeshFriction};
use clonk_mbd::force::{
    Bushing, ForceElement, FrictionTorque, RoadLoad, RotationalSpringDamper,
    TranslationalSpringDamper,
};
use clonk_mbd::law::TimeLaw;
use clonk_mbd::marker::{MarkerId, MarkerState};
use clonk_mbd::rotation::V3;
use clonk_mbd::Dae;
use clonk_mbd::Wrench;
use clonk_model::model::{ForceKind, Law, LoadCase, MarkerRef};

use super::assembly::Assembly;
use super::sensors::Probe;
use super::{frame_z, mbd, unsupported, v3, BuildError, GearHandle, JointHandle};

/// A model time law as an mbd [`TimeLaw`].
#[derive(Debug, Clone)]
pub struct LawFn {
    /// The law.
    pub law: Law,
    /// Factor applied to its value (−1 for a reaction).
    pub scale: f64,
}

impl TimeLaw for LawFn {
    fn value(&self, t: f64) -> f64 {
        self.scale * self.law.eval(t)
    }
    fn rate(&self, t: f64) -> f64 {
        let r = match &self.law {
            Law::Constant(_) | Law::Step { .. } => 0.0,
            Law::Ramp { from, to, t0, t1 } => {
                if t > *t0 && t < *t1 {
                    (to - from) / (t1 - t0)
                } else {
                    0.0
                }
            }
            Law::Table { times, values } => {
                if t <= times[0] || t >= times[times.len() - 1] {
                    0.0
                } else {
                    let k = times.partition_point(|&x| x <= t);
                    (values[k] - values[k - 1]) / (times[k] - times[k - 1])
                }
            }
            Law::Release { from, to, t0, tr } => {
                if t > *t0 && t < t0 + tr {
                    let s = (t - t0) / tr;
                    (to - from) * 0.5 * std::f64::consts::PI / tr * (std::f64::consts::PI * s).sin()
                } else {
                    0.0
                }
            }
            Law::Harmonic {
                amplitude,
                frequency,
            } => {
                let w = 2.0 * std::f64::consts::PI * frequency;
                amplitude * w * (w * t).cos()
            }
        };
        self.scale * r
    }
}

/// A torque or force of a time law on one marker with an optional reaction
/// on a second (`axis_local` in the first marker's axes).
#[derive(Debug)]
pub(super) struct AppliedLoad {
    name: String,
    markers: Vec<MarkerId>,
    axis_local: V3,
    torque: bool,
    law: LawFn,
}

impl ForceElement for AppliedLoad {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let a = s[0].pose.r * self.axis_local * self.law.value(t);
        let w = if self.torque {
            Wrench {
                force: V3::zeros(),
                torque: a,
            }
        } else {
            Wrench {
                force: a,
                torque: V3::zeros(),
            }
        };
        out[0] = w;
        if self.markers.len() > 1 {
            out[1] = Wrench {
                force: -w.force,
                torque: -w.torque - (s[0].pose.p - s[1].pose.p).cross(&w.force),
            };
        }
    }
}

/// Shares one element between the system and the sensor table.
#[derive(Debug, Clone)]
pub(super) struct Shared(pub(super) Arc<dyn ForceElement>);

impl ForceElement for Shared {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn markers(&self) -> &[MarkerId] {
        self.0.markers()
    }
    fn wrenches(&self, t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        self.0.wrenches(t, s, out)
    }
    fn jacobian(&self, t: f64, s: &[MarkerState], c_k: f64, c_c: f64, out: &mut [f64]) {
        self.0.jacobian(t, s, c_k, c_c, out)
    }
}

/// Adds the force elements of load case `lc`; returns, per model force,
/// how a sensor on it reads it (`None`: not in the case).
pub(super) fn add_forces(
    cx: &mut Assembly<'_>,
    lc: &LoadCase,
    built: &Handles<'_>,
) -> Result<Vec<Option<Probe>>, BuildError> {
    let model = cx.model;
    let joints = built.joints;
    let mut readouts: Vec<Option<Probe>> = vec![None; model.forces.len()];
    for &fi in &lc.forces {
        let f = &model.forces[fi];
        let item = format!("force `{}`", f.name);
        let (el, probe): (Arc<dyn ForceElement>, Option<Probe>) = match &f.kind {
            ForceKind::Torque { i, j, axis, law } | ForceKind::Force { i, j, axis, law } => {
                let torque = matches!(f.kind, ForceKind::Torque { .. });
                applied_load(cx, &item, &f.name, (*i, *j), v3(*axis), law, torque)?
            }
            ForceKind::RotationalSpringDamper {
                joint,
                stiffness,
                damping,
                preload,
            } => {
                let jh = &joints[*joint];
                let el = torsion(
                    &item,
                    jh.marker_j,
                    jh.marker_i,
                    *stiffness,
                    *damping,
                    *preload,
                    &f.name,
                )?;
                let probe = torque_probe(&el);
                (el, Some(probe))
            }
            ForceKind::TorsionalSpringDamper {
                i,
                j,
                axis,
                stiffness,
                damping,
                preload,
            } => {
                let fr = frame_z(v3(*axis), None);
                let pi = cx.point(*i);
                let mi = cx.marker_at(&item, i.part, pi, fr)?;
                let mj = cx.marker_at(&item, j.part, pi, fr)?;
                let el = torsion(&item, mj, mi, *stiffness, *damping, *preload, &f.name)?;
                let probe = torque_probe(&el);
                (el, Some(probe))
            }
            ForceKind::SpringDamper {
                i,
                j,
                stiffness,
                damping,
                length,
            } => {
                let mi = cx.marker_ref(&item, *i)?;
                let mj = cx.marker_ref(&item, *j)?;
                let l0 = length.unwrap_or_else(|| (cx.point(*j) - cx.point(*i)).norm());
                (
                    Arc::new(TranslationalSpringDamper::new(
                        &f.name, mi, mj, *stiffness, *damping, l0,
                    )),
                    None,
                )
            }
            ForceKind::Bushing {
                i,
                j,
                stiffness,
                damping,
            } => {
                // The bushing acts at marker i. Part j's end sits at the same
                // point with the same axes (at its interface node if the j
                // marker is one), so the bushing is undeformed in the
                // model's reference configuration; two part origins apart
                // would preload it by their distance and relative rotation.
                let o = cx.orientation(*i);
                let (mi, p) = cx.marker_on(&item, *i, cx.point(*i), o)?;
                let (mj, _) = cx.marker_on(&item, *j, p, o)?;
                (
                    Arc::new(Bushing::new(&f.name, mi, mj, *stiffness, *damping)),
                    None,
                )
            }
            ForceKind::Friction {
                joint,
                torque,
                coefficient,
                normal_from,
                static_ratio,
                smoothing,
            } => {
                let level = FrictionLevel {
                    torque: *torque,
                    coefficient: *coefficient,
                    normal_from: *normal_from,
                    static_ratio: *static_ratio,
                    smoothing: *smoothing,
                };
                friction(&item, &f.name, *joint, &level, built, model)?
            }
            ForceKind::RoadLoad {
                joint,
                i,
                axis,
                coefficient,
                mass,
                radius,
            } => {
                let g = v3(model.gravity).norm();
                let g = if g > 0.0 { g } else { 9.81 };
                let m = match (joint, i, axis) {
                    (Some(j), _, _) => joints[*j].marker_i,
                    (None, Some(i), Some(a)) => {
                        let p = cx.point(*i);
                        cx.marker_at(&item, i.part, p, frame_z(v3(*a), None))?
                    }
                    _ => return Err(unsupported(item, "road load without joint or part")),
                };
                (
                    Arc::new(RoadLoad::rolling(
                        &f.name,
                        m,
                        *radius,
                        *coefficient,
                        *mass,
                        g,
                    )),
                    None,
                )
            }
        };
        mbd(&item, cx.sys.add_force(Box::new(Shared(el))))?;
        readouts[fi] = probe;
    }
    Ok(readouts)
}

/// A torsional spring–damper with preload `T0`: torque on j
/// `−(k θ + c θ̇ + T0) z_i`, θ the twist of marker j about marker i.
fn torsion(
    item: &str,
    mi: MarkerId,
    mj: MarkerId,
    k: f64,
    c: f64,
    preload: f64,
    name: &str,
) -> Result<Arc<dyn ForceElement>, BuildError> {
    let mut s = RotationalSpringDamper::new(name, mi, mj, k, c);
    if preload != 0.0 {
        if k <= 0.0 {
            return Err(unsupported(item, "a preload needs a positive stiffness"));
        }
        s.theta0 = -preload / k;
    }
    Ok(Arc::new(s))
}

/// Element torque k θ + c θ̇ (+ T0): the wrench on marker 0 about its z.
pub(super) fn torque_probe(el: &Arc<dyn ForceElement>) -> Probe {
    Probe::ElementTorque {
        element: el.clone(),
        marker: 0,
        axis_marker: 0,
        force: false,
    }
}

/// An applied torque or force (a time law) on marker `i`, with its
/// reaction on `j` if given, about or along the world `axis`.
fn applied_load(
    cx: &mut Assembly<'_>,
    item: &str,
    name: &str,
    (i, j): (MarkerRef, Option<MarkerRef>),
    axis: V3,
    law: &Law,
    torque: bool,
) -> Result<(Arc<dyn ForceElement>, Option<Probe>), BuildError> {
    if cx.body[i.part].is_none() {
        return Err(unsupported(item, "the load acts on the ground"));
    }
    let mut ms = vec![cx.marker_ref(item, i)?];
    if let Some(j) = j {
        ms.push(cx.marker_ref(item, j)?);
    }
    let (q0, _) = cx.sys.initial_state();
    let r0 = cx
        .sys
        .marker_state(ms[0], &q0, &vec![0.0; cx.sys.sizes().n_v])
        .pose
        .r;
    let lf = LawFn {
        law: law.clone(),
        scale: 1.0,
    };
    Ok((
        Arc::new(AppliedLoad {
            name: name.to_string(),
            markers: ms,
            axis_local: r0.transpose() * axis,
            torque,
            law: lf.clone(),
        }),
        Some(Probe::Law(lf)),
    ))
}

/// What the builder made before the force elements, which they attach to.
pub(super) struct Handles<'a> {
    pub(super) joints: &'a [JointHandle],
    pub(super) gears: &'a [GearHandle],
    /// The two bearing joints of each gear pair.
    pub(super) gear_bearings: &'a [[usize; 2]],
}

/// How large a friction torque is: a level, or a coefficient times the
/// normal load of a gear mesh.
struct FrictionLevel {
    torque: Option<f64>,
    coefficient: Option<f64>,
    normal_from: Option<usize>,
    static_ratio: f64,
    smoothing: f64,
}

/// Dry friction at a joint: seed 000 eq. 3 (coefficient times the mesh
/// load of the gear pair whose bearing the joint is), or a constant level
/// with an optional static level.
fn friction(
    item: &str,
    name: &str,
    joint: usize,
    level: &FrictionLevel,
    built: &Handles<'_>,
    model: &clonk_model::Model,
) -> Result<(Arc<dyn ForceElement>, Option<Probe>), BuildError> {
    let (joints, gears, gear_bearings) = (built.joints, built.gears, built.gear_bearings);
    Ok(match (level.torque, level.coefficient, level.normal_from) {
        (_, Some(mu), Some(g)) => {
            let b = gear_bearings[g];
            let side = if b[0] == joint {
                GearSide::Pinion
            } else if b[1] == joint {
                GearSide::Wheel
            } else {
                return Err(unsupported(
                item.to_string(),
                format!(
                    "a load-dependent friction acts on a bearing of gear pair `{}` (joint `{}` or `{}`)",
                    model.gear_pairs[g].name, model.joints[b[0]].name, model.joints[b[1]].name
                ),
            ));
            };
            if level.static_ratio != 1.0 {
                return Err(unsupported(
                    item.to_string(),
                    "static friction with `normal_from`",
                ));
            }
            let ge = &gears[g].element;
            let el = Arc::new(MeshFriction::new(
                name,
                [
                    ge.markers()[0],
                    ge.markers()[1],
                    ge.markers()[2],
                    ge.markers()[3],
                ],
                ge.mesh,
                side,
                mu,
                level.smoothing,
            ));
            let k = if side == GearSide::Pinion { 0 } else { 1 };
            let probe = Probe::ElementTorque {
                element: el.clone(),
                marker: 2 * k + 1,
                axis_marker: 2 * k,
                force: false,
            };
            (el, Some(probe))
        }
        (Some(t), _, _) => {
            let jh = &joints[joint];
            let mut fr = FrictionTorque::new(name, jh.marker_j, jh.marker_i, t, level.smoothing);
            if level.static_ratio > 1.0 {
                fr = fr.with_static(level.static_ratio * t, 10.0 * level.smoothing);
            }
            let el = Arc::new(fr);
            let probe = Probe::ElementTorque {
                element: el.clone(),
                marker: 1,
                axis_marker: 0,
                force: false,
            };
            (el, Some(probe))
        }
        _ => return Err(unsupported(item.to_string(), "friction without a level")),
    })
}
