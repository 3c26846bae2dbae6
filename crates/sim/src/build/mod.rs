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
//! Sensors are read from `(t, q, v, v̇)` by [`Simulation::read_sensors_into`].

mod assembly;
mod bodies;
mod forces;
pub mod gears;
mod initial;
mod joints;
mod sensors;

use std::path::PathBuf;
use std::sync::Arc;

use clonk_gear::GearPairElement;
use clonk_mbd::marker::MarkerId;
use clonk_mbd::rotation::{Quat, M3, V3};
use clonk_mbd::{BodyId, FlexBodyId, IntegratorOptions, StepControl, System};
use clonk_model::model::{InitialState, LoadCase, Model, StepMode};
use clonk_model::spec::JointKind as FileJointKind;

use assembly::Assembly;
pub use bodies::load_superelement;
pub use forces::LawFn;
pub use sensors::SensorChannel;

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
    /// A sensor's acquisition chain cannot run on the output sampling.
    #[error("sensor `{sensor}`: acquisition: {reason}")]
    Acquisition { sensor: String, reason: String },
    /// A flexible component's superelement file is missing or unusable.
    #[error("{at}: component `{component}`: {reason}")]
    Superelement {
        /// The `[[component]]` entry in the model file.
        at: clonk_model::model::Location,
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
pub struct Simulation {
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

pub(super) fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

pub(super) fn m3(a: &clonk_model::model::Mat3) -> M3 {
    M3::new(
        a[0][0], a[0][1], a[0][2], a[1][0], a[1][1], a[1][2], a[2][0], a[2][1], a[2][2],
    )
}

pub(super) fn quat_of(r: &clonk_model::model::Mat3) -> Quat {
    Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m3(r)))
}

/// A frame with z along `axis` (and x along `x_hint` projected, if given).
pub(super) fn frame_z(axis: V3, x_hint: Option<V3>) -> Quat {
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

/// Builds the system of `model` for load case `case`.
pub fn build(model: &Model, case: &str) -> Result<Simulation, BuildError> {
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
    let mut cx = Assembly {
        model,
        sys: System::new(v3(model.gravity)),
        body: vec![None; model.parts.len()],
    };
    let flexible = bodies::add_parts(&mut cx)?;
    let joints = joints::add_joints(&mut cx)?;
    joints::add_couplers(&mut cx, &joints)?;
    joints::add_motions(&mut cx, &joints)?;
    // Gear pairs before forces: friction may read their load.
    let (gears, gear_bearings) = gears::add_gear_pairs(&mut cx)?;
    let handles = forces::Handles {
        joints: &joints,
        gears: &gears,
        gear_bearings: &gear_bearings,
    };
    let readouts = forces::add_forces(&mut cx, lc, &handles)?;
    let sensors = sensors::add_sensors(&mut cx, lc, &readouts)?;
    Ok(Simulation {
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
        integrator: integrator_options(lc),
        speeds: lc.speeds.clone(),
    })
}

/// The integrator settings of a load case: a fixed step, or adaptive steps
/// up to `max_step` (default duration/200) from a first step of at most
/// duration/1000.
fn integrator_options(lc: &LoadCase) -> IntegratorOptions {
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
    IntegratorOptions {
        rho_inf: is.rho_inf,
        h,
        control,
        newton_tol: is
            .newton_tol
            .unwrap_or(IntegratorOptions::default().newton_tol),
        ..IntegratorOptions::default()
    }
}
