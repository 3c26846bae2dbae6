//! The checked model in SI units: what the solver crates consume.
//!
//! Frames: every part has a frame whose pose in the world is
//! (`position`, `rotation`); centre of mass, inertia and markers are given
//! in that part frame. Joint locations and axes are in the world frame at
//! the model's reference configuration. Rotations are 3×3 matrices that
//! map part-frame components to world components (row-major).

use crate::spec::JointKind;
use std::path::PathBuf;

pub type Mat3 = [[f64; 3]; 3];

pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// A validated model.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub description: Option<String>,
    pub source: PathBuf,
    /// Gravity in the world frame (m/s²).
    pub gravity: [f64; 3],
    pub parts: Vec<Part>,
    /// Index of the ground part in `parts`.
    pub ground: usize,
    pub components: Vec<Component>,
    pub joints: Vec<Joint>,
    pub couplers: Vec<Coupler>,
    pub motions: Vec<Motion>,
    pub gear_pairs: Vec<GearPair>,
    pub forces: Vec<Force>,
    pub sensors: Vec<Sensor>,
    pub load_cases: Vec<LoadCase>,
}

impl Model {
    pub fn part(&self, name: &str) -> Option<usize> {
        self.parts.iter().position(|p| p.name == name)
    }
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    pub fn load_case(&self, name: &str) -> Option<&LoadCase> {
        self.load_cases.iter().find(|c| c.name == name)
    }
}

#[derive(Clone, Debug)]
pub struct Part {
    pub name: String,
    pub ground: bool,
    /// Mass (kg); 0 for the ground.
    pub mass: f64,
    /// Centre of mass in the part frame (m).
    pub cm: [f64; 3],
    /// Inertia tensor about the centre of mass, part frame (kg m²).
    pub inertia: Mat3,
    /// Part frame origin in the world (m).
    pub position: [f64; 3],
    /// Part frame to world rotation.
    pub rotation: Mat3,
    /// Flexible component carried by this part's floating frame.
    pub component: Option<usize>,
    pub markers: Vec<Marker>,
    pub provenance: Option<String>,
}

#[derive(Clone, Debug)]
pub struct Marker {
    pub name: String,
    /// Origin in the part frame (m).
    pub at: [f64; 3],
    /// Marker frame to part frame rotation.
    pub rotation: Mat3,
    /// Interface of the part's component the marker sits on.
    pub interface: Option<String>,
}

/// A part, or one of its markers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MarkerRef {
    pub part: usize,
    pub marker: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub i: MarkerRef,
    pub j: MarkerRef,
    /// Joint origin in the world (m).
    pub at: [f64; 3],
    /// Unit axis in the world (see [`JointKind::needs_axis`]).
    pub axis: Option<[f64; 3]>,
    /// Universal joint: unit cross axis on `j`.
    pub axis_j: Option<[f64; 3]>,
}

/// `q[joints[0]] = ratio · q[joints[1]]`.
#[derive(Clone, Debug)]
pub struct Coupler {
    pub name: String,
    pub joints: [usize; 2],
    pub ratio: f64,
}

#[derive(Clone, Debug)]
pub struct Motion {
    pub name: String,
    pub joint: usize,
    pub law: Law,
}

/// Isotropic linear-elastic material (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub e: f64,
    pub nu: f64,
    pub rho: f64,
}

/// Which modes a component keeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeSelection {
    pub count: Option<usize>,
    /// Upper frequency (Hz).
    pub fmax: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct Interface {
    pub name: String,
    /// Node set name in the mesh.
    pub nodes: String,
    /// Master node position (m); `None`: ring centroid.
    pub master: Option<[f64; 3]>,
}

/// One output node of a component: a node set (one node, or the one
/// nearest `at`) or the mesh node nearest `at`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputNode {
    pub name: String,
    pub nodes: Option<String>,
    /// m, component frame.
    pub at: Option<[f64; 3]>,
}

#[derive(Clone, Debug)]
pub struct Component {
    pub name: String,
    /// The file the component was read from.
    pub source: PathBuf,
    pub mesh: Option<PathBuf>,
    pub thickness: Option<f64>,
    pub material: Option<Material>,
    pub modes: ModeSelection,
    pub damping: f64,
    pub interfaces: Vec<Interface>,
    /// Interfaces clamped for modal analysis of the component alone.
    pub clamp: Vec<String>,
    /// Output nodes of a reduction (shapes kept for sensors and markers).
    pub outputs: Vec<OutputNode>,
    /// The superelement file written by `clonk reduce` (resolved against
    /// the file that names it; a `superelement` key in the model's
    /// `[[component]]` entry overrides the component file's).
    pub superelement: Option<PathBuf>,
    /// Where the `[[component]]` entry is, in the model file (for messages).
    pub declared: Location,
}

/// A line of a file, for messages (`file:line`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Location {
    pub file: PathBuf,
    /// 1-based line; 0 when unknown.
    pub line: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}", self.file.display(), self.line)
        } else {
            write!(f, "{}", self.file.display())
        }
    }
}

/// Gear pair data in SI (angles in rad, lengths in m).
#[derive(Clone, Debug, Default)]
pub struct GearData {
    pub teeth: Option<[u32; 2]>,
    pub normal_module: Option<f64>,
    pub pressure_angle: Option<f64>,
    pub helix_angle: Option<f64>,
    pub profile_shift: Option<[f64; 2]>,
    pub face_width: Option<f64>,
    pub centre_distance: Option<f64>,
    pub tip_diameter: Option<[f64; 2]>,
    pub dedendum: Option<f64>,
    pub web_ratio: Option<f64>,
    pub rim_ratio: Option<f64>,
    /// Total normal backlash (m).
    pub backlash: f64,
    /// Radii for a mesh given by radii (m).
    pub radii: Option<[f64; 2]>,
    /// Constant mesh stiffness (N/m).
    pub stiffness: Option<f64>,
    pub time_varying: bool,
    pub mesh_damping: Option<f64>,
    pub restitution: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct GearPair {
    pub name: String,
    pub source: PathBuf,
    pub pinion: Option<usize>,
    pub wheel: Option<usize>,
    pub data: GearData,
}

/// A time law.
#[derive(Clone, Debug, PartialEq)]
pub enum Law {
    Constant(f64),
    /// Linear from `from` at `t0` to `to` at `t1`.
    Ramp {
        from: f64,
        to: f64,
        t0: f64,
        t1: f64,
    },
    Step {
        from: f64,
        to: f64,
        t0: f64,
    },
    /// Piecewise linear, held constant outside the table.
    Table {
        times: Vec<f64>,
        values: Vec<f64>,
    },
    /// Smooth release from `from` to `to` starting at `t0` over `tr`
    /// (half-cosine; seed 000 eq. 6 with the transition time of Fig. 3).
    Release {
        from: f64,
        to: f64,
        t0: f64,
        tr: f64,
    },
    Harmonic {
        amplitude: f64,
        frequency: f64,
    },
}

impl Law {
    /// The law's value at time `t` (s).
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Law::Constant(v) => *v,
            Law::Ramp { from, to, t0, t1 } => {
                if t <= *t0 {
                    *from
                } else if t >= *t1 {
                    *to
                } else {
                    from + (to - from) * (t - t0) / (t1 - t0)
                }
            }
            Law::Step { from, to, t0 } => {
                if t < *t0 {
                    *from
                } else {
                    *to
                }
            }
            Law::Table { times, values } => {
                if t <= times[0] {
                    return values[0];
                }
                let k = times.partition_point(|&x| x <= t);
                if k >= times.len() {
                    return values[values.len() - 1];
                }
                let (ta, tb) = (times[k - 1], times[k]);
                values[k - 1] + (values[k] - values[k - 1]) * (t - ta) / (tb - ta)
            }
            Law::Release { from, to, t0, tr } => {
                if t <= *t0 {
                    *from
                } else if t >= t0 + tr {
                    *to
                } else {
                    let s = (t - t0) / tr;
                    from + (to - from) * 0.5 * (1.0 - (std::f64::consts::PI * s).cos())
                }
            }
            Law::Harmonic {
                amplitude,
                frequency,
            } => amplitude * (2.0 * std::f64::consts::PI * frequency * t).sin(),
        }
    }
}

/// What a force element does (SI).
#[derive(Clone, Debug)]
pub enum ForceKind {
    /// Torque about `axis` (world) on `i`, reaction on `j`.
    Torque {
        i: MarkerRef,
        j: Option<MarkerRef>,
        axis: [f64; 3],
        law: Law,
    },
    Force {
        i: MarkerRef,
        j: Option<MarkerRef>,
        axis: [f64; 3],
        law: Law,
    },
    /// On the coordinate of a single-axis joint. With `lash` b > 0 the
    /// spring acts on the deflection beyond the free play,
    /// d = θ − b/2 (θ > b/2), θ + b/2 (θ < −b/2), 0 inside, and the torque is
    /// `k d + cubic d³ + c θ̇`, the damping acting only in contact (d ≠ 0);
    /// with b = 0 it is `k θ + cubic θ³ + c θ̇` everywhere.
    RotationalSpringDamper {
        joint: usize,
        stiffness: f64,
        damping: f64,
        preload: f64,
        /// Total free play (rad), 0: none.
        lash: f64,
        /// Cubic stiffness (N m/rad³), 0: linear.
        cubic: f64,
    },
    /// Torsional spring–damper about `axis` (world) between parts `i` and
    /// `j` that need not share a joint (seed 000 eq. 2: k12, c12 between
    /// two bodies on their own bearings): torque `k θ + c θ̇ + preload`,
    /// θ the rotation of `i` relative to `j` about the axis.
    /// `lash` and `cubic` as for [`ForceKind::RotationalSpringDamper`].
    TorsionalSpringDamper {
        i: MarkerRef,
        j: MarkerRef,
        axis: [f64; 3],
        stiffness: f64,
        damping: f64,
        preload: f64,
        /// Total free play (rad), 0: none.
        lash: f64,
        /// Cubic stiffness (N m/rad³), 0: linear.
        cubic: f64,
    },
    /// Between two markers along the line joining them.
    SpringDamper {
        i: MarkerRef,
        j: MarkerRef,
        stiffness: f64,
        damping: f64,
        length: Option<f64>,
    },
    /// Six-component bushing: translational (N/m) then rotational (N m/rad).
    Bushing {
        i: MarkerRef,
        j: MarkerRef,
        stiffness: [f64; 6],
        damping: [f64; 6],
    },
    /// Dry friction on a single-axis joint: kinetic torque `torque` or
    /// `coefficient` × the normal load of gear pair `normal_from`; the
    /// static level is `static_ratio` × the kinetic one, decaying to it as
    /// `exp(−(ω/stribeck_speed)²)`.
    Friction {
        joint: usize,
        torque: Option<f64>,
        coefficient: Option<f64>,
        normal_from: Option<usize>,
        static_ratio: f64,
        /// Stribeck speed (rad/s); `None`: 10 × `smoothing`.
        stribeck_speed: Option<f64>,
        /// Speed scale of the tanh regularisation (rad/s).
        smoothing: f64,
    },
    /// Rolling resistance: a torque `coefficient · mass · g · radius`
    /// opposing the speed of a single-axis joint, or of part `i` about
    /// `axis` (world).
    RoadLoad {
        joint: Option<usize>,
        i: Option<MarkerRef>,
        axis: Option<[f64; 3]>,
        coefficient: f64,
        mass: f64,
        radius: f64,
    },
}

#[derive(Clone, Debug)]
pub struct Force {
    pub name: String,
    pub kind: ForceKind,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorQuantity {
    Angle,
    AngularVelocity,
    AngularAcceleration,
    Displacement,
    Velocity,
    Acceleration,
    Torque,
    Force,
    MeshDeflection,
}

impl SensorQuantity {
    /// The quantity's name in the file format.
    pub fn as_str(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, q)| *q == self)
            .map_or("", |(n, _)| n)
    }

    /// The dimension of its values.
    pub fn dim(self) -> crate::units::Dim {
        use crate::units::Dim;
        match self {
            SensorQuantity::Angle => Dim::ANGLE,
            SensorQuantity::AngularVelocity => Dim::ANGULAR_VELOCITY,
            SensorQuantity::AngularAcceleration => Dim::new(0, 0, -2, 1),
            SensorQuantity::Displacement | SensorQuantity::MeshDeflection => Dim::LENGTH,
            SensorQuantity::Velocity => Dim::VELOCITY,
            SensorQuantity::Acceleration => Dim::ACCELERATION,
            SensorQuantity::Torque => Dim::TORQUE,
            SensorQuantity::Force => Dim::FORCE,
        }
    }

    /// The SI unit of its values, as channels and files write it.
    pub fn si_unit(self) -> &'static str {
        match self {
            SensorQuantity::Angle => "rad",
            SensorQuantity::AngularVelocity => "rad/s",
            SensorQuantity::AngularAcceleration => "rad/s^2",
            SensorQuantity::Displacement | SensorQuantity::MeshDeflection => "m",
            SensorQuantity::Velocity => "m/s",
            SensorQuantity::Acceleration => "m/s^2",
            SensorQuantity::Torque => "N m",
            SensorQuantity::Force => "N",
        }
    }

    pub const ALL: [(&'static str, SensorQuantity); 9] = [
        ("angle", SensorQuantity::Angle),
        ("angular_velocity", SensorQuantity::AngularVelocity),
        ("angular_acceleration", SensorQuantity::AngularAcceleration),
        ("displacement", SensorQuantity::Displacement),
        ("velocity", SensorQuantity::Velocity),
        ("acceleration", SensorQuantity::Acceleration),
        ("torque", SensorQuantity::Torque),
        ("force", SensorQuantity::Force),
        ("mesh_deflection", SensorQuantity::MeshDeflection),
    ];
}

#[derive(Clone, Debug, PartialEq)]
pub enum SensorTarget {
    Marker(MarkerRef),
    Joint(usize),
    Force(usize),
    GearPair(usize),
}

#[derive(Clone, Debug)]
pub struct Sensor {
    pub name: String,
    pub quantity: SensorQuantity,
    pub target: SensorTarget,
    pub direction: Option<[f64; 3]>,
    /// The acquisition chain of the channel; `None`: the ideal signal.
    pub acquisition: Option<Acquisition>,
}

/// A sensor's acquisition chain (SI): low-pass filter, then
/// `gain · x + offset`, then a pure delay.
#[derive(Clone, Debug, PartialEq)]
pub struct Acquisition {
    /// Butterworth low-pass: (order 1..=8, −3 dB cutoff in Hz).
    pub filter: Option<(u32, f64)>,
    /// Pure delay (s), ≥ 0.
    pub delay_s: f64,
    pub gain: f64,
    /// Offset in the SI unit of the sensor quantity.
    pub offset: f64,
}

impl Default for Acquisition {
    /// The identity chain.
    fn default() -> Self {
        Acquisition {
            filter: None,
            delay_s: 0.0,
            gain: 1.0,
            offset: 0.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitialState {
    Assembled,
    Static,
    Given,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepMode {
    Fixed,
    Adaptive,
}

#[derive(Clone, Debug, PartialEq)]
pub struct IntegratorSettings {
    pub rho_inf: f64,
    pub step: Option<f64>,
    pub max_step: Option<f64>,
    pub tolerance: f64,
    /// Newton stopping tolerance relative to the step's displacement;
    /// `None`: the integrator's default.
    pub newton_tol: Option<f64>,
    pub mode: StepMode,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings {
            rho_inf: 0.8,
            step: None,
            max_step: None,
            tolerance: 1e-6,
            newton_tol: None,
            mode: StepMode::Adaptive,
        }
    }
}

#[derive(Clone, Debug)]
pub struct LoadCase {
    pub name: String,
    pub duration: f64,
    pub initial: InitialState,
    /// Active force elements (indices); all when the file names none.
    pub forces: Vec<usize>,
    /// Initial joint speeds: (joint, speed in SI).
    pub speeds: Vec<(usize, f64)>,
    pub output_rate: Option<f64>,
    pub integrator: IntegratorSettings,
}
