//! Rotational (cyclic) symmetry: a structure that maps onto itself when it
//! is turned by 2π/N about an axis — a tube meshed with N elements around,
//! clamped or tied identically at every node of a ring — is solved
//! harmonic by harmonic instead of as one large sparse problem.
//!
//! ```text
//! K, M (reduced DOFs, global axes) ──detect──▶ orbits: node (o, k) = R_k · node (o, 0)
//!   local axes u_loc(o, k) = R_kᵀ u(o, k):  K_loc is block-circulant,
//!   K_loc[(o,k), (o',k')] = C_oo'(k' − k)     (one block row read from K)
//!   harmonic h:  K_h = Σ_d C(d) e^{i 2π h d / N} = A_h + i B_h   (Hermitian)
//!   real form   D_h = [[A_h, −B_h], [B_h, A_h]]  (2·ns, h and N − h together)
//!   K u = λ M u  ⇔  for each h = 0 … N/2:  D_h φ = λ E_h φ
//!   u_loc(s, k) = x(s) cos(2π h k / N) − y(s) sin(2π h k / N),  φ = [x; y]
//! ```
//!
//! The decomposition is exact (it is a change of basis that block-
//! diagonalises a block-circulant matrix), so the spectrum is that of the
//! full problem to the solver's tolerance; each harmonic block has
//! 1/N of the DOFs and a band of a few rings, so a factorisation costs
//! microseconds to milliseconds instead of seconds. The harmonic index h of
//! each mode is its circumferential wavenumber n (h ≤ N/2), which the
//! classification of [`crate::classify`] finds again from the shapes.
//!
//! Detection does not trust the node coordinates alone: after the orbits
//! are found from the geometry, the circulant product is compared with
//! `K x` and `M x` for a pseudo-random `x`, so a mesh whose elements,
//! thickness or constraints break the symmetry falls back to the general
//! solver with the measured mismatch as the reason.

use std::collections::HashMap;
use std::f64::consts::PI;
use std::time::{Duration, Instant};

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Mat, MatRef, Side};
use rayon::prelude::*;

use crate::classify::{Cylinder, Frame};
use crate::rng::SplitMix;
use crate::eigen::{self, csc_matvec_into, EigenError, EigenOptions, EigenStats, Modes, Want};
use crate::shell::{dot, sub};
use crate::Dof;

/// Why a system is not treated as cyclic (the general solver is used).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NotCyclic {
    #[error(
        "node {node} has {count} of its 6 DOFs free; the harmonic split needs all six or none"
    )]
    PartialNode { node: usize, count: usize },
    #[error("the nodes do not define an axis (fewer than three)")]
    NoAxis,
    #[error("a node lies on the axis (a fixed point of the rotation)")]
    NodeOnAxis,
    #[error("ring at z = {z:.6e} m, r = {r:.6e} m: {count} nodes not evenly spaced around (worst {worst:.2e} rad)")]
    Uneven {
        z: f64,
        r: f64,
        count: usize,
        worst: f64,
    },
    #[error("the rings share no rotation order of 3 or more (greatest common divisor {0})")]
    Order(usize),
    #[error("{matrix} is not rotationally periodic: ‖A x − A_cyclic x‖ / ‖A x‖ = {mismatch:.2e}")]
    Matrix { matrix: &'static str, mismatch: f64 },
}

/// One term of the circulant: `C_{row, col}(d)`, slots in local axes.
#[derive(Clone, Copy, Debug)]
struct Term {
    row: u32,
    col: u32,
    d: u32,
    v: f64,
}

/// The sparsity of a harmonic block and, for each entry the block
/// builder emits (in term order: 2 per term for a real block, 8 for the
/// real form of a complex one), its position in the value array.
#[derive(Clone, Debug, Default)]
struct BlockPattern {
    dim: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    pos: Vec<usize>,
}

impl BlockPattern {
    fn new(ns: usize, terms: &[Term], real: bool) -> Self {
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

/// Which matrix of a cyclic system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operator {
    Stiffness,
    Mass,
}

/// A rotationally periodic system in its harmonic form.
#[derive(Debug)]
pub struct Cyclic {
    sectors: usize,
    slots: usize,
    /// System DOF of (slot, sector): `dof_of[slot · N + k]`.
    dof_of: Vec<usize>,
    /// Rotation of sector k (3 × 3, row-major).
    rot: Vec<[[f64; 3]; 3]>,
    k_terms: Vec<Term>,
    m_terms: Vec<Term>,
    /// Sparsity of the harmonic blocks, `[real, complex]`, of K and M.
    k_pattern: [BlockPattern; 2],
    m_pattern: [BlockPattern; 2],
    /// The symmetry axis.
    pub axis: Cylinder,
    /// max relative mismatch of the circulant product against K and M.
    pub mismatch: f64,
}

/// A harmonic's real matrices: `ns × ns` for h = 0 and h = N/2, else
/// the `2ns × 2ns` real form of the Hermitian block.
struct HarmonicPair {
    h: usize,
    k: SparseColMat<usize, f64>,
    m: SparseColMat<usize, f64>,
}

/// Modes of a cyclic system, in the DOF order of the system.
#[derive(Debug)]
pub struct CyclicModes {
    pub modes: Modes,
    /// Harmonic index (circumferential wavenumber) of each mode.
    pub harmonic: Vec<usize>,
    /// Number of sectors N.
    pub sectors: usize,
    /// Time spent forming the harmonic blocks.
    pub blocks_time: Duration,
    /// Time of the Sturm bracket of `Want::First` over all harmonics.
    pub bracket_time: Duration,
    /// Harmonic coefficients of each mode (in its harmonic `harmonic[j]`;
    /// see [`Cyclic::harmonic_block`]), scaled like the full-space mode
    /// (`Φᵀ M Φ = I`).
    pub coefficients: Vec<Vec<f64>>,
}

fn rotation(axis: [f64; 3], phi: f64) -> [[f64; 3]; 3] {
    let (s, c) = phi.sin_cos();
    let [x, y, z] = axis;
    let t = 1.0 - c;
    [
        [c + t * x * x, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, c + t * y * y, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, c + t * z * z],
    ]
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
            let rel = sub(*p, o);
            let z = dot(rel, a);
            let (x, y) = (dot(rel, e1), dot(rel, e2));
            let r = x.hypot(y);
            size = size.max(z.abs()).max(r);
            cyl.push((z, r, y.atan2(x).rem_euclid(2.0 * PI), n));
        }
        let tol = 1e-7 * size.max(f64::MIN_POSITIVE);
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
            if worst > 1e-6 {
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
            if !(worst <= 1e-9) {
                last = NotCyclic::Matrix {
                    matrix: "K",
                    mismatch: worst,
                };
                continue;
            }
            match Self::with_order(k, m, &rings, &node_dofs, nsec, o, a) {
                Ok(c) => return Ok(c),
                Err(e @ NotCyclic::Matrix { .. }) => last = e,
                Err(e) => return Err(e),
            }
        }
        Err(last)
    }

    /// The cyclic system of `nsec` sectors on the given rings, checked
    /// against `K` and `M`.
    fn with_order(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        rings: &[Vec<(f64, f64, f64, usize)>],
        node_dofs: &HashMap<usize, [usize; 6]>,
        nsec: usize,
        o: [f64; 3],
        a: [f64; 3],
    ) -> Result<Self, NotCyclic> {
        // Orbits: in a ring of c = p·N nodes, orbit t holds nodes t + p·k.
        let mut dof_of = Vec::new();
        let mut slots = 0;
        for ring in rings {
            let p = ring.len() / nsec;
            for t in 0..p {
                for c in 0..6 {
                    for kk in 0..nsec {
                        dof_of.push(node_dofs[&ring[t + p * kk].3][c]);
                    }
                    slots += 1;
                }
            }
        }
        let rot: Vec<[[f64; 3]; 3]> = (0..nsec)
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
        for (name, mat, terms) in [("K", k, &cyc.k_terms), ("M", m, &cyc.m_terms)] {
            let mismatch = cyc.check(mat, terms);
            cyc.mismatch = cyc.mismatch.max(mismatch);
            if !(mismatch <= 1e-9) {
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

    /// Number of sectors N.
    pub fn sectors(&self) -> usize {
        self.sectors
    }

    /// DOFs per sector (6 per orbit).
    pub fn slots(&self) -> usize {
        self.slots
    }

    fn ndof(&self) -> usize {
        self.dof_of.len()
    }

    fn where_of(&self) -> Vec<(u32, u32)> {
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
                for cp in 0..3 {
                    let f = r[c2 % 3][cp];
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

    /// Local-axis values of a global vector: `out[slot · N + k]`.
    fn to_local(&self, x: &[f64]) -> Vec<f64> {
        let n = self.sectors;
        let mut out = vec![0.0; self.ndof()];
        for s0 in (0..self.slots).step_by(3) {
            for k in 0..n {
                let r = &self.rot[k];
                let g = [0, 1, 2].map(|j| x[self.dof_of[(s0 + j) * n + k]]);
                for i in 0..3 {
                    out[(s0 + i) * n + k] = r[0][i] * g[0] + r[1][i] * g[1] + r[2][i] * g[2];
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
                let l = [0, 1, 2].map(|j| loc[(s0 + j) * n + k]);
                for i in 0..3 {
                    out[self.dof_of[(s0 + i) * n + k]] =
                        r[i][0] * l[0] + r[i][1] * l[1] + r[i][2] * l[2];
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

    /// Number of harmonics, N/2 + 1 (h = 0 … ⌊N/2⌋).
    pub fn harmonic_count(&self) -> usize {
        self.sectors / 2 + 1
    }

    /// Length of a coefficient vector of harmonic h: `ns` for the real
    /// harmonics (h = 0, N/2), `2 ns` (`[x; y]`) for the others.
    pub fn harmonic_dim(&self, h: usize) -> usize {
        if self.is_real(h) {
            self.slots
        } else {
            2 * self.slots
        }
    }

    /// `c_h` of `uᵀ A v = Σ_h c_h ẑ_uᵀ A_h ẑ_v`: N for the real
    /// harmonics, N/2 for the others.
    pub fn harmonic_weight(&self, h: usize) -> f64 {
        let n = self.sectors as f64;
        if self.is_real(h) {
            n
        } else {
            0.5 * n
        }
    }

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

    /// Dual transform of a vector `g` of the system (a load, or `A v`):
    /// `ǧ_h = [Σ_k g_loc(k) cos(2π h k/N); −Σ_k g_loc(k) sin(2π h k/N)]`
    /// for every harmonic, so that `uᵀ g = Σ_h ẑ_hᵀ ǧ_h` for a field with
    /// coefficients ẑ. The coefficients of a field from its values are
    /// `ǧ_h / c_h`.
    pub fn dual(&self, g: &[f64]) -> Vec<Vec<f64>> {
        let n = self.sectors;
        let ns = self.slots;
        let loc = self.to_local(g);
        // One FFT of length N per slot (forward: X_h = Σ_k x_k e^{−i2πhk/N},
        // so Re X_h = Σ x cos and Im X_h = −Σ x sin).
        let fft = rustfft::FftPlanner::<f64>::new().plan_fft_forward(n);
        let mut buf: Vec<rustfft::num_complex::Complex<f64>> = loc
            .iter()
            .map(|&x| rustfft::num_complex::Complex::new(x, 0.0))
            .collect();
        fft.process(&mut buf);
        (0..self.harmonic_count())
            .map(|h| {
                let real = self.is_real(h);
                let mut v = vec![0.0; self.harmonic_dim(h)];
                for s in 0..ns {
                    let x = buf[s * n + h];
                    v[s] = x.re;
                    if !real {
                        v[ns + s] = x.im;
                    }
                }
                v
            })
            .collect()
    }

    /// Adds the field of harmonic h with coefficients `z` to `out`
    /// (system DOF order).
    pub fn expand_add(&self, h: usize, z: &[f64], out: &mut [f64]) {
        self.expand_scaled_add(h, z, 1.0, out);
    }

    /// The harmonic parts of `e × u` (node by node, on translations and
    /// rotations; e a constant vector in global axes) for the part of u
    /// in harmonic h with coefficients `z`: harmonics h and h ± 1.
    ///
    /// In the axes of sector k, `R_kᵀ(e × R_k u_loc) = (R_kᵀ e) × u_loc`,
    /// and with a unit axis `a`, `p ⟂ a`, `q = a × p`:
    /// `R_kᵀ e = (e·a) a + Re(w e^{i2πk/N})`, `w = (e·p − i e·q)(p + i q)`.
    /// With `Z = x + i y`, `u_loc(k) = Re(Z e^{i2πhk/N})`, so
    /// `e × u` has `(e·a) a × Z` in h, `½ w × Z` in h + 1 and `½ w̄ × Z`
    /// in h − 1 (indices folded into 0 … N/2 with conjugation).
    pub fn cross(&self, e: [f64; 3], h: usize, z: &[f64]) -> Vec<(usize, Vec<f64>)> {
        type C3 = [(f64, f64); 3];
        let ns = self.slots;
        let n = self.sectors as i64;
        let a = self.axis.axis;
        let trial = if a[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let p = crate::shell::cross(a, trial);
        let pl = dot(p, p).sqrt();
        let p = p.map(|v| v / pl);
        let q = crate::shell::cross(a, p);
        let alpha = dot(e, a);
        let (beta, gamma) = (dot(e, p), dot(e, q));
        // w = (β − iγ)(p + iq)
        let w: C3 = [0, 1, 2].map(|i| (beta * p[i] + gamma * q[i], beta * q[i] - gamma * p[i]));
        let wbar: C3 = w.map(|(re, im)| (re, -im));
        let axial: C3 = [0, 1, 2].map(|i| (alpha * a[i], 0.0));
        let ccross = |u: &C3, v: &C3| -> C3 {
            let mul = |x: (f64, f64), y: (f64, f64)| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
            let sub = |x: (f64, f64), y: (f64, f64)| (x.0 - y.0, x.1 - y.1);
            [
                sub(mul(u[1], v[2]), mul(u[2], v[1])),
                sub(mul(u[2], v[0]), mul(u[0], v[2])),
                sub(mul(u[0], v[1]), mul(u[1], v[0])),
            ]
        };
        let real_in = self.is_real(h);
        let mut out: Vec<(usize, Vec<f64>)> = Vec::new();
        for (g, factor, vec) in [
            (h as i64, 1.0, &axial),
            (h as i64 + 1, 0.5, &w),
            (h as i64 - 1, 0.5, &wbar),
        ] {
            if g == h as i64 && alpha == 0.0 {
                continue;
            }
            if g != h as i64 && beta == 0.0 && gamma == 0.0 {
                continue;
            }
            // Fold g into 0 … N/2: Re(Y e^{igφ}) = Re(Ȳ e^{−igφ}).
            let (gf, conj) = if g < 0 {
                (-g, true)
            } else if g > n / 2 {
                (n - g, true)
            } else {
                (g, false)
            };
            let gf = gf as usize;
            let real_out = self.is_real(gf);
            let dim = if real_out { ns } else { 2 * ns };
            let idx = match out.iter().position(|(hh, _)| *hh == gf) {
                Some(i) => i,
                None => {
                    out.push((gf, vec![0.0; dim]));
                    out.len() - 1
                }
            };
            let dst = &mut out[idx].1;
            for s0 in (0..ns).step_by(3) {
                let zz: C3 = [0, 1, 2].map(|i| {
                    let x = z[s0 + i];
                    let y = if real_in { 0.0 } else { z[ns + s0 + i] };
                    (x, y)
                });
                let y = ccross(vec, &zz);
                for i in 0..3 {
                    let (re, im) = y[i];
                    let im = if conj { -im } else { im };
                    dst[s0 + i] += factor * re;
                    if !real_out {
                        dst[ns + s0 + i] += factor * im;
                    }
                }
            }
        }
        out.sort_by_key(|(hh, _)| *hh);
        out
    }

    /// The value at system DOF `dof` of the field of harmonic h with
    /// coefficients `z` (`where_of` is [`Self::slot_of`]).
    pub fn value_at(&self, h: usize, z: &[f64], where_of: &[(usize, usize)], dof: usize) -> f64 {
        let n = self.sectors;
        let ns = self.slots;
        let (s, k) = where_of[dof];
        let s0 = s - s % 3;
        let ang = 2.0 * PI * ((h * k) % n) as f64 / n as f64;
        let (sn, cs) = ang.sin_cos();
        let real = self.is_real(h);
        let r = &self.rot[k];
        let c = s % 3;
        (0..3)
            .map(|i| {
                let l = if real {
                    z[s0 + i] * cs
                } else {
                    z[s0 + i] * cs - z[ns + s0 + i] * sn
                };
                r[c][i] * l
            })
            .sum()
    }

    /// Harmonic and sector of each system DOF: `(slot, sector)`.
    pub fn slot_of(&self) -> Vec<(usize, usize)> {
        self.where_of()
            .into_iter()
            .map(|(s, k)| (s as usize, k as usize))
            .collect()
    }

    /// `e` as the error of harmonic h.
    fn in_harmonic(&self, h: usize, e: EigenError) -> EigenError {
        EigenError::Harmonic {
            harmonic: h,
            sectors: self.sectors,
            source: Box::new(e),
        }
    }

    /// Harmonics 0 … N/2.
    fn harmonics(&self) -> std::ops::RangeInclusive<usize> {
        0..=self.sectors / 2
    }

    /// Whether harmonic h has a real block (h = 0, or h = N/2 for even N).
    fn is_real(&self, h: usize) -> bool {
        h == 0 || 2 * h == self.sectors
    }

    /// The real form of harmonic h of a circulant, symmetrised.
    fn block(&self, op: Operator, h: usize) -> SparseColMat<usize, f64> {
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

    fn pairs(&self, which: &[usize]) -> Vec<HarmonicPair> {
        which
            .par_iter()
            .map(|&h| HarmonicPair {
                h,
                k: self.block(Operator::Stiffness, h),
                m: self.block(Operator::Mass, h),
            })
            .collect()
    }

    /// Expand a harmonic vector (`ns` or `[x; y]` of `2ns`) into the global
    /// vector `out`, scaled by `scale`.
    fn expand(&self, h: usize, phi: &[f64], scale: f64, out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        self.expand_scaled_add(h, phi, scale, out);
    }

    /// `out += scale ·` the field of harmonic h with coefficients `phi`
    /// (every DOF of the system is written by exactly one slot and sector).
    fn expand_scaled_add(&self, h: usize, phi: &[f64], scale: f64, out: &mut [f64]) {
        let n = self.sectors;
        let ns = self.slots;
        let real = self.is_real(h);
        let trig: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let (sn, cs) = (2.0 * PI * ((h * k) % n) as f64 / n as f64).sin_cos();
                (cs, sn)
            })
            .collect();
        for s0 in (0..ns).step_by(3) {
            for (k, &(cs, sn)) in trig.iter().enumerate() {
                let l = [0, 1, 2].map(|j| {
                    scale
                        * if real {
                            phi[s0 + j] * cs
                        } else {
                            phi[s0 + j] * cs - phi[ns + s0 + j] * sn
                        }
                });
                let r = &self.rot[k];
                for i in 0..3 {
                    out[self.dof_of[(s0 + i) * n + k]] +=
                        r[i][0] * l[0] + r[i][1] * l[1] + r[i][2] * l[2];
                }
            }
        }
    }

    /// Modes of `K u = λ M u` as `opts.want` asks, harmonic by harmonic.
    /// `First(n)` is bracketed with Sturm counts summed over the harmonics,
    /// then every harmonic is solved for its modes below the bracket; the
    /// per-harmonic Sturm checks of [`eigen::solve`] make the union
    /// complete.
    pub fn solve(&self, opts: &EigenOptions) -> Result<CyclicModes, EigenError> {
        self.solve_inner(opts, true)
    }

    /// [`Self::solve`] without the full-space vectors: `modes.vectors` has
    /// no columns and the modes are in `coefficients`.
    pub fn solve_harmonics(&self, opts: &EigenOptions) -> Result<CyclicModes, EigenError> {
        self.solve_inner(opts, false)
    }

    fn solve_inner(&self, opts: &EigenOptions, full: bool) -> Result<CyclicModes, EigenError> {
        let t0 = Instant::now();
        let all: Vec<usize> = self.harmonics().collect();
        let pairs = self.pairs(&all);
        let blocks_time = t0.elapsed();
        let mut stats = EigenStats::default();
        let t1 = Instant::now();
        let mut counters: Vec<eigen::SturmCounter<'_>> = pairs
            .iter()
            .map(|p| eigen::SturmCounter::new(p.k.as_ref(), p.m.as_ref(), &eigen::Ordering::Amd))
            .collect::<Result<_, _>>()?;
        let mut bound = match opts.want {
            Want::Below(b) => b,
            Want::First(0) => {
                return Ok(CyclicModes {
                    modes: Modes {
                        eigenvalues: Vec::new(),
                        vectors: Mat::zeros(self.ndof(), 0),
                        residuals: Vec::new(),
                        stats,
                    },
                    harmonic: Vec::new(),
                    sectors: self.sectors,
                    blocks_time,
                    bracket_time: Duration::ZERO,
                    coefficients: Vec::new(),
                })
            }
            Want::First(c) => self.bracket(&pairs, &mut counters, c.min(self.ndof()))?,
        };
        // Each harmonic's count at the bound (a shift moved off an
        // eigenvalue raises the bound for all): harmonics without modes
        // below it are not solved.
        let mut counts = vec![0usize; pairs.len()];
        let mut settled = false;
        for _ in 0..4 {
            let r: Vec<Result<(usize, f64), EigenError>> = counters
                .par_iter_mut()
                .map(|c| c.count_below(bound))
                .collect();
            let mut used = bound;
            for (i, x) in r.into_iter().enumerate() {
                let (c, s) = x.map_err(|e| self.in_harmonic(pairs[i].h, e))?;
                counts[i] = c;
                used = used.max(s);
            }
            if used == bound {
                settled = true;
                break;
            }
            bound = used;
        }
        gather(&mut stats, &counters);
        drop(counters);
        if let Want::First(c) = opts.want {
            let total: usize = counts.iter().sum();
            if settled && total < c.min(self.ndof()) {
                return Err(EigenError::Bracket {
                    want: c,
                    count: total,
                    bound,
                });
            }
        }
        let bracket_time = t1.elapsed();
        // Each harmonic with modes below the bound (all of them if the
        // counts did not settle at one point): its modes below it. The
        // sub-solve factorises exactly as the counter did (AMD, sequential),
        // so its own Sturm count at the bound agrees.
        let sub = EigenOptions {
            want: Want::Below(bound),
            ordering: eigen::Ordering::Amd,
            initial_shift: None,
            parallel: false,
            ..opts.clone()
        };
        let solved: Vec<Result<Modes, EigenError>> = pairs
            .par_iter()
            .zip(counts.par_iter())
            .map(|(p, &c)| {
                if c == 0 && settled {
                    return Ok(Modes {
                        eigenvalues: Vec::new(),
                        vectors: Mat::zeros(p.k.nrows(), 0),
                        residuals: Vec::new(),
                        stats: EigenStats::default(),
                    });
                }
                // A shift that lands on an eigenvalue (the real form makes
                // every eigenvalue of 0 < h < N/2 double) is refused by the
                // solver; another block size moves the shifts.
                let mut o = sub.clone();
                let mut attempt = 0;
                loop {
                    match eigen::solve(p.k.as_ref(), p.m.as_ref(), &o) {
                        Err(EigenError::Factorization { .. }) if attempt < 3 => {
                            attempt += 1;
                            o.block_size = [3, 2, 4, 5][attempt];
                            o.max_basis = o.max_basis * 7 / 8 + attempt;
                        }
                        r => return r.map_err(|e| self.in_harmonic(p.h, e)),
                    }
                }
            })
            .collect();
        let mut list: Vec<(f64, usize, usize, usize)> = Vec::new(); // λ, pair, column, h
        let mut results = Vec::with_capacity(pairs.len());
        for (pi, r) in solved.into_iter().enumerate() {
            let md = r?;
            accumulate(&mut stats, &md.stats);
            for (j, &l) in md.eigenvalues.iter().enumerate() {
                list.push((l, pi, j, pairs[pi].h));
            }
            results.push(md);
        }
        list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.3.cmp(&b.3)).then(a.2.cmp(&b.2)));
        match opts.want {
            Want::First(c) => list.truncate(c),
            // The bound may have moved up off an eigenvalue: what was asked.
            Want::Below(b) => list.retain(|l| l.0 < b),
        }
        let nd = self.ndof();
        let n = self.sectors as f64;
        let coefficients: Vec<Vec<f64>> = list
            .iter()
            .map(|&(_, pi, j, h)| {
                // ‖u‖²_M = N φᵀEφ (real harmonics), N/2 φᵀEφ (pairs).
                let scale = if self.is_real(h) {
                    1.0 / n.sqrt()
                } else {
                    (2.0 / n).sqrt()
                };
                results[pi]
                    .vectors
                    .col(j)
                    .iter()
                    .map(|&x| scale * x)
                    .collect()
            })
            .collect();
        let vectors = if full {
            let cols: Vec<Vec<f64>> = list
                .par_iter()
                .zip(&coefficients)
                .map(|(&(_, _, _, h), z)| {
                    let mut out = vec![0.0; nd];
                    self.expand(h, z, 1.0, &mut out);
                    out
                })
                .collect();
            Mat::from_fn(nd, cols.len(), |i, j| cols[j][i])
        } else {
            Mat::zeros(nd, 0)
        };
        stats.time = t0.elapsed();
        if let Want::Below(_) = opts.want {
            stats.sturm_bound = bound;
        }
        Ok(CyclicModes {
            modes: Modes {
                eigenvalues: list.iter().map(|l| l.0).collect(),
                residuals: list
                    .iter()
                    .map(|&(_, pi, j, _)| results[pi].residuals[j])
                    .collect(),
                vectors,
                stats,
            },
            harmonic: list.iter().map(|l| l.3).collect(),
            sectors: self.sectors,
            blocks_time,
            bracket_time,
            coefficients,
        })
    }

    /// A bound λ with at least `want` eigenvalues of the whole system below
    /// it, and not many more: geometric bisection on the summed Sturm count.
    /// A harmonic whose counts at the two ends of the bracket are equal has
    /// that count anywhere between (the count is monotone), so only the
    /// others are factorised at the midpoint.
    fn bracket(
        &self,
        pairs: &[HarmonicPair],
        counters: &mut [eigen::SturmCounter<'_>],
        want: usize,
    ) -> Result<f64, EigenError> {
        let np = counters.len();
        // Counts of the harmonics in `active` at σ; the others keep `known`.
        // A shift moved off an eigenvalue (count_below may raise σ by up to
        // 1e-4 relative) makes the counts refer to different points: then
        // every harmonic is counted again at the highest point used, so
        // the returned counts all hold at the returned point.
        let eval = |sigma: f64,
                    counters: &mut [eigen::SturmCounter<'_>],
                    active: &[bool],
                    known: &[usize]|
         -> Result<(Vec<usize>, f64), EigenError> {
            let mut sigma = sigma;
            let mut active = active.to_vec();
            for _ in 0..4 {
                let r: Vec<Option<Result<(usize, f64), EigenError>>> = counters
                    .par_iter_mut()
                    .zip(active.par_iter())
                    .map(|(c, &act)| act.then(|| c.count_below(sigma)))
                    .collect();
                let mut counts = known.to_vec();
                let mut used = sigma;
                for (i, x) in r.into_iter().enumerate() {
                    if let Some(x) = x {
                        let (c, s) = x.map_err(|e| self.in_harmonic(pairs[i].h, e))?;
                        counts[i] = c;
                        used = used.max(s);
                    }
                }
                if used == sigma {
                    return Ok((counts, used));
                }
                sigma = used;
                active = vec![true; np];
            }
            Err(EigenError::Bracket {
                want,
                count: 0,
                bound: sigma,
            })
        };
        let scale = pairs
            .iter()
            .map(|p| eigen::diag_ratio_max(p.k.as_ref(), p.m.as_ref()))
            .fold(0.0, f64::max);
        let slack = (want / 8).max(4);
        let all = vec![true; np];
        let mut lo = 0.0f64;
        let mut lo_counts = vec![0usize; np];
        let mut hi = 1e-6 * scale;
        // Grow until the count is reached.
        let mut grow = 0;
        let mut hi_counts;
        loop {
            let (c, s) = eval(hi, counters, &all, &lo_counts)?;
            let total: usize = c.iter().sum();
            if total >= want {
                hi = s;
                hi_counts = c;
                if total <= want + slack {
                    return Ok(hi);
                }
                break;
            }
            lo = hi;
            lo_counts = c;
            hi *= 4.0;
            grow += 1;
            if grow > 40 {
                return Err(EigenError::Bracket {
                    want,
                    count: total,
                    bound: hi,
                });
            }
        }
        // Bisect (geometrically once lo > 0) until want ≤ count ≤ want + slack.
        for _ in 0..60 {
            let mid = if lo > 0.0 { (lo * hi).sqrt() } else { 0.5 * hi };
            let active: Vec<bool> = (0..np).map(|i| lo_counts[i] != hi_counts[i]).collect();
            let (c, s) = eval(mid, counters, &active, &lo_counts)?;
            let total: usize = c.iter().sum();
            if total >= want {
                hi = s;
                hi_counts = c;
                if total <= want + slack {
                    break;
                }
            } else {
                lo = mid;
                lo_counts = c;
            }
            if hi - lo <= 1e-9 * hi {
                break;
            }
        }
        Ok(hi)
    }

    /// Factors of the harmonic blocks of K for static solves, `K x = f`.
    pub fn static_solver(&self) -> CyclicStatic<'_> {
        CyclicStatic {
            cyc: self,
            factors: std::sync::Mutex::new(HashMap::new()),
        }
    }
}

fn accumulate(total: &mut EigenStats, s: &EigenStats) {
    total.factorizations += s.factorizations;
    total.runs += s.runs;
    total.block_steps += s.block_steps;
    total.operator_columns += s.operator_columns;
    total.sturm_count += s.sturm_count;
    total.factor_nnz = total.factor_nnz.max(s.factor_nnz);
    total.factor_flops = total.factor_flops.max(s.factor_flops);
    total.symbolic_time += s.symbolic_time;
    total.factor_time += s.factor_time;
    total.solve_time += s.solve_time;
}

fn gather(total: &mut EigenStats, counters: &[eigen::SturmCounter<'_>]) {
    for c in counters {
        accumulate(total, &c.stats);
    }
}

/// Errors of a cyclic static solve.
#[derive(Debug, thiserror::Error)]
#[error("harmonic {harmonic} of the stiffness is not positive definite ({reason}): the structure is not restrained")]
pub struct CyclicStaticError {
    pub harmonic: usize,
    pub reason: String,
}

/// Static solves `K x = f` through the harmonics; each harmonic that a
/// right-hand side excites is factorised once (Cholesky) when first needed.
pub struct CyclicStatic<'a> {
    cyc: &'a Cyclic,
    factors: std::sync::Mutex<HashMap<usize, std::sync::Arc<Llt<usize, f64>>>>,
}

impl CyclicStatic<'_> {
    /// The Cholesky factor of harmonic h of K (made once).
    fn factor(&self, h: usize) -> Result<std::sync::Arc<Llt<usize, f64>>, CyclicStaticError> {
        if let Some(f) = self.factors.lock().expect("factor cache").get(&h) {
            return Ok(f.clone());
        }
        let k = self.cyc.block(Operator::Stiffness, h);
        let f = std::sync::Arc::new(k.sp_cholesky(Side::Lower).map_err(|e| CyclicStaticError {
            harmonic: h,
            reason: format!("{e:?}"),
        })?);
        self.factors
            .lock()
            .expect("factor cache")
            .insert(h, f.clone());
        Ok(f)
    }

    /// Harmonic h of `K X = F` in coefficients: `ẑ = K_h⁻¹ f̌ / c_h` for
    /// the dual transforms `f̌` (columns of `rhs`) of the loads.
    pub fn solve_coefficients(
        &self,
        h: usize,
        rhs: MatRef<'_, f64>,
    ) -> Result<Mat<f64>, CyclicStaticError> {
        let f = self.factor(h)?;
        let mut x = f.solve(rhs);
        let w = 1.0 / self.cyc.harmonic_weight(h);
        for c in x.col_iter_mut() {
            for v in c.iter_mut() {
                *v *= w;
            }
        }
        Ok(x)
    }

    /// Solve `K X = F` for the columns of F (system DOF order): the dual
    /// transform of each column, [`Self::solve_coefficients`] in the
    /// harmonics it excites (above 1e-14 of its largest part), expansion.
    pub fn solve(&self, f: MatRef<'_, f64>) -> Result<Mat<f64>, CyclicStaticError> {
        let cyc = self.cyc;
        let nd = cyc.ndof();
        let cols: Vec<Result<Vec<f64>, CyclicStaticError>> = (0..f.ncols())
            .into_par_iter()
            .map(|j| {
                let col: Vec<f64> = f.col(j).iter().copied().collect();
                let spec = cyc.dual(&col);
                let peak = spec.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
                let mut out = vec![0.0; nd];
                for (h, v) in spec.iter().enumerate() {
                    let nrm = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    if nrm <= 1e-14 * peak || peak == 0.0 {
                        continue;
                    }
                    let rhs = Mat::from_fn(v.len(), 1, |i, _| v[i]);
                    let z = self.solve_coefficients(h, rhs.as_ref())?;
                    let z: Vec<f64> = z.col(0).iter().copied().collect();
                    cyc.expand_add(h, &z, &mut out);
                }
                Ok(out)
            })
            .collect();
        let cols: Vec<Vec<f64>> = cols.into_iter().collect::<Result<_, _>>()?;
        Ok(Mat::from_fn(nd, f.ncols(), |i, j| cols[j][i]))
    }
}
