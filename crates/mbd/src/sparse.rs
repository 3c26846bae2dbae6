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

/// Sparse LU of a stamped matrix: the symbolic analysis (fill-reducing
/// ordering, elimination structure) is done once for the pattern, the
/// numeric factorisation on every refresh, into reused storage.
pub struct SparseLu {
    symbolic: SymbolicLu<u32>,
    numeric: NumericLu<u32, f64>,
    mem: MemBuffer,
    factored: bool,
}

impl core::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SparseLu")
            .field("factored", &self.factored)
            .finish()
    }
}

impl SparseLu {
    /// Symbolic analysis of the pattern of `stamp` (which must have finished
    /// recording).
    pub fn new(stamp: &Stamp) -> Result<Self> {
        let symbolic = factorize_symbolic_lu(stamp.symbolic(), LuSymbolicParams::default())
            .map_err(|_| MbdError::Decomposition {
                what: "symbolic sparse LU",
            })?;
        let req = StackReq::or(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        );
        let mem = MemBuffer::try_new(req).map_err(|_| MbdError::Decomposition {
            what: "sparse LU workspace",
        })?;
        Ok(Self {
            symbolic,
            numeric: NumericLu::new(),
            mem,
            factored: false,
        })
    }

    /// Numeric factorisation of the current values of `stamp`. Returns
    /// `false` if the matrix is singular.
    pub fn factor(&mut self, stamp: &Stamp) -> bool {
        let a = SparseColMatRef::new(stamp.symbolic(), &stamp.values);
        let stack = MemStack::new(&mut self.mem);
        let ok = self
            .symbolic
            .factorize_numeric_lu(&mut self.numeric, a, Par::Seq, stack, Default::default())
            .is_ok();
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
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let stack = MemStack::new(&mut self.mem);
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
        b.iter().all(|x| x.is_finite())
    }
}
