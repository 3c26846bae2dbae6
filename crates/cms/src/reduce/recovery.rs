//! Recovery of the full-field modes `Φ* = T Ψ N` (eq. 9) at the rows that
//! are needed, the inertia invariants, and the interface and output node
//! shapes.
//!
//! The general path forms every row of Φ* (its invariants are products
//! with the sparse full mass matrix). The harmonic path computes the
//! invariants from the fields and forms only the rows of the interface and
//! output nodes, from the reduced rows that T reads for them; with
//! [`ReduceOptions::check_invariants`] it forms all rows as well and
//! compares the two sets of invariants.

use clonk_fem::cyclic::Cyclic;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::SparseColMat;
use faer::{Accum, Mat, Par};

use super::orthonormal::ElasticModes;
use super::system::{DofPartition, TiedSystem};
use super::{Basis, ReduceOptions};
use crate::harmonic::{self, Fields, FullSpaceLayout};
use crate::invariants::{from_full_field, largest_difference, Invariants};
use crate::NodeShapes;
use clonk_fem::ShellModel;

/// The node shapes of the superelement.
pub(super) struct NodeShapeSets {
    pub interfaces: Vec<NodeShapes>,
    pub outputs: Vec<NodeShapes>,
}

/// What the recovery gives the superelement.
pub(super) struct Recovered {
    pub invariants: Invariants,
    /// The harmonic-versus-full-field difference, when checked.
    pub invariant_check: Option<f64>,
    pub shapes: NodeShapeSets,
}

/// Rows of the full-field modes (6 per node, `nq` columns).
struct FullField {
    phi: Mat<f64>,
    /// Row of full DOF d in `phi` (`usize::MAX`: not formed); `None`: all
    /// rows are formed, row d is DOF d.
    slot: Option<Vec<usize>>,
}

impl FullField {
    fn row(&self, d: usize) -> usize {
        match &self.slot {
            None => d,
            Some(slot) => slot[d],
        }
    }

    /// Every row: `Φ* = T φ_r` with `φ_r` the reduced rows (nr × nq).
    fn all(t: &SparseColMat<usize, f64>, phi_r: &Mat<f64>) -> Self {
        let mut phi = Mat::<f64>::zeros(t.nrows(), phi_r.ncols());
        sparse_dense_matmul(
            phi.as_mut(),
            Accum::Replace,
            t.as_ref(),
            phi_r.as_ref(),
            1.0,
            Par::Seq,
        );
        Self { phi, slot: None }
    }
}

/// The invariants, their check and the node shapes of the elastic modes.
pub(super) fn recover(
    basis: Basis<'_>,
    elastic: &ElasticModes,
    tied: &TiedSystem,
    dofs: &DofPartition,
    model: &ShellModel,
    opts: &ReduceOptions,
) -> Recovered {
    let nodes = &model.mesh.nodes;
    let second_order = opts.second_order_invariants;
    let t = tied.red.transformation();
    let (full, invariants, invariant_check) = match basis {
        Basis::Dense(psi) => {
            let phi_r = &psi * &elastic.modes; // nr × ne
            drop(psi);
            let full = FullField::all(t, &phi_r);
            let inv = from_full_field(&tied.m, nodes, full.phi.as_ref(), second_order);
            (full, inv, None)
        }
        Basis::Harmonic {
            cyclic,
            psi,
            m_blocks,
        } => {
            let modes = psi.combine(cyclic, elastic.modes.as_ref());
            let interior_full: Vec<usize> = dofs
                .interior
                .iter()
                .map(|&r| {
                    let d = tied.red.dofs()[r];
                    6 * d.node + d.component as usize
                })
                .collect();
            let lay = FullSpaceLayout {
                m_full: &tied.m,
                t,
                bdofs: &dofs.boundary,
                interior_full: &interior_full,
                nodes,
            };
            let rigid_q = elastic.rigid.subrows(0, dofs.nb());
            let inv = harmonic::invariants(cyclic, &m_blocks, &lay, rigid_q, &modes, second_order);
            if opts.check_invariants {
                let phi_r = harmonic_reduced_rows(cyclic, &modes, dofs, tied.red.nreduced());
                let full = FullField::all(t, &phi_r);
                let direct = from_full_field(&tied.m, nodes, full.phi.as_ref(), second_order);
                let d = largest_difference(&inv, &direct);
                (full, inv, Some(d))
            } else {
                let node_list = opts.interfaces.iter().chain(&opts.outputs).map(|(_, n)| *n);
                let full = node_rows(cyclic, &modes, t, dofs, node_list);
                (full, inv, None)
            }
        }
    };
    let shapes = node_shapes(&full, model, opts, elastic.modes.ncols());
    Recovered {
        invariants,
        invariant_check,
        shapes,
    }
}

/// Every reduced row of the field modes: boundary values and the interior
/// values expanded from the harmonics (nr × nq).
fn harmonic_reduced_rows(cyc: &Cyclic, modes: &Fields, dofs: &DofPartition, nr: usize) -> Mat<f64> {
    let ne = modes.ncols();
    let vals = modes.interior_values(cyc, dofs.ni());
    let mut phi_r = Mat::<f64>::zeros(nr, ne);
    for j in 0..ne {
        for (bi, &row) in dofs.boundary.iter().enumerate() {
            phi_r[(row, j)] = modes.q[(bi, j)];
        }
        for (li, &row) in dofs.interior.iter().enumerate() {
            phi_r[(row, j)] = vals[(li, j)];
        }
    }
    phi_r
}

/// The full-field rows of the six DOFs of each node in `nodes` only: the
/// reduced rows that T reads for them (interior values through
/// `Cyclic::value_at`, boundary values as they are), then one pass over T.
fn node_rows(
    cyc: &Cyclic,
    modes: &Fields,
    t: &SparseColMat<usize, f64>,
    dofs: &DofPartition,
    nodes: impl Iterator<Item = usize>,
) -> FullField {
    let ne = modes.ncols();
    let nr = t.ncols();
    let mut slot = vec![usize::MAX; t.nrows()];
    let mut wanted: Vec<usize> = Vec::new();
    for node in nodes {
        for c in 0..6 {
            let d = 6 * node + c;
            if slot[d] == usize::MAX {
                slot[d] = wanted.len();
                wanted.push(d);
            }
        }
    }
    // The reduced columns of T that feed the wanted rows: `index[c]` is
    // the row of reduced DOF c in `rows` (`usize::MAX`: not formed).
    let mut index = vec![usize::MAX; nr];
    let mut cols: Vec<usize> = Vec::new();
    for (c, ix) in index.iter_mut().enumerate() {
        if t.row_idx_of_col(c).any(|d| slot[d] != usize::MAX) {
            *ix = cols.len();
            cols.push(c);
        }
    }
    let interior: Vec<(usize, usize)> = cols
        .iter()
        .enumerate()
        .filter(|(_, &c)| dofs.interior_index[c] != usize::MAX)
        .map(|(i, &c)| (i, dofs.interior_index[c]))
        .collect();
    let li: Vec<usize> = interior.iter().map(|&(_, l)| l).collect();
    let vals = modes.values_at(cyc, &li);
    let mut rows = Mat::<f64>::zeros(cols.len(), ne);
    for (k, &(i, _)) in interior.iter().enumerate() {
        for j in 0..ne {
            rows[(i, j)] = vals[(k, j)];
        }
    }
    for (bi, &c) in dofs.boundary.iter().enumerate() {
        if index[c] != usize::MAX {
            for j in 0..ne {
                rows[(index[c], j)] = modes.q[(bi, j)];
            }
        }
    }
    // Row d of T φ_r for the wanted d only (one pass over T).
    let mut phi = Mat::<f64>::zeros(wanted.len(), ne);
    for c in 0..t.ncols() {
        for (d, &v) in t.row_idx_of_col(c).zip(t.val_of_col(c)) {
            if slot[d] != usize::MAX {
                for j in 0..ne {
                    phi[(slot[d], j)] += v * rows[(index[c], j)];
                }
            }
        }
    }
    FullField {
        phi,
        slot: Some(slot),
    }
}

/// Interface and output node shapes (`6 × nq` row-major each) from the
/// formed full-field rows.
fn node_shapes(
    full: &FullField,
    model: &ShellModel,
    opts: &ReduceOptions,
    ne: usize,
) -> NodeShapeSets {
    let mesh = &model.mesh;
    let shapes_of = |label: &String, node: usize| NodeShapes {
        name: label.clone(),
        node_id: mesh.node_ids.get(node).copied().unwrap_or(node as u64 + 1),
        position: mesh.nodes[node],
        shapes: (0..6)
            .flat_map(|c| (0..ne).map(move |j| (c, j)))
            .map(|(c, j)| full.phi[(full.row(6 * node + c), j)])
            .collect(),
    };
    NodeShapeSets {
        interfaces: opts
            .interfaces
            .iter()
            .map(|(name, node)| shapes_of(name, *node))
            .collect(),
        outputs: opts
            .outputs
            .iter()
            .map(|(name, node)| shapes_of(name, *node))
            .collect(),
    }
}
