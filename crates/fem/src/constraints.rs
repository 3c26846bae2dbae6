//! Boundary conditions and RBE2 rigid ties by transformation.
//!
//! The full DOF vector (6 per node) is written `u = T u_r`. A DOF that is
//! fixed has a zero row in T. A slave node of an RBE2 tie follows its
//! master rigidly,
//!
//! ```text
//! u_s = u_m + θ_m × (x_s − x_m),   θ_s = θ_m,
//! ```
//!
//! so its six rows of T hold the master's reduced columns. Every other DOF
//! (including the master's unfixed DOFs) is a column of identity. The
//! reduced matrices are `K_r = Tᵀ K T` and `M_r = Tᵀ M T`; loads reduce as
//! `f_r = Tᵀ f`. The master may be a node on no element (a ring centre).

use std::collections::BTreeMap;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rayon::prelude::*;

use crate::error::FemError;
use crate::{Mesh, Rbe2};

/// Bit mask of all six components.
pub const ALL: u8 = 0b11_1111;

/// Fixed components and RBE2 ties of a model.
#[derive(Clone, Debug, Default)]
pub struct Constraints {
    /// Fixed components of each node, as a bit mask (bit c = component c).
    fixed: BTreeMap<usize, u8>,
    ties: Vec<Rbe2>,
}

/// One DOF of the reduced system: a node and a component (0..6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dof {
    pub node: usize,
    pub component: u8,
}

impl Constraints {
    pub fn new() -> Self {
        Self::default()
    }

    /// The SPCs and RBE2 ties a mesh file carries.
    pub fn from_mesh(mesh: &Mesh) -> Result<Self, FemError> {
        let mut c = Self::new();
        for spc in &mesh.spc {
            for &n in &spc.nodes {
                c.fix(n, &spc.components)?;
            }
        }
        for t in &mesh.rbe2 {
            c.tie(t.clone());
        }
        Ok(c)
    }

    /// Fixes all six components of `node`.
    pub fn clamp(&mut self, node: usize) -> &mut Self {
        *self.fixed.entry(node).or_insert(0) |= ALL;
        self
    }

    /// Fixes the given components (0..6: ux uy uz rx ry rz) of `node`.
    pub fn fix(&mut self, node: usize, components: &[u8]) -> Result<&mut Self, FemError> {
        let mut mask = 0u8;
        for &c in components {
            if c > 5 {
                return Err(FemError::Constraint {
                    node,
                    reason: format!("component {c} is not in 0..6"),
                });
            }
            mask |= 1 << c;
        }
        *self.fixed.entry(node).or_insert(0) |= mask;
        Ok(self)
    }

    /// Adds an RBE2 tie.
    pub fn tie(&mut self, rbe2: Rbe2) -> &mut Self {
        self.ties.push(rbe2);
        self
    }

    /// Fixed-component mask of `node`.
    pub fn fixed_mask(&self, node: usize) -> u8 {
        self.fixed.get(&node).copied().unwrap_or(0)
    }
}

/// The transformation `u = T u_r` and the map from reduced DOFs to nodes.
#[derive(Clone, Debug)]
pub struct Reduction {
    nfull: usize,
    dofs: Vec<Dof>,
    /// Reduced index of each full DOF, or `usize::MAX` when it is not a
    /// retained DOF (fixed or slave).
    full_to_reduced: Vec<usize>,
    /// T by rows (CSR): row i has entries `row_ptr[i]..row_ptr[i+1]`.
    row_ptr: Vec<usize>,
    row_col: Vec<usize>,
    row_val: Vec<f64>,
    /// T by columns (CSC).
    t: SparseColMat<usize, f64>,
}

impl Reduction {
    /// Builds T for nodes at `nodes` (coordinates, m).
    pub fn new(nodes: &[[f64; 3]], c: &Constraints) -> Result<Self, FemError> {
        let master_of = master_of(nodes.len(), c)?;
        let nfull = 6 * nodes.len();
        let (full_to_reduced, dofs) = retained_dofs(&master_of, c);
        let (row_ptr, row_col, row_val) = rows_of_t(nodes, &master_of, &full_to_reduced);
        let t = csc_of_rows(nfull, dofs.len(), &row_ptr, &row_col, &row_val);
        Ok(Self {
            nfull,
            dofs,
            full_to_reduced,
            row_ptr,
            row_col,
            row_val,
            t,
        })
    }

    /// Builds T from the constraints of a mesh ([`Constraints::from_mesh`]).
    pub fn from_mesh(mesh: &Mesh) -> Result<Self, FemError> {
        Self::new(&mesh.nodes, &Constraints::from_mesh(mesh)?)
    }

    /// Number of full DOFs (6 per node).
    pub fn nfull(&self) -> usize {
        self.nfull
    }

    /// Number of reduced DOFs.
    pub fn nreduced(&self) -> usize {
        self.dofs.len()
    }

    /// Node and component of each reduced DOF.
    pub fn dofs(&self) -> &[Dof] {
        &self.dofs
    }

    /// Reduced index of (node, component) when that DOF is retained.
    pub fn reduced_index(&self, node: usize, component: u8) -> Option<usize> {
        let i = 6 * node + component as usize;
        self.full_to_reduced
            .get(i)
            .copied()
            .filter(|&r| r != usize::MAX)
    }

    /// The transformation T (full × reduced).
    pub fn transformation(&self) -> &SparseColMat<usize, f64> {
        &self.t
    }

    /// `Tᵀ A T` for a full, symmetric-storage (both triangles) matrix A.
    ///
    /// Column by column with sparse accumulators, in parallel over columns;
    /// the summation order of each entry is fixed, so the result is
    /// bit-identical for any thread count.
    pub fn reduce_matrix(
        &self,
        a: &SparseColMat<usize, f64>,
    ) -> Result<SparseColMat<usize, f64>, FemError> {
        let [r] = self.reduce_many([a])?;
        Ok(r)
    }

    /// `TᵀKT` and `TᵀMT` in one pass when K and M share their sparsity
    /// pattern (as [`crate::Assembly`] gives them): the index work — the
    /// larger part of the product — is done once for both. Matrices with
    /// different patterns are reduced one after the other.
    pub fn reduce_pair(
        &self,
        k: &SparseColMat<usize, f64>,
        m: &SparseColMat<usize, f64>,
    ) -> Result<MatrixPair, FemError> {
        let same = k.symbolic().col_ptr() == m.symbolic().col_ptr()
            && k.symbolic().row_idx() == m.symbolic().row_idx();
        if same {
            let [kr, mr] = self.reduce_many([k, m])?;
            Ok((kr, mr))
        } else {
            Ok((self.reduce_matrix(k)?, self.reduce_matrix(m)?))
        }
    }

    /// `TᵀAT` for `W` matrices of one sparsity pattern (checked by the
    /// callers), sharing the pattern of the results.
    fn reduce_many<const W: usize>(
        &self,
        mats: [&SparseColMat<usize, f64>; W],
    ) -> Result<[SparseColMat<usize, f64>; W], FemError> {
        let a = mats[0];
        for x in mats {
            if x.nrows() != self.nfull || x.ncols() != self.nfull {
                return Err(FemError::Dimension {
                    what: "matrix to reduce",
                    expected: self.nfull,
                    found: x.nrows().max(x.ncols()),
                });
            }
        }
        let nred = self.nreduced();
        let a_ptr = a.symbolic().col_ptr();
        let a_row = a.symbolic().row_idx();
        let vals: [&[f64]; W] = std::array::from_fn(|w| mats[w].val());
        let t_ptr = self.t.symbolic().col_ptr();
        let t_row = self.t.symbolic().row_idx();
        let t_val = self.t.val();
        type Column<const W: usize> = (Vec<usize>, Vec<[f64; W]>);
        // Kept DOFs, and whether they keep their order: then a column of A
        // (rows sorted, as `new_checked` requires) whose DOF and rows are
        // all kept maps straight into the result, without accumulation or
        // sorting — most columns of a tube tied at its two end rings.
        // A retained DOF's row of T is the unit vector of its reduced
        // index (slave rotations also have unit rows, but onto their
        // master's column, so they are not taken as kept).
        let unit = &self.full_to_reduced;
        let monotone = unit
            .iter()
            .filter(|&&u| u != usize::MAX)
            .try_fold(None, |last: Option<usize>, &u| match last {
                Some(l) if u <= l => Err(()),
                _ => Ok(Some(u)),
            })
            .is_ok();
        // `map_init` makes one set of accumulators per rayon job, each two
        // full-length vectors: jobs of at least 4096 columns keep that to a
        // few dozen allocations instead of one per split (measured: the
        // product of the 58 k-DOF front tube went from 0.26 s to 0.05 s).
        let columns: Vec<Column<W>> = (0..nred)
            .into_par_iter()
            .with_min_len(4096)
            .map_init(
                || Accumulators::<W> {
                    y: vec![[0.0; W]; self.nfull],
                    y_mark: vec![false; self.nfull],
                    y_list: Vec::new(),
                    z: vec![[0.0; W]; nred],
                    z_mark: vec![false; nred],
                    z_list: Vec::new(),
                },
                |acc, q| {
                    if monotone && t_ptr[q + 1] == t_ptr[q] + 1 && t_val[t_ptr[q]] == 1.0 {
                        let j = t_row[t_ptr[q]];
                        let r = a_ptr[j]..a_ptr[j + 1];
                        if unit[j] == q && a_row[r.clone()].iter().all(|&i| unit[i] != usize::MAX) {
                            let rows: Vec<usize> =
                                a_row[r.clone()].iter().map(|&i| unit[i]).collect();
                            let v: Vec<[f64; W]> =
                                r.map(|s| std::array::from_fn(|w| vals[w][s])).collect();
                            return (rows, v);
                        }
                    }
                    // y = A T[:, q]
                    for p in t_ptr[q]..t_ptr[q + 1] {
                        let (j, b) = (t_row[p], t_val[p]);
                        for s in a_ptr[j]..a_ptr[j + 1] {
                            let i = a_row[s];
                            if !acc.y_mark[i] {
                                acc.y_mark[i] = true;
                                acc.y_list.push(i);
                            }
                            for (yw, v) in acc.y[i].iter_mut().zip(&vals) {
                                *yw += v[s] * b;
                            }
                        }
                    }
                    // z = Tᵀ y, visiting y in the order its entries appeared
                    for &i in &acc.y_list {
                        let yi = acc.y[i];
                        for s in self.row_ptr[i]..self.row_ptr[i + 1] {
                            let r = self.row_col[s];
                            if !acc.z_mark[r] {
                                acc.z_mark[r] = true;
                                acc.z_list.push(r);
                            }
                            for (zw, y) in acc.z[r].iter_mut().zip(&yi) {
                                *zw += self.row_val[s] * y;
                            }
                        }
                    }
                    for &i in &acc.y_list {
                        acc.y[i] = [0.0; W];
                        acc.y_mark[i] = false;
                    }
                    acc.y_list.clear();
                    acc.z_list.sort_unstable();
                    let rows = acc.z_list.clone();
                    let v: Vec<[f64; W]> = rows.iter().map(|&r| acc.z[r]).collect();
                    for &r in &rows {
                        acc.z[r] = [0.0; W];
                        acc.z_mark[r] = false;
                    }
                    acc.z_list.clear();
                    (rows, v)
                },
            )
            .collect();
        let mut col_ptr = Vec::with_capacity(nred + 1);
        col_ptr.push(0);
        let nnz: usize = columns.iter().map(|c| c.0.len()).sum();
        let mut row_idx = Vec::with_capacity(nnz);
        let mut val: [Vec<f64>; W] = std::array::from_fn(|_| Vec::with_capacity(nnz));
        for (rows, v) in columns {
            row_idx.extend_from_slice(&rows);
            for w in 0..W {
                val[w].extend(v.iter().map(|x| x[w]));
            }
            col_ptr.push(row_idx.len());
        }
        let symbolic = SymbolicSparseColMat::new_checked(nred, nred, col_ptr, None, row_idx);
        let mut val = val.into_iter();
        Ok(std::array::from_fn(|_| {
            SparseColMat::new(symbolic.clone(), val.next().unwrap())
        }))
    }

    /// `f_r = Tᵀ f` for a full load vector.
    pub fn reduce_vector(&self, f: &[f64]) -> Result<Vec<f64>, FemError> {
        if f.len() != self.nfull {
            return Err(FemError::Dimension {
                what: "load vector",
                expected: self.nfull,
                found: f.len(),
            });
        }
        let mut fr = vec![0.0; self.nreduced()];
        for (i, fi) in f.iter().enumerate() {
            for s in self.row_ptr[i]..self.row_ptr[i + 1] {
                fr[self.row_col[s]] += self.row_val[s] * fi;
            }
        }
        Ok(fr)
    }

    /// `u = T u_r`: full DOFs (6 per node) from reduced ones.
    pub fn expand(&self, ur: &[f64]) -> Result<Vec<f64>, FemError> {
        if ur.len() != self.nreduced() {
            return Err(FemError::Dimension {
                what: "reduced vector",
                expected: self.nreduced(),
                found: ur.len(),
            });
        }
        let mut u = vec![0.0; self.nfull];
        for (i, ui) in u.iter_mut().enumerate() {
            for s in self.row_ptr[i]..self.row_ptr[i + 1] {
                *ui += self.row_val[s] * ur[self.row_col[s]];
            }
        }
        Ok(u)
    }
}

/// The master of each node that is an RBE2 slave (`usize::MAX` for the
/// others), after checking the ties and fixed nodes against each other.
fn master_of(nn: usize, c: &Constraints) -> Result<Vec<usize>, FemError> {
    let check = |n: usize| {
        if n >= nn {
            Err(FemError::Constraint {
                node: n,
                reason: format!("node index is outside the mesh ({nn} nodes)"),
            })
        } else {
            Ok(())
        }
    };
    for &n in c.fixed.keys() {
        check(n)?;
    }
    // master of each slave node
    let mut master_of = vec![usize::MAX; nn];
    for tie in &c.ties {
        check(tie.master)?;
        for &s in &tie.slaves {
            check(s)?;
            if s == tie.master {
                return Err(FemError::Constraint {
                    node: s,
                    reason: format!("RBE2 {}: the master is its own slave", tie.id),
                });
            }
            if master_of[s] != usize::MAX {
                return Err(FemError::Constraint {
                    node: s,
                    reason: format!("RBE2 {}: node is already a slave of another tie", tie.id),
                });
            }
            if c.fixed_mask(s) != 0 {
                return Err(FemError::Constraint {
                    node: s,
                    reason: format!(
                        "RBE2 {}: a slave node cannot also be fixed (fix its master)",
                        tie.id
                    ),
                });
            }
            master_of[s] = tie.master;
        }
    }
    for tie in &c.ties {
        if master_of[tie.master] != usize::MAX {
            return Err(FemError::Constraint {
                node: tie.master,
                reason: format!(
                    "RBE2 {}: the master is a slave of another tie (chained ties)",
                    tie.id
                ),
            });
        }
    }
    Ok(master_of)
}

/// The retained DOFs (free components of the nodes that are no slaves)
/// and the reduced index of each full DOF (`usize::MAX` if not retained).
fn retained_dofs(master_of: &[usize], c: &Constraints) -> (Vec<usize>, Vec<Dof>) {
    let nn = master_of.len();
    let nfull = 6 * nn;
    let mut full_to_reduced = vec![usize::MAX; nfull];
    let mut dofs = Vec::new();
    for n in 0..nn {
        if master_of[n] != usize::MAX {
            continue;
        }
        let mask = c.fixed_mask(n);
        for comp in 0..6u8 {
            if mask & (1 << comp) == 0 {
                full_to_reduced[6 * n + comp as usize] = dofs.len();
                dofs.push(Dof {
                    node: n,
                    component: comp,
                });
            }
        }
    }
    (full_to_reduced, dofs)
}

/// The rows of T (CSR): a unit entry for a retained DOF, the rigid-body
/// coefficients `u_s = u_m + θ_m × (x_s − x_m)`, `θ_s = θ_m` onto the
/// master's retained DOFs for a slave, none for a fixed DOF.
#[allow(clippy::type_complexity)] // (row_ptr, row_col, row_val): the three CSR arrays
fn rows_of_t(
    nodes: &[[f64; 3]],
    master_of: &[usize],
    full_to_reduced: &[usize],
) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let nn = nodes.len();
    let nfull = 6 * nn;
    let mut row_ptr = Vec::with_capacity(nfull + 1);
    row_ptr.push(0);
    let mut row_col = Vec::new();
    let mut row_val = Vec::new();
    for n in 0..nn {
        let m = master_of[n];
        for comp in 0..6 {
            if m == usize::MAX {
                let r = full_to_reduced[6 * n + comp];
                if r != usize::MAX {
                    row_col.push(r);
                    row_val.push(1.0);
                }
            } else {
                let d = [
                    nodes[n][0] - nodes[m][0],
                    nodes[n][1] - nodes[m][1],
                    nodes[n][2] - nodes[m][2],
                ];
                // (component of master, coefficient)
                let terms: [(usize, f64); 3] = match comp {
                    0 => [(0, 1.0), (4, d[2]), (5, -d[1])],
                    1 => [(1, 1.0), (5, d[0]), (3, -d[2])],
                    2 => [(2, 1.0), (3, d[1]), (4, -d[0])],
                    c => [(c, 1.0), (0, 0.0), (0, 0.0)],
                };
                let mut entries: Vec<(usize, f64)> = terms
                    .iter()
                    .filter(|(_, v)| *v != 0.0)
                    .filter_map(|&(mc, v)| {
                        let r = full_to_reduced[6 * m + mc];
                        (r != usize::MAX).then_some((r, v))
                    })
                    .collect();
                entries.sort_by_key(|e| e.0);
                for (r, v) in entries {
                    row_col.push(r);
                    row_val.push(v);
                }
            }
            row_ptr.push(row_col.len());
        }
    }
    (row_ptr, row_col, row_val)
}

/// T by columns from its rows.
fn csc_of_rows(
    nfull: usize,
    nred: usize,
    row_ptr: &[usize],
    row_col: &[usize],
    row_val: &[f64],
) -> SparseColMat<usize, f64> {
    // Transpose to CSC.
    let mut count = vec![0usize; nred + 1];
    for &c in row_col {
        count[c + 1] += 1;
    }
    for q in 0..nred {
        count[q + 1] += count[q];
    }
    let col_ptr = count.clone();
    let mut next = count;
    let mut t_row = vec![0usize; row_col.len()];
    let mut t_val = vec![0.0; row_col.len()];
    for i in 0..nfull {
        for p in row_ptr[i]..row_ptr[i + 1] {
            let q = row_col[p];
            t_row[next[q]] = i;
            t_val[next[q]] = row_val[p];
            next[q] += 1;
        }
    }
    let symbolic = SymbolicSparseColMat::new_checked(nfull, nred, col_ptr, None, t_row);
    SparseColMat::new(symbolic, t_val)
}

/// Two reduced matrices (stiffness, mass) of one pattern.
pub type MatrixPair = (SparseColMat<usize, f64>, SparseColMat<usize, f64>);

struct Accumulators<const W: usize> {
    y: Vec<[f64; W]>,
    y_mark: Vec<bool>,
    y_list: Vec<usize>,
    z: Vec<[f64; W]>,
    z_mark: Vec<bool>,
    z_list: Vec<usize>,
}
