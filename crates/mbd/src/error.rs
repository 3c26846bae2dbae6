//! The crate's one error type.

/// Everything that can go wrong in `clonk-mbd`, with the physical context
/// (time, step size, iteration, residual; or the named model item).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MbdError {
    /// Newton's method did not converge, even with a freshly factorised
    /// iteration matrix.
    #[error(
        "Newton iteration failed at t = {t:.9e} s (h = {h:.3e} s): iteration {iteration}, \
         correction norm {residual:.3e} (m, rad); {location}"
    )]
    NewtonFailed {
        /// Where: the coordinate with the largest correction and the
        /// constraint equation with the largest violation, by name.
        location: String,
        /// Time the step was aiming for \[s\].
        t: f64,
        /// Step size \[s\].
        h: f64,
        /// Newton iteration at which the step was abandoned.
        iteration: usize,
        /// Weighted norm of the last position correction \[m, rad\].
        residual: f64,
    },
    /// The adaptive controller asked for a step below the minimum.
    #[error(
        "step size {h:.3e} s below minimum {h_min:.3e} s at t = {t:.9e} s \
         (error estimate {error:.3e}, Newton iteration {iteration}, residual {residual:.3e}); {location}"
    )]
    StepTooSmall {
        /// Where the last attempt failed (see [`MbdError::NewtonFailed`]).
        location: String,
        /// Time at the start of the failed step \[s\].
        t: f64,
        /// Step size that would be needed \[s\].
        h: f64,
        /// Minimum permitted step \[s\].
        h_min: f64,
        /// Last weighted error estimate (1 = tolerance).
        error: f64,
        /// Newton iterations of the last attempt.
        iteration: usize,
        /// Last Newton correction norm \[m, rad\].
        residual: f64,
    },
    /// The sparse LU factorisation met a structurally or numerically
    /// singular iteration matrix.
    #[error(
        "singular iteration matrix at t = {t:.9e} s (h = {h:.3e} s), iteration {iteration}, \
         residual {residual:.3e}; {location} (dependent constraints? see assembly::rank_check)"
    )]
    SingularMatrix {
        /// Largest residuals by name.
        location: String,
        /// Time \[s\].
        t: f64,
        /// Step size \[s\].
        h: f64,
        /// Newton iteration.
        iteration: usize,
        /// Residual norm at the time of the failure.
        residual: f64,
    },
    /// A residual, matrix entry or solution was NaN or infinite.
    #[error("non-finite value in {what} at t = {t:.9e} s (h = {h:.3e} s), iteration {iteration}; {location}")]
    NonFinite {
        /// The first non-finite entry, by name.
        location: String,
        /// Which quantity.
        what: &'static str,
        /// Time \[s\].
        t: f64,
        /// Step size \[s\].
        h: f64,
        /// Newton iteration.
        iteration: usize,
    },
    /// A matrix contribution did not follow the sparsity pattern recorded at
    /// set-up (elements must stamp the same entries in the same order).
    #[error("sparsity pattern changed at entry {index}: got ({row}, {col}), recorded ({expected_row}, {expected_col})")]
    PatternMismatch {
        /// Position in the stamping sequence.
        index: usize,
        /// Row stamped now.
        row: usize,
        /// Column stamped now.
        col: usize,
        /// Row recorded at set-up.
        expected_row: usize,
        /// Column recorded at set-up.
        expected_col: usize,
    },
    /// A vector had the wrong length.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which vector or matrix.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A parameter was out of its range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name (with the item it belongs to).
        name: String,
        /// The offending value.
        value: f64,
        /// What range is allowed.
        reason: &'static str,
    },
    /// A model item referred to something that does not exist.
    #[error("{item} refers to unknown {kind} #{index}")]
    UnknownReference {
        /// The referring item's name.
        item: String,
        /// What was looked for (body, marker, joint).
        kind: &'static str,
        /// The index given.
        index: usize,
    },
    /// A flexible body has no interface node of that name.
    #[error("flexible body {body:?} has no interface node {node:?}")]
    UnknownNode {
        /// Body name.
        body: String,
        /// Node asked for.
        node: String,
    },
    /// Two items share a name.
    #[error("duplicate name {name:?}")]
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// Assembly (Newton on Φ = 0 or on static equilibrium) failed.
    #[error("{what} did not converge: residual {residual:.3e} after {iteration} iterations")]
    AssemblyFailed {
        /// Which assembly stage.
        what: &'static str,
        /// Iterations done.
        iteration: usize,
        /// Final residual norm.
        residual: f64,
    },
    /// The static equilibrium did not converge to its tolerance.
    #[error(
        "static equilibrium at t = {t:.6e} s did not converge in {iteration} iterations: \
         generalized-force residual {force_residual:.3e} (tolerance {force_tol:.3e} N, N m), \
         constraint residual {constraint_residual:.3e} (tolerance {constraint_tol:.3e} m, rad); {location}"
    )]
    StaticFailed {
        /// Time of the load \[s\].
        t: f64,
        /// Iterations done.
        iteration: usize,
        /// `‖g + Φ_qᵀ λ‖∞` at the last iterate.
        force_residual: f64,
        /// Its tolerance.
        force_tol: f64,
        /// `‖Φ‖∞` at the last iterate.
        constraint_residual: f64,
        /// Its tolerance.
        constraint_tol: f64,
        /// The coordinates and equations with the largest residuals, by name.
        location: String,
    },
    /// A dense eigen or SVD decomposition failed to converge.
    #[error("dense decomposition failed: {what}")]
    Decomposition {
        /// Which decomposition.
        what: &'static str,
    },
}

/// Shorthand used throughout the crate.
pub type Result<T> = core::result::Result<T, MbdError>;
