//! Fill-reducing orderings for the sparse LDLᵀ of the eigen solver.
//!
//! Geometric nested dissection (George 1973; the coordinate-bisection
//! variant of Liu & Sherman 1976 / Gilbert, Miller & Teng 1998): the nodes
//! are split by a plane normal to the widest extent of their bounding box,
//! through the median coordinate; the nodes of one side that touch the
//! other side form a vertex separator; both halves are ordered recursively
//! and the separator last. On a 2-D mesh of N nodes this gives O(N log N)
//! fill and O(N^{3/2}) factorisation work, against the larger fill of
//! minimum degree on long, thin, wrapped meshes such as the tubes.
//!
//! The ordering works on nodes (the six DOFs of a shell node share their
//! adjacency) and is expanded to DOFs, those of a node kept together. The
//! eigen solver receives reduced matrices (fixed DOFs and RBE2 slaves
//! removed), so [`DofPoints`] carries the node of every matrix row and the
//! node coordinates. Every choice is made by a total order (coordinate,
//! then index), so the permutation, and the factor, are the same on every
//! run and thread count.

use std::sync::Arc;

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};
use faer::sparse::SymbolicSparseColMatRef;

use crate::constraints::Reduction;

/// The node of every row of a matrix and the node coordinates: what a
/// geometric ordering needs to know about a reduced system.
#[derive(Clone, Debug, PartialEq)]
pub struct DofPoints {
    /// Node of each DOF (an index into `points`).
    pub node: Vec<usize>,
    /// Coordinates of the nodes (m).
    pub points: Vec<[f64; 3]>,
}

impl DofPoints {
    /// The reduced DOFs of `red` on the mesh nodes `nodes`.
    pub fn of_reduction(red: &Reduction, nodes: &[[f64; 3]]) -> Self {
        Self {
            node: red.dofs().iter().map(|d| d.node).collect(),
            points: nodes.to_vec(),
        }
    }

    /// The DOFs `dofs` (indices into `self.node`) in that order, e.g. the
    /// interior DOFs of a Craig–Bampton partition.
    pub fn subset(&self, dofs: &[usize]) -> Self {
        Self {
            node: dofs.iter().map(|&d| self.node[d]).collect(),
            points: self.points.clone(),
        }
    }
}

/// The fill-reducing ordering of `K − σM`.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Ordering {
    /// Approximate minimum degree (faer), from the pattern alone.
    #[default]
    Amd,
    /// Geometric nested dissection on the nodes of the DOFs.
    NestedDissection(Arc<DofPoints>),
}

/// Why an ordering could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrderingError {
    #[error("the matrix has {rows} rows but {dofs} DOFs have a node")]
    Dimension { rows: usize, dofs: usize },
    #[error("DOF {dof} lies on node {node}, but only {points} node coordinates are given")]
    Node {
        dof: usize,
        node: usize,
        points: usize,
    },
    #[error("node {node} has a non-finite coordinate")]
    Coordinate { node: usize },
}

/// Settings of the nested dissection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DissectionOptions {
    /// Node sets of at most this size are not split further (ordered by
    /// coordinate along their widest extent).
    pub leaf_nodes: usize,
    /// Try a cut normal to each coordinate axis and keep the smallest
    /// separator (else only the widest extent is cut).
    pub best_axis: bool,
}

impl Default for DissectionOptions {
    fn default() -> Self {
        Self {
            leaf_nodes: 8,
            best_axis: true,
        }
    }
}

/// A nested-dissection permutation of the rows of the square, structurally
/// symmetric `pattern` (either or both triangles stored; entries `(i, j)`,
/// `i ≠ j`, make the nodes of DOF i and DOF j neighbours): `perm[new] = old`.
pub fn nested_dissection(
    pattern: SymbolicSparseColMatRef<'_, usize>,
    points: &DofPoints,
    opts: DissectionOptions,
) -> Result<Vec<usize>, OrderingError> {
    let n = pattern.ncols();
    if pattern.nrows() != n || points.node.len() != n {
        return Err(OrderingError::Dimension {
            rows: pattern.nrows().max(n),
            dofs: points.node.len(),
        });
    }
    // Local node numbering in order of first appearance, DOFs per node.
    let mut local = vec![usize::MAX; points.points.len()];
    let mut coords: Vec<[f64; 3]> = Vec::new();
    let mut node_of = vec![0usize; n];
    for (dof, &nd) in points.node.iter().enumerate() {
        let Some(p) = points.points.get(nd) else {
            return Err(OrderingError::Node {
                dof,
                node: nd,
                points: points.points.len(),
            });
        };
        if local[nd] == usize::MAX {
            if p.iter().any(|x| !x.is_finite()) {
                return Err(OrderingError::Coordinate { node: nd });
            }
            local[nd] = coords.len();
            coords.push(*p);
        }
        node_of[dof] = local[nd];
    }
    let nn = coords.len();
    let dofs = csr_from_pairs(nn, (0..n).map(|d| (node_of[d], d)));
    let adj = {
        let mut pairs = Vec::new();
        for j in 0..n {
            let nj = node_of[j];
            for &i in pattern.row_idx_of_col_raw(j) {
                let ni = node_of[i];
                if ni != nj {
                    pairs.push((ni, nj));
                    pairs.push((nj, ni));
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        csr_from_pairs(nn, pairs.into_iter())
    };

    let mut order = Vec::with_capacity(nn);
    let mut side = vec![0u8; nn];
    let all: Vec<usize> = (0..nn).collect();
    dissect(all, &coords, &adj, &opts, &mut side, &mut order);
    debug_assert_eq!(order.len(), nn);
    let mut perm = Vec::with_capacity(n);
    for &v in &order {
        perm.extend_from_slice(dofs.row(v));
    }
    Ok(perm)
}

/// The inverse of a permutation (`inv[perm[k]] = k`), or `None` if `perm`
/// is not a permutation of `0..perm.len()`.
pub fn inverse(perm: &[usize]) -> Option<Vec<usize>> {
    let mut inv = vec![usize::MAX; perm.len()];
    for (k, &p) in perm.iter().enumerate() {
        if p >= perm.len() || inv[p] != usize::MAX {
            return None;
        }
        inv[p] = k;
    }
    Some(inv)
}

/// Size and work of a sparse Cholesky / LDLᵀ factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fill {
    /// Entries of L (lower triangle with the diagonal).
    pub nnz: usize,
    /// Multiply–adds of one numeric factorisation, Σⱼ ηⱼ(ηⱼ + 1)/2 over
    /// the columns of L with ηⱼ entries below the diagonal (the updates of
    /// the trailing submatrix; the divisions are not counted).
    pub multiply_adds: f64,
}

/// [`Fill`] of a symbolic factor (simplicial or supernodal).
pub fn factor_fill(chol: &SymbolicCholesky<usize>) -> Fill {
    let mut fill = Fill {
        nnz: 0,
        multiply_adds: 0.0,
    };
    let mut column = |eta: usize| {
        fill.nnz += eta + 1;
        fill.multiply_adds += eta as f64 * (eta as f64 + 1.0) / 2.0;
    };
    match chol.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = s.factor();
            for j in 0..f.ncols() {
                column(
                    f.row_idx()[f.col_range(j)]
                        .iter()
                        .filter(|&&i| i > j)
                        .count(),
                );
            }
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            for sn in 0..s.n_supernodes() {
                let c = s.supernode_end()[sn] - s.supernode_begin()[sn];
                let p = s.supernode(sn).pattern().len();
                for k in 0..c {
                    column(c - 1 - k + p);
                }
            }
        }
    }
    fill
}

/// Compressed rows: `row(v)` lists the values paired with v, ascending.
struct Csr {
    ptr: Vec<usize>,
    idx: Vec<usize>,
}

impl Csr {
    fn row(&self, v: usize) -> &[usize] {
        &self.idx[self.ptr[v]..self.ptr[v + 1]]
    }
}

/// Rows from (row, value) pairs; values keep the order in which they come.
fn csr_from_pairs(nrows: usize, pairs: impl Iterator<Item = (usize, usize)> + Clone) -> Csr {
    let mut ptr = vec![0usize; nrows + 1];
    for (r, _) in pairs.clone() {
        ptr[r + 1] += 1;
    }
    for r in 0..nrows {
        ptr[r + 1] += ptr[r];
    }
    let mut next = ptr.clone();
    let mut idx = vec![0usize; ptr[nrows]];
    for (r, v) in pairs {
        idx[next[r]] = v;
        next[r] += 1;
    }
    Csr { ptr, idx }
}

/// Extent of `set` along each axis.
fn extents(set: &[usize], coords: &[[f64; 3]]) -> [f64; 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &v in set {
        for a in 0..3 {
            lo[a] = lo[a].min(coords[v][a]);
            hi[a] = hi[a].max(coords[v][a]);
        }
    }
    [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]
}

/// `set` sorted along `axis` (ties by index).
fn sorted_along(set: &[usize], coords: &[[f64; 3]], axis: usize) -> Vec<usize> {
    let mut sorted = set.to_vec();
    sorted.sort_by(|&u, &v| coords[u][axis].total_cmp(&coords[v][axis]).then(u.cmp(&v)));
    sorted
}

/// Split of a node set into two halves and their separator.
struct Split {
    left: Vec<usize>,
    right: Vec<usize>,
    sep: Vec<usize>,
}

/// Bisection of `sorted` (sorted along `axis`) by a plane normal to the
/// axis at the gap between distinct coordinates nearest the median, so that
/// a row of nodes with one coordinate (a ring of the tube) is not cut
/// through; with no gap at all, at the median itself. The separator is the
/// boundary of the side where it is smaller (every cut edge then has an
/// end in it). `side` is scratch, 0 on return.
fn split(sorted: &[usize], coords: &[[f64; 3]], axis: usize, adj: &Csr, side: &mut [u8]) -> Split {
    let len = sorted.len();
    let c = |k: usize| coords[sorted[k]][axis];
    let tol = 1e-9 * (c(len - 1) - c(0)).abs();
    let half = len / 2;
    let mut cut = half;
    for d in 0..half {
        if half + d < len && c(half + d) - c(half + d - 1) > tol {
            cut = half + d;
            break;
        }
        if half > d + 1 && c(half - d - 1) - c(half - d - 2) > tol {
            cut = half - d - 1;
            break;
        }
    }
    // side: 1 left, 2 right, 3 separator.
    for (k, &v) in sorted.iter().enumerate() {
        side[v] = if k < cut { 1 } else { 2 };
    }
    let boundary = |s: u8, side: &[u8]| -> Vec<usize> {
        sorted
            .iter()
            .copied()
            .filter(|&v| side[v] == s && adj.row(v).iter().any(|&w| side[w] == 3 - s))
            .collect()
    };
    let bl = boundary(1, side);
    let br = boundary(2, side);
    let sep = if br.len() < bl.len() { br } else { bl };
    for &v in &sep {
        side[v] = 3;
    }
    let left = sorted.iter().copied().filter(|&v| side[v] == 1).collect();
    let right = sorted.iter().copied().filter(|&v| side[v] == 2).collect();
    for &v in sorted {
        side[v] = 0;
    }
    Split { left, right, sep }
}

/// Appends to `order` the nodes of `set`: both halves recursively, then
/// their separator. `side` is scratch (0 outside the current call).
fn dissect(
    set: Vec<usize>,
    coords: &[[f64; 3]],
    adj: &Csr,
    opts: &DissectionOptions,
    side: &mut [u8],
    order: &mut Vec<usize>,
) {
    let ext = extents(&set, coords);
    let mut widest = 0;
    for a in 1..3 {
        if ext[a] > ext[widest] {
            widest = a;
        }
    }
    if set.len() <= opts.leaf_nodes.max(1) {
        order.extend_from_slice(&sorted_along(&set, coords, widest));
        return;
    }
    let mut best = split(
        &sorted_along(&set, coords, widest),
        coords,
        widest,
        adj,
        side,
    );
    if opts.best_axis {
        for (a, &e) in ext.iter().enumerate() {
            if a != widest && e > 0.0 {
                let s = split(&sorted_along(&set, coords, a), coords, a, adj, side);
                if s.sep.len() < best.sep.len() {
                    best = s;
                }
            }
        }
    }
    let Split { left, right, sep } = best;
    dissect(left, coords, adj, opts, side, order);
    dissect(right, coords, adj, opts, side, order);
    order.extend_from_slice(&sep);
}
