//! Sparse generalized symmetric eigen solver `K φ = λ M φ`, `λ = ω²`.
//!
//! Method: shift-invert block Lanczos in the M-inner product with full
//! reorthogonalisation (classical Gram–Schmidt, two passes), on the operator
//! `OP = (K − σM)⁻¹ M`, whose eigenvalues are `θ = 1 / (λ − σ)`
//! (Ericsson & Ruhe 1980; Grimes, Lewis & Simon 1994). `K − σM` is factored
//! once per shift by faer's sparse LDLᵀ (AMD, or geometric nested
//! dissection when the DOFs' node coordinates are given, see
//! [`crate::ordering`]; symbolic analysis shared by all shifts). By Sylvester's law of inertia the number of
//! negative pivots of `K − σM = L D Lᵀ` is the number of eigenvalues below σ
//! (the Sturm-sequence count); it fixes how many modes must be found below a
//! bound and proves afterwards that none was missed.
//!
//! Spectrum slicing: the first shift is negative (so that rigid-body zero
//! modes of a free–free `K` are found and `K − σM` is definite); converged
//! Ritz pairs are locked, later Lanczos runs are kept M-orthogonal to them,
//! and the shift moves up to a verified frontier below which the Sturm count
//! equals the number of locked modes.
//! `Want::First(n)` runs upward from a shift just below zero, each new
//! shift in the gap above the highest locked mode (placed by the Ritz
//! estimates of the run before), and ends with one Sturm check in the gap
//! after mode n: every eigenvalue below it locked, and at least n of them.
//!
//! Input convention: `K` and `M` are square, symmetric, stored with both
//! triangles (as assembly produces them); only their lower triangles enter
//! the factorisation, both triangles enter products.
//!
//! Layout: `shift` drives the spectrum slicing (where the shifts go and
//! when the answer is complete), `factor` holds the shifted LDLᵀ and its
//! inertia ([`SturmCounter`]), `lanczos` the block iteration at one shift,
//! `kernels` the sparse products it streams M through.

use std::time::{Duration, Instant};

use faer::sparse::SparseColMatRef;
use faer::{Mat, Par};

pub use crate::ordering::Ordering;
use crate::ordering::OrderingError;

mod factor;
mod kernels;
mod lanczos;
mod shift;

pub use factor::SturmCounter;
pub(crate) use kernels::diag_ratio_max;
pub use kernels::{csc_matvec_into, sym_matmat_into, sym_mul_into, SymBlock6, SymProduct};

use factor::ShiftedMatrix;

/// Errors of the eigen solver, each with the shift or bound at which it
/// arose.
#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    #[error("K is {k_rows}×{k_cols} but M is {m_rows}×{m_cols}; both must be square and equal")]
    Dimension {
        k_rows: usize,
        k_cols: usize,
        m_rows: usize,
        m_cols: usize,
    },
    #[error("symbolic LDLᵀ analysis of K − σM failed: {0}")]
    Symbolic(String),
    #[error("fill-reducing ordering of K − σM: {0}")]
    Ordering(#[from] OrderingError),
    #[error("LDLᵀ of K − σM at σ = {shift:.6e} rad²/s² failed at pivot {pivot} even after shifting (σ sits on an eigenvalue or M is not semidefinite)")]
    Factorization { shift: f64, pivot: usize },
    #[error("K − σM at σ = {shift:.6e} rad²/s² has {count} negative pivots: K has eigenvalues below the initial shift (K not positive semidefinite, or the shift is not low enough)")]
    BelowInitialShift { shift: f64, count: usize },
    #[error("Sturm check failed: {sturm} eigenvalues lie below {bound:.6e} rad²/s² ({hz:.3} Hz) but {found} were found after {shifts} shifts")]
    MissedModes {
        bound: f64,
        hz: f64,
        sturm: usize,
        found: usize,
        shifts: usize,
    },
    #[error("no shift up to {bound:.6e} rad²/s² has {want} eigenvalues below it (Sturm count {count}): the system has fewer modes than asked")]
    Bracket {
        want: usize,
        count: usize,
        bound: f64,
    },
    #[error("Lanczos at σ = {shift:.6e} rad²/s²: dense eigen solve of the {size}×{size} projected matrix failed")]
    Projected { shift: f64, size: usize },
    #[error("harmonic {harmonic} of {sectors} sectors: {source}")]
    Harmonic {
        harmonic: usize,
        sectors: usize,
        #[source]
        source: Box<EigenError>,
    },
    #[error(
        "the problem has {n} DOF, {locked} modes locked: no room for a Lanczos block of {block}"
    )]
    TooSmall {
        n: usize,
        locked: usize,
        block: usize,
    },
}

/// Which modes to compute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Want {
    /// All modes with λ = ω² below this bound (rad²/s²).
    Below(f64),
    /// The lowest `n` modes.
    First(usize),
}

impl Want {
    /// All modes below a frequency in Hz.
    pub fn below_hz(f: f64) -> Self {
        let w = 2.0 * std::f64::consts::PI * f;
        Want::Below(w * w)
    }
}

/// Solver settings.
#[derive(Clone, Debug)]
pub struct EigenOptions {
    pub want: Want,
    /// Convergence of a Ritz pair: ‖OP y − θ y‖_M ≤ tolerance · |θ|.
    pub tolerance: f64,
    /// Lanczos block size (≥ 1); ≥ 2 finds degenerate pairs in one run.
    pub block_size: usize,
    /// Largest Lanczos basis per shift (columns).
    pub max_basis: usize,
    /// First shift (rad²/s², negative); default −10⁻³ · bound, or for
    /// `Want::First` −10⁻¹⁰ · max(Kᵢᵢ / Mᵢᵢ) (below the rigid-body modes
    /// with a margin of about 10⁶ over their rounding, ε · max(Kᵢᵢ / Mᵢᵢ),
    /// and near the bottom of the spectrum, where the lowest modes converge
    /// fastest).
    pub initial_shift: Option<f64>,
    /// Largest number of Lanczos runs (shifts) before giving up.
    pub max_runs: usize,
    /// Modes to converge per Lanczos run before moving the shift up to the
    /// new frontier. The cost of full reorthogonalisation grows with the
    /// square of the basis, so many short runs at rising shifts (one
    /// factorisation each) beat one long run that must converge the modes
    /// far from its shift.
    pub modes_per_run: usize,
    /// Fill-reducing ordering of the factorisations: nested dissection when
    /// the DOFs' node coordinates are known, else AMD (the default).
    pub ordering: Ordering,
    /// Factorise and solve on the rayon pool (the default). The harmonic
    /// blocks of [`crate::cyclic`] are small and solved many at a time, in
    /// parallel with each other: there the factorisations run sequentially
    /// (nested splitting of their small supernodes cost more in
    /// synchronisation than it gained).
    pub parallel: bool,
}

impl Default for EigenOptions {
    fn default() -> Self {
        Self {
            want: Want::First(10),
            tolerance: 1e-12,
            block_size: 3,
            max_basis: 300,
            initial_shift: None,
            max_runs: 60,
            modes_per_run: 24,
            ordering: Ordering::Amd,
            parallel: true,
        }
    }
}

impl EigenOptions {
    pub fn new(want: Want) -> Self {
        Self {
            want,
            ..Self::default()
        }
    }
}

/// Work counts and time of one solve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EigenStats {
    /// Numeric LDLᵀ factorisations (Lanczos shifts, Sturm checks, retries).
    pub factorizations: usize,
    /// Lanczos runs (one per shift used for iteration).
    pub runs: usize,
    /// Block Lanczos steps over all runs.
    pub block_steps: usize,
    /// Applications of OP to one vector (solves with the factor).
    pub operator_columns: usize,
    /// Shifts at which Lanczos ran (rad²/s²).
    pub shifts: Vec<f64>,
    /// Sturm count at the final check (eigenvalues below the verified bound).
    pub sturm_count: usize,
    /// The bound at which the Sturm count was taken (rad²/s²).
    pub sturm_bound: f64,
    /// Stored entries of one factor L (lower triangle with the diagonal).
    pub factor_nnz: usize,
    /// Multiply–adds of one numeric factorisation, Σⱼ ηⱼ(ηⱼ + 1)/2 over
    /// the columns of L with ηⱼ entries below the diagonal.
    pub factor_flops: f64,
    /// Time of the ordering and the symbolic analysis (once per solve).
    pub symbolic_time: Duration,
    /// Time in numeric factorisations (and their solve checks).
    pub factor_time: Duration,
    /// Time in solves with the factors (the operator).
    pub solve_time: Duration,
    pub time: Duration,
}

/// Modes of `K φ = λ M φ`: eigenvalues ascending, vectors M-orthonormal.
#[derive(Clone, Debug)]
pub struct Modes {
    /// λ = ω² (rad²/s²), ascending.
    pub eigenvalues: Vec<f64>,
    /// One column per mode, `Φᵀ M Φ = I`.
    pub vectors: Mat<f64>,
    /// ‖Kφ − λMφ‖ / max(‖Kφ‖, |λ|‖Mφ‖, √ε ‖K‖_max ‖φ‖) per mode; the floor
    /// keeps the figure meaningful for rigid-body modes where Kφ ≈ 0.
    pub residuals: Vec<f64>,
    pub stats: EigenStats,
}

impl Modes {
    /// Natural frequencies f = sign(λ) √|λ| / 2π (Hz).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|&l| l.signum() * l.abs().sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }
}

/// Solve `K φ = λ M φ` for the modes selected by `opts.want`.
pub fn solve(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    opts: &EigenOptions,
) -> Result<Modes, EigenError> {
    let t0 = Instant::now();
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(EigenError::Dimension {
            k_rows: k.nrows(),
            k_cols: k.ncols(),
            m_rows: m.nrows(),
            m_cols: m.ncols(),
        });
    }
    let mut stats = EigenStats::default();
    if n == 0 || matches!(opts.want, Want::First(0)) {
        stats.time = t0.elapsed();
        return Ok(Modes {
            eigenvalues: Vec::new(),
            vectors: Mat::zeros(n, 0),
            residuals: Vec::new(),
            stats,
        });
    }
    let mut shifted = ShiftedMatrix::new(k, m, &opts.ordering, &mut stats)?;
    if !opts.parallel {
        shifted.par = Par::Seq;
    }
    let scale = diag_ratio_max(k, m);

    shift::solve_below(k, m, opts, shifted, scale, stats, t0)
}
