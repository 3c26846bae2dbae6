//! The one trait the integrator depends on.
//!
//! An index-3 DAE on a configuration space that may be a Lie group:
//!
//! ```text
//! r(q, v, v̇, λ, t) = M(q) v̇ + g(q, v, t) + Φ_q(q, t)ᵀ λ = 0      (n_v equations)
//! Φ(q, t) = 0                                               (n_c equations)
//! q̇ = v, understood as q(t + dt) = q(t) ⊕ (v dt)
//! ```
//!
//! `g = −f` collects applied, gyroscopic and centrifugal terms. `q` is
//! stored with `n_q` numbers (a quaternion per body, say) and perturbed in
//! its tangent space of dimension `n_v` through [`Dae::retract_into`];
//! derivatives "with respect to q" are with respect to that tangent
//! perturbation.

use crate::error::Result;
use crate::sparse::Stamp;

/// Sizes of a DAE.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct DaeSizes {
    /// Stored configuration numbers.
    pub n_q: usize,
    /// Velocity (tangent) dimension.
    pub n_v: usize,
    /// Constraint equations.
    pub n_c: usize,
}

/// Factors of the tangent-matrix combination the integrator asks for:
/// `mass · M + damping · ∂r/∂v + stiffness · ∂r/∂q`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatrixFactors {
    /// Factor on `M(q)`.
    pub mass: f64,
    /// Factor on `C_t = ∂r/∂v`.
    pub damping: f64,
    /// Factor on `K_t = ∂r/∂q` (tangent perturbation).
    pub stiffness: f64,
}

/// The point at which the residual and its derivatives are evaluated.
#[derive(Debug, Clone, Copy)]
pub struct DaePoint<'a> {
    /// Time \[s\].
    pub t: f64,
    /// Configuration (length `n_q`).
    pub q: &'a [f64],
    /// Velocity (length `n_v`).
    pub v: &'a [f64],
    /// Acceleration v̇ (length `n_v`).
    pub vdot: &'a [f64],
    /// Multipliers (length `n_c`).
    pub lambda: &'a [f64],
}

/// An index-3 DAE as seen by the integrator. Evaluation is pure (`&self`):
/// the same arguments give the same bits.
pub trait Dae {
    /// Problem dimensions.
    fn sizes(&self) -> DaeSizes;

    /// `q_out = q ⊕ dv`, the configuration reached from `q` along the
    /// tangent vector `dv` (length `n_v`). For a vector space, `q + dv`.
    fn retract_into(&self, q: &[f64], dv: &[f64], q_out: &mut [f64]);

    /// Dynamic residual `r = M(q) v̇ + g(q, v, t) + Φ_qᵀ λ` (length `n_v`).
    fn residual_into(&self, x: &DaePoint<'_>, r: &mut [f64]);

    /// Constraint values `Φ(q, t)` (length `n_c`).
    fn constraints_into(&self, t: f64, q: &[f64], phi: &mut [f64]);

    /// Explicit time derivative `Φ_t(q, t)`; zero for scleronomic problems.
    fn constraint_rate_into(&self, t: f64, q: &[f64], phi_t: &mut [f64]) {
        let _ = (t, q);
        phi_t.iter_mut().for_each(|x| *x = 0.0);
    }

    /// Stamps `f.mass · M + f.damping · ∂r/∂v + f.stiffness · ∂r/∂q` into the
    /// `n_v × n_v` block. The same entries in the same order on every call.
    fn tangent_matrix(&self, x: &DaePoint<'_>, f: MatrixFactors, stamp: &mut Stamp);

    /// Stamps `Φ_q` (`n_c × n_v`, row = constraint, column = velocity).
    fn constraint_jacobian(&self, t: f64, q: &[f64], stamp: &mut Stamp);

    /// [`Dae::tangent_matrix`] at `x.q = q_n ⊕ dv` differentiated with
    /// respect to the increment `dv` rather than to a perturbation at `x.q`:
    /// the configuration (stiffness) columns are right-multiplied by the
    /// tangent operator `T(dv)` of the retraction, `q_n ⊕ (dv + δ) =
    /// (q_n ⊕ dv) ⊕ (T(dv) δ) + O(δ²)`. The integrator iterates on the
    /// increment, so with this form its Newton matrix is the exact Jacobian.
    /// Same entries in the same order as `tangent_matrix`. Default: `T = I`
    /// (exact for a vector space).
    fn tangent_matrix_on_increment(
        &self,
        x: &DaePoint<'_>,
        dv: &[f64],
        f: MatrixFactors,
        stamp: &mut Stamp,
    ) {
        let _ = dv;
        self.tangent_matrix(x, f, stamp);
    }

    /// `Φ_q(q) · T(dv)` with `q = q_n ⊕ dv` (see
    /// [`Dae::tangent_matrix_on_increment`]); same entries in the same order
    /// as [`Dae::constraint_jacobian`]. In a mirrored stamp block the
    /// transposed entries stay `Φ_qᵀ` (the constraint forces of the
    /// residual), via [`Stamp::add_with_transpose`]. Default: `T = I`.
    fn constraint_jacobian_on_increment(&self, t: f64, q: &[f64], dv: &[f64], stamp: &mut Stamp) {
        let _ = dv;
        self.constraint_jacobian(t, q, stamp);
    }

    /// Name of velocity coordinate `dof` for error messages (e.g.
    /// `"body link3, ω_z"`).
    fn coordinate_name(&self, dof: usize) -> String {
        format!("velocity coordinate {dof}")
    }

    /// Name of constraint row `row` for error messages (e.g.
    /// `"joint pin3, translation y"`).
    fn equation_name_of_row(&self, row: usize) -> String {
        format!("constraint equation {row}")
    }

    /// Called once per accepted step (for example to update the revolution
    /// count behind an unwrapped joint angle).
    fn step_accepted(&mut self, t: f64, q: &[f64], v: &[f64]) -> Result<()> {
        let _ = (t, q, v);
        Ok(())
    }
}
