//! Mesh files: Gmsh MSH 4.1 / 2.2 (ASCII and binary) and NASTRAN bulk data
//! readers, a Gmsh 4.1 writer, and a structured tube generator.
//!
//! Readers take files as bytes and never panic on bad input: every error
//! names the file, the line (or byte offset in binary data) and the item,
//! and counts are checked against what is left of the file before anything
//! is allocated for them.
//!
//! Readers keep file ids in [`Mesh::node_ids`] and [`Element::id`] for
//! messages; everything else refers to nodes by index. Group node lists are
//! sorted and free of duplicates.
//!
//! [`Element::id`]: crate::Element::id

pub mod error;
pub mod gmsh;
pub mod nastran;
pub mod tube;

use std::io::Write;
use std::path::{Path, PathBuf};

pub use error::MeshError;

use crate::Mesh;

/// Read a mesh, choosing the format by extension: `.msh` (Gmsh 4.1 or 2.2,
/// ASCII or binary), `.bdf`, `.nas`, `.dat` (NASTRAN bulk data).
pub fn read(path: &Path) -> Result<Mesh, MeshError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "msh" => gmsh::read(path),
        "bdf" | "nas" | "dat" => nastran::read(path),
        _ => Err(MeshError::UnknownFormat {
            file: path.to_path_buf(),
            extension: ext,
        }),
    }
}

/// Read a whole file as bytes, with the path in the error.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, MeshError> {
    std::fs::read(path).map_err(|source| MeshError::Io {
        file: path.to_path_buf(),
        source,
    })
}

/// A piece of file text for a message: at most 40 characters, control
/// characters escaped.
pub(crate) fn shown(s: &str) -> String {
    let mut out: String = s.chars().take(40).flat_map(char::escape_debug).collect();
    if s.chars().nth(40).is_some() {
        out.push('…');
    }
    out
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder,
/// flushed to disk, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), MeshError> {
    let io = |source| MeshError::Io {
        file: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

impl Mesh {
    /// The group of this name, if any.
    pub fn group(&self, name: &str) -> Option<&crate::Group> {
        self.groups.get(name)
    }
}
