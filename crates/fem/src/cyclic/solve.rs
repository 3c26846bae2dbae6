//! Modes harmonic by harmonic: the Sturm bracket of `First(n)` over all
//! harmonics, the per-harmonic solves, and their union in the system's
//! DOF order.

use std::time::{Duration, Instant};

use faer::Mat;
use rayon::prelude::*;

use super::blocks::HarmonicPair;
use super::{Cyclic, CyclicModes};
use crate::eigen::{self, EigenError, EigenOptions, EigenStats, Modes, Want};

/// A mode found in one harmonic: λ, index of its harmonic pair, column in
/// that pair's modes, harmonic h.
type Found = (f64, usize, usize, usize);

/// What a solve returns the modes as.
#[derive(Clone, Copy)]
enum Output {
    /// Full-space vectors and harmonic coefficients.
    Full,
    /// Harmonic coefficients only.
    Coefficients,
}

impl Cyclic {
    /// Modes of `K u = λ M u` as `opts.want` asks, harmonic by harmonic.
    /// `First(n)` is bracketed with Sturm counts summed over the harmonics,
    /// then every harmonic is solved for its modes below the bracket; the
    /// per-harmonic Sturm checks of [`eigen::solve`] make the union
    /// complete.
    pub fn solve(&self, opts: &EigenOptions) -> Result<CyclicModes, EigenError> {
        self.solve_inner(opts, Output::Full)
    }

    /// [`Self::solve`] without the full-space vectors: `modes.vectors` has
    /// no columns and the modes are in `coefficients`.
    pub fn solve_harmonics(&self, opts: &EigenOptions) -> Result<CyclicModes, EigenError> {
        self.solve_inner(opts, Output::Coefficients)
    }

    fn solve_inner(&self, opts: &EigenOptions, out: Output) -> Result<CyclicModes, EigenError> {
        let t0 = Instant::now();
        let all: Vec<usize> = self.harmonics().collect();
        let pairs = self.pairs(&all);
        let blocks_time = t0.elapsed();
        let mut stats = EigenStats::default();
        let t1 = Instant::now();
        let mut counters: Vec<eigen::SturmCounter<'_>> = pairs
            .iter()
            .map(|p| eigen::SturmCounter::new(p.k.as_ref(), p.m.as_ref(), &eigen::Ordering::Amd))
            .collect::<Result<_, _>>()?;
        let bound = match opts.want {
            Want::Below(b) => b,
            Want::First(0) => {
                return Ok(CyclicModes {
                    modes: Modes {
                        eigenvalues: Vec::new(),
                        vectors: Mat::zeros(self.ndof(), 0),
                        residuals: Vec::new(),
                        stats,
                    },
                    harmonic: Vec::new(),
                    sectors: self.sectors,
                    blocks_time,
                    bracket_time: Duration::ZERO,
                    coefficients: Vec::new(),
                })
            }
            Want::First(c) => self.bracket(&pairs, &mut counters, c.min(self.ndof()))?,
        };
        let (counts, bound, settled) = self.counts_at(&pairs, &mut counters, bound)?;
        gather(&mut stats, &counters);
        drop(counters);
        if let Want::First(c) = opts.want {
            let total: usize = counts.iter().sum();
            if settled && total < c.min(self.ndof()) {
                return Err(EigenError::Bracket {
                    want: c,
                    count: total,
                    bound,
                });
            }
        }
        let bracket_time = t1.elapsed();
        let solved = self.solve_blocks(&pairs, &counts, settled, opts, bound);
        let mut list: Vec<Found> = Vec::new();
        let mut results = Vec::with_capacity(pairs.len());
        for (pi, r) in solved.into_iter().enumerate() {
            let md = r?;
            accumulate(&mut stats, &md.stats);
            for (j, &l) in md.eigenvalues.iter().enumerate() {
                list.push((l, pi, j, pairs[pi].h));
            }
            results.push(md);
        }
        list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.3.cmp(&b.3)).then(a.2.cmp(&b.2)));
        match opts.want {
            Want::First(c) => list.truncate(c),
            // The bound may have moved up off an eigenvalue: what was asked.
            Want::Below(b) => list.retain(|l| l.0 < b),
        }
        let coefficients = self.scaled_coefficients(&list, &results);
        let vectors = match out {
            Output::Full => self.full_vectors(&list, &coefficients),
            Output::Coefficients => Mat::zeros(self.ndof(), 0),
        };
        stats.time = t0.elapsed();
        if let Want::Below(_) = opts.want {
            stats.sturm_bound = bound;
        }
        Ok(CyclicModes {
            modes: Modes {
                eigenvalues: list.iter().map(|l| l.0).collect(),
                residuals: list
                    .iter()
                    .map(|&(_, pi, j, _)| results[pi].residuals[j])
                    .collect(),
                vectors,
                stats,
            },
            harmonic: list.iter().map(|l| l.3).collect(),
            sectors: self.sectors,
            blocks_time,
            bracket_time,
            coefficients,
        })
    }

    /// Each harmonic's count at `bound` (a shift moved off an eigenvalue
    /// raises the bound for all, and all are counted again there): the
    /// counts, the bound they hold at, and whether they settled at one
    /// point within four rounds.
    fn counts_at(
        &self,
        pairs: &[HarmonicPair],
        counters: &mut [eigen::SturmCounter<'_>],
        mut bound: f64,
    ) -> Result<(Vec<usize>, f64, bool), EigenError> {
        let mut counts = vec![0usize; pairs.len()];
        for _ in 0..4 {
            let r: Vec<Result<(usize, f64), EigenError>> = counters
                .par_iter_mut()
                .map(|c| c.count_below(bound))
                .collect();
            let mut used = bound;
            for (i, x) in r.into_iter().enumerate() {
                let (c, s) = x.map_err(|e| self.in_harmonic(pairs[i].h, e))?;
                counts[i] = c;
                used = used.max(s);
            }
            if used == bound {
                return Ok((counts, bound, true));
            }
            bound = used;
        }
        Ok((counts, bound, false))
    }

    /// The modes below `bound` of each harmonic with modes there (all of
    /// them if the counts did not settle at one point), in parallel. The
    /// sub-solve factorises exactly as the counter did (AMD, sequential),
    /// so its own Sturm count at the bound agrees.
    fn solve_blocks(
        &self,
        pairs: &[HarmonicPair],
        counts: &[usize],
        settled: bool,
        opts: &EigenOptions,
        bound: f64,
    ) -> Vec<Result<Modes, EigenError>> {
        let sub = EigenOptions {
            want: Want::Below(bound),
            ordering: eigen::Ordering::Amd,
            initial_shift: None,
            parallel: false,
            ..opts.clone()
        };
        pairs
            .par_iter()
            .zip(counts.par_iter())
            .map(|(p, &c)| {
                if c == 0 && settled {
                    return Ok(Modes {
                        eigenvalues: Vec::new(),
                        vectors: Mat::zeros(p.k.nrows(), 0),
                        residuals: Vec::new(),
                        stats: EigenStats::default(),
                    });
                }
                // A shift that lands on an eigenvalue (the real form makes
                // every eigenvalue of 0 < h < N/2 double) is refused by the
                // solver; another block size moves the shifts.
                let mut o = sub.clone();
                let mut attempt = 0;
                loop {
                    match eigen::solve(p.k.as_ref(), p.m.as_ref(), &o) {
                        Err(EigenError::Factorization { .. }) if attempt < 3 => {
                            attempt += 1;
                            o.block_size = [3, 2, 4, 5][attempt];
                            o.max_basis = o.max_basis * 7 / 8 + attempt;
                        }
                        r => return r.map_err(|e| self.in_harmonic(p.h, e)),
                    }
                }
            })
            .collect()
    }

    /// The harmonic coefficients of the selected modes, scaled like the
    /// full-space modes: ‖u‖²_M = N φᵀEφ (real harmonics), N/2 φᵀEφ
    /// (pairs).
    fn scaled_coefficients(&self, list: &[Found], results: &[Modes]) -> Vec<Vec<f64>> {
        let n = self.sectors as f64;
        list.iter()
            .map(|&(_, pi, j, h)| {
                let scale = if self.is_real(h) {
                    1.0 / n.sqrt()
                } else {
                    (2.0 / n).sqrt()
                };
                results[pi]
                    .vectors
                    .col(j)
                    .iter()
                    .map(|&x| scale * x)
                    .collect()
            })
            .collect()
    }

    /// The full-space mode shapes from their coefficients.
    fn full_vectors(&self, list: &[Found], coefficients: &[Vec<f64>]) -> Mat<f64> {
        let nd = self.ndof();
        let cols: Vec<Vec<f64>> = list
            .par_iter()
            .zip(coefficients)
            .map(|(&(_, _, _, h), z)| {
                let mut out = vec![0.0; nd];
                self.expand(h, z, 1.0, &mut out);
                out
            })
            .collect();
        Mat::from_fn(nd, cols.len(), |i, j| cols[j][i])
    }

    /// A bound λ with at least `want` eigenvalues of the whole system below
    /// it, and not many more: geometric bisection on the summed Sturm count.
    /// A harmonic whose counts at the two ends of the bracket are equal has
    /// that count anywhere between (the count is monotone), so only the
    /// others are factorised at the midpoint.
    fn bracket(
        &self,
        pairs: &[HarmonicPair],
        counters: &mut [eigen::SturmCounter<'_>],
        want: usize,
    ) -> Result<f64, EigenError> {
        let np = counters.len();
        // Counts of the harmonics in `active` at σ; the others keep `known`.
        // A shift moved off an eigenvalue (count_below may raise σ by up to
        // 1e-4 relative) makes the counts refer to different points: then
        // every harmonic is counted again at the highest point used, so
        // the returned counts all hold at the returned point.
        let eval = |sigma: f64,
                    counters: &mut [eigen::SturmCounter<'_>],
                    active: &[bool],
                    known: &[usize]|
         -> Result<(Vec<usize>, f64), EigenError> {
            let mut sigma = sigma;
            let mut active = active.to_vec();
            for _ in 0..4 {
                let r: Vec<Option<Result<(usize, f64), EigenError>>> = counters
                    .par_iter_mut()
                    .zip(active.par_iter())
                    .map(|(c, &act)| act.then(|| c.count_below(sigma)))
                    .collect();
                let mut counts = known.to_vec();
                let mut used = sigma;
                for (i, x) in r.into_iter().enumerate() {
                    if let Some(x) = x {
                        let (c, s) = x.map_err(|e| self.in_harmonic(pairs[i].h, e))?;
                        counts[i] = c;
                        used = used.max(s);
                    }
                }
                if used == sigma {
                    return Ok((counts, used));
                }
                sigma = used;
                active = vec![true; np];
            }
            Err(EigenError::Bracket {
                want,
                count: 0,
                bound: sigma,
            })
        };
        let scale = pairs
            .iter()
            .map(|p| eigen::diag_ratio_max(p.k.as_ref(), p.m.as_ref()))
            .fold(0.0, f64::max);
        let slack = (want / 8).max(4);
        let all = vec![true; np];
        let mut lo = 0.0f64;
        let mut lo_counts = vec![0usize; np];
        let mut hi = 1e-6 * scale;
        // Grow until the count is reached.
        let mut grow = 0;
        let mut hi_counts;
        loop {
            let (c, s) = eval(hi, counters, &all, &lo_counts)?;
            let total: usize = c.iter().sum();
            if total >= want {
                hi = s;
                hi_counts = c;
                if total <= want + slack {
                    return Ok(hi);
                }
                break;
            }
            lo = hi;
            lo_counts = c;
            hi *= 4.0;
            grow += 1;
            if grow > 40 {
                return Err(EigenError::Bracket {
                    want,
                    count: total,
                    bound: hi,
                });
            }
        }
        // Bisect (geometrically once lo > 0) until want ≤ count ≤ want + slack.
        for _ in 0..60 {
            let mid = if lo > 0.0 { (lo * hi).sqrt() } else { 0.5 * hi };
            let active: Vec<bool> = (0..np).map(|i| lo_counts[i] != hi_counts[i]).collect();
            let (c, s) = eval(mid, counters, &active, &lo_counts)?;
            let total: usize = c.iter().sum();
            if total >= want {
                hi = s;
                hi_counts = c;
                if total <= want + slack {
                    break;
                }
            } else {
                lo = mid;
                lo_counts = c;
            }
            if hi - lo <= 1e-9 * hi {
                break;
            }
        }
        Ok(hi)
    }
}

fn accumulate(total: &mut EigenStats, s: &EigenStats) {
    total.factorizations += s.factorizations;
    total.runs += s.runs;
    total.block_steps += s.block_steps;
    total.operator_columns += s.operator_columns;
    total.sturm_count += s.sturm_count;
    total.factor_nnz = total.factor_nnz.max(s.factor_nnz);
    total.factor_flops = total.factor_flops.max(s.factor_flops);
    total.symbolic_time += s.symbolic_time;
    total.factor_time += s.factor_time;
    total.solve_time += s.solve_time;
}

fn gather(total: &mut EigenStats, counters: &[eigen::SturmCounter<'_>]) {
    for c in counters {
        accumulate(total, &c.stats);
    }
}
