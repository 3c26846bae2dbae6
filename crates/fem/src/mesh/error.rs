//! Errors of the mesh readers, writers and generator.

use std::path::PathBuf;

/// A mesh file could not be read or written. Every variant names the file;
/// those raised while parsing also name the line (1-based) and the card or
/// section being read.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{}: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: unknown mesh format '{extension}' (expected .msh, .bdf, .nas or .dat)", file.display())]
    UnknownFormat { file: PathBuf, extension: String },
    /// Malformed content: a field that does not parse, a wrong count, an
    /// unsupported option.
    #[error("{}:{line}: {card}: {message}", file.display())]
    Syntax {
        file: PathBuf,
        line: usize,
        card: String,
        message: String,
    },
    /// Malformed binary data: the place is a byte offset from the start of
    /// the file.
    #[error("{}: byte {offset}: {card}: {message}", file.display())]
    Binary {
        file: PathBuf,
        offset: usize,
        card: String,
        message: String,
    },
    /// An entity refers to one that the file does not define.
    #[error("{}:{line}: {card} {id} refers to {target_card} {target}, which is not defined", file.display())]
    Undefined {
        file: PathBuf,
        line: usize,
        card: String,
        id: u64,
        target_card: String,
        target: u64,
    },
    /// An id defined twice.
    #[error("{}:{line}: {card} {id} is defined twice (first at line {first_line})", file.display())]
    Duplicate {
        file: PathBuf,
        line: usize,
        card: String,
        id: u64,
        first_line: usize,
    },
    /// The file ends inside a section.
    #[error("{}:{line}: section ${section} is not closed: the file ends before ${end}", file.display())]
    Truncated {
        file: PathBuf,
        line: usize,
        section: String,
        end: String,
    },
    /// An element type the shell model cannot use.
    #[error("{}:{line}: {card}: element type {element_type} is not supported (shells: 3 = quad4, 2 = tri3; groups: 1 = line, 15 = point)", file.display())]
    UnsupportedElement {
        file: PathBuf,
        line: usize,
        card: String,
        element_type: String,
    },
    /// Invalid generator input.
    #[error("tube mesh: {0}")]
    Spec(String),
}
