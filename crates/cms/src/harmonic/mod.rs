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
//!
//! Submodules: [`metric`] (the form), [`solve`] (static solves and the
//! residual inertia vectors), [`invariants`] (the nine invariants through
//! the harmonics). This module holds the fields and the transforms.

mod invariants;
mod metric;
mod solve;

pub(crate) use invariants::{invariants, FullSpaceLayout};
pub(crate) use metric::Metric;
pub(crate) use solve::{residual_inertia_vectors, solve_loads};

use clonk_fem::cyclic::{Cyclic, Operator};
use faer::sparse::SparseColMat;
use faer::{Mat, MatRef};
use nalgebra::Vector3;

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
    pub fn cross(&self, cyc: &Cyclic, e: &Vector3<f64>) -> Self {
        // clonk_fem's cyclic API speaks `[f64; 3]`.
        let e: [f64; 3] = (*e).into();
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

/// What [`transform`] returns per harmonic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Transform {
    /// The harmonic coefficients `ǧ_h / c_h` (a field's interior part).
    Coefficients,
    /// The dual transforms `ǧ_h` themselves (a load's, for the forms).
    Dual,
}

/// The harmonic parts of interior vectors given by their values
/// (`ni × n`), as coefficients or as dual transforms ([`Transform`]).
pub(crate) fn transform(
    cyc: &Cyclic,
    values: MatRef<'_, f64>,
    kind: Transform,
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
                    if kind == Transform::Coefficients {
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
    let parts = transform(cyc, values, Transform::Dual);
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
