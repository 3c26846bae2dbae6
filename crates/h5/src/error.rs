//! The one error type of the HDF5 layer.

use std::path::PathBuf;

/// Everything that can go wrong reading, building or writing a clonk HDF5
/// file, with the file and the object path at fault.
#[derive(Debug, thiserror::Error)]
pub enum H5Error {
    /// The operating system refused a file operation.
    #[error("{}: cannot {action}: {source}", file.display())]
    Io {
        file: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A file is not a readable HDF5 file (truncated, corrupt, another
    /// format), or is HDF5 but not of the kind that was asked for.
    #[error("{}: not a readable HDF5 file: {reason}", file.display())]
    File { file: PathBuf, reason: String },
    /// An object inside an HDF5 file cannot be read or lacks something the
    /// clonk schema requires.
    #[error("{}: {object}: {reason}", file.display())]
    Object {
        file: PathBuf,
        object: String,
        reason: String,
    },
    /// An HDF5 tree being built in memory is inconsistent (name clash,
    /// shape not matching the data, missing object, a name no reader can
    /// use).
    #[error("HDF5 tree: {path}: {reason}")]
    Tree { path: String, reason: String },
    /// A file would exceed what the layer writes (see [`crate::limits`]).
    #[error("{}: {reason}", file.display())]
    TooLarge { file: PathBuf, reason: String },
}

/// Short alias used throughout the crate.
pub type Result<T> = std::result::Result<T, H5Error>;

pub(crate) fn tree_err(path: &str, reason: impl Into<String>) -> H5Error {
    H5Error::Tree {
        path: path.to_string(),
        reason: reason.into(),
    }
}
