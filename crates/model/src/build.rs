//! The builder: a validated [`Model`] and one of its load cases become a
//! `clonk_mbd::System` with the model's sensors evaluable from a state.
//!
//! # Mapping
//! - Every non-ground rigid part is one body (frame at its centre of mass,
//!   axes the part's axes).
//! - A joint becomes two markers (one on each part, or a ground marker)
//!   at the joint location, z along the joint axis, and the mbd joint.
//!   The joint coordinate is the twist of part `i` relative to part `j`
//!   about the axis, zero in the reference configuration.
//! - Couplers, motions and force elements of the load case map to their
//!   mbd counterparts; a gear pair becomes a
//!   [`clonk_gear::GearPairElement`] between the gears' bearing joints (the
//!   revolute or cylindrical joint that holds each gear); a `friction` with
//!   `normal_from` becomes a [`clonk_gear::MeshFriction`] on the gear whose
//!   bearing is the friction's joint.
//! - A part that carries a flexible component becomes a floating-frame
//!   [`clonk_mbd::FlexibleBody`] from the component's superelement file
//!   (`clonk reduce`, converted by [`crate::superelement`]); its frame is
//!   the part frame, which is the component's mesh frame. A joint or force
//!   on one of its markers with an `interface` gets a marker on that
//!   superelement node (it moves and turns with the node's deformation);
//!   other markers and plain part references sit on the floating frame.
//!
//! Sensors are read from `(t, q, v, v̇)` by [`Built::read_sensors_into`].

use crate::model::{
    ForceKind, GearPair, InitialState, Law, MarkerRef, Model, SensorQuantity, SensorTarget,
    StepMode,
};
use crate::spec::JointKind as FileJointKind;
use clonk_gear::{
    ContactLaw, GearMesh, GearPairElement, GearPairGeometry, GearSide, IsoMeshOptions,
    MeshFriction, MeshOutput, MeshStiffness, StiffnessVariation,
};
use clonk_mbd::force::{
    Bushing, ForceElement, FrictionTorque, RoadLoad, RotationalSpringDamper,
    TranslationalSpringDamper,
};
use clonk_mbd::law::TimeLaw;
use clonk_mbd::marker::{MarkerId, MarkerState};
use clonk_mbd::rotation::{Quat, M3, V3};
use clonk_mbd::{
    BodyId, FlexBodyId, FlexibleBody, IntegratorOptions, JointKind, PrescribedRotation, RigidBody,
    StepControl, System, Wrench,
};
use clonk_mbd::{Dae, DaePoint};
use std::path::PathBuf;
use std::sync::Arc;

/// What can go wrong when building.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The model uses something the builder does not map yet.
    #[error("{item}: not supported by the builder yet: {reason}")]
    Unsupported { item: String, reason: String },
    /// No load case of that name.
    #[error("model `{model}` has no load case `{case}` (it has: {available})")]
    UnknownCase {
        model: String,
        case: String,
        available: String,
    },
    /// The multibody layer refused an item.
    #[error("{item}: {source}")]
    Mbd {
        item: String,
        #[source]
        source: clonk_mbd::MbdError,
    },
    /// The gear layer refused a gear pair.
    #[error("{item}: {source}")]
    Gear {
        item: String,
        #[source]
        source: clonk_gear::GearError,
    },
    /// A flexible component's superelement file is missing or unusable.
    #[error("{at}: component `{component}`: {reason}")]
    Superelement {
        /// The `[[component]]` entry in the model file.
        at: crate::model::Location,
        component: String,
        reason: String,
    },
}

fn mbd<T>(item: &str, r: clonk_mbd::Result<T>) -> Result<T, BuildError> {
    r.map_err(|source| BuildError::Mbd {
        item: item.to_string(),
        source,
    })
}

fn unsupported(item: impl Into<String>, reason: impl Into<String>) -> BuildError {
    BuildError::Unsupported {
        item: item.into(),
        reason: reason.into(),
    }
}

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
struct AppliedLoad {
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
struct Shared(Arc<dyn ForceElement>);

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

/// The solver body of a part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartBody {
    Rigid(BodyId),
    Flexible(FlexBodyId),
}

/// A flexible part in the built system.
#[derive(Debug, Clone)]
pub struct FlexHandle {
    /// Part name (also the body's name).
    pub part: String,
    /// Component name.
    pub component: String,
    /// The body.
    pub body: FlexBodyId,
    /// The superelement file it was built from.
    pub file: PathBuf,
    /// Kept modes.
    pub modes: usize,
}

/// The mbd handles of one model joint.
#[derive(Debug, Clone)]
pub struct JointHandle {
    /// Joint name.
    pub name: String,
    /// Kind in the file format.
    pub kind: FileJointKind,
    /// Marker on part `i`.
    pub marker_i: MarkerId,
    /// Marker on part `j`.
    pub marker_j: MarkerId,
    /// Rigid bodies of `i` and `j` (`None`: ground or a flexible part).
    pub body_i: Option<BodyId>,
    pub body_j: Option<BodyId>,
    /// Bodies of `i` and `j`, rigid or flexible (`None`: ground).
    pub frame_i: Option<PartBody>,
    pub frame_j: Option<PartBody>,
}

/// How a sensor is read.
#[derive(Debug, Clone)]
enum Probe {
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
    /// A gear pair: 0 force, 1 wheel torque, 2 deflection.
    Gear {
        gear: usize,
        what: u8,
    },
}

/// Where a body's frame is in `q` and `v`, and its initial pose.
#[derive(Debug, Clone, Copy)]
struct FrameRef {
    q_off: usize,
    v_off: usize,
    x0: V3,
    r0: M3,
}

/// One output channel.
#[derive(Debug, Clone)]
pub struct SensorChannel {
    /// Sensor name.
    pub name: String,
    /// Unit of its values.
    pub unit: &'static str,
    /// Quantity name of the file format.
    pub quantity: &'static str,
    /// What it reads (`joint x`, `force y`, `part.marker`).
    pub target: String,
    probe: Probe,
}

/// A gear pair in the built system.
#[derive(Debug, Clone)]
pub struct GearHandle {
    /// Gear pair name.
    pub name: String,
    /// The element (also inside the system).
    pub element: Arc<GearPairElement>,
    /// Model part indices of the pinion and the wheel.
    pub parts: [usize; 2],
}

/// The initial state of a load case.
#[derive(Debug, Clone)]
pub struct InitialValues {
    /// Configuration.
    pub q: Vec<f64>,
    /// Velocity.
    pub v: Vec<f64>,
    /// Multipliers (from the static solution, else zeros).
    pub lambda: Vec<f64>,
}

/// A built model: the multibody system, its sensors, and the load case.
#[derive(Debug)]
pub struct Built {
    /// The multibody system.
    pub system: System,
    /// Model joints in model order.
    pub joints: Vec<JointHandle>,
    /// Sensor channels in model order.
    pub sensors: Vec<SensorChannel>,
    /// Gear pairs in model order.
    pub gears: Vec<GearHandle>,
    /// Body of each part, model order (`None`: ground).
    pub parts: Vec<Option<PartBody>>,
    /// Flexible parts in model order.
    pub flexible: Vec<FlexHandle>,
    /// Load case name, duration (s), initial-state kind, output rate (Hz).
    pub case: String,
    pub duration: f64,
    pub initial_kind: InitialState,
    pub output_rate: Option<f64>,
    /// Integrator settings of the case.
    pub integrator: IntegratorOptions,
    speeds: Vec<(usize, f64)>,
}

fn rigid(b: Option<PartBody>) -> Option<BodyId> {
    match b {
        Some(PartBody::Rigid(b)) => Some(b),
        _ => None,
    }
}

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

fn m3(a: &crate::model::Mat3) -> M3 {
    M3::new(
        a[0][0], a[0][1], a[0][2], a[1][0], a[1][1], a[1][2], a[2][0], a[2][1], a[2][2],
    )
}

fn quat_of(r: &crate::model::Mat3) -> Quat {
    Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m3(r)))
}

/// A frame with z along `axis` (and x along `x_hint` projected, if given).
fn frame_z(axis: V3, x_hint: Option<V3>) -> Quat {
    let z = axis.normalize();
    let mut x = x_hint.unwrap_or_else(|| {
        let e = if z.x.abs() < 0.9 { V3::x() } else { V3::y() };
        e - z * e.dot(&z)
    });
    x -= z * x.dot(&z);
    let x = x.normalize();
    let y = z.cross(&x);
    let r = M3::from_columns(&[x, y, z]);
    Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r))
}

struct Ctx<'a> {
    model: &'a Model,
    sys: System,
    /// Body of each part (`None`: ground).
    body: Vec<Option<PartBody>>,
}

impl Ctx<'_> {
    /// A marker on `part` at world point `p` with world orientation `o`
    /// (on a flexible part: on its floating frame).
    fn marker_at(
        &mut self,
        item: &str,
        part: usize,
        p: V3,
        o: Quat,
    ) -> Result<MarkerId, BuildError> {
        match self.body[part] {
            None => Ok(self.sys.ground_marker(p, o)),
            Some(PartBody::Rigid(b)) => mbd(item, self.sys.body_marker_world(b, p, o)),
            Some(PartBody::Flexible(b)) => {
                let fb = self.sys.flexible_body(b);
                let inv = fb.orientation.inverse();
                let (pl, rl) = (inv * (p - fb.position), inv * o);
                mbd(item, self.sys.flex_frame_marker(b, pl, rl))
            }
        }
    }

    /// The superelement node a model marker sits on, if it is a marker
    /// with an `interface` on a flexible part: (body, node name).
    fn node_of(&self, m: MarkerRef) -> Option<(FlexBodyId, String)> {
        let Some(PartBody::Flexible(b)) = self.body[m.part] else {
            return None;
        };
        let k = m.marker?;
        let iface = self.model.parts[m.part].markers[k].interface.clone()?;
        Some((b, iface))
    }

    /// A marker for the model marker `m` with world orientation `o`: on the
    /// superelement node if `m` sits on one (then at the node), else at the
    /// world point `p`. Returns the marker and its world origin.
    fn marker_on(
        &mut self,
        item: &str,
        m: MarkerRef,
        p: V3,
        o: Quat,
    ) -> Result<(MarkerId, V3), BuildError> {
        let Some((b, node)) = self.node_of(m) else {
            return Ok((self.marker_at(item, m.part, p, o)?, p));
        };
        let part = &self.model.parts[m.part];
        let mk = &part.markers[m.marker.unwrap_or(0)];
        let fb = self.sys.flexible_body(b);
        let Some(nd) = fb.data.nodes.iter().find(|n| n.name == node) else {
            let names: Vec<&str> = fb.data.nodes.iter().map(|n| n.name.as_str()).collect();
            return Err(unsupported(
                format!("marker `{}.{}`", part.name, mk.name),
                format!(
                    "its interface `{node}` is not a node of the superelement (it has {})",
                    names.join(", ")
                ),
            ));
        };
        let off = (v3(nd.position) - v3(mk.at)).norm();
        if off > NODE_TOLERANCE {
            return Err(unsupported(
                format!("marker `{}.{}`", part.name, mk.name),
                format!(
                    "it sits on interface `{node}`, but at {:?} m, {:.3} mm from the superelement's node at {:?} m (part frame = mesh frame); move the marker",
                    mk.at,
                    1e3 * off,
                    nd.position
                ),
            ));
        }
        let pw = fb.position + fb.orientation * v3(nd.position);
        let rl = fb.orientation.inverse() * o;
        let id = mbd(item, self.sys.flex_node_marker(b, &node, rl))?;
        Ok((id, pw))
    }

    /// World position of a model marker reference.
    fn point(&self, m: MarkerRef) -> V3 {
        v3(crate::validate::marker_world(&self.model.parts, m))
    }

    /// World orientation of a model marker reference (the part's, composed
    /// with the marker's own rotation).
    fn orientation(&self, m: MarkerRef) -> Quat {
        let part = &self.model.parts[m.part];
        let mut o = quat_of(&part.rotation);
        if let Some(k) = m.marker {
            o *= quat_of(&part.markers[k].rotation);
        }
        o
    }

    /// A marker at a model marker reference, oriented as the part.
    fn marker_ref(&mut self, item: &str, m: MarkerRef) -> Result<MarkerId, BuildError> {
        let o = self.orientation(m);
        let p = self.point(m);
        Ok(self.marker_on(item, m, p, o)?.0)
    }

    /// Frame offsets and initial pose of a part's body.
    fn frame(&self, b: PartBody) -> FrameRef {
        match b {
            PartBody::Rigid(b) => {
                let (q_off, v_off) = self.sys.body_offsets(b);
                let rb = self.sys.body(b);
                FrameRef {
                    q_off,
                    v_off,
                    x0: rb.position,
                    r0: rb.orientation.to_rotation_matrix().into_inner(),
                }
            }
            PartBody::Flexible(b) => {
                let (q_off, v_off) = self.sys.flexible_body_offsets(b);
                let fb = self.sys.flexible_body(b);
                FrameRef {
                    q_off,
                    v_off,
                    x0: fb.position,
                    r0: fb.orientation.to_rotation_matrix().into_inner(),
                }
            }
        }
    }
}

/// How far a marker on an interface may be from the superelement's node
/// (m): the model file's marker and the mesh must agree.
const NODE_TOLERANCE: f64 = 1e-3;

/// `a/b/../c` → `a/c` (lexically, for messages and commands).
fn tidy(p: &std::path::Path) -> PathBuf {
    use std::path::Component as C;
    let mut out: Vec<C<'_>> = Vec::new();
    for c in p.components() {
        match (c, out.last()) {
            (C::ParentDir, Some(C::Normal(_))) => {
                out.pop();
            }
            (C::CurDir, _) => {}
            _ => out.push(c),
        }
    }
    out.iter().collect()
}

/// Reads the superelement of component `c` of `model` (the file named by
/// its `superelement` key). Errors name the model file, the line of the
/// `[[component]]` entry and the `clonk reduce` command that makes the file.
pub fn load_superelement(
    model: &Model,
    c: usize,
) -> Result<(PathBuf, clonk_cms::Superelement), BuildError> {
    let comp = &model.components[c];
    let err = |reason: String| BuildError::Superelement {
        at: comp.declared.clone(),
        component: comp.name.clone(),
        reason,
    };
    let inline = tidy(&comp.source) == tidy(&model.source);
    let how = |out: &std::path::Path| {
        if inline {
            format!(
                "the component is inline in the model file; `clonk reduce` reads a component file, so move it to its own file and run `clonk reduce THAT.toml --out {}`",
                out.display()
            )
        } else {
            format!(
                "make it with `clonk reduce {} --out {}`",
                tidy(&comp.source).display(),
                out.display()
            )
        }
    };
    let Some(path) = &comp.superelement else {
        let dir = comp
            .mesh
            .as_ref()
            .and_then(|m| m.parent().map(tidy))
            .unwrap_or_default();
        let out = dir.join(format!("{}.se.h5", comp.name));
        return Err(err(format!(
            "no `superelement` file is named, so the flexible part cannot be built; {}, and add `superelement = \"...\"` to the component",
            how(&out)
        )));
    };
    let shown = tidy(path);
    if !path.exists() {
        return Err(err(format!(
            "superelement file {} does not exist; {}",
            shown.display(),
            how(&shown)
        )));
    }
    let se = clonk_cms::io::read(path).map_err(|e| err(e.to_string()))?;
    if let Some(n) = comp.modes.count {
        if se.modes() != n {
            return Err(err(format!(
                "superelement file {} has {} modes, the component keeps {n}; reduce it again ({})",
                shown.display(),
                se.modes(),
                how(&shown)
            )));
        }
    }
    Ok((path.clone(), se))
}

/// Builds the system of `model` for load case `case`.
pub fn build(model: &Model, case: &str) -> Result<Built, BuildError> {
    let lc = model
        .load_case(case)
        .ok_or_else(|| BuildError::UnknownCase {
            model: model.name.clone(),
            case: case.to_string(),
            available: model
                .load_cases
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    let mut cx = Ctx {
        model,
        sys: System::new(v3(model.gravity)),
        body: vec![None; model.parts.len()],
    };
    // Bodies.
    let mut flexible = Vec::new();
    for (pi, p) in model.parts.iter().enumerate() {
        if p.ground {
            continue;
        }
        let item = format!("part `{}`", p.name);
        if let Some(c) = p.component {
            let (file, se) = load_superelement(model, c)?;
            let comp = &model.components[c];
            let data = crate::superelement::modal_body_data(&se, &p.name).map_err(|e| {
                BuildError::Superelement {
                    at: comp.declared.clone(),
                    component: comp.name.clone(),
                    reason: format!("{}: {e}", tidy(&file).display()),
                }
            })?;
            let modes = data.n_modes();
            let fb = FlexibleBody::new(data).at(v3(p.position), quat_of(&p.rotation));
            let id = mbd(&item, cx.sys.add_flexible_body(fb))?;
            cx.body[pi] = Some(PartBody::Flexible(id));
            flexible.push(FlexHandle {
                part: p.name.clone(),
                component: comp.name.clone(),
                body: id,
                file,
                modes,
            });
            continue;
        }
        let r = m3(&p.rotation);
        let cm = v3(p.position) + r * v3(p.cm);
        let mut b = RigidBody::new(&p.name, p.mass, [1.0, 1.0, 1.0]).at(cm, quat_of(&p.rotation));
        b.inertia = m3(&p.inertia);
        let id = mbd(&item, cx.sys.add_body(b))?;
        cx.body[pi] = Some(PartBody::Rigid(id));
    }
    // Joints.
    let mut joints = Vec::new();
    for j in &model.joints {
        let item = format!("joint `{}`", j.name);
        let at = v3(j.at);
        let axis = j.axis.map(v3);
        let (oi, oj) = match j.kind {
            FileJointKind::Fixed | FileJointKind::Spherical => {
                let o = quat_of(&model.parts[j.i.part].rotation);
                (o, o)
            }
            FileJointKind::Universal => {
                let (a, b) = (axis.unwrap_or(V3::x()), j.axis_j.map(v3).unwrap_or(V3::y()));
                let z = a.cross(&b);
                (frame_z(z, Some(a)), frame_z(z, Some(a)))
            }
            _ => {
                let f = frame_z(axis.unwrap_or(V3::z()), None);
                (f, f)
            }
        };
        // A marker on a superelement node sits at the node; its partner
        // goes there too.
        let (mi, mj) = if cx.node_of(j.i).is_some() {
            let (mi, p) = cx.marker_on(&item, j.i, at, oi)?;
            (mi, cx.marker_on(&item, j.j, p, oj)?.0)
        } else {
            let (mj, p) = cx.marker_on(&item, j.j, at, oj)?;
            (cx.marker_on(&item, j.i, p, oi)?.0, mj)
        };
        let kind = match j.kind {
            FileJointKind::Fixed => JointKind::Fixed,
            FileJointKind::Revolute => JointKind::Revolute,
            FileJointKind::Translational => JointKind::Translational,
            FileJointKind::Cylindrical => JointKind::Cylindrical,
            FileJointKind::Spherical => JointKind::Spherical,
            FileJointKind::Universal => JointKind::Universal,
            FileJointKind::Planar => JointKind::Planar,
        };
        // Marker j first: the joint measures part i relative to part j.
        mbd(&item, cx.sys.add_joint(&j.name, kind, mj, mi))?;
        joints.push(JointHandle {
            name: j.name.clone(),
            kind: j.kind,
            marker_i: mi,
            marker_j: mj,
            body_i: rigid(cx.body[j.i.part]),
            body_j: rigid(cx.body[j.j.part]),
            frame_i: cx.body[j.i.part],
            frame_j: cx.body[j.j.part],
        });
    }
    for c in &model.couplers {
        let (a, b) = (&joints[c.joints[1]], &joints[c.joints[0]]);
        mbd(
            &format!("coupler `{}`", c.name),
            cx.sys.add_coupler(
                &c.name,
                [a.marker_j, a.marker_i],
                [b.marker_j, b.marker_i],
                c.ratio,
            ),
        )?;
    }
    for m in &model.motions {
        let jh = &joints[m.joint];
        if jh.kind != FileJointKind::Revolute && jh.kind != FileJointKind::Cylindrical {
            return Err(unsupported(
                format!("motion `{}`", m.name),
                "only rotations of revolute and cylindrical joints are prescribed",
            ));
        }
        let law = LawFn {
            law: m.law.clone(),
            scale: 1.0,
        };
        mbd(
            &format!("motion `{}`", m.name),
            cx.sys.add_constraint(Box::new(PrescribedRotation::new(
                &m.name,
                jh.marker_j,
                jh.marker_i,
                Box::new(law),
            ))),
        )?;
    }
    // Gear pairs (before forces: friction may read their load).
    let mut gears: Vec<GearHandle> = Vec::new();
    let mut gear_bearings: Vec<[usize; 2]> = Vec::new();
    for g in &model.gear_pairs {
        let item = format!("gear pair `{}`", g.name);
        let (pinion, wheel) = match (g.pinion, g.wheel) {
            (Some(p), Some(w)) => (p, w),
            _ => {
                return Err(unsupported(
                    item,
                    "a gear pair in a model needs `pinion` and `wheel`",
                ))
            }
        };
        let mut mk = [MarkerId(0); 4];
        let mut bearings = [0usize; 2];
        for (k, part) in [pinion, wheel].into_iter().enumerate() {
            let ji = bearing_joint(model, part).ok_or_else(|| {
                unsupported(
                    item.clone(),
                    format!(
                        "part `{}` has no revolute or cylindrical joint (its bearing)",
                        model.parts[part].name
                    ),
                )
            })?;
            bearings[k] = ji;
            let j = &model.joints[ji];
            let f = frame_z(v3(j.axis.unwrap_or([0.0, 0.0, 1.0])), None);
            let other = if j.i.part == part { j.j.part } else { j.i.part };
            let at = v3(j.at);
            mk[2 * k] = cx.marker_at(&item, other, at, f)?;
            mk[2 * k + 1] = cx.marker_at(&item, part, at, f)?;
        }
        let mesh = gear_mesh(g)?;
        let el = Arc::new(GearPairElement::new(
            &g.name, mk[0], mk[1], mk[2], mk[3], mesh,
        ));
        let shared: Arc<dyn ForceElement> = el.clone();
        mbd(&item, cx.sys.add_force(Box::new(Shared(shared))))?;
        gears.push(GearHandle {
            name: g.name.clone(),
            element: el,
            parts: [pinion, wheel],
        });
        gear_bearings.push(bearings);
    }
    // Force elements of the case.
    let mut readouts: Vec<Option<Probe>> = vec![None; model.forces.len()];
    for &fi in &lc.forces {
        let f = &model.forces[fi];
        let item = format!("force `{}`", f.name);
        let (el, probe): (Arc<dyn ForceElement>, Option<Probe>) = match &f.kind {
            ForceKind::Torque { i, j, axis, law } | ForceKind::Force { i, j, axis, law } => {
                let torque = matches!(f.kind, ForceKind::Torque { .. });
                if cx.body[i.part].is_none() {
                    return Err(unsupported(item, "the load acts on the ground"));
                }
                let mut ms = vec![cx.marker_ref(&item, *i)?];
                if let Some(j) = j {
                    ms.push(cx.marker_ref(&item, *j)?);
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
                (
                    Arc::new(AppliedLoad {
                        name: f.name.clone(),
                        markers: ms,
                        axis_local: r0.transpose() * v3(*axis),
                        torque,
                        law: lf.clone(),
                    }),
                    Some(Probe::Law(lf)),
                )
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
            } => match (torque, coefficient, normal_from) {
                (_, Some(mu), Some(g)) => {
                    let b = gear_bearings[*g];
                    let side = if b[0] == *joint {
                        GearSide::Pinion
                    } else if b[1] == *joint {
                        GearSide::Wheel
                    } else {
                        return Err(unsupported(
                            item,
                            format!(
                                "a load-dependent friction acts on a bearing of gear pair `{}` (joint `{}` or `{}`)",
                                model.gear_pairs[*g].name, model.joints[b[0]].name, model.joints[b[1]].name
                            ),
                        ));
                    };
                    if *static_ratio != 1.0 {
                        return Err(unsupported(item, "static friction with `normal_from`"));
                    }
                    let ge = &gears[*g].element;
                    let el = Arc::new(MeshFriction::new(
                        &f.name,
                        [
                            ge.markers()[0],
                            ge.markers()[1],
                            ge.markers()[2],
                            ge.markers()[3],
                        ],
                        ge.mesh,
                        side,
                        *mu,
                        *smoothing,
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
                    let jh = &joints[*joint];
                    let mut fr =
                        FrictionTorque::new(&f.name, jh.marker_j, jh.marker_i, *t, *smoothing);
                    if *static_ratio > 1.0 {
                        fr = fr.with_static(static_ratio * t, 10.0 * smoothing);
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
                _ => return Err(unsupported(item, "friction without a level")),
            },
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
    // Sensors.
    let mut sensors = Vec::new();
    for s in &model.sensors {
        let item = format!("sensor `{}`", s.name);
        let q = s.quantity;
        let (quantity, unit) = quantity_name(q);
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
            ) => {
                let what = match q {
                    SensorQuantity::Force => 0,
                    SensorQuantity::Torque => 1,
                    _ => 2,
                };
                (
                    Probe::Gear { gear: *g, what },
                    format!("gear pair {}", model.gear_pairs[*g].name),
                )
            }
            _ => return Err(unsupported(item, format!("{quantity} of this target"))),
        };
        sensors.push(SensorChannel {
            name: s.name.clone(),
            unit,
            quantity,
            target,
            probe,
        });
    }
    // Integrator settings.
    let is = &lc.integrator;
    let h_max = is.max_step.unwrap_or(lc.duration / 200.0);
    let h = is.step.unwrap_or(h_max.min(lc.duration / 1000.0));
    let control = match is.mode {
        StepMode::Fixed => StepControl::Fixed,
        StepMode::Adaptive => StepControl::Adaptive {
            rtol: is.tolerance,
            atol: is.tolerance,
            h_min: 1e-12,
            h_max,
        },
    };
    let integrator = IntegratorOptions {
        rho_inf: is.rho_inf,
        h,
        control,
        newton_tol: is.newton_tol,
        ..IntegratorOptions::default()
    };
    Ok(Built {
        system: cx.sys,
        joints,
        sensors,
        gears,
        parts: cx.body,
        flexible,
        case: lc.name.clone(),
        duration: lc.duration,
        initial_kind: lc.initial,
        output_rate: lc.output_rate,
        integrator,
        speeds: lc.speeds.clone(),
    })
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
fn torque_probe(el: &Arc<dyn ForceElement>) -> Probe {
    Probe::ElementTorque {
        element: el.clone(),
        marker: 0,
        axis_marker: 0,
        force: false,
    }
}

/// The first revolute (else cylindrical) joint holding `part`.
fn bearing_joint(model: &Model, part: usize) -> Option<usize> {
    let on = |k: FileJointKind| {
        model
            .joints
            .iter()
            .position(|j| j.kind == k && (j.i.part == part || j.j.part == part))
    };
    on(FileJointKind::Revolute).or_else(|| on(FileJointKind::Cylindrical))
}

/// The gear layer's mesh for a model gear pair.
fn gear_mesh(g: &GearPair) -> Result<GearMesh, BuildError> {
    let item = format!("gear pair `{}`", g.name);
    let d = &g.data;
    let gear = |source| BuildError::Gear {
        item: item.clone(),
        source,
    };
    let law = ContactLaw {
        restitution: d.restitution.unwrap_or(1.0),
        mesh_damping: d.mesh_damping.unwrap_or(0.0),
        damping_ramp: 1e-6,
        ..ContactLaw::default()
    };
    if let (Some(r), Some(k)) = (d.radii, d.stiffness) {
        return GearMesh::lash_by_radii(r, k, d.backlash, law).map_err(gear);
    }
    let (Some(teeth), Some(mn)) = (d.teeth, d.normal_module) else {
        return Err(unsupported(
            item,
            "neither `radii` with `stiffness` nor tooth data",
        ));
    };
    let def = GearPairGeometry::default();
    let geo = GearPairGeometry {
        teeth,
        normal_module: mn,
        pressure_angle: d.pressure_angle.unwrap_or(def.pressure_angle),
        helix_angle: d.helix_angle.unwrap_or(0.0),
        profile_shift: d.profile_shift.unwrap_or([0.0, 0.0]),
        face_width: d.face_width.unwrap_or(def.face_width),
        centre_distance: d.centre_distance,
        tip_diameter: d.tip_diameter,
        dedendum: d.dedendum.unwrap_or(def.dedendum),
        web_ratio: d.web_ratio.unwrap_or(def.web_ratio),
        rim_ratio: d.rim_ratio.unwrap_or(def.rim_ratio),
        backlash: d.backlash,
        ..def
    };
    let iso = MeshStiffness::compute(&geo).map_err(gear)?;
    let variation = if d.time_varying {
        StiffnessVariation::ContactLines
    } else {
        StiffnessVariation::Mean
    };
    let opts = IsoMeshOptions {
        variation,
        law,
        ..IsoMeshOptions::default()
    };
    GearMesh::from_iso(&iso, &opts).map_err(gear)
}

fn project(val: V3, dir: &Option<V3>) -> f64 {
    match dir {
        Some(d) => val.dot(&d.normalize()),
        None => val.norm(),
    }
}

fn quantity_name(q: SensorQuantity) -> (&'static str, &'static str) {
    match q {
        SensorQuantity::Angle => ("angle", "rad"),
        SensorQuantity::AngularVelocity => ("angular_velocity", "rad/s"),
        SensorQuantity::AngularAcceleration => ("angular_acceleration", "rad/s^2"),
        SensorQuantity::Displacement => ("displacement", "m"),
        SensorQuantity::Velocity => ("velocity", "m/s"),
        SensorQuantity::Acceleration => ("acceleration", "m/s^2"),
        SensorQuantity::Torque => ("torque", "N m"),
        SensorQuantity::Force => ("force", "N"),
        SensorQuantity::MeshDeflection => ("mesh_deflection", "m"),
    }
}

impl Built {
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
    fn offsets(&self, b: PartBody) -> (usize, usize) {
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
            Probe::Gear { gear, what } => {
                let o = self.gear_output(*gear, q, v);
                match what {
                    0 => o.force,
                    1 => o.torque[1],
                    _ => o.x,
                }
            }
        }
    }

    /// The initial state of the load case: the assembled reference
    /// configuration with the case's joint speeds, or the static
    /// equilibrium under the loads at t = 0 (motionless).
    pub fn initial_state(&self) -> Result<InitialValues, BuildError> {
        let sys = &self.system;
        let (mut q, mut v) = sys.initial_state();
        let nc = clonk_mbd::Dae::sizes(sys).n_c;
        let mut lambda = vec![0.0; nc];
        let item = format!("load case `{}`", self.case);
        mbd(
            &item,
            clonk_mbd::assembly::assemble_positions(sys, 0.0, &mut q, 1e-12, 50),
        )?;
        match self.initial_kind {
            InitialState::Static => {
                v.iter_mut().for_each(|x| *x = 0.0);
                // Continuation: first with springs ε (q − q₀) on every body,
                // ε = 10⁻¹, 10⁻², 10⁻³ of the largest tangent stiffness, each
                // anchored at the previous stage's solution, so that parts
                // held only through a gear lash (zero stiffness in the dead
                // zone) move onto the flank in bounded steps; then without.
                let kmax = self.stiffness_scale(&q);
                let what = format!("{item}: static equilibrium");
                for eps in [1e-1, 1e-2, 1e-3] {
                    let soft = Anchored {
                        sys,
                        frames: self
                            .parts
                            .iter()
                            .flatten()
                            .map(|b| self.offsets(*b))
                            .collect(),
                        q0: q.clone(),
                        eps: eps * kmax,
                    };
                    mbd(
                        &what,
                        clonk_mbd::assembly::static_equilibrium(
                            &soft,
                            0.0,
                            &mut q,
                            &mut lambda,
                            1e-9,
                            100,
                        ),
                    )?;
                }
                mbd(
                    &what,
                    clonk_mbd::assembly::static_equilibrium(
                        sys,
                        0.0,
                        &mut q,
                        &mut lambda,
                        1e-8,
                        100,
                    ),
                )?;
            }
            InitialState::Assembled | InitialState::Given => {
                if self.speeds.is_empty() {
                    mbd(
                        &item,
                        clonk_mbd::assembly::project_velocities(sys, 0.0, &q, &mut v),
                    )?;
                } else {
                    v = self.steady_velocities(&item, &q)?;
                }
            }
        }
        Ok(InitialValues { q, v, lambda })
    }
}

impl Built {
    /// Velocities of steady motion at the prescribed joint speeds: the
    /// joint speeds and a zero rate of every gear mesh are rows that `v`
    /// must meet, the joints hold exactly, and every elastic force element
    /// the rows leave free takes zero deformation rate
    /// (`clonk_mbd::assembly::steady_velocities`). Gear meshes and bushings
    /// are force elements, not constraints, so a plain velocity projection
    /// would leave every shaft behind a gear pair or a bolted flange at
    /// rest. A row that cannot be met (a wheel without a free bearing, two
    /// speeds on one shaft) is an error naming it.
    fn steady_velocities(&self, item: &str, q: &[f64]) -> Result<Vec<f64>, BuildError> {
        let sys = &self.system;
        let nv = sys.sizes().n_v;
        let mut rows: Vec<f64> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        let mut names: Vec<String> = Vec::new();
        let mut scale = 0.0f64;
        let mut e = vec![0.0; nv];
        for &(j, w) in &self.speeds {
            let h = &self.joints[j];
            for k in 0..nv {
                e[k] = 1.0;
                let rate = if h.kind == FileJointKind::Translational {
                    let si = sys.marker_state(h.marker_i, q, &e);
                    let sj = sys.marker_state(h.marker_j, q, &e);
                    (si.vel - sj.vel).dot(&sj.pose.axis(2))
                } else {
                    self.joint_rate(j, q, &e)
                };
                rows.push(rate);
                e[k] = 0.0;
            }
            rhs.push(w);
            names.push(format!("joint `{}` speed {w:.6e}", h.name));
            scale = scale.max(w.abs());
        }
        let zero = vec![0.0; nv];
        for (gi, g) in self.gears.iter().enumerate() {
            let x0 = self.gear_output(gi, q, &zero).x_rate;
            for k in 0..nv {
                e[k] = 1.0;
                rows.push(self.gear_output(gi, q, &e).x_rate - x0);
                e[k] = 0.0;
            }
            rhs.push(-x0);
            names.push(format!("gear pair `{}` mesh rate 0", g.name));
        }
        let (v, res) = mbd(
            item,
            clonk_mbd::assembly::steady_velocities(sys, 0.0, q, &rows, &rhs),
        )?;
        // Rows are rates in rad/s (joints) or m/s (meshes, pitch radii of
        // centimetres): 1e-9 of the largest prescribed speed, as rad/s or
        // as m/s at a 1 m radius, is far below either.
        let tol = 1e-9 * scale.max(1e-3);
        let bad: Vec<String> = res
            .iter()
            .zip(&names)
            .filter(|(r, _)| r.abs() > tol)
            .map(|(r, n)| format!("{n} missed by {r:.3e}"))
            .collect();
        if !bad.is_empty() {
            return Err(unsupported(
                item.to_string(),
                format!(
                    "the initial speeds cannot all be met together ({}); a wheel without a free bearing, or two speeds on one shaft?",
                    bad.join(", ")
                ),
            ));
        }
        Ok(v)
    }

    /// Largest diagonal entry of the tangent stiffness at `q` (a scale for
    /// the continuation spring of the static solve).
    fn stiffness_scale(&self, q: &[f64]) -> f64 {
        let n = self.system.sizes();
        let (zv, zc) = (vec![0.0; n.n_v], vec![0.0; n.n_c]);
        let (mut rp, mut rm) = (vec![0.0; n.n_v], vec![0.0; n.n_v]);
        let (mut qp, mut dv) = (q.to_vec(), vec![0.0; n.n_v]);
        let mut kmax = 0.0f64;
        for j in 0..n.n_v {
            for (sign, out) in [(1.0, &mut rp), (-1.0, &mut rm)] {
                dv[j] = sign * 1e-6;
                self.system.retract_into(q, &dv, &mut qp);
                let x = DaePoint {
                    t: 0.0,
                    q: &qp,
                    v: &zv,
                    vdot: &zv,
                    lambda: &zc,
                };
                self.system.residual_into(&x, out);
            }
            dv[j] = 0.0;
            kmax = kmax.max(((rp[j] - rm[j]) / 2e-6).abs());
        }
        kmax.max(1.0)
    }
}

/// The system with a spring `ε (q − q₀)` on every body coordinate
/// (positions in world, rotations as `log(R₀ᵀ R)` in body axes).
struct Anchored<'a> {
    sys: &'a System,
    /// `(q offset, v offset)` of every body frame, rigid and flexible.
    frames: Vec<(usize, usize)>,
    q0: Vec<f64>,
    eps: f64,
}

impl Dae for Anchored<'_> {
    fn sizes(&self) -> clonk_mbd::DaeSizes {
        self.sys.sizes()
    }
    fn retract_into(&self, q: &[f64], dv: &[f64], q_out: &mut [f64]) {
        self.sys.retract_into(q, dv, q_out)
    }
    fn residual_into(&self, x: &DaePoint<'_>, r: &mut [f64]) {
        self.sys.residual_into(x, r);
        for &(o, ov) in &self.frames {
            for k in 0..3 {
                r[ov + k] += self.eps * (x.q[o + k] - self.q0[o + k]);
            }
            let r0 = clonk_mbd::marker::body_rotation(&self.q0, o);
            let r1 = clonk_mbd::marker::body_rotation(x.q, o);
            let rel = nalgebra::Rotation3::from_matrix_unchecked(r0.transpose() * r1);
            let th = rel.scaled_axis();
            for k in 0..3 {
                r[ov + 3 + k] += self.eps * th[k];
            }
        }
    }
    fn constraints_into(&self, t: f64, q: &[f64], phi: &mut [f64]) {
        self.sys.constraints_into(t, q, phi)
    }
    fn constraint_rate_into(&self, t: f64, q: &[f64], phi_t: &mut [f64]) {
        self.sys.constraint_rate_into(t, q, phi_t)
    }
    fn tangent_matrix(
        &self,
        x: &DaePoint<'_>,
        f: clonk_mbd::MatrixFactors,
        stamp: &mut clonk_mbd::Stamp,
    ) {
        self.sys.tangent_matrix(x, f, stamp)
    }
    fn constraint_jacobian(&self, t: f64, q: &[f64], stamp: &mut clonk_mbd::Stamp) {
        self.sys.constraint_jacobian(t, q, stamp)
    }
}
