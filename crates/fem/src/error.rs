//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in shell assembly, constraints and solves.
#[derive(Debug, Error)]
pub enum FemError {
    /// An element refers to a node index outside the mesh.
    #[error("element {element}: node index {node} is outside the mesh ({nodes} nodes)")]
    NodeOutOfRange {
        element: u64,
        node: usize,
        nodes: usize,
    },
    /// An element's corner nodes repeat or its geometry is degenerate.
    #[error("element {element}: {reason}")]
    BadElement { element: u64, reason: String },
    /// Degenerate geometry found inside an element kernel (the caller adds
    /// the element id via [`FemError::BadElement`]).
    #[error("degenerate element geometry: {reason}")]
    DegenerateGeometry { reason: String },
    /// A section (material and thickness) is out of physical range.
    #[error("property {property}: {reason}")]
    InvalidSection { property: u32, reason: String },
    /// An element's property has no section.
    #[error("element {element}: no section for property {property}")]
    MissingSection { element: u64, property: u32 },
    /// A caller's buffer has the wrong length.
    #[error("buffer of length {found}, expected {expected}")]
    BufferSize { expected: usize, found: usize },
    /// Boundary conditions or RBE2 ties contradict each other.
    #[error("node {node}: {reason}")]
    Constraint { node: usize, reason: String },
    /// A vector or matrix does not match the model's DOF count.
    #[error("{what}: dimension {found}, expected {expected}")]
    Dimension {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// Sparse matrix construction failed.
    #[error("sparse matrix construction failed: {0}")]
    Sparse(String),
    /// The reduced stiffness is not positive definite (a mechanism or a
    /// rigid-body motion is left unconstrained).
    #[error("static solve: reduced stiffness ({dofs} DOFs) is not positive definite: {reason}")]
    NotPositiveDefinite { dofs: usize, reason: String },
}
