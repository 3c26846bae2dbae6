//! The in-memory tree: groups, datasets and attributes, the clonk file
//! kinds and the members each kind must hold.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{tree_err, H5Error, Result};
use crate::name::check_name;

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
    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            Data::F64(v) => v.len(),
            Data::I64(v) => v.len(),
            Data::U32(v) => v.len(),
            Data::Str(v) => v.len(),
        }
    }
    /// Whether there are no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The element type's name (`f64`, `i64`, `u32`, `string`).
    pub fn kind(&self) -> &'static str {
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

/// Split `"a/b/c"` (leading `/` allowed) into its names, refusing empty
/// or dot names.
fn split_path(path: &str) -> Result<Vec<&str>> {
    let trimmed = path.strip_prefix('/').unwrap_or(path);
    if trimmed.is_empty() {
        return Ok(Vec::new());
    }
    let parts: Vec<&str> = trimmed.split('/').collect();
    for p in &parts {
        check_name(p).map_err(|reason| tree_err(path, reason))?;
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
        let file_err = |reason: String| H5Error::File {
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
}
