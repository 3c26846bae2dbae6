//! Sparse matrices assembled by stamping, and their LU factorisation.
//!
//! Elements add matrix entries with [`Stamp::add`]. The first pass records
//! the sequence of `(row, col)` positions; from it the compressed-column
//! pattern and, for every position in the sequence, its value slot are built
//! once. Later passes replay the same sequence and only add values into the
//! slots: no search, no allocation. An element must therefore stamp the same
//! entries in the same order every time (zeros included); a deviation is
//! detected and reported as [`MbdError::PatternMismatch`].

use crate::error::{MbdError, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// Records, then replays, the sequence of matrix entries of a square sparse
/// matrix of dimension `n`.
#[derive(Debug, Clone)]
pub struct Stamp {
    n: usize,
    recording: bool,
    entries: Vec<(u32, u32)>,
    slots: Vec<u32>,
    values: Vec<f64>,
    cursor: usize,
    row_offset: usize,
    col_offset: usize,
    mirror: bool,
    mismatch: Option<MbdError>,
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
}

impl Stamp {
    /// A stamp for an `n × n` matrix, in recording mode.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            recording: true,
            entries: Vec::new(),
            slots: Vec::new(),
            values: Vec::new(),
            cursor: 0,
            row_offset: 0,
            col_offset: 0,
            mirror: false,
            mismatch: None,
            col_ptr: Vec::new(),
            row_idx: Vec::new(),
        }
    }

    /// Dimension of the matrix.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Sets the block offset for the following [`Stamp::add`] calls. With
    /// `mirror`, every entry is also added at its transposed position.
    pub fn set_block(&mut self, row_offset: usize, col_offset: usize, mirror: bool) {
        self.row_offset = row_offset;
        self.col_offset = col_offset;
        self.mirror = mirror;
    }

    /// Adds `value` at `(row, col)` of the current block.
    #[inline]
    pub fn add(&mut self, row: usize, col: usize, value: f64) {
        let (r, c) = (row + self.row_offset, col + self.col_offset);
        self.put(r, c, value);
        if self.mirror {
            self.put(c, r, value);
        }
    }

    /// As [`Stamp::add`], but in a mirrored block the transposed position
    /// receives `transposed` instead of `value` (for a block whose mirror
    /// image differs, e.g. `Φ_q T` below and `Φ_qᵀ` beside the diagonal).
    #[inline]
    pub fn add_with_transpose(&mut self, row: usize, col: usize, value: f64, transposed: f64) {
        let (r, c) = (row + self.row_offset, col + self.col_offset);
        self.put(r, c, value);
        if self.mirror {
            self.put(c, r, transposed);
        }
    }

    #[inline]
    fn put(&mut self, r: usize, c: usize, value: f64) {
        if self.recording {
            self.entries.push((r as u32, c as u32));
            return;
        }
        let k = self.cursor;
        self.cursor += 1;
        match self.entries.get(k) {
            Some(&(er, ec)) if er as usize == r && ec as usize == c => {
                self.values[self.slots[k] as usize] += value;
            }
            Some(&(er, ec)) => {
                if self.mismatch.is_none() {
                    self.mismatch = Some(MbdError::PatternMismatch {
                        index: k,
                        row: r,
                        col: c,
                        expected_row: er as usize,
                        expected_col: ec as usize,
                    });
                }
            }
            None => {
                if self.mismatch.is_none() {
                    self.mismatch = Some(MbdError::PatternMismatch {
                        index: k,
                        row: r,
                        col: c,
                        expected_row: usize::MAX,
                        expected_col: usize::MAX,
                    });
                }
            }
        }
    }

    /// Ends the recording pass: builds the compressed-column pattern (with
    /// every diagonal entry present) and the slot of each recorded entry.
    pub fn finish_recording(&mut self) -> Result<()> {
        for (r, c) in &self.entries {
            if *r as usize >= self.n || *c as usize >= self.n {
                return Err(MbdError::Dimension {
                    what: "stamped entry index",
                    expected: self.n,
                    got: (*r).max(*c) as usize,
                });
            }
        }
        let mut keys: Vec<(u32, u32)> = self.entries.iter().map(|&(r, c)| (c, r)).collect();
        keys.extend((0..self.n as u32).map(|i| (i, i)));
        keys.sort_unstable();
        keys.dedup();
        self.col_ptr = vec![0; self.n + 1];
        self.row_idx = Vec::with_capacity(keys.len());
        for &(c, r) in &keys {
            self.col_ptr[c as usize + 1] += 1;
            self.row_idx.push(r);
        }
        for j in 0..self.n {
            self.col_ptr[j + 1] += self.col_ptr[j];
        }
        self.slots = self
            .entries
            .iter()
            .map(|&(r, c)| keys.binary_search(&(c, r)).map(|s| s as u32).unwrap_or(0))
            .collect();
        self.values = vec![0.0; keys.len()];
        self.recording = false;
        Ok(())
    }

    /// Starts a value pass: zeroes all values and rewinds the sequence.
    pub fn begin_values(&mut self) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
        self.cursor = 0;
        self.mismatch = None;
        self.set_block(0, 0, false);
    }

    /// Ends a value pass, checking that the whole recorded sequence was
    /// replayed exactly.
    pub fn end_values(&mut self) -> Result<()> {
        if let Some(e) = self.mismatch.take() {
            return Err(e);
        }
        if self.cursor != self.entries.len() {
            return Err(MbdError::Dimension {
                what: "number of stamped entries",
                expected: self.entries.len(),
                got: self.cursor,
            });
        }
        Ok(())
    }

    /// Whether the stamp is still in its recording pass.
    pub fn is_recording(&self) -> bool {
        self.recording
    }

    /// Number of stored nonzeros.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Column pointers of the compressed-column pattern.
    pub fn col_ptr(&self) -> &[u32] {
        &self.col_ptr
    }

    /// Row indices of the compressed-column pattern.
    pub fn row_idx(&self) -> &[u32] {
        &self.row_idx
    }

    /// Values in compressed-column order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Dense copy (column-major `n × n`), for small problems and checks.
    pub fn to_dense(&self) -> faer::Mat<f64> {
        let mut m = faer::Mat::<f64>::zeros(self.n, self.n);
        for j in 0..self.n {
            for k in self.col_ptr[j] as usize..self.col_ptr[j + 1] as usize {
                m[(self.row_idx[k] as usize, j)] += self.values[k];
            }
        }
        m
    }

    /// `y = A x` with the current values.
    pub fn mul_vec_into(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (j, &xj) in x.iter().enumerate().take(self.n) {
            for k in self.col_ptr[j] as usize..self.col_ptr[j + 1] as usize {
                y[self.row_idx[k] as usize] += self.values[k] * xj;
            }
        }
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, u32> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }
}

/// Systems up to this dimension are factorised densely: below it a dense
/// LU with partial pivoting costs fewer instructions per solve than the
/// sparse one's permutations and supernode dispatch (measured on the
/// 44-unknown seed-000 rig, crates/mbd/DESIGN.md § Performance).
pub const DENSE_LU_MAX: usize = 64;

/// LU of a stamped matrix. Above [`DENSE_LU_MAX`] unknowns it is sparse:
/// the symbolic analysis (fill-reducing ordering, elimination structure) is
/// done once for the pattern, the numeric factorisation on every refresh,
/// into reused storage. Up to it the matrix is expanded into a reused dense
/// buffer and factorised with partial pivoting.
pub struct SparseLu {
    backend: Backend,
    mem: MemBuffer,
    factored: bool,
}

enum Backend {
    Sparse {
        symbolic: SymbolicLu<u32>,
        numeric: Box<NumericLu<u32, f64>>,
    },
    Dense {
        lu: faer::Mat<f64>,
        perm: Vec<u32>,
        perm_inv: Vec<u32>,
        /// Largest magnitude in each column of the matrix, the scale of the
        /// singularity test.
        col_max: Vec<f64>,
    },
}

impl core::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SparseLu")
            .field("dense", &matches!(self.backend, Backend::Dense { .. }))
            .field("factored", &self.factored)
            .finish()
    }
}

impl SparseLu {
    /// Symbolic analysis of the pattern of `stamp` (which must have finished
    /// recording).
    pub fn new(stamp: &Stamp) -> Result<Self> {
        Self::with_dense_max(stamp, DENSE_LU_MAX)
    }

    /// As [`SparseLu::new`], factorising densely up to `dense_max` unknowns
    /// (0: always sparse).
    pub fn with_dense_max(stamp: &Stamp, dense_max: usize) -> Result<Self> {
        let n = stamp.n;
        let workspace = |req| {
            MemBuffer::try_new(req).map_err(|_| MbdError::Decomposition {
                what: "LU workspace",
            })
        };
        if n <= dense_max {
            let req = StackReq::or(
                faer::linalg::lu::partial_pivoting::factor::lu_in_place_scratch::<u32, f64>(
                    n,
                    n,
                    Par::Seq,
                    Default::default(),
                ),
                faer::linalg::lu::partial_pivoting::solve::solve_in_place_scratch::<u32, f64>(
                    n,
                    1,
                    Par::Seq,
                ),
            );
            return Ok(Self {
                backend: Backend::Dense {
                    lu: faer::Mat::zeros(n, n),
                    perm: vec![0; n],
                    perm_inv: vec![0; n],
                    col_max: vec![0.0; n],
                },
                mem: workspace(req)?,
                factored: false,
            });
        }
        let symbolic = factorize_symbolic_lu(stamp.symbolic(), LuSymbolicParams::default())
            .map_err(|_| MbdError::Decomposition {
                what: "symbolic sparse LU",
            })?;
        let req = StackReq::or(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        );
        Ok(Self {
            backend: Backend::Sparse {
                symbolic,
                numeric: Box::new(NumericLu::new()),
            },
            mem: workspace(req)?,
            factored: false,
        })
    }

    /// Numeric factorisation of the current values of `stamp`. Returns
    /// `false` if the matrix is singular.
    pub fn factor(&mut self, stamp: &Stamp) -> bool {
        let stack = MemStack::new(&mut self.mem);
        let ok = match &mut self.backend {
            Backend::Sparse { symbolic, numeric } => {
                let a = SparseColMatRef::new(stamp.symbolic(), &stamp.values);
                symbolic
                    .factorize_numeric_lu(numeric, a, Par::Seq, stack, Default::default())
                    .is_ok()
            }
            Backend::Dense {
                lu,
                perm,
                perm_inv,
                col_max,
            } => {
                lu.fill(0.0);
                for j in 0..stamp.n {
                    let mut m = 0.0f64;
                    for k in stamp.col_ptr[j] as usize..stamp.col_ptr[j + 1] as usize {
                        lu[(stamp.row_idx[k] as usize, j)] += stamp.values[k];
                        m = m.max(stamp.values[k].abs());
                    }
                    col_max[j] = m;
                }
                faer::linalg::lu::partial_pivoting::factor::lu_in_place(
                    lu.as_mut(),
                    perm,
                    perm_inv,
                    Par::Seq,
                    stack,
                    Default::default(),
                );
                // A singular matrix leaves a pivot at round-off level of
                // its column (exactly zero only by luck); bad input leaves a
                // non-finite one.
                let tiny = stamp.n as f64 * f64::EPSILON;
                (0..stamp.n).all(|i| {
                    let p = lu[(i, i)].abs();
                    p.is_finite() && p > tiny * col_max[i]
                })
            }
        };
        self.factored = ok;
        ok
    }

    /// Solves `A x = b` in place (`b` becomes `x`) with the last factors.
    /// Returns `false` if there are no valid factors or the solution is not
    /// finite.
    pub fn solve_in_place(&mut self, b: &mut [f64]) -> bool {
        if !self.factored {
            return false;
        }
        let n = b.len();
        let stack = MemStack::new(&mut self.mem);
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        match &self.backend {
            Backend::Sparse { symbolic, numeric } => {
                let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(symbolic, numeric);
                lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
            }
            Backend::Dense {
                lu, perm, perm_inv, ..
            } => {
                // `perm`/`perm_inv` are the inverse pair written by `lu_in_place`.
                let p = faer::perm::PermRef::new_checked(perm, perm_inv, n);
                faer::linalg::lu::partial_pivoting::solve::solve_in_place_with_conj(
                    lu.as_ref(),
                    lu.as_ref(),
                    p,
                    Conj::No,
                    rhs,
                    Par::Seq,
                    stack,
                );
            }
        }
        b.iter().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A saddle-point matrix [[K, Gᵀ], [G, 0]] as the integrator builds it:
    /// K a tridiagonal spring chain plus mass, G picks differences of
    /// neighbouring coordinates. The zero block forces row pivoting.
    fn saddle(nk: usize, nc: usize, singular: bool) -> Stamp {
        let n = nk + nc;
        let mut st = Stamp::new(n);
        for pass in 0..2 {
            if pass == 1 {
                st.begin_values();
            }
            for i in 0..nk {
                st.add(i, i, 2.0 + 0.1 * i as f64);
                if i + 1 < nk {
                    st.add(i, i + 1, -1.0);
                    st.add(i + 1, i, -1.0);
                }
            }
            st.set_block(nk, 0, true);
            for c in 0..nc {
                // With `singular`, the last constraint row repeats the first.
                let j = if singular && c == nc - 1 { 0 } else { 2 * c };
                st.add(c, j, 1.0);
                st.add(c, j + 1, -1.0);
            }
            st.set_block(0, 0, false);
            if pass == 0 {
                st.finish_recording().unwrap();
            } else {
                st.end_values().unwrap();
            }
        }
        st
    }

    #[test]
    fn dense_and_sparse_solve_agree() {
        // Reference: the defining equation A x = b (residual to round-off),
        // and the independent sparse factorisation of the same matrix.
        let st = saddle(30, 12, false);
        let n = st.dim();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.1).collect();
        let mut xs = Vec::new();
        for dense_max in [n, 0] {
            let mut lu = SparseLu::with_dense_max(&st, dense_max).unwrap();
            assert!(lu.factor(&st));
            let mut x = b.clone();
            assert!(lu.solve_in_place(&mut x));
            let mut ax = vec![0.0; n];
            st.mul_vec_into(&x, &mut ax);
            let res = ax
                .iter()
                .zip(&b)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(res < 1e-12, "dense_max {dense_max}: residual {res:e}");
            xs.push(x);
        }
        let diff = xs[0]
            .iter()
            .zip(&xs[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-11, "dense vs sparse {diff:e}");
    }

    #[test]
    fn dense_lu_reports_singular_matrix() {
        // Two equal constraint rows: rank-deficient, no solution exists.
        let st = saddle(30, 12, true);
        let mut lu = SparseLu::with_dense_max(&st, 0).unwrap();
        let mut y = vec![1.0; st.dim()];
        assert!(!(lu.factor(&st) && lu.solve_in_place(&mut y)));
        let mut lu = SparseLu::with_dense_max(&st, st.dim()).unwrap();
        assert!(!lu.factor(&st));
        let mut x = vec![1.0; st.dim()];
        assert!(!lu.solve_in_place(&mut x));
    }
}
