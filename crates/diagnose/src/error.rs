//! The one error type of the diagnose crate.

use std::path::PathBuf;

/// Everything that can go wrong in `clonk_diagnose`, naming the parameter,
/// target, channel, file or argument at fault.
#[derive(Debug, thiserror::Error)]
pub enum DiagnoseError {
    /// A parameter definition is unusable (initial value outside its
    /// bounds, empty interval, non-finite value, duplicate name).
    #[error("parameter {name:?}: {reason}")]
    Parameter { name: String, reason: String },
    /// The model (the user closure) failed at the initial point, where the
    /// solver has nothing to fall back on.
    #[error("model failed at the initial parameters ({params}): {reason}")]
    InitialEvaluation { params: String, reason: String },
    /// The model returned a residual vector of another length than at the
    /// first evaluation, or non-finite residuals at the initial point.
    #[error("residuals: {reason}")]
    Residual { reason: String },
    /// A target cannot be compared with the simulated response.
    #[error("target {target:?}: {reason}")]
    Target { target: String, reason: String },
    /// A sweep specification (axis, shard) is malformed.
    #[error("{item}: {reason}")]
    Spec { item: String, reason: String },
    /// Sweep files that cannot be merged, or a sweep file that is not one.
    #[error("{}: {reason}", file.display())]
    SweepFile { file: PathBuf, reason: String },
    /// Shards that do not belong to one sweep.
    #[error("merge refused: {reason}")]
    Merge { reason: String },
    /// An impact-analysis call got signals it cannot work with.
    #[error("{function}: {reason}")]
    InvalidInput {
        function: &'static str,
        reason: String,
    },
    /// The HDF5 layer failed (file, object and reason inside).
    #[error(transparent)]
    H5(#[from] clonk_h5::H5Error),
    /// The operating system refused a file operation.
    #[error("{}: cannot {action}: {source}", file.display())]
    Io {
        file: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
}

/// Short alias used throughout the crate.
pub type Result<T> = std::result::Result<T, DiagnoseError>;
