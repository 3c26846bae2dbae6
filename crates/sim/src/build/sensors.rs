//! Sensors: how each of the model's sensors is read from a state
//! `(t, q, v, v̇)` of the built system — joint angle, rate and acceleration,
//! point and marker kinematics, body rotation rates, element torques
//! (through the very element in the system), law values, gear mesh force,
//! torque and deflection. A sensor on an element left out of the load case
//! reads 0.

use std::sync::Arc;

use clonk_gear::MeshOutput;
use clonk_mbd::force::ForceElement;
use clonk_mbd::law::TimeLaw;
use clonk_mbd::marker::{MarkerId, MarkerState};
use clonk_mbd::rotation::{M3, V3};
use clonk_mbd::{Dae, Wrench};
use clonk_model::model::{LoadCase, SensorQuantity, SensorTarget};
use clonk_model::spec::JointKind as FileJointKind;

use super::assembly::Assembly;
use super::forces::LawFn;
use super::{unsupported, v3, BuildError, PartBody, Simulation};

/// How a sensor is read.
#[derive(Debug, Clone)]
pub(super) enum Probe {
    JointAngle(usize),
    JointRate(usize),
    JointAccel(usize),
    /// Kinematics of a point on a rigid body: (frame, point in body axes
    /// from the centre of mass, world direction or `None` for the
    /// magnitude).
    Point {
        frame: FrameRef,
        p_local: V3,
        dir: Option<V3>,
        order: u8,
    },
    /// Kinematics of a marker's origin (a point of a flexible part, which
    /// may follow the deformation): marker, initial world position.
    Marker {
        marker: MarkerId,
        p0: V3,
        dir: Option<V3>,
        order: u8,
    },
    /// Rotation-rate kinematics of a body (a flexible part's floating
    /// frame) about a world direction.
    BodyAngular {
        frame: FrameRef,
        dir: V3,
        order: u8,
    },
    /// Torque (or force) of a force element: the wrench on its marker
    /// `marker`, projected on the z axis of marker `axis_marker`.
    ElementTorque {
        element: Arc<dyn ForceElement>,
        marker: usize,
        axis_marker: usize,
        force: bool,
    },
    /// A time law's value (applied torques and forces).
    Law(LawFn),
    /// A force element not active in the load case.
    Zero,
    /// A gear pair's mesh force, wheel torque or mesh deflection.
    Gear {
        gear: usize,
        quantity: SensorQuantity,
    },
}

/// Where a body's frame is in `q` and `v`, and its initial pose.
#[derive(Debug, Clone, Copy)]
pub(super) struct FrameRef {
    pub(super) q_off: usize,
    pub(super) v_off: usize,
    pub(super) x0: V3,
    pub(super) r0: M3,
}

/// One output channel.
#[derive(Debug, Clone)]
pub struct SensorChannel {
    /// Sensor name.
    pub name: String,
    /// Unit of its values.
    pub unit: &'static str,
    /// What it measures.
    pub quantity: SensorQuantity,
    /// What it reads (`joint x`, `force y`, `part.marker`).
    pub target: String,
    /// The acquisition chain [`crate::run_transient`] passes the channel
    /// through (the model sensor's); `None`: the ideal signal.
    pub acquisition: Option<clonk_model::model::Acquisition>,
    probe: Probe,
}

impl SensorChannel {
    /// The gear pair (model order) whose mesh this sensor reads, if any.
    pub fn gear_pair(&self) -> Option<usize> {
        match self.probe {
            Probe::Gear { gear, .. } => Some(gear),
            _ => None,
        }
    }
}

/// One channel per model sensor, in model order.
pub(super) fn add_sensors(
    cx: &mut Assembly<'_>,
    lc: &LoadCase,
    readouts: &[Option<Probe>],
) -> Result<Vec<SensorChannel>, BuildError> {
    let model = cx.model;
    let mut sensors: Vec<SensorChannel> = Vec::new();
    for s in &model.sensors {
        let item = format!("sensor `{}`", s.name);
        let q = s.quantity;
        let (quantity, unit) = (q.as_str(), q.si_unit());
        let (probe, target) = match (&s.target, q) {
            (SensorTarget::Joint(j), SensorQuantity::Angle) => (
                Probe::JointAngle(*j),
                format!("joint {}", model.joints[*j].name),
            ),
            (SensorTarget::Joint(j), SensorQuantity::AngularVelocity) => (
                Probe::JointRate(*j),
                format!("joint {}", model.joints[*j].name),
            ),
            (SensorTarget::Joint(j), SensorQuantity::AngularAcceleration) => (
                Probe::JointAccel(*j),
                format!("joint {}", model.joints[*j].name),
            ),
            (
                SensorTarget::Marker(m),
                SensorQuantity::Displacement
                | SensorQuantity::Velocity
                | SensorQuantity::Acceleration,
            ) => {
                let Some(body) = cx.body[m.part] else {
                    return Err(unsupported(item, "a kinematic sensor on the ground"));
                };
                let order = match q {
                    SensorQuantity::Displacement => 0,
                    SensorQuantity::Velocity => 1,
                    _ => 2,
                };
                let dir = s.direction.map(v3);
                let probe = match body {
                    PartBody::Rigid(b) => {
                        let rb = cx.sys.body(b);
                        let p_local = rb.orientation.inverse() * (cx.point(*m) - rb.position);
                        Probe::Point {
                            frame: cx.frame(body),
                            p_local,
                            dir,
                            order,
                        }
                    }
                    PartBody::Flexible(_) => {
                        let marker = cx.marker_ref(&item, *m)?;
                        let (q0, v0) = cx.sys.initial_state();
                        let p0 = cx.sys.marker_state(marker, &q0, &v0).pose.p;
                        Probe::Marker {
                            marker,
                            p0,
                            dir,
                            order,
                        }
                    }
                };
                (probe, model.parts[m.part].name.clone())
            }
            (
                SensorTarget::Marker(m),
                SensorQuantity::AngularVelocity | SensorQuantity::AngularAcceleration,
            ) => {
                let Some(body) = cx.body[m.part] else {
                    return Err(unsupported(item, "a kinematic sensor on the ground"));
                };
                let Some(d) = s.direction else {
                    return Err(unsupported(
                        item,
                        "an angular sensor on a part needs `direction`",
                    ));
                };
                (
                    Probe::BodyAngular {
                        frame: cx.frame(body),
                        dir: v3(d).normalize(),
                        order: if q == SensorQuantity::AngularVelocity {
                            1
                        } else {
                            2
                        },
                    },
                    model.parts[m.part].name.clone(),
                )
            }
            (SensorTarget::Force(fi), SensorQuantity::Torque | SensorQuantity::Force) => {
                let name = &model.forces[*fi].name;
                match &readouts[*fi] {
                    // An element left out of the case exerts nothing.
                    None if !lc.forces.contains(fi) => {
                        (Probe::Zero, format!("force {name} (inactive)"))
                    }
                    Some(p) => (p.clone(), format!("force {name}")),
                    None => {
                        return Err(unsupported(
                            item,
                            format!("no {quantity} readout for force `{name}`"),
                        ))
                    }
                }
            }
            (
                SensorTarget::GearPair(g),
                SensorQuantity::Force | SensorQuantity::Torque | SensorQuantity::MeshDeflection,
            ) => (
                Probe::Gear {
                    gear: *g,
                    quantity: q,
                },
                format!("gear pair {}", model.gear_pairs[*g].name),
            ),
            _ => return Err(unsupported(item, format!("{quantity} of this target"))),
        };
        sensors.push(SensorChannel {
            name: s.name.clone(),
            unit,
            quantity: q,
            target,
            acquisition: s.acquisition.clone(),
            probe,
        });
    }
    Ok(sensors)
}

/// The gear layer's mesh for a model gear pair.
fn project(val: V3, dir: &Option<V3>) -> f64 {
    match dir {
        Some(d) => val.dot(&d.normalize()),
        None => val.norm(),
    }
}

impl Simulation {
    /// Marker states of a marker list.
    fn states(&self, ms: &[MarkerId], q: &[f64], v: &[f64], out: &mut [MarkerState]) {
        for (k, m) in ms.iter().enumerate() {
            out[k] = self.system.marker_state(*m, q, v);
        }
    }

    fn zero_state() -> MarkerState {
        MarkerState {
            pose: clonk_mbd::Pose::identity(),
            vel: V3::zeros(),
            omega: V3::zeros(),
        }
    }

    /// Coordinate of joint `j` (part i relative to part j about the axis,
    /// rad; wrapped to (−π, π]).
    pub fn joint_angle(&self, j: usize, q: &[f64], v: &[f64]) -> f64 {
        let h = &self.joints[j];
        let sj = self.system.marker_state(h.marker_j, q, v);
        let si = self.system.marker_state(h.marker_i, q, v);
        let (xj, yj, xi) = (sj.pose.axis(0), sj.pose.axis(1), si.pose.axis(0));
        xi.dot(&yj).atan2(xi.dot(&xj))
    }

    /// Rate of joint `j` (rad/s).
    pub fn joint_rate(&self, j: usize, q: &[f64], v: &[f64]) -> f64 {
        let h = &self.joints[j];
        let sj = self.system.marker_state(h.marker_j, q, v);
        let si = self.system.marker_state(h.marker_i, q, v);
        (si.omega - sj.omega).dot(&sj.pose.axis(2))
    }

    /// `(q offset, v offset)` of a part's body frame.
    pub(super) fn offsets(&self, b: PartBody) -> (usize, usize) {
        match b {
            PartBody::Rigid(b) => self.system.body_offsets(b),
            PartBody::Flexible(b) => self.system.flexible_body_offsets(b),
        }
    }

    fn body_alpha_world(&self, b: Option<PartBody>, q: &[f64], vdot: &[f64]) -> V3 {
        match b {
            None => V3::zeros(),
            Some(b) => {
                let (qo, o) = self.offsets(b);
                clonk_mbd::marker::body_rotation(q, qo)
                    * V3::new(vdot[o + 3], vdot[o + 4], vdot[o + 5])
            }
        }
    }

    /// Acceleration of joint `j`'s coordinate (rad/s²); the term from the
    /// axis turning with part j is left out (zero on a grounded bearing),
    /// and so is the deformation rate of a flexible part's node.
    pub fn joint_acceleration(&self, j: usize, q: &[f64], v: &[f64], vdot: &[f64]) -> f64 {
        let h = &self.joints[j];
        let sj = self.system.marker_state(h.marker_j, q, v);
        let a =
            self.body_alpha_world(h.frame_i, q, vdot) - self.body_alpha_world(h.frame_j, q, vdot);
        a.dot(&sj.pose.axis(2))
    }

    /// Joint rates of every single-coordinate joint, as a linear map of
    /// `v` at configuration `q`: row per joint (`None` for other joints).
    pub fn joint_rate_rows(&self, q: &[f64]) -> Vec<Option<Vec<f64>>> {
        let nv = self.system.sizes().n_v;
        let zero = vec![0.0; nv];
        self.joints
            .iter()
            .enumerate()
            .map(|(j, h)| {
                if !h.kind.single_coordinate() || h.kind == FileJointKind::Translational {
                    return None;
                }
                let mut row = vec![0.0; nv];
                let mut e = zero.clone();
                for (k, r) in row.iter_mut().enumerate() {
                    e[k] = 1.0;
                    *r = self.joint_rate(j, q, &e);
                    e[k] = 0.0;
                }
                Some(row)
            })
            .collect()
    }

    /// Evaluates a gear pair at `(q, v)`.
    pub fn gear_output(&self, g: usize, q: &[f64], v: &[f64]) -> MeshOutput {
        let el = &self.gears[g].element;
        let mut s = [Self::zero_state(); 4];
        self.states(el.markers(), q, v, &mut s);
        el.evaluate(&s)
    }

    /// Acceleration of a marker's origin (world): the velocity `J(q) v` is
    /// linear in `v`, so `J v̇` is one difference; `(∂J v/∂q) q̇` is a
    /// central difference along the retraction `q ⊕ ±h v`.
    fn marker_acceleration(&self, m: MarkerId, q: &[f64], v: &[f64], vdot: &[f64]) -> V3 {
        let vel = |q: &[f64], v: &[f64]| self.system.marker_state(m, q, v).vel;
        let base = vel(q, v);
        let vv: Vec<f64> = v.iter().zip(vdot).map(|(a, b)| a + b).collect();
        let jvdot = vel(q, &vv) - base;
        let vmax = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if vmax == 0.0 {
            return jvdot;
        }
        let h = 1e-6 / vmax;
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        let dv: Vec<f64> = v.iter().map(|x| x * h).collect();
        self.system.retract_into(q, &dv, &mut qp);
        let dv: Vec<f64> = v.iter().map(|x| -x * h).collect();
        self.system.retract_into(q, &dv, &mut qm);
        jvdot + (vel(&qp, v) - vel(&qm, v)) / (2.0 * h)
    }

    /// Reads every sensor at `(t, q, v, v̇)` into `out` (model order).
    pub fn read_sensors_into(&self, t: f64, q: &[f64], v: &[f64], vdot: &[f64], out: &mut [f64]) {
        for (k, s) in self.sensors.iter().enumerate() {
            out[k] = self.read(&s.probe, t, q, v, vdot);
        }
    }

    fn read(&self, p: &Probe, t: f64, q: &[f64], v: &[f64], vdot: &[f64]) -> f64 {
        match p {
            Probe::JointAngle(j) => self.joint_angle(*j, q, v),
            Probe::JointRate(j) => self.joint_rate(*j, q, v),
            Probe::JointAccel(j) => self.joint_acceleration(*j, q, v, vdot),
            Probe::Point {
                frame,
                p_local,
                dir,
                order,
            } => {
                let (qo, o) = (frame.q_off, frame.v_off);
                let r = clonk_mbd::marker::body_rotation(q, qo);
                let rp = r * p_local;
                let w = r * V3::new(v[o + 3], v[o + 4], v[o + 5]);
                let val = match order {
                    0 => V3::new(q[qo], q[qo + 1], q[qo + 2]) + rp - frame.x0 - frame.r0 * p_local,
                    1 => V3::new(v[o], v[o + 1], v[o + 2]) + w.cross(&rp),
                    _ => {
                        let al = r * V3::new(vdot[o + 3], vdot[o + 4], vdot[o + 5]);
                        V3::new(vdot[o], vdot[o + 1], vdot[o + 2])
                            + al.cross(&rp)
                            + w.cross(&w.cross(&rp))
                    }
                };
                project(val, dir)
            }
            Probe::Marker {
                marker,
                p0,
                dir,
                order,
            } => {
                let val = match order {
                    0 => self.system.marker_state(*marker, q, v).pose.p - p0,
                    1 => self.system.marker_state(*marker, q, v).vel,
                    _ => self.marker_acceleration(*marker, q, v, vdot),
                };
                project(val, dir)
            }
            Probe::BodyAngular { frame, dir, order } => {
                let o = frame.v_off;
                let r = clonk_mbd::marker::body_rotation(q, frame.q_off);
                let src = if *order == 1 { v } else { vdot };
                (r * V3::new(src[o + 3], src[o + 4], src[o + 5])).dot(dir)
            }
            Probe::ElementTorque {
                element,
                marker,
                axis_marker,
                force,
            } => {
                let ms = element.markers();
                let mut s = [Self::zero_state(); 4];
                self.states(ms, q, v, &mut s[..ms.len()]);
                let mut w = [Wrench::default(); 4];
                element.wrenches(t, &s[..ms.len()], &mut w[..ms.len()]);
                let z = s[*axis_marker].pose.axis(2);
                if *force {
                    w[*marker].force.dot(&z)
                } else {
                    w[*marker].torque.dot(&z)
                }
            }
            Probe::Law(l) => l.value(t),
            Probe::Zero => 0.0,
            Probe::Gear { gear, quantity } => {
                let o = self.gear_output(*gear, q, v);
                match quantity {
                    SensorQuantity::Force => o.force,
                    SensorQuantity::Torque => o.torque[1],
                    _ => o.x,
                }
            }
        }
    }
}
