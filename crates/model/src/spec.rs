//! The model file as written: serde types read from TOML.
//!
//! These types mirror the file one to one. Names and references keep their
//! position in the file (`Spanned`) so that validation can point at them;
//! quantities keep theirs in [`Quantity`] and [`Vector`]. Validation
//! (`crate::validate`) turns a [`ModelFile`] into a checked
//! [`crate::Model`] in SI units.

use crate::quantity::{Quantity, Vector};
use serde::{Deserialize, Serialize};
use serde_spanned::Spanned;

pub type Name = Spanned<String>;

/// A whole model file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    pub model: ModelHeader,
    #[serde(default, rename = "part")]
    pub parts: Vec<PartSpec>,
    #[serde(default, rename = "component")]
    pub components: Vec<ComponentSpec>,
    #[serde(default, rename = "joint")]
    pub joints: Vec<JointSpec>,
    #[serde(default, rename = "coupler")]
    pub couplers: Vec<CouplerSpec>,
    #[serde(default, rename = "motion")]
    pub motions: Vec<MotionSpec>,
    #[serde(default, rename = "gear_pair")]
    pub gear_pairs: Vec<GearPairSpec>,
    #[serde(default, rename = "force")]
    pub forces: Vec<ForceSpec>,
    #[serde(default, rename = "sensor")]
    pub sensors: Vec<SensorSpec>,
    #[serde(default, rename = "load_case")]
    pub load_cases: Vec<LoadCaseSpec>,
}

/// `[model]`: name, gravity and notes.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModelHeader {
    pub name: Name,
    #[serde(default)]
    pub description: Option<String>,
    /// Gravity vector in the world frame (m/s²); default zero.
    #[serde(default)]
    pub gravity: Option<Vector>,
    /// Free text on units, axes and conventions of the file.
    #[serde(default)]
    pub notes: Option<String>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// An orientation: a single rotation or a sequence applied in order about
/// world-fixed axes (`R = R_n ⋯ R_1`), or the frame's axes given directly.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
pub enum RotationSpec {
    One(AxisAngle),
    Sequence(Vec<AxisAngle>),
}

/// A rotation by `angle` about `axis` (world frame).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AxisAngle {
    pub axis: [f64; 3],
    /// Angle, e.g. `"4.5 deg"` or a number in rad.
    pub angle: AngleText,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// An angle inside an untagged rotation (spans are not available there):
/// a number in rad or a string with a unit.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
pub enum AngleText {
    Rad(f64),
    Text(String),
}

/// `[[part]]`: a rigid part, the ground, or the floating frame of a
/// flexible component.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    pub name: Name,
    /// The ground part: fixed in space, carries no coordinates.
    #[serde(default)]
    pub ground: bool,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub mass: Option<Quantity>,
    /// Centre of mass in the part frame (m); default the origin.
    #[serde(default)]
    pub cm: Option<Vector>,
    /// Inertia about the centre of mass in the part frame:
    /// `[Ixx, Iyy, Izz]` or `[Ixx, Iyy, Izz, Ixy, Iyz, Izx]` (kg m²).
    #[serde(default)]
    pub inertia: Option<Vector>,
    /// Position of the part frame origin in the world frame (m).
    #[serde(default)]
    pub position: Option<Vector>,
    #[serde(default)]
    pub rotation: Option<RotationSpec>,
    /// Name of the flexible component whose modes this part carries.
    #[serde(default)]
    pub component: Option<Name>,
    #[serde(default, rename = "marker")]
    pub markers: Vec<MarkerSpec>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[part.marker]]`: a frame fixed on a part (or on an interface node of a
/// flexible part).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerSpec {
    pub name: Name,
    /// Origin in the part frame (m).
    #[serde(default)]
    pub at: Option<Vector>,
    #[serde(default)]
    pub rotation: Option<RotationSpec>,
    /// For a flexible part: the component interface the marker sits on.
    #[serde(default)]
    pub interface: Option<Name>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// The joint kinds of the file format.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    Fixed,
    Revolute,
    Translational,
    Cylindrical,
    Spherical,
    Universal,
    Planar,
}

impl JointKind {
    /// Constraint equations of the ideal joint (Gruebler–Kutzbach).
    pub fn constraint_count(self) -> usize {
        match self {
            JointKind::Fixed => 6,
            JointKind::Revolute | JointKind::Translational => 5,
            JointKind::Cylindrical | JointKind::Universal => 4,
            JointKind::Spherical | JointKind::Planar => 3,
        }
    }
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Fixed => "fixed",
            JointKind::Revolute => "revolute",
            JointKind::Translational => "translational",
            JointKind::Cylindrical => "cylindrical",
            JointKind::Spherical => "spherical",
            JointKind::Universal => "universal",
            JointKind::Planar => "planar",
        }
    }
    /// Whether the joint has an axis (revolute, translational, cylindrical:
    /// its axis; universal: the cross axis on `i`; planar: the normal).
    pub fn needs_axis(self) -> bool {
        !matches!(self, JointKind::Fixed | JointKind::Spherical)
    }
    /// Whether the joint has exactly one coordinate a coupler can tie.
    pub fn single_coordinate(self) -> bool {
        matches!(
            self,
            JointKind::Revolute | JointKind::Translational | JointKind::Cylindrical
        )
    }
}

/// `[[joint]]`: an ideal joint between the markers (or the frames) of two
/// parts. `i` and `j` are `"part"` or `"part.marker"`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub name: Name,
    pub kind: Spanned<JointKind>,
    pub i: Name,
    pub j: Name,
    /// Joint location in the world frame (m); default the `i` marker origin.
    #[serde(default)]
    pub at: Option<Vector>,
    /// Joint axis in the world frame (revolute, translational, cylindrical;
    /// the cross axis fixed on `i` for universal; the normal for planar).
    #[serde(default)]
    pub axis: Option<Vector>,
    /// Universal joint: the cross axis fixed on `j` (world frame).
    #[serde(default)]
    pub axis_j: Option<Vector>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[coupler]]`: ties the coordinates of two single-axis joints,
/// `q_a = ratio · q_b` (a final drive: pinion joint first, ratio > 1).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CouplerSpec {
    pub name: Name,
    pub joints: Vec<Name>,
    pub ratio: Quantity,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[motion]]`: a prescribed coordinate of a single-axis joint (one
/// constraint equation).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    pub name: Name,
    pub joint: Name,
    pub law: LawSpec,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[component]]`: a flexible component, inline or from a component file
/// (`file = "front_tube.toml"`, relative to the model file).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentSpec {
    pub name: Name,
    #[serde(default)]
    pub file: Option<Spanned<String>>,
    #[serde(default)]
    pub description: Option<String>,
    /// Mesh path (Gmsh `.msh` or NASTRAN `.bdf`), relative to the file.
    #[serde(default)]
    pub mesh: Option<Spanned<String>>,
    /// Shell thickness; overrides PSHELL when both are given.
    #[serde(default)]
    pub thickness: Option<Quantity>,
    #[serde(default)]
    pub material: Option<MaterialSpec>,
    #[serde(default)]
    pub modes: Option<ModesSpec>,
    /// Modal damping ratio of every kept mode.
    #[serde(default)]
    pub damping: Option<Quantity>,
    /// The superelement file written by `clonk reduce`, if any.
    #[serde(default)]
    pub superelement: Option<Spanned<String>>,
    #[serde(default, rename = "interface")]
    pub interfaces: Vec<InterfaceSpec>,
    #[serde(default)]
    pub boundary: Option<BoundarySpec>,
    /// Output node sets (e.g. a ring at mid-span for lateral responses).
    #[serde(default, rename = "output")]
    pub outputs: Vec<OutputSetSpec>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// A component file: `[component]` with the keys of [`ComponentSpec`].
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentFile {
    pub component: ComponentSpec,
}

#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
pub struct MaterialSpec {
    #[serde(rename = "E")]
    pub e: Option<Quantity>,
    pub nu: Option<Quantity>,
    pub rho: Option<Quantity>,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// Kept modes: a count, an upper frequency, or both (the count then caps).
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ModesSpec {
    #[serde(default)]
    pub count: Option<Spanned<i64>>,
    #[serde(default)]
    pub fmax: Option<Quantity>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// A ring of nodes tied by RBE2 to a master node at its centre.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceSpec {
    pub name: Name,
    /// Gmsh physical group name or NASTRAN set (`"set10"`).
    pub nodes: Name,
    /// Master node position (m, component frame); default: the centroid
    /// of the ring.
    #[serde(default)]
    pub master: Option<Vector>,
    #[serde(default)]
    pub provenance: Option<String>,
}

#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// Interfaces whose master nodes are clamped for the component alone.
    #[serde(default)]
    pub clamp: Vec<Name>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSetSpec {
    pub name: Name,
    /// A node set of the mesh: a single node, or, with `at`, the node of
    /// the set nearest to `at`.
    #[serde(default)]
    pub nodes: Option<Name>,
    /// A point (component frame): the mesh node nearest to it (e.g. a
    /// surface node at mid-span for the lateral response of seed 001 Fig. 8).
    #[serde(default)]
    pub at: Option<Vector>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[gear_pair]]`: a gear mesh between two parts. The ISO 6336 data may
/// stand inline or in a gear file (`file = "gear_second.toml"`, a file with
/// a `[gear_pair]` table of the same keys).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GearPairSpec {
    pub name: Name,
    #[serde(default)]
    pub file: Option<Spanned<String>>,
    /// Pinion and wheel parts (in the model; absent in a gear file).
    #[serde(default)]
    pub pinion: Option<Name>,
    #[serde(default)]
    pub wheel: Option<Name>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub teeth: Option<Spanned<Vec<i64>>>,
    #[serde(default)]
    pub normal_module: Option<Quantity>,
    #[serde(default)]
    pub pressure_angle: Option<Quantity>,
    #[serde(default)]
    pub helix_angle: Option<Quantity>,
    #[serde(default)]
    pub profile_shift: Option<Vector>,
    #[serde(default)]
    pub face_width: Option<Quantity>,
    #[serde(default)]
    pub centre_distance: Option<Quantity>,
    #[serde(default)]
    pub tip_diameter: Option<Vector>,
    /// h_fP / m_n of the basic rack.
    #[serde(default)]
    pub dedendum: Option<Quantity>,
    /// b_s / b (1.0: solid blank).
    #[serde(default)]
    pub web_ratio: Option<Quantity>,
    /// s_R / m_n.
    #[serde(default)]
    pub rim_ratio: Option<Quantity>,
    /// Total normal backlash.
    #[serde(default)]
    pub backlash: Option<Quantity>,
    /// For a mesh given by radii (bevel, hypoid): pinion and wheel radii.
    #[serde(default)]
    pub radii: Option<Vector>,
    /// Constant mesh stiffness along the line of action (N/m), instead of
    /// ISO 6336.
    #[serde(default)]
    pub stiffness: Option<Quantity>,
    /// `"iso6336"` (time-varying, default with tooth data) or `"constant"`.
    #[serde(default)]
    pub mesh_stiffness: Option<Spanned<String>>,
    /// Mesh damping ratio or coefficient.
    #[serde(default)]
    pub mesh_damping: Option<Quantity>,
    /// Coefficient of restitution of tooth impacts.
    #[serde(default)]
    pub restitution: Option<Quantity>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// A gear file: `[gear_pair]` with the keys of [`GearPairSpec`].
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GearFile {
    pub gear_pair: GearPairSpec,
}

/// A time law for a force, torque or prescribed motion.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LawSpec {
    /// `constant`, `ramp`, `step`, `table`, `release` or `harmonic`.
    pub kind: Spanned<String>,
    /// Level (constant), end level (ramp, step), amplitude (harmonic).
    #[serde(default)]
    pub value: Option<Quantity>,
    /// Start level (ramp, step, release); default 0.
    #[serde(default)]
    pub from: Option<Quantity>,
    /// Start time of the change.
    #[serde(default)]
    pub t0: Option<Quantity>,
    /// End time of the change (ramp) or transition time (release).
    #[serde(default)]
    pub t1: Option<Quantity>,
    /// Harmonic frequency.
    #[serde(default)]
    pub frequency: Option<Quantity>,
    /// Table abscissae (s) and ordinates.
    #[serde(default)]
    pub times: Option<Vector>,
    #[serde(default)]
    pub values: Option<Vector>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[force]]`: a force element. Which keys apply depends on `kind`:
/// - `torque`, `force`: `i` (part or marker), `axis`, `law`; reaction on `j`.
/// - `rotational_spring_damper`: `joint` (revolute) or `i`, `j` and `axis`;
///   `stiffness` (N m/rad), `damping` (N m s/rad), `preload`; optional
///   `lash` (total free play, an angle) and `cubic` (N m/rad^3).
/// - `spring_damper`: `i`, `j` markers; `stiffness`, `damping`, `length`.
/// - `bushing`: `i`, `j`; `stiffness` and `damping` as 6-vectors
///   (three translational, three rotational).
/// - `friction`: `joint`; `coefficient`, `torque` (constant kinetic level)
///   or `normal_from` (a gear pair whose load scales it), `static_ratio`,
///   `stribeck_speed` (rad/s, decay of the static peak; default 10 ×
///   `smoothing`), `smoothing` (rad/s).
/// - `road_load`: `joint` or `i`; `coefficient` (rolling), `mass`,
///   `radius`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ForceSpec {
    pub name: Name,
    pub kind: Name,
    #[serde(default)]
    pub i: Option<Name>,
    #[serde(default)]
    pub j: Option<Name>,
    #[serde(default)]
    pub joint: Option<Name>,
    #[serde(default)]
    pub axis: Option<Vector>,
    #[serde(default)]
    pub law: Option<LawSpec>,
    #[serde(default)]
    pub stiffness: Option<Quantity>,
    #[serde(default)]
    pub damping: Option<Quantity>,
    #[serde(default)]
    pub preload: Option<Quantity>,
    /// Total free play of a rotational spring damper (an angle).
    #[serde(default)]
    pub lash: Option<Quantity>,
    /// Cubic stiffness of a rotational spring damper (N m/rad^3).
    #[serde(default)]
    pub cubic: Option<Quantity>,
    #[serde(default)]
    pub length: Option<Quantity>,
    #[serde(default)]
    pub stiffness6: Option<Vector>,
    #[serde(default)]
    pub damping6: Option<Vector>,
    #[serde(default)]
    pub coefficient: Option<Quantity>,
    #[serde(default)]
    pub torque: Option<Quantity>,
    #[serde(default)]
    pub normal_from: Option<Name>,
    #[serde(default)]
    pub static_ratio: Option<Quantity>,
    /// Speed over which friction decays from static to kinetic (rad/s).
    #[serde(default)]
    pub stribeck_speed: Option<Quantity>,
    #[serde(default)]
    pub smoothing: Option<Quantity>,
    #[serde(default)]
    pub mass: Option<Quantity>,
    #[serde(default)]
    pub radius: Option<Quantity>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[sensor]]`: an output channel.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    pub name: Name,
    /// `angle`, `angular_velocity`, `angular_acceleration`, `displacement`,
    /// `velocity`, `acceleration`, `torque`, `force`, `mesh_deflection`.
    pub quantity: Name,
    /// A part or `part.marker` (kinematic quantities).
    #[serde(default)]
    pub at: Option<Name>,
    /// A joint (its coordinate or reaction).
    #[serde(default)]
    pub joint: Option<Name>,
    /// A force element or gear pair (its force or torque).
    #[serde(default)]
    pub force: Option<Name>,
    /// Measuring direction in the world frame.
    #[serde(default)]
    pub direction: Option<Vector>,
    /// The acquisition chain the channel passes through (filter, gain,
    /// offset, delay); none: the ideal signal.
    #[serde(default)]
    pub acquisition: Option<AcquisitionSpec>,
    #[serde(default)]
    pub description: Option<String>,
}

/// `acquisition = { filter = "butterworth", order = 4, cutoff = "1 kHz",
/// delay = "0.5 ms", gain = 1.02, offset = "0.1 N m" }` of a sensor: every
/// key optional. The signal is low-pass filtered (causal Butterworth of
/// `order` at `cutoff`), scaled by `gain`, shifted by `offset` (in the
/// sensor quantity's unit) and delayed by `delay`.
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AcquisitionSpec {
    /// `"butterworth"` (the only filter), or `"none"`.
    #[serde(default)]
    pub filter: Option<Spanned<String>>,
    /// Filter order, 1..=8 (default 2).
    #[serde(default)]
    pub order: Option<Spanned<i64>>,
    /// −3 dB frequency of the filter.
    #[serde(default)]
    pub cutoff: Option<Quantity>,
    /// Pure delay (default 0).
    #[serde(default)]
    pub delay: Option<Quantity>,
    /// Gain (default 1).
    #[serde(default)]
    pub gain: Option<Quantity>,
    /// Offset added after the gain, in the quantity's unit (default 0).
    #[serde(default)]
    pub offset: Option<Quantity>,
    #[serde(default)]
    pub provenance: Option<String>,
}

/// `[[load_case]]`: what a run does.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadCaseSpec {
    pub name: Name,
    pub duration: Quantity,
    /// `assembled` (default), `static` (equilibrium under the loads at
    /// t = 0) or `given`.
    #[serde(default)]
    pub initial: Option<Spanned<String>>,
    /// Force elements active in this case; default all.
    #[serde(default)]
    pub forces: Option<Vec<Name>>,
    /// Initial speeds of single-axis joints: `{ joint = "…", value = "…" }`.
    #[serde(default, rename = "speed")]
    pub speeds: Vec<InitialSpeedSpec>,
    /// Output sample rate.
    #[serde(default)]
    pub output_rate: Option<Quantity>,
    #[serde(default)]
    pub integrator: Option<IntegratorSpec>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub provenance: Option<String>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpeedSpec {
    pub joint: Name,
    pub value: Quantity,
}

#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    /// Spectral radius at infinity of generalized-α, 0 ≤ ρ∞ ≤ 1.
    #[serde(default)]
    pub rho_inf: Option<Quantity>,
    #[serde(default)]
    pub step: Option<Quantity>,
    #[serde(default)]
    pub max_step: Option<Quantity>,
    #[serde(default)]
    pub tolerance: Option<Quantity>,
    /// Newton stopping tolerance, relative to the step's displacement
    /// (default 1e-10).
    #[serde(default)]
    pub newton_tol: Option<Quantity>,
    /// `fixed` or `adaptive` (default).
    #[serde(default)]
    pub mode: Option<Spanned<String>>,
}
