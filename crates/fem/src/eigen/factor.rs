//! `K − σM = L D Lᵀ` for a sequence of shifts: one union pattern and one
//! symbolic analysis, a numeric factorisation per shift (moved off an
//! eigenvalue when the solve check fails), and its inertia (the Sturm
//! count).

use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef, CholeskySymbolicParams, LdltRef,
    SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, MatMut, Par, Side};

use super::kernels::{csc_matvec_into, norm};
use super::{EigenError, EigenStats, Ordering};
use crate::ordering as ord;
use crate::rng::SplitMix;

/// The lower-triangular union pattern of K and M, with maps from their
/// entries to its slots, so that `K − σM` is filled without allocation.
pub(super) struct ShiftedMatrix {
    symbolic: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    k_slot: Vec<usize>,
    m_slot: Vec<usize>,
    chol: SymbolicCholesky<usize>,
    /// Parallelism of the numeric factorisation and solves.
    pub(super) par: Par,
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
pub(super) struct Factor {
    pub(super) shift: f64,
    pub(super) negatives: usize,
    l_values: Vec<f64>,
}

impl ShiftedMatrix {
    pub(super) fn new(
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
    pub(super) fn factor(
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

    pub(super) fn solve_in_place(&self, f: &Factor, rhs: MatMut<'_, f64>) {
        let ncols = rhs.ncols();
        let ldlt = LdltRef::new(&self.chol, &f.l_values);
        let p = self.par;
        let mut mem = MemBuffer::new(self.chol.solve_in_place_scratch::<f64>(ncols, p));
        ldlt.solve_in_place_with_conj(Conj::No, rhs, p, MemStack::new(&mut mem));
    }
}

/// The shifted factorisations are always supernodal. faer's automatic
/// choice (by flops per factor entry) takes the simplicial kernel for the
/// banded harmonic blocks of a tube (≈ 25 multiply-adds per entry), which
/// measured 1.9× slower there (134 factorisations of the 9-node front
/// tube's blocks: 2.67 s simplicial, 1.43 s supernodal, same session); the
/// large general problems were supernodal already.
fn supernodal_threshold() -> faer::sparse::linalg::SupernodalThreshold {
    faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL
}

/// Number of negative entries of D in `L D Lᵀ`.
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
