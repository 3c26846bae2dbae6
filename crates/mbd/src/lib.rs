//! clonk-mbd: multibody dynamics for the clonk driveline engine.
//!
//! # Conventions
//! - SI units throughout (m, kg, s, N, rad).
//! - Coordinates: `q` configuration (stored, possibly on a Lie group), `v`
//!   velocity in the tangent space, `vdot` its time derivative, `λ` the
//!   constraint multipliers. The DAE is
//!   `M(q) v̇ + g(q, v, t) + Φ_qᵀ λ = 0`, `Φ(q, t) = 0` (see [`dae`]).
//! - Suffixes `_world` and `_local` name the frame a vector is expressed in.
//!
//! # Layers
//! [`sparse`] (stamped sparse matrices, sparse LU) → [`dae`] (the trait) →
//! [`integrator`] (generalized-α). The integrator knows nothing of bodies or
//! joints; [`problems`] holds canonical DAEs used by tests and benches.
//!
//! The multibody layer: [`rotation`] (SO(3)), [`marker`] (frames on
//! bodies, the coupling layer), [`constraint`] (joints, drivers, coupler),
//! [`force`] (force elements), [`system`] (bodies and all of the above as a
//! [`Dae`]); [`fdcheck`] verifies derivatives by finite differences.

pub mod assembly;
pub mod constraint;
pub mod dae;
pub mod error;
pub mod fdcheck;
pub mod flexible;
pub mod force;
pub mod integrator;
pub mod law;
pub mod linear;
pub mod marker;
pub mod problems;
pub mod rotation;
pub mod sparse;
pub mod system;

pub use constraint::{Constraint, Coupler, Joint, JointKind, PrescribedRotation};
pub use dae::{Dae, DaePoint, DaeSizes, MatrixFactors};
pub use error::{MbdError, Result};
pub use flexible::{
    FlexibleBody, GeometricStiffness, InertialLoad, MassPoint, ModalBodyData, ModalNode,
};
pub use force::{ForceElement, Wrench};
pub use integrator::{
    GenAlpha, GenAlphaCoefficients, IntegratorOptions, SolverStats, StateView, StepControl,
};
pub use marker::{MarkerId, MarkerKinematics, MarkerState, Pose};
pub use sparse::{SparseLu, Stamp};
pub use system::{BodyId, ConstraintId, FlexBodyId, RigidBody, System};
