//! Gmsh MSH: reader for versions 4.1 and 2.2, ASCII and binary; writer for
//! 4.1 ASCII.
//!
//! Shell elements are types 3 (4-node quadrangle), 10 (9-node quadrangle)
//! and 2 (3-node triangle); types 1 (2-node line), 8 (3-node line) and 15
//! (point) are read for physical groups only (lines are also kept in
//! [`Mesh::lines`]). Every physical group becomes a [`Group`] named from
//! `$PhysicalNames` (or by its tag if unnamed) whose nodes are the nodes of
//! all its elements of any dimension and whose elements are its shell
//! elements. A shell element's property is its first physical tag, 0 if it
//! has none.
//!
//! Binary files (`Mesh.Binary = 1`, `$MeshFormat` file-type 1) are read as
//! the format defines them: the integer 1 written after the version line
//! gives the byte order, `int` is 4 bytes, `size_t` and `double` 8. Their
//! `$PhysicalNames` stay text; `$Entities`, `$Nodes` and `$Elements` are
//! binary, and errors there name the byte offset instead of a line. Every
//! count is checked against the bytes (binary) or lines (ASCII) left before
//! anything is allocated, and tags must be in 1 ..= 2⁶³ − 1.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{read_bytes, shown, write_atomic, MeshError};
use crate::{Element, ElementKind, Group, LineElement, Mesh};

/// Largest node or element tag accepted: ids stay representable as `i64`
/// and leave room for the ids callers add (masters, ties).
pub const MAX_TAG: u64 = i64::MAX as u64;

/// Read a Gmsh `.msh` file (4.1 or 2.2, ASCII or binary).
pub fn read(path: &Path) -> Result<Mesh, MeshError> {
    let bytes = read_bytes(path)?;
    let mut mesh = parse_bytes(&bytes, path)?;
    mesh.source = Some(path.to_path_buf());
    Ok(mesh)
}

/// Parse Gmsh ASCII text; `file` is used in messages only.
pub fn parse(text: &str, file: &Path) -> Result<Mesh, MeshError> {
    parse_bytes(text.as_bytes(), file)
}

/// Byte order of a binary file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Endian {
    Little,
    Big,
}

/// Where an item was read: a line (ASCII) or a byte offset (binary).
#[derive(Clone, Copy, Debug)]
enum Loc {
    Line(usize),
    Byte(usize),
}

struct Cursor<'a> {
    file: PathBuf,
    bytes: &'a [u8],
    /// Offset of the first unread byte.
    pos: usize,
    /// Number of the last line read (1-based); binary data counts its
    /// newline bytes, so the number stays that of the physical line.
    line: usize,
    /// Byte order of the binary sections; `None` for an ASCII file.
    binary: Option<Endian>,
}

impl<'a> Cursor<'a> {
    /// Next non-blank line as (1-based number, trimmed text).
    fn next(&mut self) -> Result<Option<(usize, &'a str)>, MeshError> {
        while self.pos < self.bytes.len() {
            let rest = &self.bytes[self.pos..];
            let n = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let raw = &rest[..n];
            self.pos += (n + 1).min(rest.len());
            self.line += 1;
            let text = std::str::from_utf8(raw).map_err(|e| MeshError::Syntax {
                file: self.file.clone(),
                line: self.line,
                card: "text".into(),
                message: format!(
                    "byte 0x{:02x} at column {} is not UTF-8 (binary data where text was expected?)",
                    raw[e.valid_up_to()],
                    e.valid_up_to() + 1
                ),
            })?;
            let t = text.trim();
            if !t.is_empty() {
                return Ok(Some((self.line, t)));
            }
        }
        Ok(None)
    }

    /// Next line inside `section`; the end of file or an early `$End…` is
    /// reported as a truncated section.
    fn line(&mut self, section: &str) -> Result<(usize, &'a str), MeshError> {
        match self.next()? {
            Some((n, l)) if l.starts_with('$') => Err(MeshError::Syntax {
                file: self.file.clone(),
                line: n,
                card: format!("${section}"),
                message: format!(
                    "section ends early at '{}': more entries were announced",
                    shown(l)
                ),
            }),
            Some(x) => Ok(x),
            None => Err(self.truncated(section)),
        }
    }

    fn truncated(&self, section: &str) -> MeshError {
        MeshError::Truncated {
            file: self.file.clone(),
            line: self.line,
            section: section.to_string(),
            end: format!("End{section}"),
        }
    }

    fn end(&mut self, section: &str) -> Result<(), MeshError> {
        let want = format!("$End{section}");
        match self.next()? {
            Some((_, l)) if l == want => Ok(()),
            Some((n, l)) => Err(MeshError::Syntax {
                file: self.file.clone(),
                line: n,
                card: format!("${section}"),
                message: format!(
                    "expected {want}, found '{}' (more entries than announced?)",
                    shown(l)
                ),
            }),
            None => Err(self.truncated(section)),
        }
    }

    fn err(&self, line: usize, section: &str, message: String) -> MeshError {
        MeshError::Syntax {
            file: self.file.clone(),
            line,
            card: format!("${section}"),
            message,
        }
    }

    fn bin_err(&self, offset: usize, section: &str, message: String) -> MeshError {
        MeshError::Binary {
            file: self.file.clone(),
            offset,
            card: format!("${section}"),
            message,
        }
    }

    fn err_at(&self, at: Loc, section: &str, message: String) -> MeshError {
        match at {
            Loc::Line(l) => self.err(l, section, message),
            Loc::Byte(b) => self.bin_err(b, section, message),
        }
    }

    /// Parse whitespace-separated fields; `what` names them for messages.
    fn fields<T: std::str::FromStr>(
        &self,
        line: usize,
        text: &str,
        section: &str,
        what: &str,
        min: usize,
    ) -> Result<Vec<T>, MeshError> {
        let mut out = Vec::new();
        for (i, tok) in text.split_whitespace().enumerate() {
            match tok.parse::<T>() {
                Ok(v) => out.push(v),
                Err(_) => {
                    return Err(self.err(
                        line,
                        section,
                        format!(
                            "field {} '{}' of the {what} is not a valid number",
                            i + 1,
                            shown(tok)
                        ),
                    ))
                }
            }
        }
        if out.len() < min {
            return Err(self.err(
                line,
                section,
                format!("the {what} needs {min} fields, found {}", out.len()),
            ));
        }
        Ok(out)
    }

    /// The next `n` bytes of a binary section.
    fn take(&mut self, n: usize, section: &str, what: &str) -> Result<&'a [u8], MeshError> {
        let left = self.bytes.len() - self.pos;
        if n > left {
            return Err(self.bin_err(
                self.pos,
                section,
                format!("the file ends inside the {what} ({n} bytes needed, {left} left)"),
            ));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        self.line += s.iter().filter(|&&b| b == b'\n').count();
        Ok(s)
    }

    fn word<const N: usize>(&mut self, section: &str, what: &str) -> Result<[u8; N], MeshError> {
        let mut w = [0u8; N];
        w.copy_from_slice(self.take(N, section, what)?);
        if self.binary == Some(Endian::Big) {
            w.reverse();
        }
        Ok(w)
    }

    /// A binary `int` (4 bytes).
    fn int(&mut self, section: &str, what: &str) -> Result<i32, MeshError> {
        Ok(i32::from_le_bytes(self.word::<4>(section, what)?))
    }

    /// A binary `size_t` (8 bytes).
    fn size(&mut self, section: &str, what: &str) -> Result<u64, MeshError> {
        Ok(u64::from_le_bytes(self.word::<8>(section, what)?))
    }

    /// A binary `double`.
    fn real(&mut self, section: &str, what: &str) -> Result<f64, MeshError> {
        Ok(f64::from_le_bytes(self.word::<8>(section, what)?))
    }

    /// A count of records of at least `record` bytes each, checked against
    /// the bytes left in the file before anything is allocated for them.
    fn room(
        &self,
        count: u64,
        record: usize,
        at: usize,
        section: &str,
        what: &str,
    ) -> Result<usize, MeshError> {
        let left = (self.bytes.len() - self.pos) as u64;
        if count
            .checked_mul(record as u64)
            .is_none_or(|need| need > left)
        {
            return Err(self.bin_err(
                at,
                section,
                format!("{count} {what} announced, but only {left} bytes are left"),
            ));
        }
        Ok(count as usize)
    }

    /// A binary `int` that must be a count or flag ≥ 0.
    fn count32(&mut self, section: &str, what: &str) -> Result<u32, MeshError> {
        let at = self.pos;
        let v = self.int(section, what)?;
        u32::try_from(v).map_err(|_| self.bin_err(at, section, format!("{what} {v} is negative")))
    }
}

/// A node or element tag in 1 ..= [`MAX_TAG`].
fn check_tag(
    c: &Cursor<'_>,
    at: Loc,
    section: &str,
    what: &str,
    tag: u64,
) -> Result<u64, MeshError> {
    if tag == 0 || tag > MAX_TAG {
        return Err(c.err_at(
            at,
            section,
            format!("{what} tag {tag} is out of range (1 to {MAX_TAG})"),
        ));
    }
    Ok(tag)
}

/// A tag read as a signed binary or text value.
fn check_signed_tag(
    c: &Cursor<'_>,
    at: Loc,
    section: &str,
    what: &str,
    tag: i64,
) -> Result<u64, MeshError> {
    match u64::try_from(tag) {
        Ok(t) => check_tag(c, at, section, what, t),
        Err(_) => Err(c.err_at(at, section, format!("{what} tag {tag} is negative"))),
    }
}

/// An element as read, before node ids are resolved.
struct RawElement {
    at: Loc,
    tag: u64,
    etype: u32,
    nodes: Vec<u64>,
    /// (dimension, physical tag) pairs.
    physical: Vec<(u32, u32)>,
}

/// (nodes, dimension) of a Gmsh element type the reader takes.
fn nodes_of_type(etype: u32) -> Option<(usize, u32)> {
    match etype {
        1 => Some((2, 1)),
        2 => Some((3, 2)),
        3 => Some((4, 2)),
        8 => Some((3, 1)),
        10 => Some((9, 2)),
        15 => Some((1, 0)),
        _ => None,
    }
}

/// What the sections of a file have given so far.
#[derive(Default)]
struct Sections {
    version: Option<f64>,
    names: HashMap<(u32, u32), String>,
    entities: HashMap<(u32, u32), Vec<u32>>,
    node_ids: Vec<u64>,
    coords: Vec<[f64; 3]>,
    node_at: HashMap<u64, Loc>,
    raw: Vec<RawElement>,
}

/// Parse a Gmsh file given as bytes (ASCII or binary); `file` is used in
/// messages only.
pub fn parse_bytes(bytes: &[u8], file: &Path) -> Result<Mesh, MeshError> {
    let mut c = Cursor {
        file: file.to_path_buf(),
        bytes,
        pos: 0,
        line: 0,
        binary: None,
    };
    let mut s = Sections::default();
    while let Some((n, l)) = c.next()? {
        let Some(section) = l.strip_prefix('$') else {
            return Err(MeshError::Syntax {
                file: c.file.clone(),
                line: n,
                card: "file".into(),
                message: format!(
                    "expected a section header like $Nodes, found '{}'",
                    shown(l)
                ),
            });
        };
        let section = section.to_string();
        if s.version.is_none() && section != "MeshFormat" {
            return Err(c.err(
                n,
                &section,
                format!("${section} before $MeshFormat: not a Gmsh file?"),
            ));
        }
        let bin = c.binary.is_some();
        match (section.as_str(), s.version == Some(4.1), bin) {
            ("MeshFormat", ..) => {
                if s.version.is_some() {
                    return Err(c.err(n, &section, "a second $MeshFormat".into()));
                }
                s.version = Some(mesh_format(&mut c, &section)?);
                continue;
            }
            ("PhysicalNames", ..) => s.physical_names(&mut c, &section)?,
            ("Entities", _, false) => s.entities(&mut c, &section)?,
            ("Entities", _, true) => s.entities_bin(&mut c, &section)?,
            ("Nodes", true, false) => s.nodes_41(&mut c, &section)?,
            ("Nodes", true, true) => s.nodes_41_bin(&mut c, &section)?,
            ("Nodes", false, false) => s.nodes_22(&mut c, &section)?,
            ("Nodes", false, true) => s.nodes_22_bin(&mut c, &section)?,
            ("Elements", true, false) => s.elements_41(&mut c, &section)?,
            ("Elements", true, true) => s.elements_41_bin(&mut c, &section)?,
            ("Elements", false, false) => s.elements_22(&mut c, &section)?,
            ("Elements", false, true) => s.elements_22_bin(&mut c, &section)?,
            _ => {
                skip_section(&mut c, &section)?;
                continue;
            }
        }
        c.end(&section)?;
    }
    if s.version.is_none() {
        return Err(MeshError::Syntax {
            file: c.file.clone(),
            line: 1,
            card: "$MeshFormat".into(),
            message: "no $MeshFormat section: not a Gmsh file".into(),
        });
    }
    s.into_mesh(&c)
}

/// `$MeshFormat`: the version (4.1 or 2.2), the file type (0 ASCII, 1
/// binary) and, for binary files, the byte order from the integer 1.
fn mesh_format(c: &mut Cursor<'_>, section: &str) -> Result<f64, MeshError> {
    let (ln, t) = c.line(section)?;
    let f: Vec<&str> = t.split_whitespace().collect();
    let v: f64 = f
        .first()
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| c.err(ln, section, format!("'{}' has no version number", shown(t))))?;
    if v != 4.1 && v != 2.2 {
        return Err(c.err(
            ln,
            section,
            format!("version {v} is not supported (4.1 and 2.2 are)"),
        ));
    }
    match f.get(1).copied() {
        Some("0") => {}
        Some("1") => {
            if f.get(2).copied() != Some("8") {
                return Err(c.err(
                    ln,
                    section,
                    format!(
                        "binary data size '{}' is not supported (8-byte size_t and double are)",
                        shown(f.get(2).copied().unwrap_or(""))
                    ),
                ));
            }
            let at = c.pos;
            let one = c.take(4, section, "byte-order integer")?;
            let w = [one[0], one[1], one[2], one[3]];
            c.binary = if u32::from_le_bytes(w) == 1 {
                Some(Endian::Little)
            } else if u32::from_be_bytes(w) == 1 {
                Some(Endian::Big)
            } else {
                return Err(c.bin_err(
                    at,
                    section,
                    format!("the byte-order integer is {w:02x?}, not 1 in either byte order"),
                ));
            };
        }
        other => {
            return Err(c.err(
                ln,
                section,
                format!(
                    "file type '{}' is neither 0 (ASCII) nor 1 (binary)",
                    shown(other.unwrap_or(""))
                ),
            ))
        }
    }
    c.end(section)?;
    Ok(v)
}

/// An unknown section ($Comments, $Periodic, …), text or binary: skipped to
/// the line that starts with its `$End…`.
fn skip_section(c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
    let want = format!("$End{section}");
    let w = want.as_bytes();
    let rest = &c.bytes[c.pos..];
    let mut from = 0;
    while let Some(i) = rest[from..].windows(w.len()).position(|x| x == w) {
        let i = from + i;
        let line_start = rest[..i]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        if rest[line_start..i].iter().all(|b| b.is_ascii_whitespace()) {
            c.line += rest[..line_start].iter().filter(|&&b| b == b'\n').count();
            c.pos += line_start;
            return c.end(section);
        }
        from = i + 1;
    }
    c.line += rest.iter().filter(|&&b| b == b'\n').count();
    c.pos = c.bytes.len();
    Err(c.truncated(section))
}

impl Sections {
    /// `$PhysicalNames`: group names by (dimension, tag).
    fn physical_names(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let count: Vec<usize> = c.fields(ln, t, section, "count line", 1)?;
        for _ in 0..count[0] {
            let (ln, t) = c.line(section)?;
            let mut it = t.splitn(3, char::is_whitespace);
            let dim = it.next().and_then(|s| s.parse::<u32>().ok());
            let tag = it.next().and_then(|s| s.trim().parse::<u32>().ok());
            let name = it.next().map(|s| s.trim().trim_matches('"').to_string());
            match (dim, tag, name) {
                (Some(d), Some(g), Some(nm)) if !nm.is_empty() => {
                    self.names.insert((d, g), nm);
                }
                _ => {
                    return Err(c.err(
                        ln,
                        section,
                        format!("expected 'dim tag \"name\"', found '{}'", shown(t)),
                    ))
                }
            }
        }
        Ok(())
    }

    /// `$Entities` (4.1): the physical tags of each entity.
    fn entities(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let counts: Vec<usize> = c.fields(ln, t, section, "count line", 4)?;
        for (dim, &count) in counts.iter().take(4).enumerate() {
            for _ in 0..count {
                let (ln, t) = c.line(section)?;
                let f: Vec<f64> = c.fields(ln, t, section, "entity", 1)?;
                // point: tag x y z nphys …; others: tag 6 box values nphys …
                let at = if dim == 0 { 4 } else { 7 };
                let np = *f
                    .get(at)
                    .ok_or_else(|| c.err(ln, section, "entity line too short".into()))?;
                if !(np >= 0.0 && np <= (f.len() - at - 1) as f64) {
                    return Err(c.err(
                        ln,
                        section,
                        format!(
                            "entity announces {} physical tags but lists fewer",
                            shown(t.split_whitespace().nth(at).unwrap_or(""))
                        ),
                    ));
                }
                let np = np as usize;
                let phys = f[at + 1..at + 1 + np]
                    .iter()
                    .map(|&p| p.abs() as u32)
                    .collect();
                self.entities.insert((dim as u32, f[0] as u32), phys);
            }
        }
        Ok(())
    }

    /// `$Entities` of a binary 4.1 file.
    fn entities_bin(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let mut counts = [0u64; 4];
        for n in &mut counts {
            *n = c.size(section, "entity counts")?;
        }
        for (dim, &count) in counts.iter().enumerate() {
            // tag, box (3 or 6 doubles), physical count[, bounding count]
            let record = if dim == 0 { 4 + 24 + 8 } else { 4 + 48 + 16 };
            let count = c.room(count, record, c.pos, section, "entities")?;
            for _ in 0..count {
                let tag = c.int(section, "entity tag")?;
                for _ in 0..if dim == 0 { 3 } else { 6 } {
                    c.real(section, "entity box")?;
                }
                let at = c.pos;
                let np = c.size(section, "physical tag count")?;
                let np = c.room(np, 4, at, section, "physical tags")?;
                let mut phys = Vec::with_capacity(np);
                for _ in 0..np {
                    phys.push(c.int(section, "physical tag")?.unsigned_abs());
                }
                if dim > 0 {
                    let at = c.pos;
                    let nb = c.size(section, "bounding entity count")?;
                    let nb = c.room(nb, 4, at, section, "bounding entities")?;
                    c.take(4 * nb, section, "bounding entities")?;
                }
                self.entities.insert((dim as u32, tag.unsigned_abs()), phys);
            }
        }
        Ok(())
    }

    /// Record a node read at `at`, refusing a second definition.
    fn add_node(
        &mut self,
        c: &Cursor<'_>,
        at: Loc,
        section: &str,
        tag: u64,
        x: [f64; 3],
    ) -> Result<(), MeshError> {
        if x.iter().any(|v| !v.is_finite()) {
            return Err(c.err_at(
                at,
                section,
                format!("node {tag} has a coordinate that is not a finite number: {x:?}"),
            ));
        }
        if let Some(first) = self.node_at.insert(tag, at) {
            return Err(match (at, first) {
                (Loc::Line(line), Loc::Line(first_line)) => MeshError::Duplicate {
                    file: c.file.clone(),
                    line,
                    card: "$Nodes node".into(),
                    id: tag,
                    first_line,
                },
                (_, first) => c.err_at(
                    at,
                    section,
                    format!("node {tag} is defined twice (first at {first:?})"),
                ),
            });
        }
        self.node_ids.push(tag);
        self.coords.push(x);
        Ok(())
    }

    /// `$Nodes` of a 4.1 file: entity blocks of tags, then coordinates.
    fn nodes_41(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let h: Vec<usize> = c.fields(ln, t, section, "header", 4)?;
        for _ in 0..h[0] {
            let (ln, t) = c.line(section)?;
            let b: Vec<usize> = c.fields(ln, t, section, "entity block header", 4)?;
            let parametric = b[2] != 0;
            let count = b[3];
            let mut tags = Vec::new();
            for _ in 0..count {
                let (ln, t) = c.line(section)?;
                let id: Vec<u64> = c.fields(ln, t, section, "node tag", 1)?;
                let id = check_tag(c, Loc::Line(ln), section, "node", id[0])?;
                tags.push((id, ln));
            }
            for (id, tag_line) in tags {
                let (ln, t) = c.line(section)?;
                let x: Vec<f64> = c.fields(ln, t, section, "node coordinates", 3)?;
                if x.len() > 3 && !parametric {
                    return Err(c.err(
                        ln,
                        section,
                        format!("node coordinates have {} fields, expected 3", x.len()),
                    ));
                }
                self.add_node(c, Loc::Line(tag_line), section, id, [x[0], x[1], x[2]])?;
            }
        }
        Ok(())
    }

    /// `$Nodes` of a binary 4.1 file.
    fn nodes_41_bin(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let at = c.pos;
        let blocks = c.size(section, "header")?;
        for _ in 0..3 {
            c.size(section, "header")?;
        }
        let blocks = c.room(blocks, 20, at, section, "node blocks")?;
        for _ in 0..blocks {
            let dim = c.count32(section, "entity dimension")?;
            c.int(section, "entity tag")?;
            let parametric = c.count32(section, "parametric flag")? != 0;
            let at = c.pos;
            let count = c.size(section, "node count")?;
            let extra = if parametric { dim.min(3) as usize } else { 0 };
            let count = c.room(count, 8 + 8 * (3 + extra), at, section, "nodes")?;
            let mut tags = Vec::with_capacity(count);
            for _ in 0..count {
                let at = c.pos;
                let tag = c.size(section, "node tag")?;
                tags.push((check_tag(c, Loc::Byte(at), section, "node", tag)?, at));
            }
            for (tag, at) in tags {
                let mut x = [0.0; 3];
                for xd in &mut x {
                    *xd = c.real(section, "node coordinates")?;
                }
                for _ in 0..extra {
                    c.real(section, "parametric coordinates")?;
                }
                self.add_node(c, Loc::Byte(at), section, tag, x)?;
            }
        }
        Ok(())
    }

    /// `$Nodes` of a 2.2 file: one `tag x y z` line per node.
    fn nodes_22(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let h: Vec<usize> = c.fields(ln, t, section, "node count", 1)?;
        for _ in 0..h[0] {
            let (ln, t) = c.line(section)?;
            let f: Vec<f64> = c.fields(ln, t, section, "node line", 4)?;
            let tok = t.split_whitespace().next().unwrap_or("");
            let Ok(id) = tok.parse::<u64>() else {
                return Err(c.err(
                    ln,
                    section,
                    format!("node tag '{}' is not a positive integer", shown(tok)),
                ));
            };
            let id = check_tag(c, Loc::Line(ln), section, "node", id)?;
            self.add_node(c, Loc::Line(ln), section, id, [f[1], f[2], f[3]])?;
        }
        Ok(())
    }

    /// `$Nodes` of a binary 2.2 file: the count as text, then
    /// `int tag, double x y z` per node.
    fn nodes_22_bin(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let h: Vec<u64> = c.fields(ln, t, section, "node count", 1)?;
        let count = c.room(h[0], 28, c.pos, section, "nodes")?;
        for _ in 0..count {
            let at = c.pos;
            let tag = c.int(section, "node tag")?;
            let tag = check_signed_tag(c, Loc::Byte(at), section, "node", tag.into())?;
            let mut x = [0.0; 3];
            for xd in &mut x {
                *xd = c.real(section, "node coordinates")?;
            }
            self.add_node(c, Loc::Byte(at), section, tag, x)?;
        }
        Ok(())
    }

    /// `$Elements` of a 4.1 file: entity blocks of one type each.
    fn elements_41(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let h: Vec<usize> = c.fields(ln, t, section, "header", 4)?;
        for _ in 0..h[0] {
            let (ln, t) = c.line(section)?;
            let b: Vec<u32> = c.fields(ln, t, section, "entity block header", 4)?;
            let (dim, etag, etype, count) = (b[0], b[1], b[2], b[3]);
            let Some((nn, _)) = nodes_of_type(etype) else {
                return Err(MeshError::UnsupportedElement {
                    file: c.file.clone(),
                    line: ln,
                    card: "$Elements block".into(),
                    element_type: etype.to_string(),
                });
            };
            let physical = self.physical_of(dim, etag);
            for _ in 0..count {
                let (ln, t) = c.line(section)?;
                let f: Vec<u64> = c.fields(ln, t, section, "element line", 1)?;
                if f.len() != nn + 1 {
                    return Err(c.err(
                        ln,
                        section,
                        format!(
                            "element {} of type {etype} needs {nn} nodes, found {}",
                            f[0],
                            f.len() - 1
                        ),
                    ));
                }
                let tag = check_tag(c, Loc::Line(ln), section, "element", f[0])?;
                self.raw.push(RawElement {
                    at: Loc::Line(ln),
                    tag,
                    etype,
                    nodes: f[1..].to_vec(),
                    physical: physical.clone(),
                });
            }
        }
        Ok(())
    }

    fn physical_of(&self, dim: u32, etag: u32) -> Vec<(u32, u32)> {
        self.entities
            .get(&(dim, etag))
            .map(|p| p.iter().map(|&p| (dim, p)).collect())
            .unwrap_or_default()
    }

    /// `$Elements` of a binary 4.1 file.
    fn elements_41_bin(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let at = c.pos;
        let blocks = c.size(section, "header")?;
        for _ in 0..3 {
            c.size(section, "header")?;
        }
        let blocks = c.room(blocks, 20, at, section, "element blocks")?;
        for _ in 0..blocks {
            let block_at = c.pos;
            let dim = c.count32(section, "entity dimension")?;
            let etag = c.int(section, "entity tag")?.unsigned_abs();
            let etype = c.count32(section, "element type")?;
            let Some((nn, _)) = nodes_of_type(etype) else {
                return Err(c.bin_err(
                    block_at,
                    section,
                    format!("element type {etype} is not supported (shells: 3 = quad4, 10 = quad9, 2 = tri3; groups: 1, 8 = lines, 15 = point)"),
                ));
            };
            let at = c.pos;
            let count = c.size(section, "element count")?;
            let count = c.room(count, 8 * (1 + nn), at, section, "elements")?;
            let physical = self.physical_of(dim, etag);
            for _ in 0..count {
                let at = c.pos;
                let tag = c.size(section, "element tag")?;
                let tag = check_tag(c, Loc::Byte(at), section, "element", tag)?;
                let mut nodes = Vec::with_capacity(nn);
                for _ in 0..nn {
                    nodes.push(c.size(section, "element nodes")?);
                }
                self.raw.push(RawElement {
                    at: Loc::Byte(at),
                    tag,
                    etype,
                    nodes,
                    physical: physical.clone(),
                });
            }
        }
        Ok(())
    }

    /// `$Elements` of a 2.2 file: type and tags on every line.
    fn elements_22(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let h: Vec<usize> = c.fields(ln, t, section, "element count", 1)?;
        for _ in 0..h[0] {
            let (ln, t) = c.line(section)?;
            let f: Vec<u64> = c.fields(ln, t, section, "element line", 3)?;
            let known = u32::try_from(f[1])
                .ok()
                .and_then(|t| Some((t, nodes_of_type(t)?)));
            let Some((etype, (nn, dim))) = known else {
                return Err(MeshError::UnsupportedElement {
                    file: c.file.clone(),
                    line: ln,
                    card: format!("$Elements element {}", f[0]),
                    element_type: f[1].to_string(),
                });
            };
            let ntags = f[2];
            let want = ntags.saturating_add(3 + nn as u64);
            if f.len() as u64 != want {
                return Err(c.err(
                    ln,
                    section,
                    format!(
                        "element {} of type {etype} with {ntags} tags needs {want} fields, found {}",
                        f[0],
                        f.len()
                    ),
                ));
            }
            let ntags = ntags as usize;
            let tag = check_tag(c, Loc::Line(ln), section, "element", f[0])?;
            let physical = if ntags >= 1 && f[3] != 0 {
                let p = u32::try_from(f[3]).map_err(|_| {
                    c.err(
                        ln,
                        section,
                        format!("physical tag {} is out of range", f[3]),
                    )
                })?;
                vec![(dim, p)]
            } else {
                Vec::new()
            };
            self.raw.push(RawElement {
                at: Loc::Line(ln),
                tag,
                etype,
                nodes: f[3 + ntags..].to_vec(),
                physical,
            });
        }
        Ok(())
    }

    /// `$Elements` of a binary 2.2 file: the count as text, then blocks of
    /// `int type, count, ntags` followed by `int tag, tags…, nodes…` per
    /// element.
    fn elements_22_bin(&mut self, c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
        let (ln, t) = c.line(section)?;
        let h: Vec<u64> = c.fields(ln, t, section, "element count", 1)?;
        let total = c.room(h[0], 4, c.pos, section, "elements")?;
        let mut done = 0usize;
        while done < total {
            let block_at = c.pos;
            let etype = c.count32(section, "element type")?;
            let Some((nn, dim)) = nodes_of_type(etype) else {
                return Err(c.bin_err(
                    block_at,
                    section,
                    format!("element type {etype} is not supported (shells: 3 = quad4, 10 = quad9, 2 = tri3; groups: 1, 8 = lines, 15 = point)"),
                ));
            };
            let count = c.count32(section, "element count of the block")? as usize;
            let ntags = c.count32(section, "tag count")? as usize;
            if count == 0 || count > total - done {
                return Err(c.bin_err(
                    block_at,
                    section,
                    format!(
                        "a block of {count} elements where {} remain of the {total} announced",
                        total - done
                    ),
                ));
            }
            let count = c.room(
                count as u64,
                4 * (1 + ntags + nn),
                block_at,
                section,
                "elements",
            )?;
            for _ in 0..count {
                let at = c.pos;
                let tag = c.int(section, "element tag")?;
                let tag = check_signed_tag(c, Loc::Byte(at), section, "element", tag.into())?;
                let mut tags = Vec::with_capacity(ntags);
                for _ in 0..ntags {
                    tags.push(c.int(section, "element tags")?);
                }
                let mut nodes = Vec::with_capacity(nn);
                for _ in 0..nn {
                    let at = c.pos;
                    let n = c.int(section, "element nodes")?;
                    nodes.push(u64::try_from(n).map_err(|_| {
                        c.bin_err(
                            at,
                            section,
                            format!("element {tag}: node tag {n} is negative"),
                        )
                    })?);
                }
                let physical = match tags.first() {
                    Some(&p) if p != 0 => vec![(dim, p.unsigned_abs())],
                    _ => Vec::new(),
                };
                self.raw.push(RawElement {
                    at: Loc::Byte(at),
                    tag,
                    etype,
                    nodes,
                    physical,
                });
            }
            done += count;
        }
        Ok(())
    }

    /// The mesh: node ids resolved to indices, shell and line elements,
    /// physical groups.
    fn into_mesh(self, c: &Cursor<'_>) -> Result<Mesh, MeshError> {
        let index: HashMap<u64, usize> = self
            .node_ids
            .iter()
            .enumerate()
            .map(|(i, &id)| (id, i))
            .collect();
        let mut mesh = Mesh {
            nodes: self.coords,
            node_ids: self.node_ids,
            ..Mesh::default()
        };
        let mut groups: BTreeMap<String, (BTreeSet<usize>, Vec<usize>)> = BTreeMap::new();
        for e in &self.raw {
            let mut idx = [0usize; crate::shell::MAX_NODES];
            for (k, id) in e.nodes.iter().enumerate() {
                idx[k] = *index.get(id).ok_or_else(|| match e.at {
                    Loc::Line(line) => MeshError::Undefined {
                        file: c.file.clone(),
                        line,
                        card: "$Elements element".into(),
                        id: e.tag,
                        target_card: "node".into(),
                        target: *id,
                    },
                    at => c.err_at(
                        at,
                        "Elements",
                        format!(
                            "element {} refers to node {id}, which is not defined",
                            e.tag
                        ),
                    ),
                })?;
            }
            let shell = match e.etype {
                3 => Some(ElementKind::Quad4),
                10 => Some(ElementKind::Quad9),
                2 => Some(ElementKind::Tri3),
                _ => None,
            };
            if let Some(kind) = shell {
                mesh.elements.push(Element {
                    kind,
                    nodes: idx,
                    property: e.physical.first().map(|p| p.1).unwrap_or(0),
                    id: e.tag,
                });
            } else if e.etype == 1 || e.etype == 8 {
                mesh.lines.push(LineElement {
                    nodes: [idx[0], idx[1]],
                    mid: (e.etype == 8).then_some(idx[2]),
                    id: e.tag,
                });
            }
            for p in &e.physical {
                let name = self
                    .names
                    .get(p)
                    .cloned()
                    .unwrap_or_else(|| p.1.to_string());
                let g = groups.entry(name).or_default();
                g.0.extend(idx.iter().take(e.nodes.len()).copied());
                if shell.is_some() {
                    g.1.push(mesh.elements.len() - 1);
                }
            }
        }
        mesh.groups = groups
            .into_iter()
            .map(|(name, (nodes, elements))| {
                (
                    name,
                    Group {
                        nodes: nodes.into_iter().collect(),
                        elements,
                    },
                )
            })
            .collect();
        Ok(mesh)
    }
}

/// Write a mesh as Gmsh 4.1 ASCII, atomically.
///
/// Shell elements are grouped into one surface entity per distinct set of
/// groups containing them; a group without shell elements is written as
/// line elements (those of [`Mesh::lines`] with both nodes in the group),
/// and any of its nodes not on such a line as point elements. RBE2 and SPC
/// data have no Gmsh form and are not written.
pub fn write(path: &Path, mesh: &Mesh) -> Result<(), MeshError> {
    write_atomic(path, to_string(mesh).as_bytes())
}

/// The Gmsh 4.1 ASCII text of a mesh (see [`write`]).
pub fn to_string(mesh: &Mesh) -> String {
    let ent = entities_of(mesh);
    let tags = node_tags(mesh);
    let mut s = String::new();
    s.push_str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    write_entities(&mut s, mesh, &ent);
    write_nodes(&mut s, mesh, &ent, &tags);
    write_elements(&mut s, mesh, &ent, &tags);
    s
}

/// The geometric entities a mesh is written as: one surface per distinct
/// set of groups holding shell elements, one curve per set of node-only
/// groups covering lines, one point per other node of such groups. Group
/// tags are positions in [`Mesh::groups`] + 1.
struct Entities {
    surfaces: Vec<(Vec<u32>, Vec<usize>)>,
    curves: BTreeMap<Vec<u32>, Vec<usize>>,
    points: BTreeMap<usize, Vec<u32>>,
}

fn entities_of(mesh: &Mesh) -> Entities {
    let names: Vec<&String> = mesh.groups.keys().collect();
    let tag_of = |i: usize| (i + 1) as u32;

    // Shell elements: entity key = sorted group tags containing it.
    let mut elem_groups: Vec<Vec<u32>> = vec![Vec::new(); mesh.elements.len()];
    let mut shell_group = vec![false; names.len()];
    for (gi, g) in mesh.groups.values().enumerate() {
        for &e in &g.elements {
            if e < elem_groups.len() {
                elem_groups[e].push(tag_of(gi));
                shell_group[gi] = true;
            }
        }
    }
    let mut surfaces: BTreeMap<Vec<u32>, Vec<usize>> = BTreeMap::new();
    for (e, gs) in elem_groups.into_iter().enumerate() {
        surfaces.entry(gs).or_default().push(e);
    }
    // Lines and points for node-only groups.
    let mut curves: BTreeMap<Vec<u32>, Vec<usize>> = BTreeMap::new();
    let mut points: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
    let mut line_groups: Vec<Vec<u32>> = vec![Vec::new(); mesh.lines.len()];
    for (gi, g) in mesh.groups.values().enumerate() {
        if shell_group[gi] {
            continue;
        }
        let set: BTreeSet<usize> = g.nodes.iter().copied().collect();
        let mut covered = BTreeSet::new();
        for (li, l) in mesh.lines.iter().enumerate() {
            if set.contains(&l.nodes[0])
                && set.contains(&l.nodes[1])
                && l.mid.is_none_or(|m| set.contains(&m))
            {
                line_groups[li].push(tag_of(gi));
                covered.insert(l.nodes[0]);
                covered.insert(l.nodes[1]);
                if let Some(m) = l.mid {
                    covered.insert(m);
                }
            }
        }
        for &nd in set.difference(&covered) {
            points.entry(nd).or_default().push(tag_of(gi));
        }
    }
    for (li, gs) in line_groups.into_iter().enumerate() {
        if !gs.is_empty() {
            curves.entry(gs).or_default().push(li);
        }
    }
    let surfaces: Vec<(Vec<u32>, Vec<usize>)> = surfaces
        .into_iter()
        .filter(|(_, v)| !v.is_empty())
        .collect();

    Entities {
        surfaces,
        curves,
        points,
    }
}

/// The node tag of each node: the file's ids when they are positive and
/// unique, else positions + 1.
fn node_tags(mesh: &Mesh) -> Vec<u64> {
    let ids_ok = {
        let mut seen = std::collections::HashSet::new();
        mesh.node_ids.len() == mesh.nodes.len()
            && mesh.node_ids.iter().all(|&id| id > 0 && seen.insert(id))
    };
    (0..mesh.nodes.len())
        .map(|i| {
            if ids_ok {
                mesh.node_ids[i]
            } else {
                i as u64 + 1
            }
        })
        .collect()
}

/// `$PhysicalNames` and `$Entities`.
fn write_entities(s: &mut String, mesh: &Mesh, ent: &Entities) {
    let names: Vec<&String> = mesh.groups.keys().collect();
    let Entities {
        surfaces,
        curves,
        points,
    } = ent;
    let bbox = |nodes: &mut dyn Iterator<Item = usize>| {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for n in nodes {
            for d in 0..3 {
                lo[d] = lo[d].min(mesh.nodes[n][d]);
                hi[d] = hi[d].max(mesh.nodes[n][d]);
            }
        }
        (lo, hi)
    };
    let phys_list = |gs: &[u32]| {
        let mut s = gs.len().to_string();
        for g in gs {
            let _ = write!(s, " {g}");
        }
        s
    };

    // Physical names: a group may appear in several dimensions.
    let mut pn: BTreeSet<(u32, u32)> = BTreeSet::new();
    for (gs, _) in surfaces {
        for &g in gs {
            pn.insert((2, g));
        }
    }
    for gs in curves.keys() {
        for &g in gs {
            pn.insert((1, g));
        }
    }
    for gs in points.values() {
        for &g in gs {
            pn.insert((0, g));
        }
    }
    let _ = writeln!(s, "$PhysicalNames\n{}", pn.len());
    for (d, g) in &pn {
        let _ = writeln!(s, "{d} {g} \"{}\"", names[(*g - 1) as usize]);
    }
    s.push_str("$EndPhysicalNames\n");
    let _ = writeln!(
        s,
        "$Entities\n{} {} {} 0",
        points.len(),
        curves.len(),
        surfaces.len()
    );
    for (pi, (n, gs)) in points.iter().enumerate() {
        let x = mesh.nodes[*n];
        let _ = writeln!(s, "{} {} {} {} {}", pi + 1, x[0], x[1], x[2], phys_list(gs));
    }
    for (ci, (gs, ls)) in curves.iter().enumerate() {
        let (lo, hi) = bbox(&mut ls.iter().flat_map(|&l| {
            let ln = &mesh.lines[l];
            ln.nodes.into_iter().chain(ln.mid)
        }));
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {} {} 0",
            ci + 1,
            lo[0],
            lo[1],
            lo[2],
            hi[0],
            hi[1],
            hi[2],
            phys_list(gs)
        );
    }
    for (si, (gs, es)) in surfaces.iter().enumerate() {
        let (lo, hi) = bbox(&mut es.iter().flat_map(|&e| {
            let el = &mesh.elements[e];
            el.nodes.into_iter().take(el.kind.node_count())
        }));
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {} {} 0",
            si + 1,
            lo[0],
            lo[1],
            lo[2],
            hi[0],
            hi[1],
            hi[2],
            phys_list(gs)
        );
    }
    s.push_str("$EndEntities\n");
}

/// `$Nodes`: one block holding every node.
fn write_nodes(s: &mut String, mesh: &Mesh, ent: &Entities, tags: &[u64]) {
    let node_tag = |i: usize| tags[i];
    let Entities {
        surfaces, curves, ..
    } = ent;
    let n = mesh.nodes.len();
    let max_tag = (0..n).map(node_tag).max().unwrap_or(0);
    let (bdim, btag) = if !surfaces.is_empty() {
        (2, 1)
    } else if !curves.is_empty() {
        (1, 1)
    } else {
        (0, 1)
    };
    let blocks = usize::from(n > 0);
    let _ = writeln!(s, "$Nodes\n{blocks} {n} {} {max_tag}", usize::from(n > 0));
    if n > 0 {
        let _ = writeln!(s, "{bdim} {btag} 0 {n}");
        for i in 0..n {
            let _ = writeln!(s, "{}", node_tag(i));
        }
        for x in &mesh.nodes {
            let _ = writeln!(s, "{} {} {}", x[0], x[1], x[2]);
        }
    }
    s.push_str("$EndNodes\n");
}

/// `$Elements`: one block per (entity, element type).
fn write_elements(s: &mut String, mesh: &Mesh, ent: &Entities, tags: &[u64]) {
    let node_tag = |i: usize| tags[i];
    let Entities {
        surfaces,
        curves,
        points,
    } = ent;
    // Element blocks: one per (entity, type).
    let mut body = String::new();
    let mut nblocks = 0;
    let mut tag = 0u64;
    for (si, (_, es)) in surfaces.iter().enumerate() {
        for (etype, kind, nn) in [
            (3, ElementKind::Quad4, 4),
            (10, ElementKind::Quad9, 9),
            (2, ElementKind::Tri3, 3),
        ] {
            let list: Vec<usize> = es
                .iter()
                .copied()
                .filter(|&e| mesh.elements[e].kind == kind)
                .collect();
            if list.is_empty() {
                continue;
            }
            nblocks += 1;
            let _ = writeln!(body, "2 {} {etype} {}", si + 1, list.len());
            for e in list {
                tag += 1;
                let _ = write!(body, "{tag}");
                for &nd in &mesh.elements[e].nodes[..nn] {
                    let _ = write!(body, " {}", node_tag(nd));
                }
                body.push('\n');
            }
        }
    }
    for (ci, (_, ls)) in curves.iter().enumerate() {
        // One block per line type: 2-node (type 1) and 3-node (type 8).
        for quadratic in [false, true] {
            let list: Vec<usize> = ls
                .iter()
                .copied()
                .filter(|&l| mesh.lines[l].mid.is_some() == quadratic)
                .collect();
            if list.is_empty() {
                continue;
            }
            nblocks += 1;
            let etype = if quadratic { 8 } else { 1 };
            let _ = writeln!(body, "1 {} {etype} {}", ci + 1, list.len());
            for l in list {
                tag += 1;
                let ln = &mesh.lines[l];
                let [a, b] = ln.nodes;
                let _ = write!(body, "{tag} {} {}", node_tag(a), node_tag(b));
                if let Some(m) = ln.mid {
                    let _ = write!(body, " {}", node_tag(m));
                }
                body.push('\n');
            }
        }
    }
    for (pi, nd) in points.keys().enumerate() {
        nblocks += 1;
        tag += 1;
        let _ = writeln!(body, "0 {} 15 1\n{tag} {}", pi + 1, node_tag(*nd));
    }
    let _ = writeln!(s, "$Elements\n{nblocks} {tag} {} {tag}", u64::from(tag > 0));
    s.push_str(&body);
    s.push_str("$EndElements\n");
}
