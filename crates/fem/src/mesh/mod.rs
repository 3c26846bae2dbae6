//! Mesh files: Gmsh MSH 4.1 / 2.2 ASCII and NASTRAN bulk data readers, a
//! Gmsh 4.1 writer, and a structured tube generator.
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

/// Read a mesh, choosing the format by extension: `.msh` (Gmsh 4.1 or 2.2
/// ASCII), `.bdf`, `.nas`, `.dat` (NASTRAN bulk data).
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

/// Read a whole file, with the path in the error.
pub(crate) fn read_text(path: &Path) -> Result<String, MeshError> {
    std::fs::read_to_string(path).map_err(|source| MeshError::Io {
        file: path.to_path_buf(),
        source,
    })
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
