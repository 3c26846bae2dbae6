//! NASTRAN bulk data reader: GRID, CQUAD4, CTRIA3, PSHELL, MAT1, RBE2, RBE3,
//! SPC1, SET1, CBAR / CROD / PLOTEL (as set carriers), in small field (8 characters), large field (`NAME*`, 16
//! characters, `*` continuation) and free field (commas), with continuation
//! lines (a first field that is blank or starts with `+` or `*`; markers are
//! not matched), `$` comments and `INCLUDE 'file'`.
//!
//! Reading starts after `BEGIN BULK` if the file has one and stops at
//! `ENDDATA`. Cards that do not change the structure (PARAM, EIGRL, CORD…,
//! …) are skipped; structural cards the shell model cannot represent (other
//! elements, CONM2, MPC, …) are errors rather than silent omissions.
//!
//! Groups: `SET1 n` becomes group `set<n>`; `SPC1 n` adds an [`Spc`] and
//! the nodes to group `spc<n>`; every property id `n` of a shell or line
//! element gives group `pid<n>` (the nodes of its elements, its shells) —
//! how pre-processors such as gmsh export physical groups; `RBE2 n` gives
//! group `rbe2_<n>` (its dependent grids, the tie is kept as an [`Rbe2`])
//! and `RBE3 n` group `rbe3_<n>` (its independent grids; the shell model
//! has no RBE3, so it is read as a node set for an interface). CBAR, CROD
//! and PLOTEL are kept as [`LineElement`]s, not as structure. Property ids
//! are PSHELL ids; if the file has any PSHELL, every shell element must
//! refer to one.
//!
//! Files are read as bytes: a comment may hold any bytes, a card's fields
//! must be UTF-8 text without control characters, else the line is named.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use super::{read_bytes, MeshError};
use crate::{Element, ElementKind, FileProperty, Group, LineElement, Material, Mesh, Rbe2, Spc};

/// Read a NASTRAN bulk data file (and the files it includes).
pub fn read(path: &Path) -> Result<Mesh, MeshError> {
    let mut files = Vec::new();
    let mut lines = Vec::new();
    collect(path, &mut files, &mut lines, 0)?;
    let mut mesh = build(&files, &lines)?;
    mesh.source = Some(path.to_path_buf());
    Ok(mesh)
}

/// Parse bulk data given as text; `file` names it in messages and anchors
/// `INCLUDE` paths.
pub fn parse(text: &str, file: &Path) -> Result<Mesh, MeshError> {
    let mut files = vec![file.to_path_buf()];
    let mut lines = Vec::new();
    split(text.as_bytes(), 0, &mut files, &mut lines, 0)?;
    build(&files, &lines)
}

/// Parse bulk data given as bytes (see [`parse`]).
pub fn parse_bytes(bytes: &[u8], file: &Path) -> Result<Mesh, MeshError> {
    let mut files = vec![file.to_path_buf()];
    let mut lines = Vec::new();
    split(bytes, 0, &mut files, &mut lines, 0)?;
    build(&files, &lines)
}

struct Line {
    file: usize,
    number: usize,
    text: String,
}

fn collect(
    path: &Path,
    files: &mut Vec<PathBuf>,
    lines: &mut Vec<Line>,
    depth: usize,
) -> Result<(), MeshError> {
    let bytes = read_bytes(path)?;
    files.push(path.to_path_buf());
    let fi = files.len() - 1;
    split(&bytes, fi, files, lines, depth)
}

/// The card text of one line: the bytes before any `$` comment, which must
/// be UTF-8 without control characters (tabs are expanded later).
fn line_body<'b>(raw: &'b [u8], file: &Path, number: usize) -> Result<&'b str, MeshError> {
    let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
    let body = &raw[..raw.iter().position(|&b| b == b'$').unwrap_or(raw.len())];
    let bad = |message: String| MeshError::Syntax {
        file: file.to_path_buf(),
        line: number,
        card: "text".into(),
        message,
    };
    if let Some(col) = body
        .iter()
        .position(|&b| b < 0x20 && b != b'\t' && b != b'\r')
    {
        return Err(bad(format!(
            "control byte 0x{:02x} at column {} (binary data, not a bulk data deck?)",
            body[col],
            col + 1
        )));
    }
    std::str::from_utf8(body).map_err(|e| {
        bad(format!(
            "byte 0x{:02x} at column {} is not UTF-8 (only comments may hold other encodings)",
            body[e.valid_up_to()],
            e.valid_up_to() + 1
        ))
    })
}

fn split(
    bytes: &[u8],
    fi: usize,
    files: &mut Vec<PathBuf>,
    lines: &mut Vec<Line>,
    depth: usize,
) -> Result<(), MeshError> {
    let raw_lines = || bytes.split(|&b| b == b'\n');
    let has_begin = raw_lines().any(|l| {
        let start = l
            .iter()
            .position(|b| !b.is_ascii_whitespace())
            .unwrap_or(l.len());
        l[start..].len() >= 10 && l[start..start + 10].eq_ignore_ascii_case(b"BEGIN BULK")
    });
    let mut in_bulk = !has_begin;
    for (i, raw) in raw_lines().enumerate() {
        let number = i + 1;
        if !in_bulk {
            let upper = String::from_utf8_lossy(raw).trim().to_ascii_uppercase();
            if upper.starts_with("BEGIN BULK") {
                in_bulk = true;
            }
            continue;
        }
        let body = line_body(raw, &files[fi], number)?;
        let upper = body.trim().to_ascii_uppercase();
        if upper.starts_with("ENDDATA") {
            break;
        }
        if upper.starts_with("INCLUDE") {
            let name = body.trim()[7..]
                .trim()
                .trim_matches(|c| c == '\'' || c == '"');
            let base = files[fi]
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            if depth >= 8 || name.is_empty() {
                return Err(MeshError::Syntax {
                    file: files[fi].clone(),
                    line: number,
                    card: "INCLUDE".into(),
                    message: if name.is_empty() {
                        "no file name given".into()
                    } else {
                        "includes nested more than 8 deep (a cycle?)".into()
                    },
                });
            }
            let target = base.join(name);
            collect(&target, files, lines, depth + 1)?;
            continue;
        }
        if body.trim().is_empty() {
            continue;
        }
        lines.push(Line {
            file: fi,
            number,
            text: expand_tabs(body),
        });
    }
    Ok(())
}

fn expand_tabs(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut col = 0;
    for ch in s.chars() {
        if ch == '\t' {
            let next = (col / 8 + 1) * 8;
            while col < next {
                out.push(' ');
                col += 1;
            }
        } else {
            out.push(ch);
            col += 1;
        }
    }
    out
}

/// A card: name and data fields (field 1 of each line excluded), each with
/// its line.
struct Card {
    name: String,
    file: usize,
    line: usize,
    fields: Vec<(String, usize)>,
}

/// Split one physical line into (first field, data fields).
fn fields_of(text: &str) -> (String, Vec<String>, bool) {
    if text.contains(',') {
        let mut parts: Vec<String> = text.split(',').map(|s| s.trim().to_string()).collect();
        // A continuation marker may close a short free-field line: `+` alone
        // or `+` followed by a letter (a signed number is data).
        if parts.len() > 1 && parts.len() < 10 {
            let last = &parts[parts.len() - 1];
            let marker = last == "+"
                || (last.starts_with('+')
                    && last[1..].starts_with(|c: char| c.is_ascii_alphabetic()));
            if marker {
                parts.pop();
            }
        }
        let first = parts[0].clone();
        let large = first.ends_with('*') || first.starts_with('*');
        let take = if large { 4 } else { 8 };
        let data = parts.iter().skip(1).take(take).cloned().collect();
        (first, data, large)
    } else {
        let chars: Vec<char> = text.chars().collect();
        let slice = |a: usize, b: usize| -> String {
            if a >= chars.len() {
                String::new()
            } else {
                chars[a..b.min(chars.len())]
                    .iter()
                    .collect::<String>()
                    .trim()
                    .to_string()
            }
        };
        let first = slice(0, 8);
        let large = first.ends_with('*') || first.starts_with('*');
        let data = if large {
            (0..4).map(|k| slice(8 + 16 * k, 24 + 16 * k)).collect()
        } else {
            (0..8).map(|k| slice(8 + 8 * k, 16 + 8 * k)).collect()
        };
        (first, data, large)
    }
}

fn cards(files: &[PathBuf], lines: &[Line]) -> Result<Vec<Card>, MeshError> {
    let mut out: Vec<Card> = Vec::new();
    for l in lines {
        let (first, data, _large) = fields_of(&l.text);
        let continuation = first.is_empty() || first.starts_with('+') || first.starts_with('*');
        if continuation {
            match out.last_mut() {
                Some(c) => {
                    c.fields.extend(data.into_iter().map(|d| (d, l.number)));
                }
                _ => {
                    return Err(MeshError::Syntax {
                        file: files[l.file].clone(),
                        line: l.number,
                        card: first,
                        message: "continuation line without a card before it".into(),
                    })
                }
            }
        } else {
            let name = first.trim_end_matches('*').to_ascii_uppercase();
            out.push(Card {
                name,
                file: l.file,
                line: l.number,
                fields: data.into_iter().map(|d| (d, l.number)).collect(),
            });
        }
    }
    // Trailing blank fields carry no data.
    for c in &mut out {
        while c.fields.last().is_some_and(|f| f.0.is_empty()) {
            c.fields.pop();
        }
    }
    Ok(out)
}

/// Parse a NASTRAN real: `1.5`, `1.5E3`, `1.5D3`, `1.5+3`, `-2.-4`, `.5`.
pub fn parse_real(s: &str) -> Option<f64> {
    let t = s.trim().replace(['D', 'd'], "E");
    if t.is_empty() {
        return None;
    }
    if let Ok(v) = t.parse::<f64>() {
        return Some(v);
    }
    if !t.is_ascii() {
        return None;
    }
    let p = t[1..].rfind(['+', '-'])? + 1;
    if t[..p].ends_with(['E', 'e']) {
        return None;
    }
    format!("{}E{}", &t[..p], &t[p..]).parse().ok()
}

struct Ctx<'a> {
    files: &'a [PathBuf],
    /// Bulk data lines of the deck: no id range can name more GRIDs.
    lines: usize,
}

impl Ctx<'_> {
    fn syntax(&self, c: &Card, k: usize, id: Option<i64>, message: String) -> MeshError {
        let line = c.fields.get(k).map(|f| f.1).unwrap_or(c.line);
        MeshError::Syntax {
            file: self.files[c.file].clone(),
            line,
            card: match id {
                Some(id) => format!("{} {id}", c.name),
                None => c.name.clone(),
            },
            message,
        }
    }

    fn text<'c>(&self, c: &'c Card, k: usize) -> &'c str {
        c.fields.get(k).map(|f| f.0.as_str()).unwrap_or("")
    }

    fn int(
        &self,
        c: &Card,
        k: usize,
        what: &str,
        id: Option<i64>,
    ) -> Result<Option<i64>, MeshError> {
        let t = self.text(c, k);
        if t.is_empty() {
            return Ok(None);
        }
        t.parse::<i64>()
            .map(Some)
            .map_err(|_| self.syntax(c, k, id, format!("{what} '{t}' is not an integer")))
    }

    fn req_int(&self, c: &Card, k: usize, what: &str, id: Option<i64>) -> Result<i64, MeshError> {
        let v = self.int(c, k, what, id)?;
        match v {
            Some(v) if v > 0 => Ok(v),
            Some(v) => Err(self.syntax(c, k, id, format!("{what} {v} must be a positive integer"))),
            None => Err(self.syntax(c, k, id, format!("{what} is blank"))),
        }
    }

    fn real(
        &self,
        c: &Card,
        k: usize,
        what: &str,
        id: Option<i64>,
    ) -> Result<Option<f64>, MeshError> {
        let t = self.text(c, k);
        if t.is_empty() {
            return Ok(None);
        }
        parse_real(t)
            .map(Some)
            .ok_or_else(|| self.syntax(c, k, id, format!("{what} '{t}' is not a real number")))
    }

    /// A list of positive ids from field `from` on, with `a THRU b` ranges.
    fn id_list(
        &self,
        c: &Card,
        from: usize,
        what: &str,
        id: i64,
    ) -> Result<Vec<(i64, usize)>, MeshError> {
        let mut out = Vec::new();
        let mut k = from;
        while k < c.fields.len() {
            let t = self.text(c, k).to_ascii_uppercase();
            if t.is_empty() {
                k += 1;
                continue;
            }
            if t == "THRU" {
                let lo = out
                    .last()
                    .map(|x: &(i64, usize)| x.0)
                    .ok_or_else(|| self.syntax(c, k, Some(id), "THRU without a first id".into()))?;
                let hi = self.req_int(c, k + 1, what, Some(id))?;
                if hi < lo {
                    return Err(self.syntax(
                        c,
                        k + 1,
                        Some(id),
                        format!("THRU range {lo}..{hi} is empty"),
                    ));
                }
                if (hi - lo) as u64 >= self.lines as u64 {
                    return Err(self.syntax(
                        c,
                        k + 1,
                        Some(id),
                        format!(
                            "THRU range {lo}..{hi} spans more ids than the deck has lines ({})",
                            self.lines
                        ),
                    ));
                }
                let line = c.fields[k].1;
                out.extend((lo + 1..=hi).map(|g| (g, line)));
                k += 2;
                continue;
            }
            out.push((self.req_int(c, k, what, Some(id))?, c.fields[k].1));
            k += 1;
        }
        Ok(out)
    }

    fn components(&self, c: &Card, k: usize, id: i64) -> Result<Vec<u8>, MeshError> {
        let t = self.text(c, k);
        let mut set = BTreeSet::new();
        for ch in t.chars() {
            match ch.to_digit(10) {
                Some(d @ 1..=6) => {
                    set.insert(d as u8 - 1);
                }
                _ => {
                    return Err(self.syntax(
                        c,
                        k,
                        Some(id),
                        format!("component list '{t}' must hold digits 1 to 6"),
                    ))
                }
            }
        }
        if set.is_empty() {
            return Err(self.syntax(c, k, Some(id), "component list is blank".into()));
        }
        Ok(set.into_iter().collect())
    }
}

/// A list of grid ids, each with its line.
type IdList = Vec<(i64, usize)>;

const SKIPPED: &[&str] = &[
    "PARAM", "EIGRL", "EIGR", "CORD1R", "CORD2R", "CORD1C", "CORD2C", "CORD1S", "CORD2S", "MAT8",
    "MAT2", "DOPTPRM", "NLPARM", "TABDMP1", "FREQ", "FREQ1", "TSTEP", "SPCADD", "MPCADD",
];

/// A CBAR / CROD / PLOTEL: card, id, property id, two (grid, line).
type RawLine<'c> = (&'c Card, i64, Option<i64>, [(i64, usize); 2]);

/// An element card as read, before its grid ids are resolved.
struct RawElem<'c> {
    card: &'c Card,
    eid: i64,
    pid: i64,
    grids: Vec<(i64, usize)>,
}

/// What the cards of a deck have given so far; references to other cards
/// (grids, properties, materials) are resolved by [`Deck::resolve`] once
/// all are read, so the cards may come in any order.
#[derive(Default)]
struct Deck<'c> {
    mesh: Mesh,
    /// GRID id → (node index, line).
    grid_at: HashMap<i64, (usize, usize)>,
    elem_line: HashMap<i64, usize>,
    raw_elems: Vec<RawElem<'c>>,
    pshell: BTreeMap<i64, (Option<i64>, Option<f64>, &'c Card)>,
    mat1: HashMap<i64, Material>,
    raw_rbe2: Vec<(&'c Card, i64, (i64, usize), IdList)>,
    raw_spc: Vec<(&'c Card, i64, Vec<u8>, IdList)>,
    raw_set: Vec<(&'c Card, i64, IdList)>,
    /// CBAR / CROD / PLOTEL: (card, id, property id, two grids).
    raw_lines: Vec<RawLine<'c>>,
    raw_rbe3: Vec<(&'c Card, i64, IdList)>,
}

fn build(files: &[PathBuf], lines: &[Line]) -> Result<Mesh, MeshError> {
    let ctx = Ctx {
        files,
        lines: lines.len(),
    };
    let cards = cards(files, lines)?;
    let mut deck = Deck::default();
    for c in &cards {
        match c.name.as_str() {
            "GRID" => deck.grid(&ctx, c)?,
            "CQUAD4" | "CTRIA3" => deck.shell_element(&ctx, c)?,
            "PSHELL" => deck.pshell(&ctx, c)?,
            "MAT1" => deck.mat1(&ctx, c)?,
            "RBE2" => deck.rbe2(&ctx, c)?,
            "RBE3" => deck.rbe3(&ctx, c)?,
            "CBAR" | "CROD" | "PLOTEL" => deck.line_element(&ctx, c)?,
            "SPC1" => {
                let sid = ctx.req_int(c, 0, "set id", None)?;
                let comps = ctx.components(c, 1, sid)?;
                let list = ctx.id_list(c, 2, "grid id", sid)?;
                deck.raw_spc.push((c, sid, comps, list));
            }
            "SET1" => {
                let sid = ctx.req_int(c, 0, "set id", None)?;
                let list = ctx.id_list(c, 1, "grid id", sid)?;
                deck.raw_set.push((c, sid, list));
            }
            name if SKIPPED.contains(&name) => {}
            name if name.starts_with('C')
                || name.starts_with("RB")
                || name.starts_with("MPC")
                || name.starts_with('P')
                || name.starts_with("MAT")
                || name.starts_with("SPC") =>
            {
                return Err(MeshError::Syntax {
                    file: files[c.file].clone(),
                    line: c.line,
                    card: name.to_string(),
                    message: "card is not supported by the shell model (GRID, CQUAD4, CTRIA3, PSHELL, MAT1, RBE2, RBE3, SPC1, SET1; CBAR, CROD, PLOTEL as sets are)".into(),
                });
            }
            _ => {}
        }
    }
    let lines_read = lines.last().map_or(0, |l| l.number);
    let mesh = deck.resolve(files)?;
    if mesh.nodes.is_empty() {
        return Err(MeshError::Syntax {
            file: files[0].clone(),
            line: lines_read.max(1),
            card: "GRID".into(),
            message: "the deck has no GRID cards (not NASTRAN bulk data?)".into(),
        });
    }
    Ok(mesh)
}

impl<'c> Deck<'c> {
    /// GRID: a node in the basic system, with its permanent SPC if any.
    fn grid(&mut self, ctx: &Ctx<'_>, c: &'c Card) -> Result<(), MeshError> {
        let id = ctx.req_int(c, 0, "grid id", None)?;
        if let Some(cp) = ctx.int(c, 1, "CP", Some(id))? {
            if cp != 0 {
                return Err(ctx.syntax(
                    c,
                    1,
                    Some(id),
                    format!(
                        "coordinate system CP = {cp} is not supported (only the basic system 0)"
                    ),
                ));
            }
        }
        let mut x = [0.0; 3];
        for (d, xd) in x.iter_mut().enumerate() {
            *xd = ctx
                .real(c, 2 + d, ["X1", "X2", "X3"][d], Some(id))?
                .unwrap_or(0.0);
        }
        if let Some(cd) = ctx.int(c, 5, "CD", Some(id))? {
            if cd != 0 {
                return Err(ctx.syntax(
                    c,
                    5,
                    Some(id),
                    format!("output system CD = {cd} is not supported (only the basic system 0)"),
                ));
            }
        }
        let index = self.mesh.nodes.len();
        if let Some(&(_, first)) = self.grid_at.get(&id) {
            return Err(MeshError::Duplicate {
                file: ctx.files[c.file].clone(),
                line: c.line,
                card: "GRID".into(),
                id: id as u64,
                first_line: first,
            });
        }
        self.grid_at.insert(id, (index, c.line));
        self.mesh.nodes.push(x);
        self.mesh.node_ids.push(id as u64);
        if !ctx.text(c, 6).is_empty() {
            let comps = ctx.components(c, 6, id)?;
            self.mesh.spc.push(Spc {
                set: 0,
                components: comps,
                nodes: vec![index],
            });
        }
        Ok(())
    }

    /// CQUAD4 / CTRIA3: a shell element without offsets or corner
    /// thicknesses.
    fn shell_element(&mut self, ctx: &Ctx<'_>, c: &'c Card) -> Result<(), MeshError> {
        let nn = if c.name == "CQUAD4" { 4 } else { 3 };
        let eid = ctx.req_int(c, 0, "element id", None)?;
        let pid = ctx.int(c, 1, "PID", Some(eid))?.unwrap_or(eid);
        if u32::try_from(pid).is_err() {
            return Err(ctx.syntax(c, 1, Some(eid), format!("PID {pid} is out of range")));
        }
        let mut grids = Vec::new();
        for g in 0..nn {
            let gid = ctx.req_int(c, 2 + g, &format!("G{}", g + 1), Some(eid))?;
            grids.push((gid, c.fields[2 + g].1));
        }
        let zoffs = ctx.real(c, 3 + nn, "ZOFFS", Some(eid))?;
        if zoffs.is_some_and(|z| z != 0.0) {
            return Err(ctx.syntax(c, 3 + nn, Some(eid), "offset ZOFFS is not supported".into()));
        }
        for k in 4 + nn..c.fields.len() {
            if !ctx.text(c, k).is_empty() {
                return Err(ctx.syntax(
                    c,
                    k,
                    Some(eid),
                    format!(
                        "field '{}' (TFLAG/corner thicknesses) is not supported",
                        ctx.text(c, k)
                    ),
                ));
            }
        }
        if let Some(first) = self.elem_line.insert(eid, c.line) {
            return Err(MeshError::Duplicate {
                file: ctx.files[c.file].clone(),
                line: c.line,
                card: c.name.clone(),
                id: eid as u64,
                first_line: first,
            });
        }
        self.raw_elems.push(RawElem {
            card: c,
            eid,
            pid,
            grids,
        });
        Ok(())
    }

    /// CBAR, CROD (EID PID GA GB …) or PLOTEL (EID G1 G2): a line that
    /// carries a node set (its property's group), not structure.
    fn line_element(&mut self, ctx: &Ctx<'_>, c: &'c Card) -> Result<(), MeshError> {
        let eid = ctx.req_int(c, 0, "element id", None)?;
        let (pid, g0) = if c.name == "PLOTEL" {
            (None, 1)
        } else {
            (Some(ctx.int(c, 1, "PID", Some(eid))?.unwrap_or(eid)), 2)
        };
        let ga = ctx.req_int(c, g0, "GA", Some(eid))?;
        let gb = ctx.req_int(c, g0 + 1, "GB", Some(eid))?;
        if let Some(first) = self.elem_line.insert(eid, c.line) {
            return Err(MeshError::Duplicate {
                file: ctx.files[c.file].clone(),
                line: c.line,
                card: c.name.clone(),
                id: eid as u64,
                first_line: first,
            });
        }
        let at = |k: usize| c.fields[k].1;
        self.raw_lines
            .push((c, eid, pid, [(ga, at(g0)), (gb, at(g0 + 1))]));
        Ok(())
    }

    /// RBE3: EID, blank, REFGRID, REFC, then groups of (weight, components,
    /// grids…); the independent grids become a node set.
    fn rbe3(&mut self, ctx: &Ctx<'_>, c: &'c Card) -> Result<(), MeshError> {
        let eid = ctx.req_int(c, 0, "element id", None)?;
        ctx.req_int(c, 2, "REFGRID", Some(eid))?;
        let mut grids = Vec::new();
        let mut k = 4;
        while k < c.fields.len() {
            let t = ctx.text(c, k).to_ascii_uppercase();
            if t == "UM" || t == "ALPHA" {
                break;
            }
            if t.is_empty() {
                k += 1;
                continue;
            }
            // A weight (a real), then its components, then grids.
            ctx.real(c, k, "WT", Some(eid))?;
            ctx.components(c, k + 1, eid)?;
            k += 2;
            while k < c.fields.len() {
                let t = ctx.text(c, k);
                if t.is_empty() {
                    k += 1;
                    continue;
                }
                if t.contains('.')
                    || t.eq_ignore_ascii_case("UM")
                    || t.eq_ignore_ascii_case("ALPHA")
                {
                    break;
                }
                grids.push((ctx.req_int(c, k, "G", Some(eid))?, c.fields[k].1));
                k += 1;
            }
        }
        if grids.is_empty() {
            return Err(ctx.syntax(c, 4, Some(eid), "no independent grids".into()));
        }
        self.raw_rbe3.push((c, eid, grids));
        Ok(())
    }

    /// PSHELL: thickness and membrane material of a property.
    fn pshell(&mut self, ctx: &Ctx<'_>, c: &'c Card) -> Result<(), MeshError> {
        let pid = ctx.req_int(c, 0, "property id", None)?;
        let mid = ctx.int(c, 1, "MID1", Some(pid))?;
        let t = ctx.real(c, 2, "T", Some(pid))?;
        if t.is_some_and(|t| t <= 0.0) {
            return Err(ctx.syntax(
                c,
                2,
                Some(pid),
                format!("thickness T = {} must be positive", t.unwrap_or(0.0)),
            ));
        }
        self.pshell.insert(pid, (mid, t, c));
        Ok(())
    }

    /// MAT1: an isotropic material from two of E, G, NU and a density.
    fn mat1(&mut self, ctx: &Ctx<'_>, c: &'c Card) -> Result<(), MeshError> {
        let mid = ctx.req_int(c, 0, "material id", None)?;
        let e = ctx.real(c, 1, "E", Some(mid))?;
        let g = ctx.real(c, 2, "G", Some(mid))?;
        let nu = ctx.real(c, 3, "NU", Some(mid))?;
        let rho = ctx.real(c, 4, "RHO", Some(mid))?;
        let (e, nu) = match (e, g, nu) {
            (Some(e), _, Some(nu)) => (e, nu),
            (Some(e), Some(g), None) => (e, e / (2.0 * g) - 1.0),
            (None, Some(g), Some(nu)) => (2.0 * g * (1.0 + nu), nu),
            _ => return Err(ctx.syntax(c, 1, Some(mid), "two of E, G, NU are needed".into())),
        };
        let rho = rho.ok_or_else(|| {
            ctx.syntax(
                c,
                4,
                Some(mid),
                "RHO is blank: modal analysis needs a density".into(),
            )
        })?;
        if e <= 0.0 || rho <= 0.0 || !(-1.0..0.5).contains(&nu) {
            return Err(ctx.syntax(
                c,
                1,
                Some(mid),
                format!("E = {e}, NU = {nu}, RHO = {rho} is not a valid isotropic material"),
            ));
        }
        self.mat1.insert(mid, Material { e, nu, rho });
        Ok(())
    }

    /// RBE2: a rigid tie of all six components.
    fn rbe2(&mut self, ctx: &Ctx<'_>, c: &'c Card) -> Result<(), MeshError> {
        let eid = ctx.req_int(c, 0, "element id", None)?;
        let gn = ctx.req_int(c, 1, "GN", Some(eid))?;
        let cm = ctx.components(c, 2, eid)?;
        if cm.len() != 6 {
            return Err(ctx.syntax(
                c,
                2,
                Some(eid),
                format!(
                    "CM = '{}': only all six components (123456) are supported",
                    ctx.text(c, 2)
                ),
            ));
        }
        // Slaves until the end or a real (ALPHA) field.
        let mut slaves = Vec::new();
        for k in 3..c.fields.len() {
            let t = ctx.text(c, k);
            if t.is_empty() {
                continue;
            }
            if t.contains('.') {
                break;
            }
            slaves.push((ctx.req_int(c, k, "GM", Some(eid))?, c.fields[k].1));
        }
        self.raw_rbe2.push((c, eid, (gn, c.fields[1].1), slaves));
        Ok(())
    }

    /// The mesh, with every grid, property and material reference
    /// resolved.
    fn resolve(self, files: &[PathBuf]) -> Result<Mesh, MeshError> {
        let Deck {
            mut mesh,
            grid_at,
            raw_elems,
            pshell,
            mat1,
            raw_rbe2,
            raw_spc,
            raw_set,
            raw_lines,
            raw_rbe3,
            ..
        } = self;
        let undefined =
            |c: &Card, line: usize, id: i64, target_card: &str, target: i64| MeshError::Undefined {
                file: files[c.file].clone(),
                line,
                card: c.name.clone(),
                id: id as u64,
                target_card: target_card.into(),
                target: target as u64,
            };
        let node = |c: &Card, id: i64, (g, line): (i64, usize)| {
            grid_at
                .get(&g)
                .map(|x| x.0)
                .ok_or_else(|| undefined(c, line, id, "GRID", g))
        };

        for (&pid, &(mid, t, c)) in &pshell {
            let material = match mid {
                Some(m) => Some(
                    *mat1
                        .get(&m)
                        .ok_or_else(|| undefined(c, c.line, pid, "MAT1", m))?,
                ),
                None => None,
            };
            mesh.properties.insert(
                pid as u32,
                FileProperty {
                    thickness: t,
                    material,
                },
            );
        }
        for e in &raw_elems {
            let mut idx = [0usize; 4];
            for (k, &g) in e.grids.iter().enumerate() {
                idx[k] = node(e.card, e.eid, g)?;
            }
            if e.grids.len() == 3 {
                idx[3] = idx[2];
            }
            if !pshell.is_empty() && !pshell.contains_key(&e.pid) {
                return Err(undefined(e.card, e.card.line, e.eid, "PSHELL", e.pid));
            }
            mesh.elements.push(Element {
                kind: if e.grids.len() == 4 {
                    ElementKind::Quad4
                } else {
                    ElementKind::Tri3
                },
                nodes: crate::element_nodes(&idx),
                property: e.pid as u32,
                id: e.eid as u64,
            });
        }
        // Property groups: the nodes of the shells and lines of each id.
        let mut by_pid: BTreeMap<i64, (BTreeSet<usize>, Vec<usize>)> = BTreeMap::new();
        for (i, e) in mesh.elements.iter().enumerate() {
            let g = by_pid.entry(i64::from(e.property)).or_default();
            g.0.extend(e.nodes[..e.kind.node_count()].iter().copied());
            g.1.push(i);
        }
        for &(c, eid, pid, ends) in &raw_lines {
            let a = node(c, eid, ends[0])?;
            let b = node(c, eid, ends[1])?;
            mesh.lines.push(LineElement {
                nodes: [a, b],
                mid: None,
                id: eid as u64,
            });
            if let Some(pid) = pid {
                by_pid.entry(pid).or_default().0.extend([a, b]);
            }
        }
        for (pid, (nodes, elements)) in by_pid {
            mesh.groups.insert(
                format!("pid{pid}"),
                Group {
                    nodes: nodes.into_iter().collect(),
                    elements,
                },
            );
        }
        for (c, eid, grids) in &raw_rbe3 {
            let nodes = grids
                .iter()
                .map(|&g| node(c, *eid, g))
                .collect::<Result<Vec<_>, _>>()?;
            mesh.groups
                .entry(format!("rbe3_{eid}"))
                .or_default()
                .nodes
                .extend(nodes);
        }
        for (c, eid, gn, slaves) in &raw_rbe2 {
            let master = node(c, *eid, *gn)?;
            let slaves = slaves
                .iter()
                .map(|&g| node(c, *eid, g))
                .collect::<Result<Vec<_>, _>>()?;
            mesh.groups
                .entry(format!("rbe2_{eid}"))
                .or_default()
                .nodes
                .extend(slaves.iter().copied());
            mesh.rbe2.push(Rbe2 {
                id: *eid as u64,
                master,
                slaves,
            });
        }
        for (c, sid, comps, list) in &raw_spc {
            let nodes = list
                .iter()
                .map(|&g| node(c, *sid, g))
                .collect::<Result<Vec<_>, _>>()?;
            let g = mesh
                .groups
                .entry(format!("spc{sid}"))
                .or_insert_with(Group::default);
            g.nodes.extend(nodes.iter().copied());
            mesh.spc.push(Spc {
                set: *sid as u64,
                components: comps.clone(),
                nodes,
            });
        }
        for (c, sid, list) in &raw_set {
            let nodes = list
                .iter()
                .map(|&g| node(c, *sid, g))
                .collect::<Result<Vec<_>, _>>()?;
            mesh.groups
                .entry(format!("set{sid}"))
                .or_insert_with(Group::default)
                .nodes
                .extend(nodes);
        }
        for g in mesh.groups.values_mut() {
            g.nodes.sort_unstable();
            g.nodes.dedup();
        }
        Ok(mesh)
    }
}
