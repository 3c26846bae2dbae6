//! `clonk_h5`: the HDF5 files clonk writes and reads.
//!
//! An in-memory tree of groups, datasets and attributes ([`H5File`]),
//! serialised through the pure-Rust `hdf5-pure` crate (no C libhdf5) in a
//! layout that libhdf5 1.x and 2.x, h5py and h5dump read at every size
//! ([`file`]), the clonk file kinds and the members each must hold
//! ([`FileKind`], `docs/hdf5-schema.md`), the names that may stand in an
//! object path or a file name ([`check_name`]), and the atomic-write
//! discipline of every clonk output ([`output`]).
//!
//! The subset: nested groups; `f64`, `i64`, `u32` datasets of rank 1 or 2
//! (row-major, shape recorded); string datasets; scalar and array
//! attributes of `f64`, `i64` and strings. Every dataset carries `unit` and
//! `description` attributes and the root carries `clonk_schema`
//! ([`SCHEMA_VERSION`]).
//!
//! ```
//! use clonk_h5::{Attr, H5File};
//! let mut f = H5File::new();
//! f.add_f64("run/time", &[0.0, 1e-3, 2e-3], &[3], "s", "sample times").unwrap();
//! f.add_f64("modes/shapes", &[1.0, 0.0, 0.0, 1.0], &[2, 2], "1", "mass-normalised").unwrap();
//! f.set_attr("run", "integrator", Attr::Str("HHT-alpha".into())).unwrap();
//! let dir = std::env::temp_dir().join(format!("clonk_h5_doc_{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("doc.h5");
//! f.write(&path).unwrap();
//! let back = H5File::read(&path).unwrap();
//! assert_eq!(back, f);
//! assert_eq!(back.f64("modes/shapes").unwrap().1, &[2, 2]);
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

pub mod error;
pub mod file;
pub mod name;
pub mod output;
pub mod tree;

pub use error::{H5Error, Result};
pub use file::MAX_CHUNK_DIM;
pub use name::{check_name, unique_file_stems};
pub use output::{prepare_output_dir, prepare_output_file, write_atomic, TempFile};
pub use tree::{
    Attr, Data, Dataset, FileKind, Group, H5File, KIND_ATTR, SCHEMA_ATTR, SCHEMA_VERSION,
    UNIT_DIMENSIONLESS, UNIT_NONE,
};
