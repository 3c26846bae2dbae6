//! The one error type of the signal crate.

use std::path::PathBuf;

/// Everything that can go wrong in `clonk_signal`, with the file, line,
/// column, object path or argument that caused it.
#[derive(Debug, thiserror::Error)]
pub enum SignalError {
    /// The operating system refused a file operation.
    #[error("{}: cannot {action}: {source}", file.display())]
    Io {
        file: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A text recording (CSV, UFF58) is malformed at a given place.
    /// `line` and `column` are 1-based; `column` counts fields in CSV and
    /// characters in fixed-width formats.
    #[error("{}:{line}:{column}: {reason}", file.display())]
    Parse {
        file: PathBuf,
        line: usize,
        column: usize,
        reason: String,
    },
    /// A binary recording (WAV) is malformed at a byte offset.
    #[error("{}: byte {offset}: {reason}", file.display())]
    Binary {
        file: PathBuf,
        offset: u64,
        reason: String,
    },
    /// A recording's samples are unusable at a place that has no line
    /// (an HDF5 dataset and sample, a binary UFF dataset and point): the
    /// place names the object and sample, the reason the defect.
    #[error("{}: {place}: {reason}", file.display())]
    Data {
        file: PathBuf,
        place: String,
        reason: String,
    },
    /// A file is readable in its format but holds no recording layout this
    /// crate knows (e.g. HDF5 without a `time` dataset); the reason names
    /// what was found.
    #[error("{}: {reason}", file.display())]
    Layout { file: PathBuf, reason: String },
    /// A recording has no channel of the requested name.
    #[error("{}: no channel {name:?}; channels: {}", file.display(), available.join(", "))]
    UnknownChannel {
        file: PathBuf,
        name: String,
        available: Vec<String>,
    },
    /// A file's extension names no recording format this crate reads.
    #[error("{}: unknown recording format {extension:?} (csv, txt, wav, uff, unv, h5, hdf5)", file.display())]
    UnknownFormat { file: PathBuf, extension: String },
    /// An HDF5 file or tree (the clonk HDF5 layer).
    #[error(transparent)]
    H5(#[from] clonk_h5::H5Error),
    /// A signal-processing call got arguments it cannot work with.
    #[error("{function}: {reason}")]
    InvalidInput {
        function: &'static str,
        reason: String,
    },
    /// A plot could not be drawn or saved.
    #[error("{}: plot failed: {reason}", file.display())]
    Plot { file: PathBuf, reason: String },
}

/// Short alias used throughout the crate.
pub type Result<T> = std::result::Result<T, SignalError>;

pub(crate) fn invalid(function: &'static str, reason: impl Into<String>) -> SignalError {
    SignalError::InvalidInput {
        function,
        reason: reason.into(),
    }
}
