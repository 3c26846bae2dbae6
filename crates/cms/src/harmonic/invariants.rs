//! The nine inertia invariants through the harmonics.
//!
//! The form is the *full* mass matrix. A field's ring-slave part is a
//! linear map of its boundary values, `F_0 q` (plain fields) or
//! `F_a q = e_a × (F_0 q)` (the cross fields `e_a × φ`), so the coupling
//! blocks of the form are built once per kind of field from the few
//! columns of the ring nodes ([`full_mass_metric`]).

use clonk_fem::cyclic::Cyclic;
use faer::sparse::SparseColMat;
use faer::{Mat, MatRef};
use nalgebra::Vector3;

use super::{dual_blocks, transform, Fields, Metric, Transform};
use crate::invariants::{rigid_mass_properties, Invariants};
use crate::nodal::{cross_field, rigid_motion_component};

/// Kind of a plain field in the [`Metric`] of [`full_mass_metric`].
const PLAIN: usize = 0;

/// Kind of the cross fields `e_a × u` in that metric.
fn crossed(a: usize) -> usize {
    1 + a
}

/// Everything the invariants need about the component outside the cyclic
/// interior.
pub(crate) struct FullSpaceLayout<'a> {
    /// Full mass matrix (6 DOF per node, both triangles).
    pub m_full: &'a SparseColMat<usize, f64>,
    /// RBE2 transformation, full × reduced.
    pub t: &'a SparseColMat<usize, f64>,
    /// Reduced index of each boundary DOF.
    pub bdofs: &'a [usize],
    /// Full index of each interior DOF, in the cyclic system's order.
    pub interior_full: &'a [usize],
    /// Node positions of the mesh (m).
    pub nodes: &'a [[f64; 3]],
}

/// The nine inertia invariants of the fields `modes` (the final elastic
/// modes), as the general path defines them ([`crate::invariants`]),
/// through the harmonics. `rigid_q` holds the boundary values of the six
/// rigid fields (translations, rotations about the frame origin).
pub(crate) fn invariants(
    cyc: &Cyclic,
    m_blocks: &[SparseColMat<usize, f64>],
    lay: &FullSpaceLayout<'_>,
    rigid_q: MatRef<'_, f64>,
    modes: &Fields,
    second_order: bool,
) -> Invariants {
    let metric = full_mass_metric(cyc, m_blocks, lay);
    let rigid = rigid_fields(cyc, lay, rigid_q);

    let nq = modes.ncols();
    let rr = metric.form(&rigid, PLAIN, &rigid, PLAIN);
    let (mass, first_moment, inertia) = rigid_mass_properties(&rr);
    let a_modes = metric.prepare(modes);
    let rp = metric.form_prepared(&rigid, PLAIN, modes, PLAIN, &a_modes);
    let mut i3 = vec![0.0; 3 * nq];
    let mut i4 = vec![0.0; 3 * nq];
    for a in 0..3 {
        for j in 0..nq {
            i3[a * nq + j] = rp[(a, j)];
            i4[a * nq + j] = rp[(3 + a, j)];
        }
    }
    let g6 = metric.form_prepared(modes, PLAIN, modes, PLAIN, &a_modes);
    let i6: Vec<f64> = (0..nq * nq).map(|t| g6[(t / nq, t % nq)]).collect();
    let cross_fields: Vec<Fields> = (0..3)
        .map(|a| modes.cross(cyc, &Vector3::ith(a, 1.0)))
        .collect();
    let mut i5 = vec![0.0; 3 * nq * nq];
    for (a, ca) in cross_fields.iter().enumerate() {
        let g5 = metric.form_prepared(ca, crossed(a), modes, PLAIN, &a_modes);
        for j in 0..nq {
            for k in 0..nq {
                i5[(3 * j + a) * nq + k] = g5[(j, k)];
            }
        }
    }
    // The prepared cross fields serve I8 and I9; without I9 they are not
    // worth forming for I8 alone.
    let a_crossed: Vec<Vec<Mat<f64>>> = if second_order {
        cross_fields.iter().map(|c| metric.prepare(c)).collect()
    } else {
        Vec::new()
    };
    let mut i8 = vec![0.0; 3 * nq * 3];
    for (b, cb) in cross_fields.iter().enumerate() {
        let g8 = match a_crossed.get(b) {
            Some(ac) => metric.form_prepared(&rigid, PLAIN, cb, crossed(b), ac),
            None => metric.form(&rigid, PLAIN, cb, crossed(b)),
        };
        for j in 0..nq {
            for a in 0..3 {
                i8[(3 * j + a) * 3 + b] = -g8[(3 + a, j)];
            }
        }
    }
    let i9 = if second_order {
        second_order_invariant(&metric, &cross_fields, &a_crossed)
    } else {
        Vec::new()
    };
    Invariants {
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

/// I9 from the three cross fields `e_a × φ` and their prepared products,
/// block `(j, k)` entry `(a, b)` = `(e_a × φ_j)ᵀ M (e_b × φ_k)`, made
/// symmetric as the general path does.
fn second_order_invariant(
    metric: &Metric<'_>,
    cross_fields: &[Fields],
    a_crossed: &[Vec<Mat<f64>>],
) -> Vec<f64> {
    let nq = cross_fields[0].ncols();
    let n3 = 3 * nq;
    let mut i9 = vec![0.0; n3 * n3];
    for a in 0..3 {
        for b in a..3 {
            let g = metric.form_prepared(
                &cross_fields[a],
                crossed(a),
                &cross_fields[b],
                crossed(b),
                &a_crossed[b],
            );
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
    for x in 0..n3 {
        for y in x + 1..n3 {
            let v = 0.5 * (i9[x * n3 + y] + i9[y * n3 + x]);
            i9[x * n3 + y] = v;
            i9[y * n3 + x] = v;
        }
    }
    i9
}

/// The full mass matrix as a [`Metric`] on fields of four kinds: plain
/// ([`PLAIN`]) and `e_a ×` ([`crossed`]`(a)`).
///
/// `F_0` is T restricted to the boundary columns (masters and their ring
/// slaves), `F_a = e_a × F_0` node by node; `P_k = M F_k` from the support
/// columns of M gives the dual coupling (its interior rows) and the
/// boundary block `S_ab = F_aᵀ P_b` (its support rows).
fn full_mass_metric<'a>(
    cyc: &'a Cyclic,
    m_blocks: &'a [SparseColMat<usize, f64>],
    lay: &FullSpaceLayout<'_>,
) -> Metric<'a> {
    let nb = lay.bdofs.len();
    let nfull = lay.m_full.nrows();
    let ni = lay.interior_full.len();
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
        cross_field(a, f[0].as_ref(), &mut fa, 0);
        f.push(fa);
    }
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
    Metric::new(cyc, m_blocks, duals, s)
}

/// The six rigid-body motions as fields: boundary values `rigid_q`, the
/// interior part from the node positions.
fn rigid_fields(cyc: &Cyclic, lay: &FullSpaceLayout<'_>, rigid_q: MatRef<'_, f64>) -> Fields {
    let ni = lay.interior_full.len();
    let vals = Mat::from_fn(ni, 6, |i, j| {
        let d = lay.interior_full[i];
        let x = Vector3::from(lay.nodes[d / 6]);
        rigid_motion_component(&x, d % 6, j)
    });
    Fields::from_parts(
        cyc,
        rigid_q.to_owned(),
        transform(cyc, vals.as_ref(), Transform::Coefficients),
    )
}
