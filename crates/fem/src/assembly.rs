//! Sparse assembly of the global stiffness K and consistent mass M.
//!
//! The sparsity pattern (CSC, both triangles, 6×6 node blocks) is computed
//! once in [`Assembly::new`]. Elements are greedily coloured so that no two
//! elements of one colour share a node; colours are assembled one after the
//! other, the elements of a colour in parallel (rayon). Each matrix entry
//! therefore receives its element contributions in a fixed order (colour
//! order, at most one element per colour), so K and M are bit-identical
//! from run to run and for any number of threads.

use std::collections::BTreeMap;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use nalgebra::Vector3;
use rayon::prelude::*;

use crate::error::FemError;
use crate::shell::{self, element_normal, ElementGeometry, ShellSection, MAX_NODES};
use crate::{ElementKind, Mesh};

/// How nodal directors are chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Directors {
    /// Each element uses its own normals: the flat normal at all nodes of a
    /// 4-node or 3-node element (faceted shell), the curved surface's normal
    /// at each node of a 9-node one (not averaged with the neighbours).
    Element,
    /// Area-weighted average of the normals of the elements around a node;
    /// an element whose normal deviates from that average by more than
    /// `crease_deg` degrees (a fold, a T-junction) keeps its own normal.
    Averaged { crease_deg: f64 },
}

impl Default for Directors {
    fn default() -> Self {
        Directors::Averaged { crease_deg: 20.0 }
    }
}

/// A mesh with sections: what assembly needs.
#[derive(Clone, Debug)]
pub struct ShellModel {
    pub mesh: Mesh,
    /// Section of elements whose property has no entry in `sections`.
    pub section: ShellSection,
    /// Sections by property id.
    pub sections: BTreeMap<u32, ShellSection>,
    pub directors: Directors,
}

impl ShellModel {
    /// One section for every element, averaged directors.
    pub fn new(mesh: Mesh, section: ShellSection) -> Self {
        Self {
            mesh,
            section,
            sections: BTreeMap::new(),
            directors: Directors::default(),
        }
    }

    /// The section of element `e`.
    pub fn section_of(&self, e: usize) -> &ShellSection {
        self.sections
            .get(&self.mesh.elements[e].property)
            .unwrap_or(&self.section)
    }

    /// Number of DOFs of the unreduced model (6 per node).
    pub fn ndof(&self) -> usize {
        6 * self.mesh.nodes.len()
    }
}

/// Node count of an element kind.
pub fn node_count(kind: ElementKind) -> usize {
    kind.node_count()
}

/// The precomputed pattern, element colouring and element geometries.
#[derive(Clone, Debug)]
pub struct Assembly {
    symbolic: SymbolicSparseColMat<usize>,
    /// For element e and local nodes (a, b): rank of node a among the
    /// (sorted) neighbours of node b; the block starts at
    /// `col_ptr[6 nb + c] + 6 rank` in column `6 nb + c`.
    ranks: Vec<[u32; 81]>,
    colours: Vec<Vec<usize>>,
    geometry: Vec<ElementGeometry>,
}

struct SharedValues(*mut f64);
// SAFETY: used only to scatter element matrices of one colour, whose
// elements share no node and hence write disjoint entries (see `scatter`).
unsafe impl Sync for SharedValues {}
unsafe impl Send for SharedValues {}

impl SharedValues {
    /// Adds `v` to entry `i`.
    ///
    /// # Safety
    /// `i` must be in bounds and no other thread may access entry `i`
    /// concurrently.
    #[inline]
    unsafe fn add(&self, i: usize, v: f64) {
        *self.0.add(i) += v;
    }
}

impl Assembly {
    /// Checks the model, computes the sparsity pattern, the colouring and
    /// the element geometries (with directors).
    pub fn new(model: &ShellModel) -> Result<Self, FemError> {
        let mesh = &model.mesh;
        let nn = mesh.nodes.len();
        for (p, s) in &model.sections {
            s.validate(*p)?;
        }
        model.section.validate(0)?;
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nn];
        let mut node_elems: Vec<Vec<usize>> = vec![Vec::new(); nn];
        for (e, el) in mesh.elements.iter().enumerate() {
            let n = node_count(el.kind);
            let nodes = &el.nodes[..n];
            for (i, &a) in nodes.iter().enumerate() {
                if a >= nn {
                    return Err(FemError::NodeOutOfRange {
                        element: el.id,
                        node: a,
                        nodes: nn,
                    });
                }
                if nodes[..i].contains(&a) {
                    return Err(FemError::BadElement {
                        element: el.id,
                        reason: format!("node {a} repeats"),
                    });
                }
            }
            for &a in nodes {
                node_elems[a].push(e);
                adj[a].extend_from_slice(nodes);
            }
        }
        for a in adj.iter_mut() {
            a.sort_unstable();
            a.dedup();
        }
        let ndof = 6 * nn;
        let mut col_ptr = Vec::with_capacity(ndof + 1);
        col_ptr.push(0usize);
        let mut row_idx = Vec::new();
        for nbrs in &adj {
            for _ in 0..6 {
                for &m in nbrs {
                    row_idx.extend(6 * m..6 * m + 6);
                }
                col_ptr.push(row_idx.len());
            }
        }
        let symbolic = SymbolicSparseColMat::new_checked(ndof, ndof, col_ptr, None, row_idx);

        let mut ranks = Vec::with_capacity(mesh.elements.len());
        for el in &mesh.elements {
            let n = node_count(el.kind);
            let mut r = [0u32; 81];
            for b in 0..n {
                let nb = &adj[el.nodes[b]];
                for a in 0..n {
                    let pos = nb
                        .binary_search(&el.nodes[a])
                        .map_err(|_| FemError::BadElement {
                            element: el.id,
                            reason: "node missing from its own adjacency".into(),
                        })?;
                    r[MAX_NODES * a + b] = pos as u32;
                }
            }
            ranks.push(r);
        }

        // Greedy colouring.
        let mut colour_of = vec![usize::MAX; mesh.elements.len()];
        let mut colours: Vec<Vec<usize>> = Vec::new();
        let mut used: Vec<usize> = Vec::new();
        for (e, el) in mesh.elements.iter().enumerate() {
            used.clear();
            for &a in &el.nodes[..node_count(el.kind)] {
                for &f in &node_elems[a] {
                    if colour_of[f] != usize::MAX {
                        used.push(colour_of[f]);
                    }
                }
            }
            used.sort_unstable();
            used.dedup();
            let mut c = 0;
            for &u in &used {
                if u == c {
                    c += 1;
                } else if u > c {
                    break;
                }
            }
            colour_of[e] = c;
            if c == colours.len() {
                colours.push(Vec::new());
            }
            colours[c].push(e);
        }

        let geometry = element_geometries(model)?;
        Ok(Self {
            symbolic,
            ranks,
            colours,
            geometry,
        })
    }

    /// The sparsity pattern of K and M (both triangles).
    pub fn symbolic(&self) -> &SymbolicSparseColMat<usize> {
        &self.symbolic
    }

    /// Number of colours of the element colouring.
    pub fn colour_count(&self) -> usize {
        self.colours.len()
    }

    /// Element geometry (corner coordinates and directors) of element `e`.
    pub fn geometry(&self, e: usize) -> &ElementGeometry {
        &self.geometry[e]
    }

    /// Assembles the global stiffness.
    pub fn stiffness(&self, model: &ShellModel) -> Result<SparseColMat<usize, f64>, FemError> {
        let mut val = vec![0.0; self.symbolic.row_idx().len()];
        self.assemble_into(model, Kind::Stiffness, &mut val)?;
        Ok(SparseColMat::new(self.symbolic.clone(), val))
    }

    /// Assembles the global consistent mass.
    pub fn mass(&self, model: &ShellModel) -> Result<SparseColMat<usize, f64>, FemError> {
        let mut val = vec![0.0; self.symbolic.row_idx().len()];
        self.assemble_into(model, Kind::Mass, &mut val)?;
        Ok(SparseColMat::new(self.symbolic.clone(), val))
    }

    /// Assembles the stiffness values into `val` (the pattern's length),
    /// overwriting it.
    pub fn stiffness_values_into(
        &self,
        model: &ShellModel,
        val: &mut [f64],
    ) -> Result<(), FemError> {
        self.assemble_into(model, Kind::Stiffness, val)
    }

    /// Assembles the mass values into `val`, overwriting it.
    pub fn mass_values_into(&self, model: &ShellModel, val: &mut [f64]) -> Result<(), FemError> {
        self.assemble_into(model, Kind::Mass, val)
    }

    fn assemble_into(
        &self,
        model: &ShellModel,
        kind: Kind,
        val: &mut [f64],
    ) -> Result<(), FemError> {
        let nnz = self.symbolic.row_idx().len();
        if val.len() != nnz {
            return Err(FemError::BufferSize {
                expected: nnz,
                found: val.len(),
            });
        }
        val.fill(0.0);
        let col_ptr = self.symbolic.col_ptr();
        let shared = SharedValues(val.as_mut_ptr());
        let shared = &shared;
        for colour in &self.colours {
            colour.par_iter().try_for_each_init(
                || vec![0.0f64; 6 * MAX_NODES * 6 * MAX_NODES],
                |buf, &e| -> Result<(), FemError> {
                    let el = &model.mesh.elements[e];
                    let n = node_count(el.kind);
                    let nd = 6 * n;
                    let k = &mut buf[..nd * nd];
                    let section = model.section_of(e);
                    let geo = &self.geometry[e];
                    let res = match (kind, el.kind) {
                        (Kind::Stiffness, ElementKind::Quad4) => {
                            shell::mitc4::stiffness_into(geo, section, k)
                        }
                        (Kind::Mass, ElementKind::Quad4) => {
                            shell::mitc4::mass_into(geo, section, k)
                        }
                        (Kind::Stiffness, ElementKind::Quad9) => {
                            shell::mitc9::stiffness_into(geo, section, k)
                        }
                        (Kind::Mass, ElementKind::Quad9) => {
                            shell::mitc9::mass_into(geo, section, k)
                        }
                        (Kind::Stiffness, ElementKind::Tri3) => {
                            shell::mitc3::stiffness_into(geo, section, k)
                        }
                        (Kind::Mass, ElementKind::Tri3) => shell::mitc3::mass_into(geo, section, k),
                    };
                    res.map_err(|err| FemError::BadElement {
                        element: el.id,
                        reason: err.to_string(),
                    })?;
                    let ranks = &self.ranks[e];
                    for b in 0..n {
                        let nb = el.nodes[b];
                        for cb in 0..6 {
                            let col = 6 * b + cb;
                            let start = col_ptr[6 * nb + cb];
                            for a in 0..n {
                                let base = start + 6 * ranks[MAX_NODES * a + b] as usize;
                                for ca in 0..6 {
                                    let row = 6 * a + ca;
                                    // SAFETY: `base + ca < nnz` by construction of
                                    // the pattern; within one colour no two
                                    // elements share a node, so no two threads
                                    // write the same (node a, node b) block.
                                    unsafe { shared.add(base + ca, k[row * nd + col]) };
                                }
                            }
                        }
                    }
                    Ok(())
                },
            )?;
        }
        Ok(())
    }
}

#[derive(Clone, Copy)]
enum Kind {
    Stiffness,
    Mass,
}

/// Element geometries with directors chosen as `model.directors` says.
fn element_geometries(model: &ShellModel) -> Result<Vec<ElementGeometry>, FemError> {
    let mesh = &model.mesh;
    let mut geos = Vec::with_capacity(mesh.elements.len());
    // The element's own normal at each node: the flat normal of a linear
    // element, the curved surface's normal at the node of a 9-node one.
    let mut normals = Vec::with_capacity(mesh.elements.len());
    for el in &mesh.elements {
        let n = node_count(el.kind);
        let x = node_points(mesh, el);
        let mut g = ElementGeometry::flat(&x, n);
        let own = g.node_normals(n);
        if own[..n].contains(&Vector3::zeros()) {
            return Err(FemError::BadElement {
                element: el.id,
                reason: "zero area".into(),
            });
        }
        g.director[..n].copy_from_slice(&own[..n]);
        normals.push(own);
        geos.push(g);
    }
    if let Directors::Averaged { crease_deg } = model.directors {
        let cos_crease = crease_deg.to_radians().cos();
        let mut avg = vec![Vector3::<f64>::zeros(); mesh.nodes.len()];
        for (e, el) in mesh.elements.iter().enumerate() {
            let n = node_count(el.kind);
            let area = approx_area(&geos[e].x, n);
            for (k, &a) in el.nodes[..n].iter().enumerate() {
                avg[a] += normals[e][k] * area;
            }
        }
        for v in avg.iter_mut() {
            let l = v.norm();
            if l > 0.0 {
                *v *= 1.0 / l;
            }
        }
        for (e, el) in mesh.elements.iter().enumerate() {
            let n = node_count(el.kind);
            for (k, &node) in el.nodes[..n].iter().enumerate() {
                let v = avg[node];
                if v.dot(&normals[e][k]) >= cos_crease {
                    geos[e].director[k] = v;
                }
            }
        }
    }
    Ok(geos)
}

fn approx_area(x: &[Vector3<f64>; MAX_NODES], n: usize) -> f64 {
    let c = if n == 4 || n == 9 {
        (x[2] - x[0]).cross(&(x[3] - x[1]))
    } else {
        (x[1] - x[0]).cross(&(x[2] - x[0]))
    };
    0.5 * c.norm()
}

/// The coordinates of an element's nodes (unused entries zero).
fn node_points(mesh: &Mesh, el: &crate::Element) -> [[f64; 3]; MAX_NODES] {
    let mut x = [[0.0; 3]; MAX_NODES];
    let n = node_count(el.kind);
    for (xk, &node) in x.iter_mut().zip(&el.nodes[..n]) {
        *xk = mesh.nodes[node];
    }
    x
}

/// Unit normal of element `e` of `mesh` (flat approximation).
pub fn normal_of(mesh: &Mesh, e: usize) -> Vector3<f64> {
    let el = &mesh.elements[e];
    let g = ElementGeometry::flat(&node_points(mesh, el), node_count(el.kind));
    element_normal(&g.x, node_count(el.kind))
}
