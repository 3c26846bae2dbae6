//! The real harmonic blocks of a circulant: their sparsity (shared by all
//! harmonics) and values.

use std::f64::consts::PI;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rayon::prelude::*;

use super::{Cyclic, Operator};

/// One term of the circulant: `C_{row, col}(d)`, slots in local axes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Term {
    pub(super) row: u32,
    pub(super) col: u32,
    pub(super) d: u32,
    pub(super) v: f64,
}

/// The sparsity of a harmonic block and, for each entry the block
/// builder emits (in term order: 2 per term for a real block, 8 for the
/// real form of a complex one), its position in the value array.
#[derive(Clone, Debug, Default)]
pub(super) struct BlockPattern {
    dim: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    pos: Vec<usize>,
}

impl BlockPattern {
    pub(super) fn new(ns: usize, terms: &[Term], real: bool) -> Self {
        let dim = if real { ns } else { 2 * ns };
        let mut ent: Vec<(usize, usize)> = Vec::with_capacity(terms.len() * 8);
        for t in terms {
            let (r, c) = (t.row as usize, t.col as usize);
            ent.push((c, r));
            ent.push((r, c));
            if !real {
                ent.push((ns + c, ns + r));
                ent.push((ns + r, ns + c));
                ent.push((c, ns + r));
                ent.push((r, ns + c));
                ent.push((ns + c, r));
                ent.push((ns + r, c));
            }
        }
        // (column, row) pairs: sorted with their emission index (one
        // contiguous sort, not an index sort that chases `ent`),
        // deduplicated, then each emitted entry's index in the sorted list.
        let mut keyed: Vec<(usize, usize, u32)> = ent
            .iter()
            .enumerate()
            .map(|(i, &(c, r))| (c, r, i as u32))
            .collect();
        keyed.sort_unstable();
        let mut pos = vec![0; ent.len()];
        let mut rows = Vec::new();
        let mut col_ptr = vec![0usize; dim + 1];
        let mut last = None;
        for &(c, r, i) in &keyed {
            if last != Some((c, r)) {
                rows.push(r);
                col_ptr[c + 1] += 1;
                last = Some((c, r));
            }
            pos[i as usize] = rows.len() - 1;
        }
        for c in 0..dim {
            col_ptr[c + 1] += col_ptr[c];
        }
        Self {
            dim,
            col_ptr,
            rows,
            pos,
        }
    }
}

/// A harmonic's real matrices: `ns × ns` for h = 0 and h = N/2, else
/// the `2ns × 2ns` real form of the Hermitian block.
pub(super) struct HarmonicPair {
    pub(super) h: usize,
    pub(super) k: SparseColMat<usize, f64>,
    pub(super) m: SparseColMat<usize, f64>,
}

impl Cyclic {
    /// The real form `A_h` of harmonic h of K or M (`harmonic_dim(h)`
    /// square, both triangles stored).
    ///
    /// Coefficients: a field `u` of the system is `Σ_h` of its harmonic
    /// parts, `u_loc(s, k) = x_h(s) cos(2π h k/N) − y_h(s) sin(2π h k/N)`
    /// in the local axes of sector k; then `uᵀ A v = Σ_h c_h ẑ_uᵀ A_h ẑ_v`
    /// ([`Self::harmonic_weight`]) and `A u = f` holds harmonic by harmonic
    /// as `c_h A_h ẑ_u = f̌_h` with the dual transform f̌ of
    /// [`Self::dual`].
    pub fn harmonic_block(&self, op: Operator, h: usize) -> SparseColMat<usize, f64> {
        self.block(op, h)
    }

    /// The real form of harmonic h of a circulant, symmetrised.
    pub(super) fn block(&self, op: Operator, h: usize) -> SparseColMat<usize, f64> {
        let (terms, pattern) = match op {
            Operator::Stiffness => (&self.k_terms, &self.k_pattern),
            Operator::Mass => (&self.m_terms, &self.m_pattern),
        };
        let real = self.is_real(h);
        let pat = &pattern[usize::from(!real)];
        let n = self.sectors;
        let mut vals = vec![0.0; pat.rows.len()];
        let mut t_i = 0;
        for t in terms {
            // cos and sin of 2π h d / N from the reduced angle index.
            let ang = 2.0 * PI * ((h * t.d as usize) % n) as f64 / n as f64;
            let (sn, cs) = ang.sin_cos();
            let a = 0.5 * t.v * cs;
            let per = if real { 2 } else { 8 };
            let slot = &pat.pos[t_i..t_i + per];
            vals[slot[0]] += a;
            vals[slot[1]] += a;
            if !real {
                let b = 0.5 * t.v * sn;
                vals[slot[2]] += a;
                vals[slot[3]] += a;
                // B antisymmetric: B(r,c) = b, B(c,r) = −b; D = [[A, −B], [B, A]].
                vals[slot[4]] += b;
                vals[slot[5]] -= b;
                vals[slot[6]] -= b;
                vals[slot[7]] += b;
            }
            t_i += per;
        }
        let sym = SymbolicSparseColMat::new_checked(
            pat.dim,
            pat.dim,
            pat.col_ptr.clone(),
            None,
            pat.rows.clone(),
        );
        SparseColMat::new(sym, vals)
    }

    pub(super) fn pairs(&self, which: &[usize]) -> Vec<HarmonicPair> {
        which
            .par_iter()
            .map(|&h| HarmonicPair {
                h,
                k: self.block(Operator::Stiffness, h),
                m: self.block(Operator::Mass, h),
            })
            .collect()
    }
}
