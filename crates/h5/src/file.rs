//! Serialising the tree to HDF5 bytes and parsing it back.
//!
//! # Layout
//! Numeric and string datasets are stored chunked with the fletcher32
//! checksum filter (which libhdf5 and h5py verify too), so that a flipped
//! data byte is refused on reading rather than returned. Every chunk
//! dimension, and every element size, is at most [`MAX_CHUNK_DIM`]:
//! hdf5-pure writes the v4 layout message's dimension width as 1, 2 or 4
//! bytes while libhdf5 ≥ 2.0 requires the smallest width that holds the
//! largest dimension (3 bytes from 65 536 to 2²⁴ − 1) and refuses the file
//! otherwise. Below 65 536 both rules give the same width. A string
//! dataset whose longest string exceeds that size is stored contiguous
//! (without a checksum), the one layout with no dimension field. Empty
//! datasets are contiguous (nothing to chunk).

use std::collections::BTreeMap;
use std::path::Path;

use hdf5_pure::{AttrValue, DType, FileBuilder, GroupBuilder};

use crate::error::{tree_err, H5Error, Result};
use crate::output::write_atomic;
use crate::tree::{Attr, Data, Dataset, Group, H5File, SCHEMA_ATTR, SCHEMA_VERSION};

/// Largest chunk dimension (and element size in bytes) whose encoding
/// width hdf5-pure and libhdf5 agree on (see the module documentation).
pub const MAX_CHUNK_DIM: usize = 65_535;

/// Elements per chunk of a numeric dataset at most (64 Ki elements, 512 KiB
/// of f64).
const CHUNK_ELEMENTS: usize = 65_536;

impl H5File {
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
    /// flushed to disk and renamed over `path` ([`write_atomic`]); nothing
    /// is written when the tree cannot be serialised.
    pub fn write(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes()?;
        write_atomic(path, &bytes)
    }

    /// Read a clonk HDF5 file, verifying every checksum, and check the clonk
    /// rules ([`H5File::validate`]) and that the schema version is one this
    /// reader knows.
    pub fn read(path: &Path) -> Result<Self> {
        let f = Self::read_unchecked(path)?;
        let file_err = |reason: String| H5Error::File {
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
        let bytes = std::fs::read(path).map_err(|source| H5Error::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_bytes(bytes, path)
    }

    /// Parse HDF5 bytes; `path` only names the source in errors.
    pub fn from_bytes(bytes: Vec<u8>, path: &Path) -> Result<Self> {
        Self::parse(bytes, path, None)
    }

    /// Read any HDF5 file, verifying every checksum, keeping what lies in
    /// the clonk subset and skipping the rest: datasets of rank 0 or above
    /// 2, datatypes other than numbers and strings, attributes of other
    /// types. Returns the tree and one line per skipped object
    /// (`/path: reason`). For files other tools wrote (h5py recordings
    /// with a scalar `fs` dataset or a boolean attribute), where refusing
    /// the whole file for one such object would help no one.
    pub fn read_lenient(path: &Path) -> Result<(Self, Vec<String>)> {
        let bytes = std::fs::read(path).map_err(|source| H5Error::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        let mut skipped = Vec::new();
        let f = Self::parse(bytes, path, Some(&mut skipped))?;
        Ok((f, skipped))
    }

    fn parse(bytes: Vec<u8>, path: &Path, skipped: Option<&mut Vec<String>>) -> Result<Self> {
        let file_err = |reason: String| H5Error::File {
            file: path.to_path_buf(),
            reason,
        };
        check_superblock(&bytes).map_err(file_err)?;
        let file = hdf5_pure::File::from_bytes(bytes).map_err(|e| file_err(e.to_string()))?;
        let root = file.root();
        let mut skip = skipped;
        let g = read_group(&root, "", path, &mut skip)?;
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

/// `n` split into the fewest pieces of at most `max`, all of (nearly) equal
/// size, so that no edge chunk is mostly padding.
fn even_extent(n: usize, max: usize) -> usize {
    let n = n.max(1);
    n.div_ceil(n.div_ceil(max))
}

/// Chunk shape of a dataset: every dimension at most [`MAX_CHUNK_DIM`], at
/// most [`CHUNK_ELEMENTS`] elements, rows kept whole where they fit.
pub(crate) fn chunk_shape(shape: &[usize]) -> Vec<u64> {
    match shape {
        [n] => vec![even_extent(*n, MAX_CHUNK_DIM) as u64],
        [r, c] => {
            let cols = even_extent(*c, MAX_CHUNK_DIM);
            let rows = even_extent(*r, (CHUNK_ELEMENTS / cols).clamp(1, MAX_CHUNK_DIM));
            vec![rows as u64, cols as u64]
        }
        _ => shape
            .iter()
            .map(|&s| even_extent(s, MAX_CHUNK_DIM) as u64)
            .collect(),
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
    let element_fits = match &d.data {
        Data::Str(v) => v.iter().map(String::len).max().unwrap_or(0) <= MAX_CHUNK_DIM,
        _ => true,
    };
    if n > 0 && element_fits {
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

/// Where objects outside the clonk subset are listed instead of refused
/// ([`H5File::read_lenient`]); `None`: refuse them.
type Skipped<'a> = Option<&'a mut Vec<String>>;

fn read_attrs(
    map: std::result::Result<std::collections::HashMap<String, AttrValue>, hdf5_pure::Error>,
    object: &str,
    file: &Path,
    skipped: &mut Skipped<'_>,
) -> Result<BTreeMap<String, Attr>> {
    let obj_err = |reason: String| H5Error::Object {
        file: file.to_path_buf(),
        object: object.to_string(),
        reason,
    };
    let map = map.map_err(|e| obj_err(format!("attributes unreadable: {e}")))?;
    let mut out = BTreeMap::new();
    for (k, v) in &map {
        let Some(a) = attr_from_h5(v) else {
            let reason = format!(
                "attribute {k:?} has type {} outside the clonk subset",
                v.type_name()
            );
            match skipped {
                Some(list) => {
                    list.push(format!("{object}: {reason}"));
                    continue;
                }
                None => return Err(obj_err(reason)),
            }
        };
        out.insert(k.clone(), a);
    }
    Ok(out)
}

fn read_group(
    g: &hdf5_pure::Group,
    prefix: &str,
    file: &Path,
    skipped: &mut Skipped<'_>,
) -> Result<Group> {
    let object = if prefix.is_empty() { "/" } else { prefix };
    let obj_err = |object: &str, reason: String| H5Error::Object {
        file: file.to_path_buf(),
        object: object.to_string(),
        reason,
    };
    let mut out = Group {
        attrs: read_attrs(g.attrs(), object, file, skipped)?,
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
            let reason = format!("rank {} outside the clonk subset (1 or 2)", shape.len());
            match skipped {
                Some(list) => {
                    list.push(format!("{p}: {reason}"));
                    continue;
                }
                None => return Err(obj_err(&p, reason)),
            }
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
                let reason =
                    format!("datatype {other} outside the clonk subset (f64, i64, u32, string)");
                match skipped {
                    Some(list) => {
                        list.push(format!("{p}: {reason}"));
                        continue;
                    }
                    None => return Err(obj_err(&p, reason)),
                }
            }
        };
        let n: usize = shape.iter().product();
        if data.len() != n {
            return Err(obj_err(
                &p,
                format!("shape {shape:?} but {} elements read", data.len()),
            ));
        }
        let attrs = read_attrs(ds.attrs(), &p, file, skipped)?;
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
        out.groups
            .insert(name, read_group(&sub, &p, file, skipped)?);
    }
    Ok(out)
}
