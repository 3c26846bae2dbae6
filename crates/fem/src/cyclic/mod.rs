//! Rotational (cyclic) symmetry: a structure that maps onto itself when it
//! is turned by 2π/N about an axis — a tube meshed with N elements around,
//! clamped or tied identically at every node of a ring — is solved
//! harmonic by harmonic instead of as one large sparse problem.
//!
//! ```text
//! K, M (reduced DOFs, global axes) ──detect──▶ orbits: node (o, k) = R_k · node (o, 0)
//!   local axes u_loc(o, k) = R_kᵀ u(o, k):  K_loc is block-circulant,
//!   K_loc[(o,k), (o',k')] = C_oo'(k' − k)     (one block row read from K)
//!   harmonic h:  K_h = Σ_d C(d) e^{i 2π h d / N} = A_h + i B_h   (Hermitian)
//!   real form   D_h = [[A_h, −B_h], [B_h, A_h]]  (2·ns, h and N − h together)
//!   K u = λ M u  ⇔  for each h = 0 … N/2:  D_h φ = λ E_h φ
//!   u_loc(s, k) = x(s) cos(2π h k / N) − y(s) sin(2π h k / N),  φ = [x; y]
//! ```
//!
//! The decomposition is exact (it is a change of basis that block-
//! diagonalises a block-circulant matrix), so the spectrum is that of the
//! full problem to the solver's tolerance; each harmonic block has
//! 1/N of the DOFs and a band of a few rings, so a factorisation costs
//! microseconds to milliseconds instead of seconds. The harmonic index h of
//! each mode is its circumferential wavenumber n (h ≤ N/2), which the
//! classification of [`crate::classify`] finds again from the shapes.
//!
//! Detection does not trust the node coordinates alone: after the orbits
//! are found from the geometry, the circulant product is compared with
//! `K x` and `M x` for a pseudo-random `x`, so a mesh whose elements,
//! thickness or constraints break the symmetry falls back to the general
//! solver with the measured mismatch as the reason.
//!
//! Layout: `detect` finds the orbits and reads and checks the circulant,
//! `blocks` forms the real harmonic blocks of K and M, `algebra` moves
//! fields between the system and its harmonics, `solve` finds the modes
//! harmonic by harmonic, `statics` solves `K x = f` the same way.

use std::time::Duration;

use nalgebra::Matrix3;

use crate::classify::Cylinder;
use crate::eigen::{EigenError, Modes};

mod algebra;
mod blocks;
mod detect;
mod solve;
mod statics;

pub use statics::{CyclicStatic, CyclicStaticError};

use blocks::{BlockPattern, Term};

/// Why a system is not treated as cyclic (the general solver is used).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NotCyclic {
    #[error(
        "node {node} has {count} of its 6 DOFs free; the harmonic split needs all six or none"
    )]
    PartialNode { node: usize, count: usize },
    #[error("the nodes do not define an axis (fewer than three)")]
    NoAxis,
    #[error("a node lies on the axis (a fixed point of the rotation)")]
    NodeOnAxis,
    #[error("ring at z = {z:.6e} m, r = {r:.6e} m: {count} nodes not evenly spaced around (worst {worst:.2e} rad)")]
    Uneven {
        z: f64,
        r: f64,
        count: usize,
        worst: f64,
    },
    #[error("the rings share no rotation order of 3 or more (greatest common divisor {0})")]
    Order(usize),
    #[error("{matrix} is not rotationally periodic: ‖A x − A_cyclic x‖ / ‖A x‖ = {mismatch:.2e}")]
    Matrix { matrix: &'static str, mismatch: f64 },
}

/// Which matrix of a cyclic system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operator {
    Stiffness,
    Mass,
}

/// A rotationally periodic system in its harmonic form.
#[derive(Debug)]
pub struct Cyclic {
    sectors: usize,
    slots: usize,
    /// System DOF of (slot, sector): `dof_of[slot · N + k]`.
    dof_of: Vec<usize>,
    /// Rotation of sector k.
    rot: Vec<Matrix3<f64>>,
    k_terms: Vec<Term>,
    m_terms: Vec<Term>,
    /// Sparsity of the harmonic blocks, `[real, complex]`, of K and M.
    k_pattern: [BlockPattern; 2],
    m_pattern: [BlockPattern; 2],
    /// The symmetry axis.
    pub axis: Cylinder,
    /// max relative mismatch of the circulant product against K and M.
    pub mismatch: f64,
}

/// Modes of a cyclic system, in the DOF order of the system.
#[derive(Debug)]
pub struct CyclicModes {
    pub modes: Modes,
    /// Harmonic index (circumferential wavenumber) of each mode.
    pub harmonic: Vec<usize>,
    /// Number of sectors N.
    pub sectors: usize,
    /// Time spent forming the harmonic blocks.
    pub blocks_time: Duration,
    /// Time of the Sturm bracket of `Want::First` over all harmonics.
    pub bracket_time: Duration,
    /// Harmonic coefficients of each mode (in its harmonic `harmonic[j]`;
    /// see [`Cyclic::harmonic_block`]), scaled like the full-space mode
    /// (`Φᵀ M Φ = I`).
    pub coefficients: Vec<Vec<f64>>,
}

impl Cyclic {
    /// Number of sectors N.
    pub fn sectors(&self) -> usize {
        self.sectors
    }

    /// DOFs per sector (6 per orbit).
    pub fn slots(&self) -> usize {
        self.slots
    }

    fn ndof(&self) -> usize {
        self.dof_of.len()
    }

    /// `e` as the error of harmonic h.
    fn in_harmonic(&self, h: usize, e: EigenError) -> EigenError {
        EigenError::Harmonic {
            harmonic: h,
            sectors: self.sectors,
            source: Box::new(e),
        }
    }

    /// Harmonics 0 … N/2.
    fn harmonics(&self) -> std::ops::RangeInclusive<usize> {
        0..=self.sectors / 2
    }

    /// Whether harmonic h has a real block (h = 0, or h = N/2 for even N).
    fn is_real(&self, h: usize) -> bool {
        h == 0 || 2 * h == self.sectors
    }
}
