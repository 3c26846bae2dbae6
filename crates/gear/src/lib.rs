//! Gear-contact physics for clonk: ISO 6336-1 method B mesh stiffness,
//! time-varying contact-line stiffness, backlash, impact, and a mesh force
//! kernel for the multibody solver.
//!
//! # Conventions
//! - SI units inside (m, kg, s, N, rad; stiffness per face width in N/m²).
//!   Only [`GearReport`] speaks ISO units (mm, N/(mm·µm)).
//! - Index 0 is the pinion, 1 the wheel. Each shaft angle is positive in its
//!   own running sense, so that in mesh both advance together:
//!   x = R1 φ1 − R2 φ2 on the transverse line of action (seed 001 §3.2).
//! - F > 0 loads the drive flank (x > b), F < 0 the coast flank (x < −b);
//!   the shaft torques are T1 = −R1 F, T2 = +R2 F.
//! - The mesh stiffness acts along the transverse line of action with lever
//!   arms equal to the base radii; backlash on that line is j_bn / cos β_b.
//!
//! # Data flow
//! [`GearPairGeometry`] → [`MeshStiffness::compute`] (every ISO
//! intermediate) → [`GearReport`] / [`write_stiffness_csv`] for the CLI, and
//! → [`GearMesh::from_iso`] (or [`GearMesh::lash_by_radii`]) →
//! [`GearMesh::evaluate_into`] per solver evaluation, with
//! [`ContactMemory::observe`] after each accepted step.
//!
//! # References
//! - ISO 6336-1:2019 method B: single stiffness c′, mesh stiffness c_γα,
//!   c_γβ and their correction factors (`iso6336`); ISO 21771 for the
//!   cylindrical-gear geometry it needs.
//! - ISO/TR 6336-30, Example 1: the worked example of the tests
//!   ([`canonical::iso_tr_6336_30_example_1`]).
//! - Seed 001: Gnanakumarr, Theodossiades, Rahnejat, Menday 2005,
//!   "Impact-induced vibration in vehicular driveline systems: theoretical
//!   and experimental investigations", Proc. IMechE Part K 219; eq. 10-12
//!   (stiffness, contact lines, mesh periodicity), Table 3 (backlash).
//! - Seed 000: Gurm, Chen, Keyvanmanesh, Abe, Crowther, Singh 2007,
//!   "Transient clunk response of a driveline system", SAE 2007-01-2233;
//!   eq. 3 (bearing friction), eq. 4-5 (lash mesh).
//! - Hunt & Crossley 1975 (impact damping).
//!
//! ```
//! use clonk_gear::{GearPairGeometry, MeshStiffness, GearReport};
//! let iso = MeshStiffness::compute(&GearPairGeometry::default()).unwrap();
//! let r = GearReport::from_stiffness(&iso);
//! // c_γα = c′ (0.75 ε_α + 0.25), ISO 6336-1.
//! assert!((r.c_gamma_alpha - r.c_prime * (0.75 * r.eps_alpha + 0.25)).abs() < 1e-12);
//! ```

pub mod canonical;
mod contact;
mod contact_lines;
pub mod element;
mod error;
mod geometry;
mod iso6336;
mod mesh;
mod report;
mod spatial;

pub use contact::{
    dead_zone, hunt_crossley_factor, hunt_crossley_restitution, ContactLaw, ContactMemory,
    ContactState,
};
pub use contact_lines::{ContactLines, StiffnessCurve, StiffnessSample, StiffnessVariation};
pub use element::{GearPairElement, GearSide, MeshFriction};
pub use error::GearError;
pub use geometry::GearPairGeometry;
pub use iso6336::{
    inverse_involute, involute, MeshStiffness, C_M, E_STEEL_ISO, ISO_STIFFNESS_UNIT, Q_COEFFICIENTS,
};
pub use mesh::{GearMesh, IsoMeshOptions, LineForce, MeshInput, MeshOutput, MeshStiffnessModel};
pub use report::{write_stiffness_csv, GearReport};
pub use spatial::{FlankAction, HelixHand, MeshWrench, ParallelHelicalPair, SpatialMesh};
