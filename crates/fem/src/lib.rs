//! Shell finite elements for thin-walled driveline tubes.
//!
//! Conventions: SI units throughout (m, kg, s, N, Pa); six degrees of freedom
//! per node, ordered `ux uy uz rx ry rz`; node indices are positions in
//! [`Mesh::nodes`], never the file's node ids (those stay in
//! [`Mesh::node_ids`] for messages and output).
//!
//! Data flow: a mesh file is read into a [`Mesh`] (`mesh` module), a
//! [`ShellModel`] adds material and thickness, assembly produces sparse K and
//! M, boundary conditions and RBE2 ties are applied by a transformation
//! `u = T u_r`, the eigen solver returns modes, and `classify` names them.

pub mod assembly;
pub mod constraints;
pub mod error;
pub mod shell;
pub mod static_solve;

mod rng;

pub use assembly::{Assembly, Directors, ShellModel};
pub use constraints::{Constraints, Dof, Reduction};
pub use error::FemError;
pub use shell::ShellSection;

use std::collections::BTreeMap;
use std::path::PathBuf;

/// The element types the shell model knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// 4-node quadrilateral shell (MITC4).
    Quad4,
    /// 9-node quadrilateral shell (MITC9), nodes in Gmsh order: corners,
    /// edge midpoints, centre.
    Quad9,
    /// 3-node triangular shell (MITC3).
    Tri3,
}

impl ElementKind {
    /// Nodes of one element of this kind.
    pub fn node_count(self) -> usize {
        match self {
            ElementKind::Quad4 => 4,
            ElementKind::Quad9 => 9,
            ElementKind::Tri3 => 3,
        }
    }

    /// Corner nodes (the first ones of every kind).
    pub fn corner_count(self) -> usize {
        match self {
            ElementKind::Quad4 | ElementKind::Quad9 => 4,
            ElementKind::Tri3 => 3,
        }
    }
}

/// One shell element: its kind, node indices (into [`Mesh::nodes`]; only the
/// first [`ElementKind::node_count`] are used) and property id.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    pub kind: ElementKind,
    pub nodes: [usize; shell::MAX_NODES],
    /// Property id (PSHELL id or Gmsh physical tag); 0 when the file has none.
    pub property: u32,
    /// The element's id in the source file, for messages.
    pub id: u64,
}

/// Pads a node list to the fixed array of [`Element::nodes`] (unused
/// entries 0).
pub fn element_nodes(nodes: &[usize]) -> [usize; shell::MAX_NODES] {
    let mut out = [0; shell::MAX_NODES];
    out[..nodes.len()].copy_from_slice(nodes);
    out
}

/// A two- or three-node line element (edge rings in Gmsh files); kept so
/// that a mesh written back to Gmsh keeps its rings as curves.
#[derive(Clone, Debug, PartialEq)]
pub struct LineElement {
    /// End node indices into [`Mesh::nodes`].
    pub nodes: [usize; 2],
    /// The midpoint node of a quadratic (3-node) line.
    pub mid: Option<usize>,
    /// The element's id in the source file.
    pub id: u64,
}

/// A named set of nodes and elements (a Gmsh physical group, a NASTRAN SET
/// or SPC1 set).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Group {
    pub nodes: Vec<usize>,
    pub elements: Vec<usize>,
}

/// An RBE2 rigid tie: the slave nodes follow the master node rigidly in all
/// six components.
#[derive(Clone, Debug, PartialEq)]
pub struct Rbe2 {
    pub id: u64,
    pub master: usize,
    pub slaves: Vec<usize>,
}

/// A single-point constraint from the file: `components` holds the fixed
/// DOFs (0..6) of `nodes`.
#[derive(Clone, Debug, PartialEq)]
pub struct Spc {
    pub set: u64,
    pub components: Vec<u8>,
    pub nodes: Vec<usize>,
}

/// Material and thickness read from a file (NASTRAN MAT1/PSHELL).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FileProperty {
    pub thickness: Option<f64>,
    pub material: Option<Material>,
}

/// Isotropic linear-elastic material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus (Pa).
    pub e: f64,
    /// Poisson's ratio.
    pub nu: f64,
    /// Density (kg/m³).
    pub rho: f64,
}

impl Material {
    /// Shear modulus G = E / (2 (1 + ν)).
    pub fn shear_modulus(&self) -> f64 {
        self.e / (2.0 * (1.0 + self.nu))
    }
}

/// A shell mesh as read from a file or generated.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Node coordinates (m).
    pub nodes: Vec<[f64; 3]>,
    /// The file's id of each node, parallel to `nodes`.
    pub node_ids: Vec<u64>,
    pub elements: Vec<Element>,
    /// Line elements (not part of the shell model; they define groups).
    pub lines: Vec<LineElement>,
    /// Named groups, by name (Gmsh physical names; NASTRAN sets as `set<id>`).
    pub groups: BTreeMap<String, Group>,
    pub rbe2: Vec<Rbe2>,
    pub spc: Vec<Spc>,
    /// Properties by property id, as given by the file.
    pub properties: BTreeMap<u32, FileProperty>,
    /// The file the mesh came from, for messages.
    pub source: Option<PathBuf>,
}

pub mod classify;
pub mod cyclic;
pub mod eigen;
pub mod mesh;
pub mod modal;
pub mod ordering;
