//! Sparse products with the symmetric K and M (both triangles stored):
//! y = A x, the gather Y = A X for a few columns, the 6 × 6 block product
//! (with run-time AVX2 / AVX-512 dispatch) for many; all bit-identical for
//! any thread count.

use faer::sparse::SparseColMatRef;
use faer::{MatMut, MatRef};

pub(super) fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

pub(super) fn max_abs(a: SparseColMatRef<'_, usize, f64>) -> f64 {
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

/// A symmetric sparse matrix in 6 × 6 blocks (one block per pair of
/// nodes of a shell model, 6 DOFs each), for products with many columns.
///
/// The CSC product reads one X row per stored entry; the block product
/// reads it once per block of 36 entries and keeps a 6 × 8 tile of Y in
/// registers, so the same flops move about six times less memory. Built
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
