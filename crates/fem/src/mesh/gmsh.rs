//! Gmsh MSH ASCII: reader for versions 4.1 and 2.2, writer for 4.1.
//!
//! Shell elements are types 3 (4-node quadrangle) and 2 (3-node triangle);
//! types 1 (2-node line) and 15 (point) are read for physical groups only
//! (lines are also kept in [`Mesh::lines`]). Every physical group becomes a
//! [`Group`] named from `$PhysicalNames` (or by its tag if unnamed) whose
//! nodes are the nodes of all its elements of any dimension and whose
//! elements are its shell elements. A shell element's property is its first
//! physical tag, 0 if it has none.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{read_text, write_atomic, MeshError};
use crate::{Element, ElementKind, Group, LineElement, Mesh};

/// Read a Gmsh `.msh` file (ASCII 4.1 or 2.2).
pub fn read(path: &Path) -> Result<Mesh, MeshError> {
    let text = read_text(path)?;
    let mut mesh = parse(&text, path)?;
    mesh.source = Some(path.to_path_buf());
    Ok(mesh)
}

struct Cursor<'a> {
    file: PathBuf,
    lines: Vec<&'a str>,
    pos: usize,
}

impl<'a> Cursor<'a> {
    /// Next non-blank line as (1-based number, trimmed text).
    fn next(&mut self) -> Option<(usize, &'a str)> {
        while self.pos < self.lines.len() {
            let l = self.lines[self.pos].trim();
            self.pos += 1;
            if !l.is_empty() {
                return Some((self.pos, l));
            }
        }
        None
    }

    /// Next line inside `section`; the end of file or an early `$End…` is
    /// reported as a truncated section.
    fn line(&mut self, section: &str) -> Result<(usize, &'a str), MeshError> {
        match self.next() {
            Some((n, l)) if l.starts_with('$') => Err(MeshError::Syntax {
                file: self.file.clone(),
                line: n,
                card: format!("${section}"),
                message: format!("section ends early at '{l}': more entries were announced"),
            }),
            Some(x) => Ok(x),
            None => Err(self.truncated(section)),
        }
    }

    fn truncated(&self, section: &str) -> MeshError {
        MeshError::Truncated {
            file: self.file.clone(),
            line: self.lines.len(),
            section: section.to_string(),
            end: format!("End{section}"),
        }
    }

    fn end(&mut self, section: &str) -> Result<(), MeshError> {
        let want = format!("$End{section}");
        match self.next() {
            Some((_, l)) if l == want => Ok(()),
            Some((n, l)) => Err(MeshError::Syntax {
                file: self.file.clone(),
                line: n,
                card: format!("${section}"),
                message: format!("expected {want}, found '{l}' (more entries than announced?)"),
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
                            "field {} '{tok}' of the {what} is not a valid number",
                            i + 1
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
}

/// An element as read, before node ids are resolved.
struct RawElement {
    line: usize,
    tag: u64,
    etype: u32,
    nodes: Vec<u64>,
    /// (dimension, physical tag) pairs.
    physical: Vec<(u32, u32)>,
}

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
    node_line: HashMap<u64, usize>,
    raw: Vec<RawElement>,
}

/// Parse Gmsh ASCII text; `file` is used in messages only.
pub fn parse(text: &str, file: &Path) -> Result<Mesh, MeshError> {
    let mut c = Cursor {
        file: file.to_path_buf(),
        lines: text.lines().collect(),
        pos: 0,
    };
    let mut s = Sections::default();
    while let Some((n, l)) = c.next() {
        let Some(section) = l.strip_prefix('$') else {
            return Err(MeshError::Syntax {
                file: c.file.clone(),
                line: n,
                card: "file".into(),
                message: format!("expected a section header like $Nodes, found '{l}'"),
            });
        };
        let section = section.to_string();
        match section.as_str() {
            "MeshFormat" => s.version = Some(mesh_format(&mut c, &section)?),
            "PhysicalNames" => s.physical_names(&mut c, &section)?,
            "Entities" => s.entities(&mut c, &section)?,
            "Nodes" | "Elements" => {
                let v = s
                    .version
                    .ok_or_else(|| c.err(n, &section, format!("${section} before $MeshFormat")))?;
                match (section.as_str(), v == 4.1) {
                    ("Nodes", true) => s.nodes_41(&mut c, &section)?,
                    ("Nodes", false) => s.nodes_22(&mut c, &section)?,
                    (_, true) => s.elements_41(&mut c, &section)?,
                    (_, false) => s.elements_22(&mut c, &section)?,
                }
                c.end(&section)?;
            }
            _ => skip_section(&mut c, &section)?,
        }
    }
    if s.version.is_none() {
        return Err(MeshError::Syntax {
            file: c.file.clone(),
            line: 1,
            card: "$MeshFormat".into(),
            message: "no $MeshFormat section: not a Gmsh file".into(),
        });
    }
    s.into_mesh(&c.file)
}

/// `$MeshFormat`: the version (4.1 or 2.2, ASCII only).
fn mesh_format(c: &mut Cursor<'_>, section: &str) -> Result<f64, MeshError> {
    let (ln, t) = c.line(section)?;
    let f: Vec<&str> = t.split_whitespace().collect();
    let v: f64 = f
        .first()
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| c.err(ln, section, format!("'{t}' has no version number")))?;
    if v != 4.1 && v != 2.2 {
        return Err(c.err(
            ln,
            section,
            format!("version {v} is not supported (4.1 and 2.2 ASCII are)"),
        ));
    }
    if f.get(1).copied() != Some("0") {
        return Err(c.err(ln, section, "binary files are not supported".into()));
    }
    c.end(section)?;
    Ok(v)
}

/// An unknown section ($Comments, $Periodic, …): skipped to its end.
fn skip_section(c: &mut Cursor<'_>, section: &str) -> Result<(), MeshError> {
    let want = format!("$End{section}");
    loop {
        match c.next() {
            Some((_, l)) if l == want => break,
            Some(_) => {}
            None => return Err(c.truncated(section)),
        }
    }
    Ok(())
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
                        format!("expected 'dim tag \"name\"', found '{t}'"),
                    ))
                }
            }
        }
        c.end(section)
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
                    .ok_or_else(|| c.err(ln, section, "entity line too short".into()))?
                    as usize;
                if f.len() < at + 1 + np {
                    return Err(c.err(
                        ln,
                        section,
                        format!("entity announces {np} physical tags but lists fewer"),
                    ));
                }
                let phys = f[at + 1..at + 1 + np]
                    .iter()
                    .map(|&p| p.abs() as u32)
                    .collect();
                self.entities.insert((dim as u32, f[0] as u32), phys);
            }
        }
        c.end(section)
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
            let start = self.node_ids.len();
            for _ in 0..count {
                let (ln, t) = c.line(section)?;
                let id: Vec<u64> = c.fields(ln, t, section, "node tag", 1)?;
                if let Some(first) = self.node_line.insert(id[0], ln) {
                    return Err(MeshError::Duplicate {
                        file: c.file.clone(),
                        line: ln,
                        card: "$Nodes node".into(),
                        id: id[0],
                        first_line: first,
                    });
                }
                self.node_ids.push(id[0]);
            }
            for _ in 0..count {
                let (ln, t) = c.line(section)?;
                let x: Vec<f64> = c.fields(ln, t, section, "node coordinates", 3)?;
                if x.len() > 3 && !parametric {
                    return Err(c.err(
                        ln,
                        section,
                        format!("node coordinates have {} fields, expected 3", x.len()),
                    ));
                }
                self.coords.push([x[0], x[1], x[2]]);
            }
            debug_assert_eq!(self.coords.len(), start + count);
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
            let id = f[0] as u64;
            if f[0] < 0.0 || f[0].fract() != 0.0 {
                return Err(c.err(
                    ln,
                    section,
                    format!("node tag '{}' is not a positive integer", f[0]),
                ));
            }
            if let Some(first) = self.node_line.insert(id, ln) {
                return Err(MeshError::Duplicate {
                    file: c.file.clone(),
                    line: ln,
                    card: "$Nodes node".into(),
                    id,
                    first_line: first,
                });
            }
            self.node_ids.push(id);
            self.coords.push([f[1], f[2], f[3]]);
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
            let physical: Vec<(u32, u32)> = self
                .entities
                .get(&(dim, etag))
                .map(|p| p.iter().map(|&p| (dim, p)).collect())
                .unwrap_or_default();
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
                self.raw.push(RawElement {
                    line: ln,
                    tag: f[0],
                    etype,
                    nodes: f[1..].to_vec(),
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
            let etype = f[1] as u32;
            let Some((nn, dim)) = nodes_of_type(etype) else {
                return Err(MeshError::UnsupportedElement {
                    file: c.file.clone(),
                    line: ln,
                    card: format!("$Elements element {}", f[0]),
                    element_type: etype.to_string(),
                });
            };
            let ntags = f[2] as usize;
            if f.len() != 3 + ntags + nn {
                return Err(c.err(
                    ln,
                    section,
                    format!(
                        "element {} of type {etype} with {ntags} tags needs {} fields, found {}",
                        f[0],
                        3 + ntags + nn,
                        f.len()
                    ),
                ));
            }
            let physical = if ntags >= 1 && f[3] != 0 {
                vec![(dim, f[3] as u32)]
            } else {
                Vec::new()
            };
            self.raw.push(RawElement {
                line: ln,
                tag: f[0],
                etype,
                nodes: f[3 + ntags..].to_vec(),
                physical,
            });
        }
        Ok(())
    }

    /// The mesh: node ids resolved to indices, shell and line elements,
    /// physical groups.
    fn into_mesh(self, file: &Path) -> Result<Mesh, MeshError> {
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
                idx[k] = *index.get(id).ok_or_else(|| MeshError::Undefined {
                    file: file.to_path_buf(),
                    line: e.line,
                    card: "$Elements element".into(),
                    id: e.tag,
                    target_card: "node".into(),
                    target: *id,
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
