//! Finding the rotational symmetry: orbits of nodes from the geometry,
//! the circulant read from the sector-0 columns of K and M, and the check
//! of that circulant against the matrices themselves.

use std::collections::HashMap;
use std::f64::consts::PI;

use faer::sparse::SparseColMatRef;
use nalgebra::{Matrix3, Vector3};

use super::blocks::{BlockPattern, Term};
use super::{Cyclic, NotCyclic};
use crate::classify::{Cylinder, Frame};
use crate::eigen::csc_matvec_into;
use crate::rng::SplitMix;
use crate::Dof;

/// The rotation by `phi` about the unit `axis` (Rodrigues).
fn rotation(axis: Vector3<f64>, phi: f64) -> Matrix3<f64> {
    let (s, c) = phi.sin_cos();
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let t = 1.0 - c;
    Matrix3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

/// Largest relative difference, over the orbits of an `nsec`-fold
/// rotation, between the Frobenius norms of the nodes' 6×6 diagonal blocks
/// of `k` (a rotation-invariant of each node).
fn diagonal_block_mismatch(
    k: SparseColMatRef<'_, usize, f64>,
    rings: &[Vec<(f64, f64, f64, usize)>],
    node_dofs: &HashMap<usize, [usize; 6]>,
    nsec: usize,
) -> f64 {
    let norm = |node: usize| -> f64 {
        let dofs = &node_dofs[&node];
        let mut s = 0.0;
        for &c in dofs {
            for (r, &v) in k.row_idx_of_col(c).zip(k.val_of_col(c)) {
                if dofs.contains(&r) {
                    s += v * v;
                }
            }
        }
        s.sqrt()
    };
    let mut worst: f64 = 0.0;
    for ring in rings {
        let p = ring.len() / nsec;
        for t in 0..p {
            let n0 = norm(ring[t].3);
            for kk in 1..nsec {
                let n1 = norm(ring[t + p * kk].3);
                worst = worst.max((n1 - n0).abs() / n0.max(n1).max(f64::MIN_POSITIVE));
            }
        }
    }
    worst
}

/// Relative precision of the coordinates as written: half a unit in the
/// last of the most significant digits any coordinate needs (the shortest
/// decimal that gives back its double). A generated or 17-digit mesh gives
/// ~1e-16; one written with 8 significant digits (NASTRAN small field,
/// gmsh's `%g`) 5e-8, so its symmetry holds only to that precision.
pub(crate) fn coordinate_precision(points: &[[f64; 3]]) -> f64 {
    let mut digits = 1;
    for v in points.iter().flatten() {
        if *v == 0.0 || !v.is_finite() {
            continue;
        }
        let s = format!("{:e}", v.abs());
        let mantissa = s.split('e').next().unwrap_or("");
        digits = digits.max(mantissa.bytes().filter(u8::is_ascii_digit).count());
        if digits >= 17 {
            break;
        }
    }
    0.5 * 10f64.powi(1 - digits as i32)
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

impl Cyclic {
    /// Find the rotational symmetry of the system `K, M` whose DOFs are
    /// `dofs` (node and component, global axes) on `nodes`.
    pub fn detect(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        dofs: &[Dof],
        nodes: &[[f64; 3]],
    ) -> Result<Self, NotCyclic> {
        // Nodes and their six DOFs.
        let mut node_dofs: HashMap<usize, [usize; 6]> = HashMap::new();
        for (i, d) in dofs.iter().enumerate() {
            node_dofs.entry(d.node).or_insert([usize::MAX; 6])[d.component as usize] = i;
        }
        let mut node_list: Vec<usize> = node_dofs.keys().copied().collect();
        node_list.sort_unstable();
        for &n in &node_list {
            let c = node_dofs[&n].iter().filter(|&&i| i != usize::MAX).count();
            if c != 6 {
                return Err(NotCyclic::PartialNode { node: n, count: c });
            }
        }
        let points: Vec<[f64; 3]> = node_list.iter().map(|&n| nodes[n]).collect();
        let axis = Cylinder::fit(&points).ok_or(NotCyclic::NoAxis)?;
        let Frame { o, a, e1, e2 } = Frame::new(&axis).map_err(|_| NotCyclic::NoAxis)?;
        // Cylindrical coordinates (z, r, θ).
        let mut cyl: Vec<(f64, f64, f64, usize)> = Vec::with_capacity(points.len());
        let mut size: f64 = 0.0;
        for (p, &n) in points.iter().zip(&node_list) {
            let rel = Vector3::from(*p) - o;
            let z = rel.dot(&a);
            let (x, y) = (rel.dot(&e1), rel.dot(&e2));
            let r = x.hypot(y);
            size = size.max(z.abs()).max(r);
            cyl.push((z, r, y.atan2(x).rem_euclid(2.0 * PI), n));
        }
        // Tolerances: the fixed ones of an exactly periodic mesh, widened to
        // the precision the coordinates were written with (an absolute
        // error of up to `noise` on every coordinate).
        let cmax = points.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let noise = 10.0 * coordinate_precision(&points) * cmax;
        let tol = (1e-7 * size).max(4.0 * noise).max(f64::MIN_POSITIVE);
        // K and M of a mesh whose nodes are off by `noise` are periodic to
        // about noise / (element size) (2e-8 measured for 8 digits on the
        // 16 × 8 test tube, where 100 · noise / size is 5e-5).
        let matrix_tol = 1e-9f64.max(100.0 * noise / size.max(f64::MIN_POSITIVE));
        if cyl.iter().any(|c| c.1 <= tol * 10.0) {
            return Err(NotCyclic::NodeOnAxis);
        }
        // Rings: equal z, then equal r.
        cyl.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
        let mut by_z: Vec<Vec<(f64, f64, f64, usize)>> = Vec::new();
        for c in cyl {
            match by_z.last_mut() {
                Some(g) if (c.0 - g[0].0).abs() <= tol => g.push(c),
                _ => by_z.push(vec![c]),
            }
        }
        let mut rings: Vec<Vec<(f64, f64, f64, usize)>> = Vec::new();
        for mut g in by_z {
            g.sort_by(|p, q| p.1.total_cmp(&q.1));
            let mut cur: Vec<(f64, f64, f64, usize)> = Vec::new();
            for c in g {
                if let Some(last) = cur.last() {
                    if (c.1 - last.1).abs() > tol {
                        rings.push(std::mem::take(&mut cur));
                    }
                }
                cur.push(c);
            }
            rings.push(cur);
        }
        let mut order = 0;
        for ring in &mut rings {
            ring.sort_by(|p, q| p.2.total_cmp(&q.2));
            let c = ring.len();
            let step = 2.0 * PI / c as f64;
            let th0 = ring[0].2;
            let worst = ring
                .iter()
                .enumerate()
                .map(|(j, p)| {
                    let d = (p.2 - th0 - step * j as f64).rem_euclid(2.0 * PI);
                    d.min(2.0 * PI - d)
                })
                .fold(0.0, f64::max);
            if worst > 1e-6f64.max(4.0 * noise / ring[0].1) {
                return Err(NotCyclic::Uneven {
                    z: ring[0].0,
                    r: ring[0].1,
                    count: c,
                    worst,
                });
            }
            order = gcd(order, c);
        }
        if order < 3 {
            return Err(NotCyclic::Order(order));
        }
        // The largest rotation order the node pattern allows may be more
        // than the structure has: the rings of a 9-node mesh alternate
        // corner and mid-edge nodes, so a turn by one node spacing maps the
        // nodes, not the elements. Divisors of the node order are tried from
        // the largest down; the matrices decide.
        let mut last = NotCyclic::Order(order);
        for nsec in (3..=order).rev().filter(|d| order % d == 0) {
            // A cheap necessary condition first: the Frobenius norm of each
            // node's 6×6 diagonal block of K is invariant under the
            // rotation, so it must repeat from sector to sector.
            let worst = diagonal_block_mismatch(k, &rings, &node_dofs, nsec);
            if worst.is_nan() || worst > matrix_tol {
                last = NotCyclic::Matrix {
                    matrix: "K",
                    mismatch: worst,
                };
                continue;
            }
            match Self::with_order(k, m, &rings, &node_dofs, nsec, o, a, matrix_tol) {
                Ok(c) => return Ok(c),
                Err(e @ NotCyclic::Matrix { .. }) => last = e,
                Err(e) => return Err(e),
            }
        }
        Err(last)
    }

    /// The cyclic system of `nsec` sectors on the given rings, checked
    /// against `K` and `M`.
    #[allow(clippy::too_many_arguments)]
    fn with_order(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        rings: &[Vec<(f64, f64, f64, usize)>],
        node_dofs: &HashMap<usize, [usize; 6]>,
        nsec: usize,
        o: Vector3<f64>,
        a: Vector3<f64>,
        matrix_tol: f64,
    ) -> Result<Self, NotCyclic> {
        // Orbits: in a ring of c = p·N nodes, orbit t holds nodes t + p·k.
        let mut dof_of = Vec::new();
        let mut slots = 0;
        for ring in rings {
            let p = ring.len() / nsec;
            for t in 0..p {
                let orbit: Vec<&[usize; 6]> = (0..nsec)
                    .map(|kk| &node_dofs[&ring[t + p * kk].3])
                    .collect();
                for c in 0..6 {
                    dof_of.extend(orbit.iter().map(|dofs| dofs[c]));
                    slots += 1;
                }
            }
        }
        let rot: Vec<Matrix3<f64>> = (0..nsec)
            .map(|kk| rotation(a, 2.0 * PI * kk as f64 / nsec as f64))
            .collect();
        let mut cyc = Cyclic {
            sectors: nsec,
            slots,
            dof_of,
            rot,
            k_terms: Vec::new(),
            m_terms: Vec::new(),
            k_pattern: Default::default(),
            m_pattern: Default::default(),
            axis: Cylinder { origin: o, axis: a },
            mismatch: 0.0,
        };
        cyc.k_terms = cyc.terms(k);
        cyc.m_terms = cyc.terms(m);
        // A mesh periodic only to the precision of its coordinates: the
        // circulant read from sector 0 alone is off by that much, which
        // the low (bending) modes feel magnified by ‖K‖ / λ. The average
        // over all sectors is the nearest circulant, whose eigenvalues
        // differ from those of K only to second order.
        if cyc.check(k, &cyc.k_terms).max(cyc.check(m, &cyc.m_terms)) > 1e-9 {
            cyc.k_terms = cyc.terms_averaged(k);
            cyc.m_terms = cyc.terms_averaged(m);
        }
        for (name, mat, terms) in [("K", k, &cyc.k_terms), ("M", m, &cyc.m_terms)] {
            let mismatch = cyc.check(mat, terms);
            cyc.mismatch = cyc.mismatch.max(mismatch);
            if mismatch.is_nan() || mismatch > matrix_tol {
                return Err(NotCyclic::Matrix {
                    matrix: name,
                    mismatch,
                });
            }
        }
        let ns = cyc.slots;
        cyc.k_pattern = [
            BlockPattern::new(ns, &cyc.k_terms, true),
            BlockPattern::new(ns, &cyc.k_terms, false),
        ];
        // K and M of one assembly read the same entries, so their terms
        // usually share (row, col, d) and hence the block patterns.
        let same = cyc.k_terms.len() == cyc.m_terms.len()
            && cyc
                .k_terms
                .iter()
                .zip(&cyc.m_terms)
                .all(|(a, b)| (a.row, a.col, a.d) == (b.row, b.col, b.d));
        cyc.m_pattern = if same {
            cyc.k_pattern.clone()
        } else {
            [
                BlockPattern::new(ns, &cyc.m_terms, true),
                BlockPattern::new(ns, &cyc.m_terms, false),
            ]
        };
        Ok(cyc)
    }

    pub(super) fn where_of(&self) -> Vec<(u32, u32)> {
        let n = self.sectors;
        let mut w = vec![(0u32, 0u32); self.ndof()];
        for (i, &d) in self.dof_of.iter().enumerate() {
            w[d] = ((i / n) as u32, (i % n) as u32);
        }
        w
    }

    /// The circulant blocks `C_{s, s'}(d)` in local axes, read from the
    /// columns of the sector-0 DOFs (A is symmetric).
    fn terms(&self, a: SparseColMatRef<'_, usize, f64>) -> Vec<Term> {
        let n = self.sectors;
        let w = self.where_of();
        let mut acc: HashMap<(u32, u32, u32), f64> = HashMap::new();
        for s in 0..self.slots {
            let col = self.dof_of[s * n];
            for (&i, &v) in a.row_idx_of_col_raw(col).iter().zip(a.val_of_col(col)) {
                let (s2, k2) = w[i];
                let c2 = (s2 % 6) as usize;
                let base = s2 - c2 as u32 + 3 * (c2 as u32 / 3);
                let r = &self.rot[k2 as usize];
                // Entries indexed directly: a strided row view iterator
                // cost 10 % more instructions here.
                let row = c2 % 3;
                for cp in 0..3 {
                    let f = r[(row, cp)];
                    if f != 0.0 {
                        *acc.entry((s as u32, base + cp as u32, k2)).or_insert(0.0) += v * f;
                    }
                }
            }
        }
        let scale = acc.values().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut t: Vec<Term> = acc
            .into_iter()
            .filter(|(_, v)| v.abs() > 1e-15 * scale)
            .map(|((row, col, d), v)| Term { row, col, d, v })
            .collect();
        t.sort_by_key(|t| (t.col, t.row, t.d));
        t
    }

    /// The circulant blocks averaged over the columns of every sector
    /// (both sides rotated to local axes): the nearest block-circulant.
    fn terms_averaged(&self, a: SparseColMatRef<'_, usize, f64>) -> Vec<Term> {
        let n = self.sectors;
        let w = self.where_of();
        let mut acc: HashMap<(u32, u32, u32), f64> = HashMap::new();
        for s in 0..self.slots {
            let c = s % 6;
            let cbase = s - c + 3 * (c / 3);
            for k0 in 0..n {
                let col = self.dof_of[s * n + k0];
                let rc = &self.rot[k0];
                for (&i, &v) in a.row_idx_of_col_raw(col).iter().zip(a.val_of_col(col)) {
                    let (s2, k2) = w[i];
                    let c2 = (s2 % 6) as usize;
                    let base = s2 - c2 as u32 + 3 * (c2 as u32 / 3);
                    let r = &self.rot[k2 as usize];
                    let d = ((k2 as usize + n - k0) % n) as u32;
                    for cq in 0..3 {
                        let g = rc[(c % 3, cq)];
                        if g == 0.0 {
                            continue;
                        }
                        for cp in 0..3 {
                            let f = r[(c2 % 3, cp)];
                            if f != 0.0 {
                                *acc.entry(((cbase + cq) as u32, base + cp as u32, d))
                                    .or_insert(0.0) += v * f * g / n as f64;
                            }
                        }
                    }
                }
            }
        }
        let scale = acc.values().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut t: Vec<Term> = acc
            .into_iter()
            .filter(|(_, v)| v.abs() > 1e-15 * scale)
            .map(|((row, col, d), v)| Term { row, col, d, v })
            .collect();
        t.sort_by_key(|t| (t.col, t.row, t.d));
        t
    }

    /// Local-axis values of a global vector: `out[slot · N + k]`.
    pub(super) fn to_local(&self, x: &[f64]) -> Vec<f64> {
        let n = self.sectors;
        let mut out = vec![0.0; self.ndof()];
        for s0 in (0..self.slots).step_by(3) {
            for k in 0..n {
                let r = &self.rot[k];
                let g = Vector3::from_fn(|j, _| x[self.dof_of[(s0 + j) * n + k]]);
                let l = r.tr_mul(&g);
                for i in 0..3 {
                    out[(s0 + i) * n + k] = l[i];
                }
            }
        }
        out
    }

    /// Global vector from local-axis values.
    fn to_global(&self, loc: &[f64], out: &mut [f64]) {
        let n = self.sectors;
        for s0 in (0..self.slots).step_by(3) {
            for k in 0..n {
                let r = &self.rot[k];
                let l = Vector3::from_fn(|j, _| loc[(s0 + j) * n + k]);
                let g = r * l;
                for i in 0..3 {
                    out[self.dof_of[(s0 + i) * n + k]] = g[i];
                }
            }
        }
    }

    /// ‖A x − A_cyclic x‖ / ‖A x‖ for a pseudo-random x.
    fn check(&self, a: SparseColMatRef<'_, usize, f64>, terms: &[Term]) -> f64 {
        let n = self.sectors;
        let mut rng = SplitMix(0xC1C1_1C5E);
        let x: Vec<f64> = (0..self.ndof()).map(|_| rng.next_signed()).collect();
        let mut y = vec![0.0; self.ndof()];
        csc_matvec_into(a, &x, &mut y);
        let xl = self.to_local(&x);
        let mut yl = vec![0.0; self.ndof()];
        for t in terms {
            let (r, c, d) = (t.row as usize, t.col as usize, t.d as usize);
            for k in 0..n {
                yl[r * n + k] += t.v * xl[c * n + (k + d) % n];
            }
        }
        let mut y2 = vec![0.0; self.ndof()];
        self.to_global(&yl, &mut y2);
        let num: f64 = y.iter().zip(&y2).map(|(a, b)| (a - b).powi(2)).sum();
        let den: f64 = y.iter().map(|a| a * a).sum();
        (num / den.max(f64::MIN_POSITIVE)).sqrt()
    }
}
