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

use std::time::{Duration, Instant};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::matmul::matmul;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef, CholeskySymbolicParams, LdltRef,
    SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par, Side};

pub use crate::ordering::Ordering;
use crate::ordering::{self as ord, OrderingError};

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

    solve_below(k, m, opts, shifted, scale, stats, t0)
}

fn solve_below(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    opts: &EigenOptions,
    mut shifted: ShiftedMatrix,
    scale: f64,
    mut stats: EigenStats,
    t0: Instant,
) -> Result<Modes, EigenError> {
    let n = k.nrows();
    let b = opts.block_size.max(1);
    let empty = |stats: EigenStats| Modes {
        eigenvalues: Vec::new(),
        vectors: Mat::zeros(n, 0),
        residuals: Vec::new(),
        stats,
    };
    let kmax = max_abs(k);
    let hi = match opts.want {
        Want::Below(l) => Some(l),
        Want::First(_) => None,
    };
    let sigma0 = opts.initial_shift.unwrap_or(match hi {
        Some(l) if l > 0.0 => -1e-3 * l,
        _ => -1e-10 * scale.max(f64::MIN_POSITIVE),
    });

    // Sturm count at the bound: how many modes the answer must hold.
    let target = match opts.want {
        Want::Below(l) => {
            let f = shifted.factor(k, m, l, &mut stats)?;
            let c = f.negatives;
            stats.sturm_count = c;
            stats.sturm_bound = f.shift;
            c
        }
        Want::First(c) => c.min(n),
    };
    if target == 0 {
        stats.time = t0.elapsed();
        return Ok(empty(stats));
    }

    let mut fac = shifted.factor(k, m, sigma0, &mut stats)?;
    if fac.negatives > 0 {
        return Err(EigenError::BelowInitialShift {
            shift: fac.shift,
            count: fac.negatives,
        });
    }
    let mut frontier = fac.shift;
    let mut locked = Locked::new(n, target + 2 * b);
    let mut lanczos = Lanczos::new(n, b, opts.max_basis);

    for _run in 0..opts.max_runs {
        stats.runs += 1;
        stats.shifts.push(fac.shift);
        let remaining = target.saturating_sub(locked.count);
        let lo = frontier;
        let accept = |l: f64| l >= lo && hi.is_none_or(|h| l < h);
        let new = lanczos.run(
            m,
            &shifted,
            &fac,
            &mut locked,
            remaining.min(opts.modes_per_run.max(1)).max(1),
            opts.tolerance,
            &accept,
            &mut stats,
        )?;
        let done = match hi {
            Some(h) => {
                if locked.count >= target {
                    true
                } else {
                    // Verify the frontier just above the highest locked mode.
                    let top = locked.max_eigenvalue().unwrap_or(frontier);
                    let cand = top + 1e-6 * top.abs().max(1e-12 * h.abs());
                    if cand >= h {
                        false
                    } else {
                        let f2 = shifted.factor(k, m, cand, &mut stats)?;
                        let below = locked.count_below(f2.shift);
                        if f2.negatives == below && new > 0 {
                            frontier = f2.shift;
                            fac = f2;
                        } else {
                            // Missing modes between the frontier and cand:
                            // iterate from the middle of that slice.
                            let mid = 0.5 * (frontier + cand);
                            fac = shifted.factor(k, m, mid, &mut stats)?;
                        }
                        false
                    }
                }
            }
            None => {
                if locked.count >= target {
                    // Sturm check in the gap after mode `target`, or after
                    // the cluster it belongs to (no shift separates the two
                    // members of a degenerate pair): every eigenvalue below
                    // it must be locked, and at least `target` of them.
                    let ls = locked.sorted_eigenvalues();
                    let floor = 1e-12 * scale;
                    let mut t = target;
                    while t < ls.len() && ls[t] - ls[t - 1] <= 2e-6 * ls[t].abs().max(floor) {
                        t += 1;
                    }
                    let cand = if t < ls.len() {
                        0.5 * (ls[t - 1] + ls[t])
                    } else {
                        gap_above(ls[t - 1], &lanczos.estimates, floor)
                    };
                    let f2 = shifted.factor(k, m, cand, &mut stats)?;
                    stats.sturm_count = f2.negatives;
                    stats.sturm_bound = f2.shift;
                    let below = locked.count_below(f2.shift);
                    if f2.negatives == below && below >= target {
                        true
                    } else {
                        fac = f2;
                        false
                    }
                } else {
                    // The next shift, in the gap above the highest locked
                    // mode; its Sturm count verifies the frontier when no
                    // mode below it is missing, else the run from there
                    // finds the missing ones (the extreme θ of the deflated
                    // operator below the shift).
                    let top = locked.max_eigenvalue().unwrap_or(frontier);
                    let cand = gap_above(top, &lanczos.estimates, 1e-12 * scale);
                    let f2 = shifted.factor(k, m, cand, &mut stats)?;
                    if f2.negatives == locked.count_below(f2.shift) && new > 0 {
                        frontier = f2.shift;
                    }
                    fac = f2;
                    false
                }
            }
        };
        if done {
            return Ok(finish(k, m, locked, target, kmax, stats, t0));
        }
    }
    let bound = hi.unwrap_or(stats.sturm_bound);
    Err(EigenError::MissedModes {
        bound,
        hz: bound.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
        sturm: target,
        found: locked.count.min(target),
        shifts: stats.runs,
    })
}

/// A shift above `top` and clear of it: the middle of the gap to the lowest
/// estimate above `top` (1 + 10⁻⁴) (closer estimates are taken for the same
/// mode or an unconverged partner of it), or 10⁻³ |top| above it without
/// such an estimate. Far enough from the eigenvalue at `top` that the
/// factor is accurate (a shift within 10⁻⁶ of an eigenvalue fails the
/// solve check of `factor` and costs retries).
fn gap_above(top: f64, estimates: &[f64], floor: f64) -> f64 {
    let scale = top.abs().max(floor);
    let next = estimates
        .iter()
        .copied()
        .filter(|&e| e > top + 1e-4 * scale)
        .fold(f64::INFINITY, f64::min);
    if next.is_finite() {
        0.5 * (top + next)
    } else {
        top + 1e-3 * scale
    }
}

fn finish(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    locked: Locked,
    target: usize,
    kmax: f64,
    mut stats: EigenStats,
    t0: Instant,
) -> Modes {
    let n = locked.vectors.nrows();
    let mut order: Vec<usize> = (0..locked.count).collect();
    order.sort_by(|&a, &b| locked.values[a].total_cmp(&locked.values[b]));
    order.truncate(target);
    let mut vectors = Mat::zeros(n, order.len());
    let mut eigenvalues = Vec::with_capacity(order.len());
    for (c, &i) in order.iter().enumerate() {
        vectors.col_mut(c).copy_from(locked.vectors.col(i));
        eigenvalues.push(locked.values[i]);
    }
    let mut kx = vec![0.0; n];
    let mut mx = vec![0.0; n];
    let residuals = (0..order.len())
        .map(|c| {
            let x = vectors.col(c).try_as_col_major().map(|v| v.as_slice());
            let x: Vec<f64> = match x {
                Some(s) => s.to_vec(),
                None => (0..n).map(|i| vectors[(i, c)]).collect(),
            };
            csc_matvec_into(k, &x, &mut kx);
            csc_matvec_into(m, &x, &mut mx);
            let l = eigenvalues[c];
            let r: f64 = kx
                .iter()
                .zip(&mx)
                .map(|(a, b)| (a - l * b).powi(2))
                .sum::<f64>()
                .sqrt();
            let nk = norm(&kx);
            let nm = norm(&mx) * l.abs();
            let floor = f64::EPSILON.sqrt() * kmax * norm(&x);
            r / nk.max(nm).max(floor).max(f64::MIN_POSITIVE)
        })
        .collect();
    stats.time = t0.elapsed();
    Modes {
        eigenvalues,
        vectors,
        residuals,
        stats,
    }
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn max_abs(a: SparseColMatRef<'_, usize, f64>) -> f64 {
    let mut v: f64 = 0.0;
    for j in 0..a.ncols() {
        for x in a.val_of_col(j) {
            v = v.max(x.abs());
        }
    }
    v
}

/// max over i of Kᵢᵢ / Mᵢᵢ (for Mᵢᵢ > 0): an upper estimate of the spectrum.
pub(crate) fn diag_ratio_max(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> f64 {
    let dk = diagonal(k);
    let dm = diagonal(m);
    dk.iter()
        .zip(&dm)
        .filter(|(_, &mm)| mm > 0.0)
        .map(|(&kk, &mm)| kk / mm)
        .fold(0.0, f64::max)
}

fn diagonal(a: SparseColMatRef<'_, usize, f64>) -> Vec<f64> {
    let mut d = vec![0.0; a.ncols()];
    for (j, dj) in d.iter_mut().enumerate() {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            if i == j {
                *dj += v;
            }
        }
    }
    d
}

/// y = A x for a CSC matrix (all stored entries).
pub fn csc_matvec_into(a: SparseColMatRef<'_, usize, f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for (j, &xj) in x.iter().enumerate().take(a.ncols()) {
        if xj == 0.0 {
            continue;
        }
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            y[i] += v * xj;
        }
    }
}

/// Rows of this many entries are transposed as one tile: the tile of the
/// row-major copy stays in cache while the columns are read, instead of
/// one cache miss per element for wide X.
const TILE: usize = 64;

/// X (column-major) as a row-major vector, `xr[i · b + c] = X[i, c]`.
fn to_row_major(x: MatRef<'_, f64>) -> Vec<f64> {
    let (n, b) = (x.nrows(), x.ncols());
    let mut xr = vec![0.0; n * b];
    for i0 in (0..n).step_by(TILE) {
        let i1 = (i0 + TILE).min(n);
        for c in 0..b {
            let col = x.col(c);
            for (i, v) in (i0..i1).zip(col.subrows(i0, i1 - i0).iter()) {
                xr[i * b + c] = *v;
            }
        }
    }
    xr
}

/// The inverse of [`to_row_major`], into Y.
fn from_row_major(yr: &[f64], mut y: MatMut<'_, f64>) {
    let (n, b) = (y.nrows(), y.ncols());
    for i0 in (0..n).step_by(TILE) {
        let i1 = (i0 + TILE).min(n);
        for c in 0..b {
            let col = y.as_mut().col_mut(c).subrows_mut(i0, i1 - i0);
            for (i, v) in (i0..i1).zip(col.iter_mut()) {
                *v = yr[i * b + c];
            }
        }
    }
}

/// Y = A X for a symmetric A stored with both triangles (as the assembly
/// and the constraint reduction give K and M): y_j = Σᵢ A_ij xᵢ over
/// column j, a gather. Each entry of Y is summed by one task in the order of
/// its column, so Y is bit-identical for any thread count; A is streamed
/// once for all columns of X.
pub fn sym_matmat_into(
    a: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    mut y: MatMut<'_, f64>,
) {
    use rayon::prelude::*;
    const ROWS: usize = 512;
    let n = a.ncols();
    let b = x.ncols();
    if b == 0 || n == 0 {
        return;
    }
    // X row-major, so that the b values of a row are adjacent.
    let xr = to_row_major(x);
    let mut yr = vec![0.0; n * b];
    // A fixed block width lets the compiler keep the accumulators in
    // registers; other widths take the general loop.
    fn rows<const B: usize>(
        a: SparseColMatRef<'_, usize, f64>,
        xr: &[f64],
        j0: usize,
        chunk: &mut [f64],
    ) {
        for (jj, out) in chunk.chunks_exact_mut(B).enumerate() {
            let j = j0 + jj;
            let mut acc = [0.0; B];
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                let xi = &xr[i * B..i * B + B];
                for c in 0..B {
                    acc[c] += v * xi[c];
                }
            }
            out.copy_from_slice(&acc);
        }
    }
    yr.par_chunks_mut(ROWS * b)
        .enumerate()
        .for_each(|(blk, chunk)| {
            let j0 = blk * ROWS;
            match b {
                1 => rows::<1>(a, &xr, j0, chunk),
                2 => rows::<2>(a, &xr, j0, chunk),
                3 => rows::<3>(a, &xr, j0, chunk),
                4 => rows::<4>(a, &xr, j0, chunk),
                5 => rows::<5>(a, &xr, j0, chunk),
                6 => rows::<6>(a, &xr, j0, chunk),
                8 => rows::<8>(a, &xr, j0, chunk),
                _ => {
                    // Wide X: eight columns at a time in registers, the
                    // row pattern of A re-read per group (it is small next
                    // to the eight values per entry), then the rest.
                    let groups = b / 8;
                    for (jj, out) in chunk.chunks_mut(b).enumerate() {
                        let j = j0 + jj;
                        let idx = a.row_idx_of_col_raw(j);
                        let val = a.val_of_col(j);
                        for g in 0..groups {
                            let c0 = 8 * g;
                            let mut acc = [0.0; 8];
                            for (&i, &v) in idx.iter().zip(val) {
                                let xi = &xr[i * b + c0..i * b + c0 + 8];
                                for c in 0..8 {
                                    acc[c] += v * xi[c];
                                }
                            }
                            out[c0..c0 + 8].copy_from_slice(&acc);
                        }
                        for c in 8 * groups..b {
                            let mut acc = 0.0;
                            for (&i, &v) in idx.iter().zip(val) {
                                acc += v * xr[i * b + c];
                            }
                            out[c] = acc;
                        }
                    }
                }
            }
        });
    from_row_major(&yr, y.as_mut());
}

/// The lower-triangular union pattern of K and M, with maps from their
/// entries to its slots, so that `K − σM` is filled without allocation.
struct ShiftedMatrix {
    symbolic: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    k_slot: Vec<usize>,
    m_slot: Vec<usize>,
    chol: SymbolicCholesky<usize>,
    /// Parallelism of the numeric factorisation and solves.
    par: Par,
}

/// Parallelism of the sparse factorisation and solves: every rayon thread
/// (faer splits the dense supernode updates; the result does not depend on
/// the split, so the factor is the same for any thread count).
fn par() -> Par {
    Par::rayon(0)
}

/// Sylvester's law of inertia as a tool: the number of eigenvalues of
/// `K φ = λ M φ` below a shift, from the negative pivots of `K − σM = LDLᵀ`.
/// The symbolic analysis is done once; each count is one numeric
/// factorisation, run sequentially (counters of independent blocks run in
/// parallel with each other). Used to bracket "the first n" over several independent
/// blocks (the harmonics of a cyclic structure, [`crate::cyclic`]).
pub struct SturmCounter<'a> {
    k: SparseColMatRef<'a, usize, f64>,
    m: SparseColMatRef<'a, usize, f64>,
    shifted: ShiftedMatrix,
    /// Factorisations and their time.
    pub stats: EigenStats,
}

impl<'a> SturmCounter<'a> {
    pub fn new(
        k: SparseColMatRef<'a, usize, f64>,
        m: SparseColMatRef<'a, usize, f64>,
        ordering: &Ordering,
    ) -> Result<Self, EigenError> {
        let mut stats = EigenStats::default();
        let mut shifted = ShiftedMatrix::new(k, m, ordering, &mut stats)?;
        shifted.par = Par::Seq;
        Ok(Self {
            k,
            m,
            shifted,
            stats,
        })
    }

    /// Eigenvalues below `sigma`. A shift that lands on an eigenvalue is
    /// moved up by at most 10⁻⁴ relative (as for the Lanczos shifts); the
    /// shift actually used is returned with the count.
    pub fn count_below(&mut self, sigma: f64) -> Result<(usize, f64), EigenError> {
        let f = self
            .shifted
            .factor(self.k, self.m, sigma, &mut self.stats)?;
        Ok((f.negatives, f.shift))
    }
}

/// A numeric LDLᵀ factor of `K − σM` and its inertia.
struct Factor {
    shift: f64,
    negatives: usize,
    l_values: Vec<f64>,
}

impl ShiftedMatrix {
    fn new(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        ordering: &Ordering,
        stats: &mut EigenStats,
    ) -> Result<Self, EigenError> {
        let t_start = Instant::now();
        let n = k.ncols();
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::new();
        let mut mark = vec![usize::MAX; n];
        let mut rows = Vec::new();
        for j in 0..n {
            rows.clear();
            for a in [k, m] {
                for &i in a.row_idx_of_col_raw(j) {
                    if i >= j && mark[i] != j {
                        mark[i] = j;
                        rows.push(i);
                    }
                }
            }
            if mark[j] != j {
                rows.push(j);
            }
            rows.sort_unstable();
            row_idx.extend_from_slice(&rows);
            col_ptr[j + 1] = row_idx.len();
        }
        let slot_of = |a: SparseColMatRef<'_, usize, f64>| {
            let mut s = Vec::new();
            for j in 0..n {
                let col = &row_idx[col_ptr[j]..col_ptr[j + 1]];
                for &i in a.row_idx_of_col_raw(j) {
                    if i >= j {
                        let p = col.binary_search(&i).unwrap_or(0);
                        s.push(col_ptr[j] + p);
                    } else {
                        s.push(usize::MAX);
                    }
                }
            }
            s
        };
        let k_slot = slot_of(k);
        let m_slot = slot_of(m);
        let nnz = row_idx.len();
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let perm = match ordering {
            Ordering::Amd => None,
            Ordering::NestedDissection(points) => {
                let fwd = ord::nested_dissection(symbolic.as_ref(), points, Default::default())?;
                let inv = ord::inverse(&fwd).ok_or_else(|| {
                    EigenError::Symbolic("nested dissection gave no permutation".into())
                })?;
                Some((fwd, inv))
            }
        };
        let sym_ord = match &perm {
            None => SymmetricOrdering::Amd,
            Some((fwd, inv)) => SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, n)),
        };
        let chol = factorize_symbolic_cholesky(
            symbolic.as_ref(),
            Side::Lower,
            sym_ord,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: supernodal_threshold(),
                ..Default::default()
            },
        )
        .map_err(|e| EigenError::Symbolic(format!("{e:?}")))?;
        let fill = ord::factor_fill(&chol);
        stats.factor_nnz = fill.nnz;
        stats.factor_flops = fill.multiply_adds;
        stats.symbolic_time += t_start.elapsed();
        Ok(Self {
            symbolic,
            values: vec![0.0; nnz],
            k_slot,
            m_slot,
            chol,
            par: par(),
        })
    }

    fn fill(
        &mut self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        sigma: f64,
    ) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
        let mut e = 0;
        for j in 0..k.ncols() {
            for &v in k.val_of_col(j) {
                let s = self.k_slot[e];
                if s != usize::MAX {
                    self.values[s] += v;
                }
                e += 1;
            }
        }
        e = 0;
        for j in 0..m.ncols() {
            for &v in m.val_of_col(j) {
                let s = self.m_slot[e];
                if s != usize::MAX {
                    self.values[s] -= sigma * v;
                }
                e += 1;
            }
        }
    }

    /// Factor `K − σM`; if the factor fails or is inaccurate (σ too close to
    /// an eigenvalue), move σ up slightly and retry.
    fn factor(
        &mut self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        sigma: f64,
        stats: &mut EigenStats,
    ) -> Result<Factor, EigenError> {
        let t_start = Instant::now();
        let res = self.factor_inner(k, m, sigma, stats);
        stats.factor_time += t_start.elapsed();
        res
    }

    fn factor_inner(
        &mut self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        sigma: f64,
        stats: &mut EigenStats,
    ) -> Result<Factor, EigenError> {
        let n = k.ncols();
        let mut shift = sigma;
        let mut last_pivot = 0;
        let step = 1e-7 * sigma.abs().max(1e-30);
        for attempt in 0..4 {
            self.fill(k, m, shift);
            let mut l_values = vec![0.0; self.chol.len_val()];
            let a = SparseColMatRef::new(self.symbolic.as_ref(), &self.values);
            let mut mem = MemBuffer::new(
                self.chol
                    .factorize_numeric_ldlt_scratch::<f64>(self.par, Default::default()),
            );
            stats.factorizations += 1;
            let res = self.chol.factorize_numeric_ldlt(
                &mut l_values,
                a,
                Side::Lower,
                LdltRegularization::default(),
                self.par,
                MemStack::new(&mut mem),
                Default::default(),
            );
            match res {
                Ok(_) => {
                    let negatives = count_negative_pivots(&self.chol, &l_values);
                    let f = Factor {
                        shift,
                        negatives,
                        l_values,
                    };
                    if self.solve_check(k, m, &f) < 1e-6 {
                        return Ok(f);
                    }
                    last_pivot = n;
                }
                Err(e) => {
                    let faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } = e;
                    last_pivot = index;
                }
            }
            shift = sigma + step * 10f64.powi(attempt);
        }
        Err(EigenError::Factorization {
            shift,
            pivot: last_pivot,
        })
    }

    /// Relative residual of one solve with a fixed right-hand side.
    fn solve_check(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        f: &Factor,
    ) -> f64 {
        let n = k.ncols();
        let mut rng = SplitMix(0x005e_ed0f_c10c);
        let rhs: Vec<f64> = (0..n).map(|_| rng.next_signed()).collect();
        let mut x = Mat::<f64>::zeros(n, 1);
        for i in 0..n {
            x[(i, 0)] = rhs[i];
        }
        self.solve_in_place(f, x.as_mut());
        let xs: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        let mut kx = vec![0.0; n];
        let mut mx = vec![0.0; n];
        csc_matvec_into(k, &xs, &mut kx);
        csc_matvec_into(m, &xs, &mut mx);
        let r: f64 = (0..n)
            .map(|i| (kx[i] - f.shift * mx[i] - rhs[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let r = r / norm(&rhs);
        if r.is_finite() {
            r
        } else {
            f64::INFINITY
        }
    }

    fn solve_in_place(&self, f: &Factor, rhs: MatMut<'_, f64>) {
        let ncols = rhs.ncols();
        let ldlt = LdltRef::new(&self.chol, &f.l_values);
        let p = self.par;
        let mut mem = MemBuffer::new(self.chol.solve_in_place_scratch::<f64>(ncols, p));
        ldlt.solve_in_place_with_conj(Conj::No, rhs, p, MemStack::new(&mut mem));
    }
}

/// Number of negative entries of D in `L D Lᵀ`.
/// The shifted factorisations are always supernodal. faer's automatic
/// choice (by flops per factor entry) takes the simplicial kernel for the
/// banded harmonic blocks of a tube (≈ 25 multiply-adds per entry), which
/// measured 1.9× slower there (134 factorisations of the 9-node front
/// tube's blocks: 2.67 s simplicial, 1.43 s supernodal, same session); the
/// large general problems were supernodal already.
fn supernodal_threshold() -> faer::sparse::linalg::SupernodalThreshold {
    faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL
}

fn count_negative_pivots(chol: &SymbolicCholesky<usize>, l_values: &[f64]) -> usize {
    match chol.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = s.factor();
            (0..f.ncols())
                .filter(|&j| {
                    let r = f.col_range(j);
                    f.row_idx()[r.clone()]
                        .iter()
                        .zip(&l_values[r])
                        .any(|(&i, &v)| i == j && v < 0.0)
                })
                .count()
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let l = SupernodalLdltRef::new(s, l_values);
            let mut c = 0;
            for sn in 0..s.n_supernodes() {
                let node = l.supernode(sn).val();
                for d in 0..node.ncols() {
                    if node[(d, d)] < 0.0 {
                        c += 1;
                    }
                }
            }
            c
        }
    }
}

/// Locked (converged) eigenpairs, M-orthonormal.
struct Locked {
    vectors: Mat<f64>,
    values: Vec<f64>,
    count: usize,
}

impl Locked {
    fn new(n: usize, cap: usize) -> Self {
        Self {
            vectors: Mat::zeros(n, cap.min(n)),
            values: Vec::new(),
            count: 0,
        }
    }

    fn push(&mut self, value: f64, v: faer::ColRef<'_, f64>) {
        if self.count == self.vectors.ncols() {
            let n = self.vectors.nrows();
            let cap = (2 * self.count).max(8).min(n).max(self.count + 1);
            let mut grown = Mat::zeros(n, cap);
            grown
                .as_mut()
                .subcols_mut(0, self.count)
                .copy_from(self.vectors.as_ref().subcols(0, self.count));
            self.vectors = grown;
        }
        self.vectors.col_mut(self.count).copy_from(v);
        self.values.push(value);
        self.count += 1;
    }

    fn view(&self) -> MatRef<'_, f64> {
        self.vectors.as_ref().subcols(0, self.count)
    }

    fn max_eigenvalue(&self) -> Option<f64> {
        self.values.iter().copied().reduce(f64::max)
    }

    fn count_below(&self, x: f64) -> usize {
        self.values.iter().filter(|&&v| v < x).count()
    }

    fn sorted_eigenvalues(&self) -> Vec<f64> {
        let mut v = self.values.clone();
        v.sort_by(f64::total_cmp);
        v
    }
}

/// Deterministic pseudo-random numbers for start and restart vectors.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    /// Uniform in [−1, 1).
    pub(crate) fn next_signed(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Workspace of the block Lanczos iteration (allocated once per solve).
struct Lanczos {
    b: usize,
    max_basis: usize,
    /// Lanczos basis, M-orthonormal columns (`max_basis + b` of them).
    q: Mat<f64>,
    /// Projected matrix H = Qᵀ M OP Q (block tridiagonal up to roundoff).
    h: Mat<f64>,
    r: Mat<f64>,
    mr: Mat<f64>,
    coef: Mat<f64>,
    x: Vec<f64>,
    mx: Vec<f64>,
    rng: SplitMix,
    /// Eigenvalue estimates σ + 1/θ of the Ritz pairs the last run did not
    /// lock (upper bounds for the modes above σ that they approximate).
    estimates: Vec<f64>,
}

impl Lanczos {
    fn new(n: usize, b: usize, max_basis: usize) -> Self {
        let max_basis = (max_basis.max(2 * b) / b) * b;
        let cols = max_basis + b;
        Self {
            b,
            max_basis,
            q: Mat::zeros(n, cols),
            h: Mat::zeros(cols, cols),
            r: Mat::zeros(n, b),
            mr: Mat::zeros(n, b),
            coef: Mat::zeros(cols, b),
            x: vec![0.0; n],
            mx: vec![0.0; n],
            rng: SplitMix(0x00c1_0ec0_1d5e_ed00),
            estimates: Vec::new(),
        }
    }

    /// Orthogonalise the block `r` against the locked vectors and the first
    /// `kk` basis columns (classical Gram–Schmidt in the M-inner product,
    /// two passes); the coefficients against the basis are added to
    /// `h[0..kk, hcol..hcol+b]` if `hcol` is given.
    fn orthogonalise(
        &mut self,
        m: SparseColMatRef<'_, usize, f64>,
        locked: MatRef<'_, f64>,
        kk: usize,
        hcol: Option<usize>,
        mr_fresh: bool,
    ) {
        let b = self.b;
        for pass in 0..2 {
            if pass > 0 || !mr_fresh {
                sym_matmat_into(m, self.r.as_ref(), self.mr.as_mut());
            }
            if locked.ncols() > 0 {
                let mut cl = Mat::<f64>::zeros(locked.ncols(), b);
                matmul(
                    cl.as_mut(),
                    Accum::Replace,
                    locked.transpose(),
                    self.mr.as_ref(),
                    1.0,
                    Par::Seq,
                );
                matmul(
                    self.r.as_mut(),
                    Accum::Add,
                    locked,
                    cl.as_ref(),
                    -1.0,
                    Par::Seq,
                );
            }
            if kk > 0 {
                let qk = self.q.as_ref().subcols(0, kk);
                matmul(
                    self.coef.as_mut().subrows_mut(0, kk),
                    Accum::Replace,
                    qk.transpose(),
                    self.mr.as_ref(),
                    1.0,
                    Par::Seq,
                );
                matmul(
                    self.r.as_mut(),
                    Accum::Add,
                    qk,
                    self.coef.as_ref().subrows(0, kk),
                    -1.0,
                    Par::Seq,
                );
                if let Some(hc) = hcol {
                    for c in 0..b {
                        for i in 0..kk {
                            self.h[(i, hc + c)] += self.coef[(i, c)];
                        }
                    }
                }
            }
        }
    }

    /// M-orthonormalise the block `r` (already orthogonal to the basis
    /// before column `kk` and to the locked vectors) into basis columns
    /// `kk..kk+b`; the triangular factor goes to `h[kk.., hcol..]`. A column
    /// that vanishes (invariant subspace reached) is replaced by a fresh
    /// random vector orthogonal to everything, with a zero coupling.
    fn normalise_block(
        &mut self,
        m: SparseColMatRef<'_, usize, f64>,
        locked: MatRef<'_, f64>,
        kk: usize,
        hcol: Option<usize>,
        ref_norms: &[f64],
    ) {
        if self.cholesky_qr(m, kk, hcol, ref_norms) {
            return;
        }
        self.normalise_by_columns(m, locked, kk, hcol, ref_norms);
    }

    /// Block M-orthonormalisation by two passes of Cholesky QR
    /// (r = Q S, G = rᵀ M r = Sᵀ S): two products with M for the block
    /// instead of 3b with single columns. Refused (returns false, nothing
    /// changed) when a column has lost more than 10⁻⁶ of its M-norm to the
    /// orthogonalisation, where the Gram matrix is too ill-conditioned for
    /// Cholesky QR; the column-wise Gram–Schmidt then handles it.
    fn cholesky_qr(
        &mut self,
        m: SparseColMatRef<'_, usize, f64>,
        kk: usize,
        hcol: Option<usize>,
        ref_norms: &[f64],
    ) -> bool {
        let b = self.b;
        let mut r = self.r.clone();
        let mut s_total = Mat::<f64>::identity(b, b);
        for pass in 0..2 {
            sym_matmat_into(m, r.as_ref(), self.mr.as_mut());
            let mut g = Mat::<f64>::zeros(b, b);
            matmul(
                g.as_mut(),
                Accum::Replace,
                r.transpose(),
                self.mr.as_ref(),
                1.0,
                Par::Seq,
            );
            // Upper-triangular S with Sᵀ S = G (Cholesky, by columns).
            let mut sm = Mat::<f64>::zeros(b, b);
            for j in 0..b {
                for i in 0..=j {
                    let mut v = 0.5 * (g[(i, j)] + g[(j, i)]);
                    for k in 0..i {
                        v -= sm[(k, i)] * sm[(k, j)];
                    }
                    if i == j {
                        let floor = if pass == 0 { 1e-6 * ref_norms[j] } else { 0.5 };
                        if v.is_nan() || v <= 0.0 || v.sqrt() <= floor {
                            return false;
                        }
                        sm[(j, j)] = v.sqrt();
                    } else {
                        sm[(i, j)] = v / sm[(i, i)];
                    }
                }
            }
            // r ← r S⁻¹ (column by column, forward).
            let n = r.nrows();
            for j in 0..b {
                for k in 0..j {
                    let f = sm[(k, j)];
                    if f != 0.0 {
                        for i in 0..n {
                            let v = r[(i, k)];
                            r[(i, j)] -= f * v;
                        }
                    }
                }
                let inv = 1.0 / sm[(j, j)];
                for v in r.col_mut(j).iter_mut() {
                    *v *= inv;
                }
            }
            // r_before = r_after · S · S_total_before.
            let mut st = Mat::<f64>::zeros(b, b);
            matmul(
                st.as_mut(),
                Accum::Replace,
                sm.as_ref(),
                s_total.as_ref(),
                1.0,
                Par::Seq,
            );
            s_total = st;
        }
        self.q.as_mut().subcols_mut(kk, b).copy_from(&r);
        if let Some(hc) = hcol {
            for a in 0..b {
                for p in 0..=a {
                    self.h[(kk + p, hc + a)] += s_total[(p, a)];
                }
            }
        }
        true
    }

    /// Column-wise M-orthonormalisation (two passes of Gram–Schmidt per
    /// column), with fresh random columns where the block lost rank.
    fn normalise_by_columns(
        &mut self,
        m: SparseColMatRef<'_, usize, f64>,
        locked: MatRef<'_, f64>,
        kk: usize,
        hcol: Option<usize>,
        ref_norms: &[f64],
    ) {
        let n = self.q.nrows();
        for (a, &ref_norm) in ref_norms.iter().enumerate().take(self.b) {
            for i in 0..n {
                self.x[i] = self.r[(i, a)];
            }
            for _pass in 0..2 {
                csc_matvec_into(m, &self.x, &mut self.mx);
                for p in 0..a {
                    let c: f64 = (0..n).map(|i| self.q[(i, kk + p)] * self.mx[i]).sum();
                    for i in 0..n {
                        self.x[i] -= c * self.q[(i, kk + p)];
                    }
                    if let Some(hc) = hcol {
                        self.h[(kk + p, hc + a)] += c;
                    }
                }
            }
            csc_matvec_into(m, &self.x, &mut self.mx);
            let nr = dot(&self.x, &self.mx).max(0.0).sqrt();
            if nr > 1e-10 * ref_norm && nr > 0.0 {
                for i in 0..n {
                    self.q[(i, kk + a)] = self.x[i] / nr;
                }
                if let Some(hc) = hcol {
                    self.h[(kk + a, hc + a)] += nr;
                }
            } else {
                for i in 0..n {
                    self.x[i] = self.rng.next_signed();
                }
                for _pass in 0..2 {
                    csc_matvec_into(m, &self.x, &mut self.mx);
                    let against = locked
                        .col_iter()
                        .chain(self.q.as_ref().subcols(0, kk + a).col_iter());
                    for v in against {
                        let c: f64 = (0..n).map(|i| v[i] * self.mx[i]).sum();
                        for i in 0..n {
                            self.x[i] -= c * v[i];
                        }
                    }
                }
                csc_matvec_into(m, &self.x, &mut self.mx);
                let nx = dot(&self.x, &self.mx).max(0.0).sqrt();
                let s = if nx > 1e-12 { 1.0 / nx } else { 0.0 };
                for i in 0..n {
                    self.q[(i, kk + a)] = self.x[i] * s;
                }
            }
        }
    }

    /// One Lanczos run at the factor's shift. Locks every converged Ritz
    /// pair whose eigenvalue passes `accept`, stopping when `wanted` such
    /// pairs have converged or the basis is full; returns how many it locked.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        m: SparseColMatRef<'_, usize, f64>,
        sm: &ShiftedMatrix,
        fac: &Factor,
        locked: &mut Locked,
        wanted: usize,
        tol: f64,
        accept: &dyn Fn(f64) -> bool,
        stats: &mut EigenStats,
    ) -> Result<usize, EigenError> {
        let n = self.q.nrows();
        let b = self.b;
        let room = n.saturating_sub(locked.count);
        if room < b {
            return Err(EigenError::TooSmall {
                n,
                locked: locked.count,
                block: b,
            });
        }
        let max_basis = (self.max_basis.min(room) / b) * b;
        self.h.fill(0.0);

        // Start block: OP applied to fixed pseudo-random vectors, which
        // removes components along M's null space.
        for c in 0..b {
            for i in 0..n {
                self.r[(i, c)] = self.rng.next_signed();
            }
        }
        self.apply_op(m, sm, fac, stats);
        self.orthogonalise(m, locked.view(), 0, None, false);
        sym_matmat_into(m, self.r.as_ref(), self.mr.as_mut());
        let refs = m_norms(self.r.as_ref(), self.mr.as_ref());
        self.normalise_block(m, locked.view(), 0, None, &refs);

        let mut kk = 0; // basis columns whose OP image is projected into H
        let mut next_check = 4 * b;
        loop {
            for c in 0..b {
                for i in 0..n {
                    self.r[(i, c)] = self.q[(i, kk + c)];
                }
            }
            self.apply_op(m, sm, fac, stats);
            sym_matmat_into(m, self.r.as_ref(), self.mr.as_mut());
            let refs = m_norms(self.r.as_ref(), self.mr.as_ref());
            self.orthogonalise(m, locked.view(), kk + b, Some(kk), true);
            self.normalise_block(m, locked.view(), kk + b, Some(kk), &refs);
            kk += b;
            stats.block_steps += 1;
            let full = kk >= max_basis;
            if kk >= next_check || full {
                next_check = (kk as f64 * 1.15) as usize + b;
                let (theta, u, res) = self.projected(kk, fac.shift)?;
                let converged = |i: usize| theta[i] != 0.0 && res[i] <= tol * theta[i].abs();
                let n_acc = (0..kk)
                    .filter(|&i| converged(i) && accept(fac.shift + 1.0 / theta[i]))
                    .count();
                if n_acc >= wanted || full {
                    let qk = self.q.as_ref().subcols(0, kk);
                    let mut y = Mat::<f64>::zeros(n, 1);
                    let mut added = 0;
                    self.estimates.clear();
                    for i in (0..kk).rev() {
                        let l = fac.shift + 1.0 / theta[i];
                        if !converged(i) || !accept(l) {
                            if theta[i] != 0.0 {
                                self.estimates.push(l);
                            }
                            continue;
                        }
                        matmul(
                            y.as_mut(),
                            Accum::Replace,
                            qk,
                            u.as_ref().subcols(i, 1),
                            1.0,
                            Par::Seq,
                        );
                        locked.push(l, y.col(0));
                        added += 1;
                    }
                    return Ok(added);
                }
            }
        }
    }

    /// r ← OP r = (K − σM)⁻¹ M r.
    fn apply_op(
        &mut self,
        m: SparseColMatRef<'_, usize, f64>,
        sm: &ShiftedMatrix,
        fac: &Factor,
        stats: &mut EigenStats,
    ) {
        sym_matmat_into(m, self.r.as_ref(), self.mr.as_mut());
        self.r.copy_from(&self.mr);
        let t = Instant::now();
        sm.solve_in_place(fac, self.r.as_mut());
        stats.solve_time += t.elapsed();
        stats.operator_columns += self.b;
    }

    /// Eigen decomposition of the symmetrised `kk`-column projection and
    /// the residual norm ‖B_{k+1} Eₖᵀ sᵢ‖ of every Ritz pair.
    #[allow(clippy::type_complexity)]
    fn projected(
        &self,
        kk: usize,
        shift: f64,
    ) -> Result<(Vec<f64>, Mat<f64>, Vec<f64>), EigenError> {
        let b = self.b;
        let t = Mat::<f64>::from_fn(kk, kk, |i, j| 0.5 * (self.h[(i, j)] + self.h[(j, i)]));
        let evd = t
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| EigenError::Projected { shift, size: kk })?;
        let s = evd.S().column_vector();
        let u = evd.U().to_owned();
        let theta: Vec<f64> = (0..kk).map(|i| s[i]).collect();
        let res: Vec<f64> = (0..kk)
            .map(|i| {
                let mut acc = 0.0;
                for r in 0..b {
                    let mut v = 0.0;
                    for c in 0..b {
                        v += self.h[(kk + r, kk - b + c)] * u[(kk - b + c, i)];
                    }
                    acc += v * v;
                }
                acc.sqrt()
            })
            .collect();
        Ok((theta, u, res))
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn m_norms(r: MatRef<'_, f64>, mr: MatRef<'_, f64>) -> Vec<f64> {
    (0..r.ncols())
        .map(|c| {
            (0..r.nrows())
                .map(|i| r[(i, c)] * mr[(i, c)])
                .sum::<f64>()
                .max(0.0)
                .sqrt()
        })
        .collect()
}

/// A symmetric sparse matrix in 6 × 6 blocks (one block per pair of
/// nodes of a shell model, 6 DOFs each), for products with many columns.
///
/// The CSC product reads one X row per stored entry; the block product
/// reads it once per block of 36 entries and keeps a 6 × 8 tile of Y in
/// registers, so the same flops move about six times less memory. Simulation
/// from a CSC matrix with both triangles stored (K and M as the assembly
/// and the constraint reduction give them); any dimension divisible by 6
/// works (entries are grouped by index / 6, absent ones are zeros).
#[derive(Clone, Debug)]
pub struct SymBlock6 {
    nb: usize,
    row_ptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<[f64; 36]>,
}

impl SymBlock6 {
    /// `None` when the dimension is not a multiple of 6.
    pub fn from_csc(a: SparseColMatRef<'_, usize, f64>) -> Option<Self> {
        let n = a.ncols();
        if n % 6 != 0 || a.nrows() != n {
            return None;
        }
        let nb = n / 6;
        let mut row_ptr = vec![0usize; nb + 1];
        let mut col = Vec::new();
        let mut val: Vec<[f64; 36]> = Vec::new();
        let mut slot = vec![usize::MAX; nb];
        let mut touched = Vec::new();
        for p in 0..nb {
            // Block row p = block column p (symmetry): A[6p + r, i] = A[i, 6p + r].
            let start = col.len();
            for r in 0..6 {
                let j = 6 * p + r;
                for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    let q = i / 6;
                    if slot[q] == usize::MAX {
                        slot[q] = col.len();
                        col.push(q);
                        val.push([0.0; 36]);
                        touched.push(q);
                    }
                    val[slot[q]][r * 6 + i % 6] += v;
                }
            }
            // Blocks of a row in ascending column order (a fixed summation
            // order, whatever the CSC order was).
            let mut order: Vec<usize> = (start..col.len()).collect();
            order.sort_by_key(|&k| col[k]);
            let c2: Vec<usize> = order.iter().map(|&k| col[k]).collect();
            let v2: Vec<[f64; 36]> = order.iter().map(|&k| val[k]).collect();
            col.truncate(start);
            val.truncate(start);
            col.extend(c2);
            val.extend(v2);
            for q in touched.drain(..) {
                slot[q] = usize::MAX;
            }
            row_ptr[p + 1] = col.len();
        }
        Some(Self {
            nb,
            row_ptr,
            col,
            val,
        })
    }

    /// Y = A X. Each block row of Y is summed by one task in a fixed order,
    /// so Y is bit-identical for any thread count.
    pub fn mul_into(&self, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
        use rayon::prelude::*;
        const ROWS: usize = 64; // block rows per task
        let n = 6 * self.nb;
        let b = x.ncols();
        if b == 0 || n == 0 {
            return;
        }
        let xr = to_row_major(x);
        let mut yr = vec![0.0; n * b];
        let wide = simd_level();
        yr.par_chunks_mut(ROWS * 6 * b)
            .enumerate()
            .for_each(|(blk, chunk)| {
                let p0 = blk * ROWS;
                match wide {
                    // SAFETY: the features were detected at run time.
                    #[cfg(target_arch = "x86_64")]
                    Simd::Avx512 => unsafe { self.rows_avx512(&xr, b, p0, chunk) },
                    #[cfg(target_arch = "x86_64")]
                    Simd::Avx2 => unsafe { self.rows_avx2(&xr, b, p0, chunk) },
                    _ => self.rows(&xr, b, p0, chunk),
                }
            });
        from_row_major(&yr, y.as_mut());
    }

    /// Block rows `p0 …` of Y (row-major, `6 · b` values per block row).
    /// The same operations in the same order per element whatever the
    /// vector width the compiler picks, so Y does not depend on it.
    #[inline(always)]
    fn rows(&self, xr: &[f64], b: usize, p0: usize, chunk: &mut [f64]) {
        let groups = b / 8;
        for (pp, out) in chunk.chunks_mut(6 * b).enumerate() {
            let p = p0 + pp;
            let range = self.row_ptr[p]..self.row_ptr[p + 1];
            for g in 0..groups {
                let c0 = 8 * g;
                let mut acc = [[0.0f64; 8]; 6];
                for k in range.clone() {
                    let q = self.col[k];
                    let blkv = &self.val[k];
                    for s in 0..6 {
                        let o = (6 * q + s) * b + c0;
                        let xs: &[f64; 8] = xr[o..o + 8].try_into().expect("eight columns");
                        for (r, acc_r) in acc.iter_mut().enumerate() {
                            let v = blkv[r * 6 + s];
                            for c in 0..8 {
                                acc_r[c] += v * xs[c];
                            }
                        }
                    }
                }
                for (r, acc_r) in acc.iter().enumerate() {
                    out[r * b + c0..r * b + c0 + 8].copy_from_slice(acc_r);
                }
            }
            for c in 8 * groups..b {
                let mut acc = [0.0f64; 6];
                for k in range.clone() {
                    let q = self.col[k];
                    let blkv = &self.val[k];
                    for s in 0..6 {
                        let xv = xr[(6 * q + s) * b + c];
                        for (r, a) in acc.iter_mut().enumerate() {
                            *a += blkv[r * 6 + s] * xv;
                        }
                    }
                }
                for (r, a) in acc.iter().enumerate() {
                    out[r * b + c] = *a;
                }
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn rows_avx2(&self, xr: &[f64], b: usize, p0: usize, chunk: &mut [f64]) {
        self.rows(xr, b, p0, chunk)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn rows_avx512(&self, xr: &[f64], b: usize, p0: usize, chunk: &mut [f64]) {
        self.rows(xr, b, p0, chunk)
    }
}

/// Vector width of this processor for the block kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Simd {
    Base,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

fn simd_level() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Simd::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return Simd::Avx2;
        }
    }
    Simd::Base
}

/// Y = A X for a symmetric A with both triangles stored: the 6 × 6 block
/// product for eight or more columns when the dimension allows it, else
/// [`sym_matmat_into`]. For several products with one matrix, build a
/// [`SymProduct`] once.
pub fn sym_mul_into(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>, y: MatMut<'_, f64>) {
    if x.ncols() >= 8 {
        SymProduct::new(a).mul_into(x, y)
    } else {
        sym_matmat_into(a, x, y)
    }
}

/// Products with one symmetric matrix, its block form built once.
pub struct SymProduct<'a> {
    a: SparseColMatRef<'a, usize, f64>,
    blocks: Option<SymBlock6>,
}

impl<'a> SymProduct<'a> {
    pub fn new(a: SparseColMatRef<'a, usize, f64>) -> Self {
        Self {
            a,
            blocks: SymBlock6::from_csc(a),
        }
    }

    /// Y = A X, as [`sym_mul_into`] chooses.
    pub fn mul_into(&self, x: MatRef<'_, f64>, y: MatMut<'_, f64>) {
        match &self.blocks {
            Some(b) if x.ncols() >= 8 => b.mul_into(x, y),
            _ => sym_matmat_into(self.a, x, y),
        }
    }
}
