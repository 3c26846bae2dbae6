//! The crate's error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong in a reduction or with a superelement file.
#[derive(Debug, Error)]
pub enum CmsError {
    /// The shell model could not be assembled or constrained.
    #[error("component {component}: {source}")]
    Fem {
        component: String,
        #[source]
        source: clonk_fem::FemError,
    },
    /// The fixed-interface eigen solve failed.
    #[error("component {component}: fixed-interface modes: {source}")]
    Eigen {
        component: String,
        #[source]
        source: clonk_fem::eigen::EigenError,
    },
    /// An interface or output node is not usable.
    #[error("component {component}: {item}: {reason}")]
    Node {
        component: String,
        item: String,
        reason: String,
    },
    /// The requested mode set cannot be built.
    #[error("component {component}: mode selection {selection}: {reason}")]
    Selection {
        component: String,
        selection: String,
        reason: String,
    },
    /// A numerical step failed (a factorisation, a dense eigen solve).
    #[error("component {component}: {step}: {reason}")]
    Numerical {
        component: String,
        step: &'static str,
        reason: String,
    },
    /// A superelement file cannot be read or written, or breaks the schema.
    #[error("{}: {reason}", file.display())]
    File { file: PathBuf, reason: String },
}
