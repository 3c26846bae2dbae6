//! Block Lanczos at one shift in the M-inner product, with full
//! reorthogonalisation against the basis and the locked modes.

use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::sparse::SparseColMatRef;
use faer::{Accum, Mat, MatRef, Par, Side};

use super::factor::{Factor, ShiftedMatrix};
use super::kernels::{csc_matvec_into, sym_matmat_into};
use super::{EigenError, EigenStats};
use crate::rng::SplitMix;

/// Locked (converged) eigenpairs, M-orthonormal.
pub(super) struct Locked {
    pub(super) vectors: Mat<f64>,
    pub(super) values: Vec<f64>,
    pub(super) count: usize,
}

impl Locked {
    pub(super) fn new(n: usize, cap: usize) -> Self {
        Self {
            vectors: Mat::zeros(n, cap.min(n)),
            values: Vec::new(),
            count: 0,
        }
    }

    pub(super) fn push(&mut self, value: f64, v: faer::ColRef<'_, f64>) {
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

    pub(super) fn view(&self) -> MatRef<'_, f64> {
        self.vectors.as_ref().subcols(0, self.count)
    }

    pub(super) fn max_eigenvalue(&self) -> Option<f64> {
        self.values.iter().copied().reduce(f64::max)
    }

    pub(super) fn count_below(&self, x: f64) -> usize {
        self.values.iter().filter(|&&v| v < x).count()
    }

    pub(super) fn sorted_eigenvalues(&self) -> Vec<f64> {
        let mut v = self.values.clone();
        v.sort_by(f64::total_cmp);
        v
    }
}

/// Workspace of the block Lanczos iteration (allocated once per solve).
pub(super) struct Lanczos {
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
    pub(super) estimates: Vec<f64>,
}

impl Lanczos {
    pub(super) fn new(n: usize, b: usize, max_basis: usize) -> Self {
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
    pub(super) fn run(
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
