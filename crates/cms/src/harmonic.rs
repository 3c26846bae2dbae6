//! Craig–Bampton on a rotationally periodic interior, in harmonic
//! coefficients.
//!
//! When the interior of a component passes [`Cyclic::detect`], every
//! vector of the reduction is a *field*: its boundary values `q` (the 6k
//! master DOFs) and the harmonic coefficients of its interior part
//! ([`Cyclic::harmonic_block`] gives the convention). The constraint modes
//! and residual vectors live in harmonics 0 and 1 (loads from rigid rings),
//! each fixed-interface mode in one harmonic, and `e × u` shifts a harmonic
//! by at most one. So every product of the reduction — M̂, K̂ (eq. 6), the
//! orthogonalisations, and the inertia invariants with their `e_a × φ`
//! fields — is a sum over a few harmonics of products with blocks of
//! `1/N` of the interior, instead of products with the full sparse
//! matrices and dense full-length bases.
//!
//! A symmetric form `uᵀ A v` of two fields splits as
//!
//! ```text
//! Σ_h c_h ẑ_uᵀ A_h ẑ_v  +  ẑ_u · Ď_v q_v  +  ẑ_v · Ď_u q_u  +  q_uᵀ S_uv q_v
//! ```
//!
//! with `Ď` the dual transform of the interior–boundary coupling and `S`
//! the boundary–boundary block ([`Metric`]). For the invariants the form
//! is the full mass matrix, and a field's slave part (the RBE2 rings,
//! rigid with the masters) is a linear map of `q`: plain, or `e_a ×` of
//! it, so the coupling blocks are formed once per kind of field (plain,
//! `e_x ×`, `e_y ×`, `e_z ×`) from the few columns of the ring slaves.

use clonk_fem::cyclic::{Cyclic, CyclicStatic, Operator};

use crate::reduce::max_abs;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::SparseColMat;
use faer::{Accum, Mat, MatRef, Par, Side};

/// A harmonic's part of a set of fields: the fields with coefficients in
/// it and their coefficients (`harmonic_dim(h) × cols.len()`).
#[derive(Clone, Debug)]
pub(crate) struct Block {
    pub cols: Vec<usize>,
    pub z: Mat<f64>,
}

/// A set of fields: boundary values and interior harmonic coefficients.
#[derive(Clone, Debug)]
pub(crate) struct Fields {
    /// `nb × n`.
    pub q: Mat<f64>,
    /// One block per harmonic h = 0 … N/2.
    pub harm: Vec<Block>,
}

/// A harmonic part below this fraction of its field's largest is dropped
/// (round-off of the transforms and of the reduced eigenvectors).
const PRUNE: f64 = 1e-14;

impl Fields {
    pub fn ncols(&self) -> usize {
        self.q.ncols()
    }

    /// Fields from each column's harmonic parts, `(h, coefficients)`;
    /// parts below [`PRUNE`] of their field's largest are dropped.
    pub fn from_parts(cyc: &Cyclic, q: Mat<f64>, parts: Vec<Vec<(usize, Vec<f64>)>>) -> Self {
        Self::from_parts_pruned(cyc, q, parts, PRUNE)
    }

    fn from_parts_pruned(
        cyc: &Cyclic,
        q: Mat<f64>,
        parts: Vec<Vec<(usize, Vec<f64>)>>,
        prune: f64,
    ) -> Self {
        let nh = cyc.harmonic_count();
        let mut by_h: Vec<Vec<(usize, Vec<f64>)>> = vec![Vec::new(); nh];
        for (j, col) in parts.into_iter().enumerate() {
            let peak = col
                .iter()
                .flat_map(|(_, v)| v.iter())
                .fold(0.0f64, |m, x| m.max(x.abs()));
            for (h, v) in col {
                let nrm = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                if nrm > prune * peak {
                    by_h[h].push((j, v));
                }
            }
        }
        let harm = by_h
            .into_iter()
            .enumerate()
            .map(|(h, list)| {
                let dim = cyc.harmonic_dim(h);
                let z = Mat::from_fn(dim, list.len(), |i, c| list[c].1[i]);
                Block {
                    cols: list.into_iter().map(|(j, _)| j).collect(),
                    z,
                }
            })
            .collect();
        Self { q, harm }
    }

    /// The fields `self · c` (`c` is `n × m`), each harmonic part kept
    /// unless it is exactly zero (for intermediate bases, where a later
    /// ill-conditioned combination could magnify a dropped part).
    pub fn combine_exact(&self, cyc: &Cyclic, c: MatRef<'_, f64>) -> Self {
        self.combine_with(cyc, c, 0.0)
    }

    /// The fields `self · c` (`c` is `n × m`), with the round-off parts of
    /// other harmonics (below [`PRUNE`] of each field's largest) dropped:
    /// for the final modes, each of which lives in one harmonic (or in
    /// harmonics 0 and 1 together with the boundary).
    pub fn combine(&self, cyc: &Cyclic, c: MatRef<'_, f64>) -> Self {
        self.combine_with(cyc, c, PRUNE)
    }

    fn combine_with(&self, cyc: &Cyclic, c: MatRef<'_, f64>, prune: f64) -> Self {
        let m = c.ncols();
        let q = &self.q * c;
        let mut parts: Vec<Vec<(usize, Vec<f64>)>> = vec![Vec::new(); m];
        for (h, b) in self.harm.iter().enumerate() {
            if b.cols.is_empty() {
                continue;
            }
            let rows = Mat::from_fn(b.cols.len(), m, |i, j| c[(b.cols[i], j)]);
            let z = &b.z * &rows;
            for (j, part) in parts.iter_mut().enumerate() {
                part.push((h, z.col(j).iter().copied().collect()));
            }
        }
        Self::from_parts_pruned(cyc, q, parts, prune)
    }

    /// The columns of `self` followed by those of `other`.
    pub fn hcat(&self, other: &Fields) -> Self {
        let (n1, n2) = (self.ncols(), other.ncols());
        let nb = self.q.nrows();
        let q = Mat::from_fn(nb, n1 + n2, |i, j| {
            if j < n1 {
                self.q[(i, j)]
            } else {
                other.q[(i, j - n1)]
            }
        });
        let harm = self
            .harm
            .iter()
            .zip(&other.harm)
            .map(|(a, b)| {
                let dim = a.z.nrows();
                let mut cols = a.cols.clone();
                cols.extend(b.cols.iter().map(|j| j + n1));
                let z = Mat::from_fn(dim, cols.len(), |i, c| {
                    if c < a.cols.len() {
                        a.z[(i, c)]
                    } else {
                        b.z[(i, c - a.cols.len())]
                    }
                });
                Block { cols, z }
            })
            .collect();
        Self { q, harm }
    }

    /// `e × u` of the interior parts (the boundary values are kept: the
    /// caller's metric knows what the slave part of each kind of field is).
    pub fn cross(&self, cyc: &Cyclic, e: [f64; 3]) -> Self {
        let n = self.ncols();
        let mut parts: Vec<Vec<(usize, Vec<f64>)>> = vec![Vec::new(); n];
        for (h, b) in self.harm.iter().enumerate() {
            for (c, &j) in b.cols.iter().enumerate() {
                let z: Vec<f64> = b.z.col(c).iter().copied().collect();
                parts[j].extend(cyc.cross(e, h, &z));
            }
        }
        // Merge parts of the same harmonic.
        let parts = parts
            .into_iter()
            .map(|mut list| {
                list.sort_by_key(|(h, _)| *h);
                let mut merged: Vec<(usize, Vec<f64>)> = Vec::new();
                for (h, v) in list {
                    match merged.last_mut() {
                        Some((hh, acc)) if *hh == h => {
                            for (a, x) in acc.iter_mut().zip(&v) {
                                *a += x;
                            }
                        }
                        _ => merged.push((h, v)),
                    }
                }
                merged
            })
            .collect();
        Self::from_parts(cyc, self.q.clone(), parts)
    }

    /// Interior values at the system DOFs `dofs` (`dofs.len() × n`).
    pub fn values_at(&self, cyc: &Cyclic, dofs: &[usize]) -> Mat<f64> {
        let where_of = cyc.slot_of();
        let mut out = Mat::<f64>::zeros(dofs.len(), self.ncols());
        for (h, b) in self.harm.iter().enumerate() {
            for (c, &j) in b.cols.iter().enumerate() {
                let z = b.z.col(c);
                let z = z.try_as_col_major().expect("contiguous column").as_slice();
                for (i, &d) in dofs.iter().enumerate() {
                    out[(i, j)] += cyc.value_at(h, z, &where_of, d);
                }
            }
        }
        out
    }

    /// Interior values (cyclic system DOF order), `ni × n`.
    pub fn interior_values(&self, cyc: &Cyclic, ni: usize) -> Mat<f64> {
        let n = self.ncols();
        let mut out = Mat::<f64>::zeros(ni, n);
        let mut col = vec![0.0; ni];
        let mut owner: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
        for (h, b) in self.harm.iter().enumerate() {
            for (c, &j) in b.cols.iter().enumerate() {
                owner[j].push((h, c));
            }
        }
        for (j, parts) in owner.iter().enumerate() {
            col.iter_mut().for_each(|x| *x = 0.0);
            for &(h, c) in parts {
                let z = self.harm[h].z.col(c);
                let z = z.try_as_col_major().expect("contiguous column").as_slice();
                cyc.expand_add(h, z, &mut col);
            }
            for (i, &x) in col.iter().enumerate() {
                out[(i, j)] = x;
            }
        }
        out
    }
}

/// The harmonic parts of interior vectors given by their values
/// (`ni × n`): coefficients `ǧ_h / c_h` (`dual = false`) or the dual
/// transforms `ǧ_h` themselves (`dual = true`).
pub(crate) fn transform(
    cyc: &Cyclic,
    values: MatRef<'_, f64>,
    dual: bool,
) -> Vec<Vec<(usize, Vec<f64>)>> {
    use rayon::prelude::*;
    (0..values.ncols())
        .into_par_iter()
        .map(|j| {
            let col: Vec<f64> = values.col(j).iter().copied().collect();
            cyc.dual(&col)
                .into_iter()
                .enumerate()
                .map(|(h, mut v)| {
                    if !dual {
                        let w = 1.0 / cyc.harmonic_weight(h);
                        for x in v.iter_mut() {
                            *x *= w;
                        }
                    }
                    (h, v)
                })
                .collect()
        })
        .collect()
}

/// Per harmonic, the `harmonic_dim(h) × n` matrix of the dual transforms
/// of the columns of `values`.
pub(crate) fn dual_blocks(cyc: &Cyclic, values: MatRef<'_, f64>) -> Vec<Mat<f64>> {
    let parts = transform(cyc, values, true);
    (0..cyc.harmonic_count())
        .map(|h| Mat::from_fn(cyc.harmonic_dim(h), values.ncols(), |i, j| parts[j][h].1[i]))
        .collect()
}

/// The harmonic blocks of K or M, h = 0 … N/2.
pub(crate) fn harmonic_blocks(cyc: &Cyclic, op: Operator) -> Vec<SparseColMat<usize, f64>> {
    use rayon::prelude::*;
    (0..cyc.harmonic_count())
        .into_par_iter()
        .map(|h| cyc.harmonic_block(op, h))
        .collect()
}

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

/// Interior static solves `K_II X = F` for loads given by their dual
/// transforms per harmonic (`harmonic_dim(h) × n`); harmonics whose load
/// is below `1e-14` of the largest are not solved (not excited).
pub(crate) fn solve_loads(
    cyc: &Cyclic,
    st: &CyclicStatic<'_>,
    nb: usize,
    loads: &[Mat<f64>],
) -> Result<Fields, clonk_fem::cyclic::CyclicStaticError> {
    let n = loads.first().map(|m| m.ncols()).unwrap_or(0);
    let peak = loads
        .iter()
        .map(|m| max_abs(m.as_ref()))
        .fold(0.0f64, f64::max);
    let mut parts: Vec<Vec<(usize, Vec<f64>)>> = vec![Vec::new(); n];
    for (h, f) in loads.iter().enumerate() {
        if max_abs(f.as_ref()) <= 1e-14 * peak || peak == 0.0 {
            continue;
        }
        let z = st.solve_coefficients(h, f.as_ref())?;
        for (j, part) in parts.iter_mut().enumerate() {
            part.push((h, z.col(j).iter().copied().collect()));
        }
    }
    Ok(Fields::from_parts(cyc, Mat::zeros(nb, n), parts))
}

/// The residual inertia vectors of [`crate::reduce`] in harmonic form:
/// `X = K_II⁻¹(M_II Φ_IC + M_IB)`, made `M_II`-orthogonal to the kept
/// normal modes (twice) and orthonormalised among themselves, directions
/// with a Gram eigenvalue below `1e-10` of the largest dropped — the same
/// steps as the sparse path.
pub(crate) fn residual_inertia_vectors(
    cyc: &Cyclic,
    st: &CyclicStatic<'_>,
    m_red: &Metric<'_>,
    constraint: &Fields,
    normal: &Fields,
) -> Result<Fields, String> {
    let nb = constraint.q.nrows();
    // M_r Ψ_C restricted to the interior = M_II Φ_IC + M_IB.
    let loads = m_red.apply(constraint, 0);
    let mut x = solve_loads(cyc, st, nb, &loads).map_err(|e| e.to_string())?;
    let gram_llt = if normal.ncols() > 0 {
        Some(
            crate::reduce::symmetrise(&m_red.form(normal, 0, normal, 0))
                .llt(Side::Lower)
                .map_err(|e| {
                    format!("the Gram matrix of the fixed-interface modes is not positive definite ({e:?})")
                })?,
        )
    } else {
        None
    };
    let project_out = |x: &Fields| -> Fields {
        if normal.ncols() == 0 {
            return x.clone();
        }
        let c = m_red.form(normal, 0, x, 0);
        let coef = match &gram_llt {
            Some(l) => l.solve(&c),
            None => c,
        };
        // [Φ_IN X] · [−coef; I]
        let (nn, nx) = (normal.ncols(), x.ncols());
        let comb = Mat::from_fn(nn + nx, nx, |i, j| {
            if i < nn {
                -coef[(i, j)]
            } else if i - nn == j {
                1.0
            } else {
                0.0
            }
        });
        normal.hcat(x).combine_exact(cyc, comb.as_ref())
    };
    x = project_out(&x);
    x = project_out(&x);
    let gram = crate::reduce::symmetrise(&m_red.form(&x, 0, &x, 0));
    let t = crate::reduce::whitening(&gram).map_err(|e| format!("residual vectors: {e}"))?;
    let out = x.combine_exact(cyc, t.as_ref());
    Ok(project_out(&out))
}

/// Everything the invariants need about the component outside the cyclic
/// interior.
pub(crate) struct Layout<'a> {
    /// Full mass matrix (6 DOF per node, both triangles).
    pub m_full: &'a SparseColMat<usize, f64>,
    /// RBE2 transformation, full × reduced.
    pub t: &'a SparseColMat<usize, f64>,
    /// Reduced index of each boundary DOF.
    pub bdofs: &'a [usize],
    /// Full index of each interior DOF, in the cyclic system's order.
    pub interior_full: &'a [usize],
    pub nodes: &'a [[f64; 3]],
}

/// The nine inertia invariants of the fields `modes` (the final elastic
/// modes), as [`crate::reduce`]'s sparse path defines them, through the
/// harmonics. `rigid_q` holds the boundary values of the six rigid
/// fields (translations, rotations about the frame origin).
pub(crate) fn invariants(
    cyc: &Cyclic,
    m_blocks: &[SparseColMat<usize, f64>],
    lay: &Layout<'_>,
    rigid_q: MatRef<'_, f64>,
    modes: &Fields,
    second_order: bool,
) -> crate::Invariants {
    let nb = lay.bdofs.len();
    let nfull = lay.m_full.nrows();
    let ni = lay.interior_full.len();
    // F_0 = T restricted to the boundary columns (masters and their ring
    // slaves), and F_a = e_a × F_0 node by node; the rows they touch.
    let tm = lay.t.as_ref();
    let mut rows: Vec<usize> = Vec::new();
    for &c in lay.bdofs {
        rows.extend(tm.row_idx_of_col_raw(c).iter().copied());
    }
    // Whole nodes (a cross product mixes the three components); F_k is
    // stored on these support rows only.
    let mut nodes_touched: Vec<usize> = rows.iter().map(|r| r / 6).collect();
    nodes_touched.sort_unstable();
    nodes_touched.dedup();
    let support: Vec<usize> = nodes_touched
        .iter()
        .flat_map(|&p| (0..6).map(move |c| 6 * p + c))
        .collect();
    let mut at = vec![usize::MAX; nfull];
    for (i, &d) in support.iter().enumerate() {
        at[d] = i;
    }
    let ns = support.len();
    let mut f0 = Mat::<f64>::zeros(ns, nb);
    for (i, &c) in lay.bdofs.iter().enumerate() {
        for (&r, &v) in tm.row_idx_of_col_raw(c).iter().zip(tm.val_of_col(c)) {
            f0[(at[r], i)] = v;
        }
    }
    let mut f = vec![f0];
    for a in 0..3 {
        let mut fa = Mat::<f64>::zeros(ns, nb);
        crate::reduce::cross_field(a, f[0].as_ref(), &mut fa, 0);
        f.push(fa);
    }
    // P_k = M F_k from the support columns of M: its interior rows (the
    // dual coupling) and its support rows (the boundary block).
    let mf = lay.m_full.as_ref();
    let mut interior_at = vec![usize::MAX; nfull];
    for (i, &d) in lay.interior_full.iter().enumerate() {
        interior_at[d] = i;
    }
    let products: Vec<(Mat<f64>, Mat<f64>)> = f
        .iter()
        .map(|fk| {
            let mut p_int = Mat::<f64>::zeros(ni, nb);
            let mut p_sup = Mat::<f64>::zeros(ns, nb);
            for (si, &r) in support.iter().enumerate() {
                for (&i, &v) in mf.row_idx_of_col_raw(r).iter().zip(mf.val_of_col(r)) {
                    if interior_at[i] != usize::MAX {
                        for j in 0..nb {
                            p_int[(interior_at[i], j)] += v * fk[(si, j)];
                        }
                    } else if at[i] != usize::MAX {
                        for j in 0..nb {
                            p_sup[(at[i], j)] += v * fk[(si, j)];
                        }
                    }
                }
            }
            (p_int, p_sup)
        })
        .collect();
    let duals: Vec<Vec<Mat<f64>>> = products
        .iter()
        .map(|(p_int, _)| dual_blocks(cyc, p_int.as_ref()))
        .collect();
    let s: Vec<Vec<Mat<f64>>> = (0..4)
        .map(|a| (0..4).map(|b| f[a].transpose() * &products[b].1).collect())
        .collect();
    let metric = Metric::new(cyc, m_blocks, duals, s);

    // The six rigid fields.
    let vals = Mat::from_fn(ni, 6, |i, j| {
        let d = lay.interior_full[i];
        let (node, c) = (d / 6, d % 6);
        let x = lay.nodes[node];
        let a = j % 3;
        if j < 3 {
            f64::from(u8::from(c == a))
        } else if c >= 3 {
            f64::from(u8::from(c - 3 == a))
        } else {
            let mut e = [0.0; 3];
            e[a] = 1.0;
            crate::cross(e, x)[c]
        }
    });
    let rigid = Fields::from_parts(
        cyc,
        rigid_q.to_owned(),
        transform(cyc, vals.as_ref(), false),
    );

    let nq = modes.ncols();
    let rr = metric.form(&rigid, 0, &rigid, 0);
    let mass = (rr[(0, 0)] + rr[(1, 1)] + rr[(2, 2)]) / 3.0;
    let first_moment = [
        0.5 * (rr[(1, 5)] - rr[(2, 4)]),
        0.5 * (rr[(2, 3)] - rr[(0, 5)]),
        0.5 * (rr[(0, 4)] - rr[(1, 3)]),
    ];
    let mut inertia = [[0.0; 3]; 3];
    for (a, row) in inertia.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = 0.5 * (rr[(3 + a, 3 + b)] + rr[(3 + b, 3 + a)]);
        }
    }
    let a_modes = metric.prepare(modes);
    let rp = metric.form_prepared(&rigid, 0, modes, 0, &a_modes);
    let mut i3 = vec![0.0; 3 * nq];
    let mut i4 = vec![0.0; 3 * nq];
    for a in 0..3 {
        for j in 0..nq {
            i3[a * nq + j] = rp[(a, j)];
            i4[a * nq + j] = rp[(3 + a, j)];
        }
    }
    let g6 = metric.form_prepared(modes, 0, modes, 0, &a_modes);
    let i6: Vec<f64> = (0..nq * nq).map(|t| g6[(t / nq, t % nq)]).collect();
    let unit = |a: usize| {
        let mut e = [0.0; 3];
        e[a] = 1.0;
        e
    };
    let crossed: Vec<Fields> = (0..3).map(|a| modes.cross(cyc, unit(a))).collect();
    let mut i5 = vec![0.0; 3 * nq * nq];
    for (a, ca) in crossed.iter().enumerate() {
        let g5 = metric.form_prepared(ca, 1 + a, modes, 0, &a_modes);
        for j in 0..nq {
            for k in 0..nq {
                i5[(3 * j + a) * nq + k] = g5[(j, k)];
            }
        }
    }
    let a_crossed: Vec<Vec<Mat<f64>>> = if second_order {
        crossed.iter().map(|c| metric.prepare(c)).collect()
    } else {
        Vec::new()
    };
    let mut i8 = vec![0.0; 3 * nq * 3];
    for (b, cb) in crossed.iter().enumerate() {
        let g8 = match a_crossed.get(b) {
            Some(ac) => metric.form_prepared(&rigid, 0, cb, 1 + b, ac),
            None => metric.form(&rigid, 0, cb, 1 + b),
        };
        for j in 0..nq {
            for a in 0..3 {
                i8[(3 * j + a) * 3 + b] = -g8[(3 + a, j)];
            }
        }
    }
    let mut i9 = Vec::new();
    if second_order {
        let n3 = 3 * nq;
        i9 = vec![0.0; n3 * n3];
        for a in 0..3 {
            for b in a..3 {
                let g = metric.form_prepared(&crossed[a], 1 + a, &crossed[b], 1 + b, &a_crossed[b]);
                for j in 0..nq {
                    for k in 0..nq {
                        i9[(3 * j + a) * n3 + 3 * k + b] = g[(j, k)];
                        if a != b {
                            i9[(3 * k + b) * n3 + 3 * j + a] = g[(j, k)];
                        }
                    }
                }
            }
        }
        // Symmetrise as the sparse path does.
        for x in 0..n3 {
            for y in x + 1..n3 {
                let v = 0.5 * (i9[x * n3 + y] + i9[y * n3 + x]);
                i9[x * n3 + y] = v;
                i9[y * n3 + x] = v;
            }
        }
    }
    crate::Invariants {
        mass,
        first_moment,
        inertia,
        i3,
        i4,
        i5,
        i6,
        i8,
        i9,
    }
}
