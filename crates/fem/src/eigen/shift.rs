//! The spectrum-slicing driver: where each Lanczos run's shift goes, when
//! the Sturm count proves the locked modes complete, and the residuals of
//! the answer.

use std::time::Instant;

use faer::sparse::SparseColMatRef;
use faer::Mat;

use super::factor::{Factor, ShiftedMatrix};
use super::kernels::{csc_matvec_into, max_abs, norm};
use super::lanczos::{Lanczos, Locked};
use super::{EigenError, EigenOptions, EigenStats, Modes, Want};

/// `solve` after the checks: the modes `opts.want` asks for, by Lanczos
/// runs at rising shifts.
pub(super) fn solve_below(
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
        return Ok(Modes {
            eigenvalues: Vec::new(),
            vectors: Mat::zeros(n, 0),
            residuals: Vec::new(),
            stats,
        });
    }

    let fac = shifted.factor(k, m, sigma0, &mut stats)?;
    if fac.negatives > 0 {
        return Err(EigenError::BelowInitialShift {
            shift: fac.shift,
            count: fac.negatives,
        });
    }
    let mut sl = Slicer {
        k,
        m,
        shifted,
        stats,
        frontier: fac.shift,
        fac,
        locked: Locked::new(n, target + 2 * b),
        lanczos: Lanczos::new(n, b, opts.max_basis),
        target,
        scale,
    };
    for _run in 0..opts.max_runs {
        let new = sl.run(opts, hi)?;
        let done = match hi {
            Some(h) => sl.next_below(h, new)?,
            None => sl.next_first(new)?,
        };
        if done {
            return Ok(finish(k, m, sl.locked, target, kmax, sl.stats, t0));
        }
    }
    let bound = hi.unwrap_or(sl.stats.sturm_bound);
    Err(EigenError::MissedModes {
        bound,
        hz: bound.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
        sturm: target,
        found: sl.locked.count.min(target),
        shifts: sl.stats.runs,
    })
}

/// The state of the spectrum slicing between Lanczos runs: the factor of
/// the current shift, the verified frontier (every eigenvalue below it is
/// locked) and the locked modes.
struct Slicer<'a> {
    k: SparseColMatRef<'a, usize, f64>,
    m: SparseColMatRef<'a, usize, f64>,
    shifted: ShiftedMatrix,
    stats: EigenStats,
    fac: Factor,
    frontier: f64,
    locked: Locked,
    lanczos: Lanczos,
    /// Modes the answer must hold.
    target: usize,
    /// max(Kᵢᵢ / Mᵢᵢ), the scale of the spectrum.
    scale: f64,
}

impl Slicer<'_> {
    /// One Lanczos run at the current shift; returns how many modes it
    /// locked (above the frontier and, for `Below(h)`, below h).
    fn run(&mut self, opts: &EigenOptions, hi: Option<f64>) -> Result<usize, EigenError> {
        self.stats.runs += 1;
        self.stats.shifts.push(self.fac.shift);
        let remaining = self.target.saturating_sub(self.locked.count);
        let lo = self.frontier;
        let accept = |l: f64| l >= lo && hi.is_none_or(|h| l < h);
        self.lanczos.run(
            self.m,
            &self.shifted,
            &self.fac,
            &mut self.locked,
            remaining.min(opts.modes_per_run.max(1)).max(1),
            opts.tolerance,
            &accept,
            &mut self.stats,
        )
    }

    /// `Below(h)` after a run: done when the Sturm count at h is reached;
    /// else the frontier is verified just above the highest locked mode,
    /// or the next run starts in the middle of the slice that misses modes.
    fn next_below(&mut self, h: f64, new: usize) -> Result<bool, EigenError> {
        if self.locked.count >= self.target {
            return Ok(true);
        }
        let top = self.locked.max_eigenvalue().unwrap_or(self.frontier);
        let cand = top + 1e-6 * top.abs().max(1e-12 * h.abs());
        if cand >= h {
            return Ok(false);
        }
        let f2 = self.factor(cand)?;
        let below = self.locked.count_below(f2.shift);
        if f2.negatives == below && new > 0 {
            self.frontier = f2.shift;
            self.fac = f2;
        } else {
            // Missing modes between the frontier and cand: iterate from
            // the middle of that slice.
            let mid = 0.5 * (self.frontier + cand);
            self.fac = self.factor(mid)?;
        }
        Ok(false)
    }

    /// `First(n)` after a run: with n modes locked, the final Sturm check;
    /// else the next shift in the gap above the highest locked mode.
    fn next_first(&mut self, new: usize) -> Result<bool, EigenError> {
        if self.locked.count >= self.target {
            return self.final_check();
        }
        // Its Sturm count verifies the frontier when no mode below it is
        // missing, else the run from there finds the missing ones (the
        // extreme θ of the deflated operator below the shift).
        let top = self.locked.max_eigenvalue().unwrap_or(self.frontier);
        let cand = gap_above(top, &self.lanczos.estimates, 1e-12 * self.scale);
        let f2 = self.factor(cand)?;
        if f2.negatives == self.locked.count_below(f2.shift) && new > 0 {
            self.frontier = f2.shift;
        }
        self.fac = f2;
        Ok(false)
    }

    /// Sturm check in the gap after mode `target`, or after the cluster it
    /// belongs to (no shift separates the two members of a degenerate
    /// pair): every eigenvalue below it must be locked, and at least
    /// `target` of them. A failed check leaves its factor as the next
    /// shift.
    fn final_check(&mut self) -> Result<bool, EigenError> {
        let target = self.target;
        let ls = self.locked.sorted_eigenvalues();
        let floor = 1e-12 * self.scale;
        let mut t = target;
        while t < ls.len() && ls[t] - ls[t - 1] <= 2e-6 * ls[t].abs().max(floor) {
            t += 1;
        }
        let cand = if t < ls.len() {
            0.5 * (ls[t - 1] + ls[t])
        } else {
            gap_above(ls[t - 1], &self.lanczos.estimates, floor)
        };
        let f2 = self.factor(cand)?;
        self.stats.sturm_count = f2.negatives;
        self.stats.sturm_bound = f2.shift;
        let below = self.locked.count_below(f2.shift);
        if f2.negatives == below && below >= target {
            Ok(true)
        } else {
            self.fac = f2;
            Ok(false)
        }
    }

    fn factor(&mut self, sigma: f64) -> Result<Factor, EigenError> {
        self.shifted.factor(self.k, self.m, sigma, &mut self.stats)
    }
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

/// The answer: the `target` lowest locked modes, ascending, with their
/// residuals.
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
