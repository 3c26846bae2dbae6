//! The symmetric bilinear form on fields (the module notes of
//! [`super`] give its four terms).

use clonk_fem::cyclic::Cyclic;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::SparseColMat;
use faer::{Accum, Mat, Par};

use super::Fields;

/// A symmetric bilinear form on fields of several kinds (see the module
/// notes): harmonic blocks, per kind the dual transforms of its
/// interior–boundary coupling, and per pair of kinds the boundary block.
pub(crate) struct Metric<'a> {
    cyc: &'a Cyclic,
    blocks: &'a [SparseColMat<usize, f64>],
    /// `duals[kind][h]`: `harmonic_dim(h) × nb`.
    duals: Vec<Vec<Mat<f64>>>,
    /// `s[kind_u][kind_v]`: `nb × nb`.
    s: Vec<Vec<Mat<f64>>>,
}

impl<'a> Metric<'a> {
    /// The form with harmonic `blocks` ([`harmonic_blocks`]).
    pub fn new(
        cyc: &'a Cyclic,
        blocks: &'a [SparseColMat<usize, f64>],
        duals: Vec<Vec<Mat<f64>>>,
        s: Vec<Vec<Mat<f64>>>,
    ) -> Self {
        Self {
            cyc,
            blocks,
            duals,
            s,
        }
    }

    /// `c_h A_h ẑ_v` per harmonic, for several forms with the same v.
    pub fn prepare(&self, v: &Fields) -> Vec<Mat<f64>> {
        (0..self.blocks.len())
            .map(|h| {
                let bv = &v.harm[h];
                let mut av = Mat::<f64>::zeros(bv.z.nrows(), bv.cols.len());
                if !bv.cols.is_empty() {
                    sparse_dense_matmul(
                        av.as_mut(),
                        Accum::Replace,
                        self.blocks[h].as_ref(),
                        bv.z.as_ref(),
                        self.cyc.harmonic_weight(h),
                        Par::Seq,
                    );
                }
                av
            })
            .collect()
    }

    /// `uᵀ A v` for fields u of kind `ku` and v of kind `kv`
    /// (`nu × nv`).
    pub fn form(&self, u: &Fields, ku: usize, v: &Fields, kv: usize) -> Mat<f64> {
        let av = self.prepare(v);
        self.form_prepared(u, ku, v, kv, &av)
    }

    /// [`Self::form`] with `av = self.prepare(v)`.
    pub fn form_prepared(
        &self,
        u: &Fields,
        ku: usize,
        v: &Fields,
        kv: usize,
        av: &[Mat<f64>],
    ) -> Mat<f64> {
        let (nu, nv) = (u.ncols(), v.ncols());
        let mut out = u.q.transpose() * &self.s[ku][kv] * &v.q;
        let qdu = &self.duals[ku];
        let qdv = &self.duals[kv];
        for h in 0..self.blocks.len() {
            let (bu, bv) = (&u.harm[h], &v.harm[h]);
            if !bv.cols.is_empty() {
                // ẑ_v · Ď_u q_u: (q_uᵀ Ď_uᵀ) Z_v
                let t = (qdu[h].transpose() * &bv.z).to_owned(); // nb × |v_h|
                let add = u.q.transpose() * &t; // nu × |v_h|
                for (c, &j) in bv.cols.iter().enumerate() {
                    for i in 0..nu {
                        out[(i, j)] += add[(i, c)];
                    }
                }
            }
            if bu.cols.is_empty() {
                continue;
            }
            // ẑ_u · Ď_v q_v
            let t = bu.z.transpose() * &qdv[h]; // |u_h| × nb
            let add = &t * &v.q; // |u_h| × nv
            for (c, &i) in bu.cols.iter().enumerate() {
                for j in 0..nv {
                    out[(i, j)] += add[(c, j)];
                }
            }
            if bv.cols.is_empty() {
                continue;
            }
            // c_h ẑ_uᵀ A_h ẑ_v
            let g = bu.z.transpose() * &av[h];
            for (c, &i) in bu.cols.iter().enumerate() {
                for (d, &j) in bv.cols.iter().enumerate() {
                    out[(i, j)] += g[(c, d)];
                }
            }
        }
        out
    }

    /// The dual transform of `A u` restricted to the interior, for fields
    /// of kind `k` (`c_h A_h ẑ_h + Ď_k q`), per harmonic as
    /// `harmonic_dim(h) × n`.
    pub fn apply(&self, u: &Fields, k: usize) -> Vec<Mat<f64>> {
        let au = self.prepare(u);
        (0..self.blocks.len())
            .map(|h| {
                let mut out = &self.duals[k][h] * &u.q;
                for (c, &j) in u.harm[h].cols.iter().enumerate() {
                    for i in 0..out.nrows() {
                        out[(i, j)] += au[h][(i, c)];
                    }
                }
                out
            })
            .collect()
    }
}
