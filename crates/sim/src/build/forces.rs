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
                lash,
                cubic,
            } => {
                let jh = &joints[*joint];
                let el = torsion(
                    &item,
                    (jh.marker_j, jh.marker_i),
                    Spring {
                        k: *stiffness,
                        c: *damping,
                        preload: *preload,
                        lash: *lash,
                        cubic: *cubic,
                    },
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
                lash,
                cubic,
            } => {
                let fr = frame_z(v3(*axis), None);
                let pi = cx.point(*i);
                let mi = cx.marker_at(&item, i.part, pi, fr)?;
                let mj = cx.marker_at(&item, j.part, pi, fr)?;
                let spring = Spring {
                    k: *stiffness,
                    c: *damping,
                    preload: *preload,
                    lash: *lash,
                    cubic: *cubic,
                };
                let el = torsion(&item, (mj, mi), spring, &f.name)?;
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
                stribeck_speed,
                smoothing,
            } => {
                let level = FrictionLevel {
                    torque: *torque,
                    coefficient: *coefficient,
                    normal_from: *normal_from,
                    static_ratio: *static_ratio,
                    stribeck_speed: stribeck_speed.unwrap_or(10.0 * smoothing),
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

/// The terms of a rotational spring damper (SI).
struct Spring {
    k: f64,
    c: f64,
    preload: f64,
    lash: f64,
    cubic: f64,
}

/// A torsional spring–damper with preload `T0`: torque on j
/// `−(k θ + c θ̇ + T0) z_i`, θ the twist of marker j about marker i; with a
/// lash or a cubic term, the law of [`RotationalSpringDamper`] about the
/// free angle θ0 = −T0/k (a preload with a lash or a cubic term shifts the
/// centre of the gap, it is not the torque at θ = 0 any more).
fn torsion(
    item: &str,
    (mi, mj): (MarkerId, MarkerId),
    sp: Spring,
    name: &str,
) -> Result<Arc<dyn ForceElement>, BuildError> {
    let mut s =
        RotationalSpringDamper::new(name, mi, mj, sp.k, sp.c).with_lash_cubic(sp.lash, sp.cubic);
    if sp.preload != 0.0 {
        if sp.k <= 0.0 {
            return Err(unsupported(item, "a preload needs a positive stiffness"));
        }
        s.theta0 = -sp.preload / sp.k;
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
    /// Decay rate of the static peak (rad/s).
    stribeck_speed: f64,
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
            let ge = &gears[g].element;
            let kinetic = MeshFriction::new(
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
            );
            let el: Arc<dyn ForceElement> = if level.static_ratio > 1.0 {
                Arc::new(StribeckMeshFriction {
                    kinetic,
                    static_ratio: level.static_ratio,
                    stribeck_speed: level.stribeck_speed,
                })
            } else {
                Arc::new(kinetic)
            };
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
                fr = fr.with_static(level.static_ratio * t, level.stribeck_speed);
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

/// Seed 000 eq. 3 with a static peak: the load-dependent friction of
/// [`MeshFriction`] with its coefficient raised at low speed,
/// `μ(ω) = μ_k (1 + (r − 1) exp(−(ω/ω_s)²))`, `r` the static ratio,
/// `ω_s` the Stribeck speed, so that
/// `T_f = −μ(ω) |T_gear| tanh(ω/ω_r)` (the law of [`FrictionTorque`] with
/// the level `μ_k |T_gear|`).
#[derive(Debug, Clone)]
struct StribeckMeshFriction {
    kinetic: MeshFriction,
    static_ratio: f64,
    stribeck_speed: f64,
}

impl StribeckMeshFriction {
    /// Index of the friction's gear (0 pinion, 1 wheel).
    fn gear(&self) -> usize {
        match self.kinetic.side {
            GearSide::Pinion => 0,
            GearSide::Wheel => 1,
        }
    }

    /// μ(ω)/μ_k and its derivative in ω, at the gear's rate on its bearing.
    fn factor(&self, s: &[MarkerState]) -> (f64, f64) {
        let g = self.gear();
        let z = s[2 * g].pose.axis(2);
        let w = (s[2 * g + 1].omega - s[2 * g].omega).dot(&z);
        let u = w / self.stribeck_speed;
        let e = (-(u * u)).exp();
        let r1 = self.static_ratio - 1.0;
        (1.0 + r1 * e, -2.0 * r1 * u * e / self.stribeck_speed)
    }
}

impl ForceElement for StribeckMeshFriction {
    fn name(&self) -> &str {
        self.kinetic.name()
    }
    fn markers(&self) -> &[MarkerId] {
        self.kinetic.markers()
    }
    fn wrenches(&self, t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        self.kinetic.wrenches(t, s, out);
        let (f, _) = self.factor(s);
        for w in out.iter_mut().take(4) {
            w.torque *= f;
        }
    }
    /// The kinetic element's Jacobian scaled by μ(ω)/μ_k, plus the
    /// speed dependence of the factor, `T_k f'(ω) ∂ω/∂ω_b` on the gear and
    /// its bearing (the turning of the axis with the bearing, a term of
    /// order ω·T, is left out: Newton's matrix needs no more).
    fn jacobian(&self, t: f64, s: &[MarkerState], c_k: f64, c_c: f64, out: &mut [f64]) {
        self.kinetic.jacobian(t, s, c_k, c_c, out);
        let (f, df) = self.factor(s);
        const N: usize = 24;
        out[..N * N].iter_mut().for_each(|x| *x *= f);
        if c_c == 0.0 || df == 0.0 {
            return;
        }
        let g = self.gear();
        let (tf, _) = self.kinetic.torque(s);
        let z = s[2 * g].pose.axis(2);
        // Torque on the gear z T(ω), on its bearing −z T(ω);
        // ω = (ω_gear − ω_bearing)·z.
        for (a, sa) in [(2 * g + 1, 1.0), (2 * g, -1.0)] {
            for (b, sb) in [(2 * g + 1, 1.0), (2 * g, -1.0)] {
                for r in 0..3 {
                    for c in 0..3 {
                        out[(6 * a + 3 + r) * N + 6 * b + 3 + c] -=
                            c_c * sa * sb * z[r] * z[c] * tf * df;
                    }
                }
            }
        }
    }
}
