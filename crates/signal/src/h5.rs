//! The clonk HDF5 layer: an in-memory tree of groups, datasets and
//! attributes, written to and read from HDF5 files through the pure-Rust
//! `hdf5-pure` crate (no C libhdf5).
//!
//! The subset: nested groups; `f64`, `i64`, `u32` datasets of rank 1 or 2
//! (row-major, shape recorded); string datasets; scalar and array
//! attributes of `f64`, `i64` and strings. Every dataset carries `unit` and
//! `description` attributes and the root carries `clonk_schema`
//! ([`SCHEMA_VERSION`]); the schema is in `docs/hdf5-schema.md`.
//!
//! Writing goes to a temporary file in the target directory that is renamed
//! over the target only once it is complete, so a reader never sees a
//! half-written file. Numeric datasets are stored chunked with the
//! fletcher32 checksum filter (which libhdf5 and h5py verify too), so that
//! a flipped data byte is refused on reading rather than returned.
//!
//! ```
//! use clonk_signal::h5::{H5File, Attr};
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

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use hdf5_pure::{AttrValue, DType, FileBuilder, GroupBuilder};

use crate::error::{Result, SignalError};

/// Version of the clonk HDF5 schema written by this crate, stored as the
/// root attribute `clonk_schema`.
pub const SCHEMA_VERSION: i64 = 1;

/// Name of the root attribute carrying the schema version.
pub const SCHEMA_ATTR: &str = "clonk_schema";

/// Unit string of dimensionless quantities.
pub const UNIT_DIMENSIONLESS: &str = "1";

/// Unit string of labels, names and indices (not a physical quantity).
pub const UNIT_NONE: &str = "-";

/// Name of the root attribute naming the kind of file.
pub const KIND_ATTR: &str = "clonk_file";

/// The kinds of clonk file (docs/hdf5-schema.md), named by the root
/// attribute `clonk_file`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    Run,
    Modes,
    Superelement,
    Sweep,
}

impl FileKind {
    /// The value of `clonk_file`.
    pub fn as_str(self) -> &'static str {
        match self {
            FileKind::Run => "run",
            FileKind::Modes => "modes",
            FileKind::Superelement => "superelement",
            FileKind::Sweep => "sweep",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        [Self::Run, Self::Modes, Self::Superelement, Self::Sweep]
            .into_iter()
            .find(|k| k.as_str() == s)
    }
}

/// Elements per chunk of a numeric dataset (64 Ki elements, 512 KiB of f64).
const CHUNK_ELEMENTS: usize = 65_536;

/// An attribute value.
#[derive(Debug, Clone, PartialEq)]
pub enum Attr {
    F64(f64),
    I64(i64),
    Str(String),
    F64s(Vec<f64>),
    I64s(Vec<i64>),
    Strs(Vec<String>),
}

impl Attr {
    /// The string, if this is a string attribute.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Attr::Str(s) => Some(s),
            _ => None,
        }
    }
    /// The integer, if this is an integer attribute.
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Attr::I64(v) => Some(*v),
            _ => None,
        }
    }
    /// The number, if this is a numeric scalar attribute.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Attr::F64(v) => Some(*v),
            Attr::I64(v) => Some(*v as f64),
            _ => None,
        }
    }
}

/// The elements of a dataset, flat in row-major order.
#[derive(Debug, Clone)]
pub enum Data {
    F64(Vec<f64>),
    I64(Vec<i64>),
    U32(Vec<u32>),
    Str(Vec<String>),
}

impl PartialEq for Data {
    /// Bit-wise equality: `NaN == NaN` and `0.0 != -0.0`, as a round trip
    /// through a file must preserve.
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Data::F64(a), Data::F64(b)) => {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
            }
            (Data::I64(a), Data::I64(b)) => a == b,
            (Data::U32(a), Data::U32(b)) => a == b,
            (Data::Str(a), Data::Str(b)) => a == b,
            _ => false,
        }
    }
}

impl Data {
    fn len(&self) -> usize {
        match self {
            Data::F64(v) => v.len(),
            Data::I64(v) => v.len(),
            Data::U32(v) => v.len(),
            Data::Str(v) => v.len(),
        }
    }
    fn kind(&self) -> &'static str {
        match self {
            Data::F64(_) => "f64",
            Data::I64(_) => "i64",
            Data::U32(_) => "u32",
            Data::Str(_) => "string",
        }
    }
}

/// A dataset: shape (rank 1 or 2), data, attributes.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub shape: Vec<usize>,
    pub data: Data,
    pub attrs: BTreeMap<String, Attr>,
}

impl Dataset {
    /// The `unit` attribute.
    pub fn unit(&self) -> Option<&str> {
        self.attrs.get("unit").and_then(Attr::as_str)
    }
    /// The `description` attribute.
    pub fn description(&self) -> Option<&str> {
        self.attrs.get("description").and_then(Attr::as_str)
    }
}

/// A group: attributes, child groups and datasets, each keyed by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Group {
    pub attrs: BTreeMap<String, Attr>,
    pub groups: BTreeMap<String, Group>,
    pub datasets: BTreeMap<String, Dataset>,
}

/// A whole clonk HDF5 file held in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct H5File {
    pub root: Group,
}

impl Default for H5File {
    fn default() -> Self {
        Self::new()
    }
}

fn tree_err(path: &str, reason: impl Into<String>) -> SignalError {
    SignalError::Tree {
        path: path.to_string(),
        reason: reason.into(),
    }
}

/// Split `"a/b/c"` (leading `/` allowed) into its names, refusing empty
/// or dot names.
fn split_path(path: &str) -> Result<Vec<&str>> {
    let trimmed = path.strip_prefix('/').unwrap_or(path);
    if trimmed.is_empty() {
        return Ok(Vec::new());
    }
    let parts: Vec<&str> = trimmed.split('/').collect();
    for p in &parts {
        if p.is_empty() || *p == "." || *p == ".." {
            return Err(tree_err(path, format!("invalid name {p:?} in path")));
        }
    }
    Ok(parts)
}

impl H5File {
    /// An empty file whose root carries `clonk_schema = SCHEMA_VERSION`.
    pub fn new() -> Self {
        let mut root = Group::default();
        root.attrs
            .insert(SCHEMA_ATTR.to_string(), Attr::I64(SCHEMA_VERSION));
        Self { root }
    }

    /// An empty file of the given kind: `clonk_schema`, `clonk_file` and
    /// `clonk_version` set at the root.
    pub fn of_kind(kind: FileKind) -> Self {
        let mut f = Self::new();
        f.root
            .attrs
            .insert(KIND_ATTR.to_string(), Attr::Str(kind.as_str().to_string()));
        f.root.attrs.insert(
            "clonk_version".to_string(),
            Attr::Str(env!("CARGO_PKG_VERSION").to_string()),
        );
        f
    }

    /// The kind named by the root attribute `clonk_file`.
    pub fn kind(&self) -> Result<FileKind> {
        let s = self
            .root
            .attrs
            .get(KIND_ATTR)
            .and_then(Attr::as_str)
            .ok_or_else(|| tree_err("/", "root attribute clonk_file missing"))?;
        FileKind::parse(s).ok_or_else(|| {
            tree_err(
                "/",
                format!("clonk_file {s:?} is not run, modes, superelement or sweep"),
            )
        })
    }

    /// Check the members the schema requires for the file's kind and that
    /// their shapes agree with each other.
    pub fn check_kind(&self) -> Result<()> {
        let len = |p: &str| -> Result<usize> { Ok(self.dataset(p)?.shape[0]) };
        let shape = |p: &str| -> Result<Vec<usize>> { Ok(self.dataset(p)?.shape.clone()) };
        let expect = |p: &str, got: Vec<usize>, want: Vec<usize>| -> Result<()> {
            if got == want {
                Ok(())
            } else {
                Err(tree_err(
                    p,
                    format!("shape {got:?}, the schema needs {want:?}"),
                ))
            }
        };
        match self.kind()? {
            FileKind::Run => {
                let n = len("run/time")?;
                for name in self.group("run/sensors")?.datasets.keys() {
                    let p = format!("run/sensors/{name}");
                    expect(&p, shape(&p)?, vec![n])?;
                }
                if let Ok(g) = self.group("run/events") {
                    let e = len("run/events/time")?;
                    for name in g.datasets.keys() {
                        let p = format!("run/events/{name}");
                        expect(&p, shape(&p)?, vec![e])?;
                    }
                }
            }
            FileKind::Modes => {
                let m = len("modes/frequency")?;
                let rows = shape("modes/shapes")?;
                let (n, _) = self.u32("modes/n")?;
                let (mm, _) = self.u32("modes/m")?;
                expect("modes/n", vec![n.len()], vec![1])?;
                expect("modes/m", vec![mm[0] as usize], vec![m])?;
                expect("modes/shapes", rows, vec![n[0] as usize, m])?;
                expect("modes/kind", shape("modes/kind")?, vec![m])?;
            }
            FileKind::Superelement => {
                let r = len("superelement/dof_names")?;
                expect("superelement/M", shape("superelement/M")?, vec![r, r])?;
                expect("superelement/K", shape("superelement/K")?, vec![r, r])?;
                expect(
                    "superelement/invariants/mass",
                    shape("superelement/invariants/mass")?,
                    vec![1],
                )?;
            }
            FileKind::Sweep => {
                let c = len("sweep/status")?;
                let p = len("sweep/parameters/names")?;
                let k = len("sweep/metrics/names")?;
                expect(
                    "sweep/parameters/values",
                    shape("sweep/parameters/values")?,
                    vec![c, p],
                )?;
                expect(
                    "sweep/metrics/values",
                    shape("sweep/metrics/values")?,
                    vec![c, k],
                )?;
            }
        }
        Ok(())
    }

    /// Read a clonk file that must be of `kind` and satisfy
    /// [`H5File::check_kind`].
    pub fn read_kind(path: &Path, kind: FileKind) -> Result<Self> {
        let f = Self::read(path)?;
        let file_err = |reason: String| SignalError::Hdf5File {
            file: path.to_path_buf(),
            reason,
        };
        let got = f.kind().map_err(|e| file_err(e.to_string()))?;
        if got != kind {
            return Err(file_err(format!(
                "a {} file, expected a {} file",
                got.as_str(),
                kind.as_str()
            )));
        }
        f.check_kind().map_err(|e| file_err(e.to_string()))?;
        Ok(f)
    }

    /// The group at `path`, created with its parents if missing.
    pub fn group_mut(&mut self, path: &str) -> Result<&mut Group> {
        let parts = split_path(path)?;
        let mut g = &mut self.root;
        for p in parts {
            if g.datasets.contains_key(p) {
                return Err(tree_err(path, format!("{p:?} is a dataset, not a group")));
            }
            g = g.groups.entry(p.to_string()).or_default();
        }
        Ok(g)
    }

    /// The group at `path`.
    pub fn group(&self, path: &str) -> Result<&Group> {
        let mut g = &self.root;
        for p in split_path(path)? {
            g = g
                .groups
                .get(p)
                .ok_or_else(|| tree_err(path, format!("no group {p:?}")))?;
        }
        Ok(g)
    }

    /// Add a dataset at `path` (parents created), checking that `shape` has
    /// rank 1 or 2 and matches the number of elements.
    pub fn add(
        &mut self,
        path: &str,
        data: Data,
        shape: &[usize],
        unit: &str,
        description: &str,
    ) -> Result<()> {
        let mut parts = split_path(path)?;
        let name = parts
            .pop()
            .ok_or_else(|| tree_err(path, "a dataset needs a name"))?;
        if shape.is_empty() || shape.len() > 2 {
            return Err(tree_err(
                path,
                format!("rank {} unsupported (1 or 2)", shape.len()),
            ));
        }
        let n: usize = shape.iter().product();
        if n != data.len() {
            return Err(tree_err(
                path,
                format!(
                    "shape {shape:?} holds {n} elements but {} were given",
                    data.len()
                ),
            ));
        }
        let parent = self.group_mut(&parts.join("/"))?;
        if parent.groups.contains_key(name) || parent.datasets.contains_key(name) {
            return Err(tree_err(path, "name already used"));
        }
        let mut attrs = BTreeMap::new();
        attrs.insert("unit".to_string(), Attr::Str(unit.to_string()));
        attrs.insert(
            "description".to_string(),
            Attr::Str(description.to_string()),
        );
        parent.datasets.insert(
            name.to_string(),
            Dataset {
                shape: shape.to_vec(),
                data,
                attrs,
            },
        );
        Ok(())
    }

    /// Add an `f64` dataset.
    pub fn add_f64(
        &mut self,
        path: &str,
        data: &[f64],
        shape: &[usize],
        unit: &str,
        description: &str,
    ) -> Result<()> {
        self.add(path, Data::F64(data.to_vec()), shape, unit, description)
    }

    /// Add an `i64` dataset.
    pub fn add_i64(
        &mut self,
        path: &str,
        data: &[i64],
        shape: &[usize],
        unit: &str,
        description: &str,
    ) -> Result<()> {
        self.add(path, Data::I64(data.to_vec()), shape, unit, description)
    }

    /// Add a `u32` dataset.
    pub fn add_u32(
        &mut self,
        path: &str,
        data: &[u32],
        shape: &[usize],
        unit: &str,
        description: &str,
    ) -> Result<()> {
        self.add(path, Data::U32(data.to_vec()), shape, unit, description)
    }

    /// Add a 1-D string dataset (unit [`UNIT_NONE`]).
    pub fn add_strings<S: AsRef<str>>(
        &mut self,
        path: &str,
        data: &[S],
        description: &str,
    ) -> Result<()> {
        let v: Vec<String> = data.iter().map(|s| s.as_ref().to_string()).collect();
        let n = v.len();
        self.add(path, Data::Str(v), &[n], UNIT_NONE, description)
    }

    /// Set an attribute on the group or dataset at `path` (`""` is the
    /// root). A group path that does not exist yet is created.
    pub fn set_attr(&mut self, path: &str, name: &str, value: Attr) -> Result<()> {
        let mut parts = split_path(path)?;
        if let Some(last) = parts.pop() {
            let parent = self.group_mut(&parts.join("/"))?;
            if let Some(ds) = parent.datasets.get_mut(last) {
                ds.attrs.insert(name.to_string(), value);
                return Ok(());
            }
            parent
                .groups
                .entry(last.to_string())
                .or_default()
                .attrs
                .insert(name.to_string(), value);
            return Ok(());
        }
        self.root.attrs.insert(name.to_string(), value);
        Ok(())
    }

    /// The dataset at `path`.
    pub fn dataset(&self, path: &str) -> Result<&Dataset> {
        let mut parts = split_path(path)?;
        let name = parts
            .pop()
            .ok_or_else(|| tree_err(path, "a dataset needs a name"))?;
        let g = self.group(&parts.join("/"))?;
        g.datasets
            .get(name)
            .ok_or_else(|| tree_err(path, "no such dataset"))
    }

    /// The `f64` dataset at `path` with its shape.
    pub fn f64(&self, path: &str) -> Result<(&[f64], &[usize])> {
        let d = self.dataset(path)?;
        match &d.data {
            Data::F64(v) => Ok((v, &d.shape)),
            other => Err(tree_err(path, format!("is {}, not f64", other.kind()))),
        }
    }

    /// The `i64` dataset at `path` with its shape.
    pub fn i64(&self, path: &str) -> Result<(&[i64], &[usize])> {
        let d = self.dataset(path)?;
        match &d.data {
            Data::I64(v) => Ok((v, &d.shape)),
            other => Err(tree_err(path, format!("is {}, not i64", other.kind()))),
        }
    }

    /// The `u32` dataset at `path` with its shape.
    pub fn u32(&self, path: &str) -> Result<(&[u32], &[usize])> {
        let d = self.dataset(path)?;
        match &d.data {
            Data::U32(v) => Ok((v, &d.shape)),
            other => Err(tree_err(path, format!("is {}, not u32", other.kind()))),
        }
    }

    /// The string dataset at `path`.
    pub fn strings(&self, path: &str) -> Result<&[String]> {
        let d = self.dataset(path)?;
        match &d.data {
            Data::Str(v) => Ok(v),
            other => Err(tree_err(path, format!("is {}, not string", other.kind()))),
        }
    }

    /// The attribute `name` of the group or dataset at `path`.
    pub fn attr(&self, path: &str, name: &str) -> Result<&Attr> {
        let attrs = match self.dataset(path) {
            Ok(d) => &d.attrs,
            Err(_) => &self.group(path)?.attrs,
        };
        attrs
            .get(name)
            .ok_or_else(|| tree_err(path, format!("no attribute {name:?}")))
    }

    /// Check the clonk rules: root `clonk_schema`, and `unit` and
    /// `description` string attributes on every dataset.
    pub fn validate(&self) -> Result<()> {
        match self.root.attrs.get(SCHEMA_ATTR) {
            Some(Attr::I64(v)) if *v >= 1 => {}
            _ => return Err(tree_err("/", "root attribute clonk_schema missing")),
        }
        fn walk(g: &Group, prefix: &str) -> Result<()> {
            for (name, d) in &g.datasets {
                for key in ["unit", "description"] {
                    if d.attrs.get(key).and_then(Attr::as_str).is_none() {
                        return Err(tree_err(
                            &format!("{prefix}/{name}"),
                            format!("string attribute {key:?} missing"),
                        ));
                    }
                }
            }
            for (name, sub) in &g.groups {
                walk(sub, &format!("{prefix}/{name}"))?;
            }
            Ok(())
        }
        walk(&self.root, "")
    }

    /// Serialise to HDF5 bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        self.validate()?;
        let mut fb = FileBuilder::new();
        for (k, v) in &self.root.attrs {
            fb.set_attr(k, attr_to_h5(v));
        }
        for (name, d) in &self.root.datasets {
            let b = fb.create_dataset(name);
            fill_dataset(b, d, &format!("/{name}"))?;
        }
        for (name, g) in &self.root.groups {
            let mut gb = fb.create_group(name);
            fill_group(&mut gb, g, &format!("/{name}"))?;
            fb.add_group(gb.finish());
        }
        fb.finish()
            .map_err(|e| tree_err("/", format!("serialising: {e}")))
    }

    /// Write to `path` atomically: a temporary file beside it is written,
    /// flushed to disk and renamed over `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes()?;
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let file_name = path
            .file_name()
            .ok_or_else(|| SignalError::Io {
                file: path.to_path_buf(),
                action: "write (no file name)",
                source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
            })?
            .to_string_lossy()
            .into_owned();
        let tmp = dir.join(format!(".{file_name}.tmp{}", std::process::id()));
        let io = |action: &'static str, file: &Path| {
            let file = file.to_path_buf();
            move |source| SignalError::Io {
                file,
                action,
                source,
            }
        };
        let result = (|| {
            let mut f = std::fs::File::create(&tmp).map_err(io("create", &tmp))?;
            f.write_all(&bytes).map_err(io("write", &tmp))?;
            f.sync_all().map_err(io("flush", &tmp))?;
            std::fs::rename(&tmp, path).map_err(io("rename into place", path))
        })();
        if result.is_err() {
            // Best effort: the temporary file is ours and incomplete.
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    /// Read a clonk HDF5 file, verifying every checksum, and check the clonk
    /// rules ([`H5File::validate`]) and that the schema version is one this
    /// reader knows.
    pub fn read(path: &Path) -> Result<Self> {
        let f = Self::read_unchecked(path)?;
        let file_err = |reason: String| SignalError::Hdf5File {
            file: path.to_path_buf(),
            reason,
        };
        match f.root.attrs.get(SCHEMA_ATTR) {
            Some(Attr::I64(v)) if *v >= 1 && *v <= SCHEMA_VERSION => {}
            Some(Attr::I64(v)) => {
                return Err(file_err(format!(
                    "clonk_schema {v} is not one this reader knows (1..={SCHEMA_VERSION})"
                )))
            }
            _ => {
                return Err(file_err(
                    "root attribute clonk_schema missing: not a clonk file".into(),
                ))
            }
        }
        f.validate().map_err(|e| file_err(e.to_string()))?;
        Ok(f)
    }

    /// Read any HDF5 file within the clonk subset, verifying every checksum,
    /// without requiring the clonk attributes.
    pub fn read_unchecked(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| SignalError::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_bytes(bytes, path)
    }

    /// Parse HDF5 bytes; `path` only names the source in errors.
    pub fn from_bytes(bytes: Vec<u8>, path: &Path) -> Result<Self> {
        let file_err = |reason: String| SignalError::Hdf5File {
            file: path.to_path_buf(),
            reason,
        };
        check_superblock(&bytes).map_err(file_err)?;
        let file = hdf5_pure::File::from_bytes(bytes).map_err(|e| file_err(e.to_string()))?;
        let root = file.root();
        let g = read_group(&root, "", path)?;
        Ok(Self { root: g })
    }
}

/// Check the HDF5 signature and, for version 2 and 3 superblocks (the ones
/// with a checksum and an end-of-file address), that the file is as long
/// as the superblock says: a truncated file is named as such.
fn check_superblock(bytes: &[u8]) -> std::result::Result<(), String> {
    const SIG: [u8; 8] = [0x89, b'H', b'D', b'F', b'\r', b'\n', 0x1a, b'\n'];
    // The superblock may sit at 0, 512, 1024, ... (after a user block).
    let mut at = 0usize;
    loop {
        if at + 8 > bytes.len() {
            return Err(format!(
                "no HDF5 signature found ({} bytes; empty, truncated or another format)",
                bytes.len()
            ));
        }
        if bytes[at..at + 8] == SIG {
            break;
        }
        at = if at == 0 { 512 } else { at * 2 };
    }
    let version = *bytes.get(at + 8).ok_or("truncated inside the superblock")?;
    if version == 2 || version == 3 {
        let off = *bytes.get(at + 9).ok_or("truncated inside the superblock")? as usize;
        if off != 8 {
            return Ok(()); // unusual offset size; leave the checks to the parser
        }
        let eof_at = at + 12 + 2 * off;
        if bytes.len() < eof_at + off {
            return Err(format!(
                "truncated inside the superblock ({} bytes)",
                bytes.len()
            ));
        }
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[eof_at..eof_at + 8]);
        let eof = u64::from_le_bytes(b);
        let base = {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[at + 12..at + 20]);
            u64::from_le_bytes(b)
        };
        let expected = base.saturating_add(eof);
        if (bytes.len() as u64) < expected {
            return Err(format!(
                "truncated: the superblock gives an end of file at byte {expected}, the file has {} bytes",
                bytes.len()
            ));
        }
    }
    Ok(())
}

fn attr_to_h5(a: &Attr) -> AttrValue {
    match a {
        Attr::F64(v) => AttrValue::F64(*v),
        Attr::I64(v) => AttrValue::I64(*v),
        Attr::Str(s) => AttrValue::String(s.clone()),
        Attr::F64s(v) => AttrValue::F64Array(v.clone()),
        Attr::I64s(v) => AttrValue::I64Array(v.clone()),
        Attr::Strs(v) => AttrValue::StringArray(v.clone()),
    }
}

fn attr_from_h5(a: &AttrValue) -> Option<Attr> {
    match a {
        AttrValue::F64(v) => Some(Attr::F64(*v)),
        AttrValue::F32(v) => Some(Attr::F64(f64::from(*v))),
        AttrValue::F64Array(v) => Some(Attr::F64s(v.clone())),
        AttrValue::I64Array(v) => Some(Attr::I64s(v.clone())),
        AttrValue::U64(v) => i64::try_from(*v).ok().map(Attr::I64),
        _ => {
            if let Some(s) = a.as_str() {
                Some(Attr::Str(s.to_string()))
            } else if let Some(v) = a.as_i64() {
                Some(Attr::I64(v))
            } else {
                a.as_strings().map(|s| Attr::Strs(s.to_vec()))
            }
        }
    }
}

/// Chunk shape for a numeric dataset: whole rows, about [`CHUNK_ELEMENTS`]
/// elements per chunk.
fn chunk_shape(shape: &[usize]) -> Vec<u64> {
    match shape {
        [n] => vec![(*n).clamp(1, CHUNK_ELEMENTS) as u64],
        [r, c] => {
            let rows = (CHUNK_ELEMENTS / (*c).max(1)).clamp(1, (*r).max(1));
            vec![rows as u64, (*c).max(1) as u64]
        }
        _ => shape.iter().map(|&s| s.max(1) as u64).collect(),
    }
}

fn fill_dataset(b: &mut hdf5_pure::DatasetBuilder, d: &Dataset, path: &str) -> Result<()> {
    let shape: Vec<u64> = d.shape.iter().map(|&s| s as u64).collect();
    let n = d.data.len();
    match &d.data {
        Data::F64(_) if n == 0 => {
            b.with_dtype(hdf5_pure::make_f64_type());
        }
        Data::I64(_) if n == 0 => {
            b.with_dtype(hdf5_pure::make_i64_type());
        }
        Data::U32(_) if n == 0 => {
            b.with_dtype(hdf5_pure::make_u32_type());
        }
        Data::F64(v) => {
            b.with_f64_data(v);
        }
        Data::I64(v) => {
            b.with_i64_data(v);
        }
        Data::U32(v) => {
            b.with_u32_data(v);
        }
        Data::Str(v) => {
            if n == 0 {
                return Err(tree_err(path, "an empty string dataset cannot be stored"));
            }
            let refs: Vec<&str> = v.iter().map(String::as_str).collect();
            b.with_strings(&refs)
                .map_err(|e| tree_err(path, format!("strings not storable: {e}")))?;
        }
    }
    b.with_shape(&shape);
    if n > 0 {
        b.with_chunks(&chunk_shape(&d.shape)).with_fletcher32();
    }
    for (k, v) in &d.attrs {
        b.set_attr(k, attr_to_h5(v));
    }
    Ok(())
}

fn fill_group(gb: &mut GroupBuilder, g: &Group, path: &str) -> Result<()> {
    for (k, v) in &g.attrs {
        gb.set_attr(k, attr_to_h5(v));
    }
    for (name, d) in &g.datasets {
        let b = gb.create_dataset(name);
        fill_dataset(b, d, &format!("{path}/{name}"))?;
    }
    for (name, sub) in &g.groups {
        let mut sb = gb.create_group(name);
        fill_group(&mut sb, sub, &format!("{path}/{name}"))?;
        gb.add_group(sb.finish());
    }
    Ok(())
}

fn read_attrs(
    map: std::result::Result<std::collections::HashMap<String, AttrValue>, hdf5_pure::Error>,
    object: &str,
    file: &Path,
) -> Result<BTreeMap<String, Attr>> {
    let obj_err = |reason: String| SignalError::Hdf5Object {
        file: file.to_path_buf(),
        object: object.to_string(),
        reason,
    };
    let map = map.map_err(|e| obj_err(format!("attributes unreadable: {e}")))?;
    let mut out = BTreeMap::new();
    for (k, v) in &map {
        let a = attr_from_h5(v).ok_or_else(|| {
            obj_err(format!(
                "attribute {k:?} has type {} outside the clonk subset",
                v.type_name()
            ))
        })?;
        out.insert(k.clone(), a);
    }
    Ok(out)
}

fn read_group(g: &hdf5_pure::Group, prefix: &str, file: &Path) -> Result<Group> {
    let object = if prefix.is_empty() { "/" } else { prefix };
    let obj_err = |object: &str, reason: String| SignalError::Hdf5Object {
        file: file.to_path_buf(),
        object: object.to_string(),
        reason,
    };
    let mut out = Group {
        attrs: read_attrs(g.attrs(), object, file)?,
        ..Group::default()
    };
    let names = g
        .datasets()
        .map_err(|e| obj_err(object, format!("cannot list datasets: {e}")))?;
    for name in names {
        let p = format!("{prefix}/{name}");
        let ds = g
            .dataset(&name)
            .map_err(|e| obj_err(&p, format!("cannot open: {e}")))?;
        let shape: Vec<usize> = ds
            .shape()
            .map_err(|e| obj_err(&p, format!("dataspace unreadable: {e}")))?
            .iter()
            .map(|&s| s as usize)
            .collect();
        if shape.is_empty() || shape.len() > 2 {
            return Err(obj_err(
                &p,
                format!("rank {} outside the clonk subset (1 or 2)", shape.len()),
            ));
        }
        let dtype = ds
            .dtype()
            .map_err(|e| obj_err(&p, format!("datatype unreadable: {e}")))?;
        let rd = |e: hdf5_pure::Error| obj_err(&p, format!("data unreadable: {e}"));
        let data = match dtype {
            DType::F64 | DType::F32 => Data::F64(ds.read_f64().map_err(rd)?),
            DType::I64 | DType::I32 | DType::I16 | DType::I8 => {
                Data::I64(ds.read_i64().map_err(rd)?)
            }
            DType::U32 | DType::U16 | DType::U8 => Data::U32(ds.read_u32().map_err(rd)?),
            DType::String | DType::VariableLengthString => Data::Str(ds.read_string().map_err(rd)?),
            other => {
                return Err(obj_err(
                    &p,
                    format!("datatype {other} outside the clonk subset (f64, i64, u32, string)"),
                ))
            }
        };
        let n: usize = shape.iter().product();
        if data.len() != n {
            return Err(obj_err(
                &p,
                format!("shape {shape:?} but {} elements read", data.len()),
            ));
        }
        let attrs = read_attrs(ds.attrs(), &p, file)?;
        out.datasets.insert(name, Dataset { shape, data, attrs });
    }
    let names = g
        .groups()
        .map_err(|e| obj_err(object, format!("cannot list groups: {e}")))?;
    for name in names {
        let p = format!("{prefix}/{name}");
        let sub = g
            .group(&name)
            .map_err(|e| obj_err(&p, format!("cannot open: {e}")))?;
        out.groups.insert(name, read_group(&sub, &p, file)?);
    }
    Ok(out)
}
