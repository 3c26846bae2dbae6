//! Recordings: named channels with units on a common time base, read from
//! CSV, WAV, UFF datasets 58 (ASCII) and 58b (binary), clonk HDF5 run
//! files and plain HDF5 files (h5py: `time` plus one dataset per channel).
//!
//! Units are converted to SI at this boundary (`time_ms` → s, `[rpm]` →
//! rad/s, `[deg]` → rad, `[mm]` → m, …); a channel whose unit the file
//! does not state gets the unit given in [`CsvOptions::units`], or
//! [`UNIT_UNKNOWN`].

use std::path::{Path, PathBuf};

use crate::error::{Result, SignalError};
use clonk_h5::H5File;

/// Unit of a channel whose file states none.
pub const UNIT_UNKNOWN: &str = "unknown";

/// Relative deviation of a time stamp from the uniform grid (in sample
/// intervals) below which a time base counts as uniform.
const UNIFORM_TOLERANCE: f64 = 1e-3;

/// One channel: name, SI unit and samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub name: String,
    pub unit: String,
    pub values: Vec<f64>,
}

/// Channels sampled at common instants.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The file it was read from (for messages).
    pub source: PathBuf,
    /// Sample instants, s, strictly increasing.
    pub time: Vec<f64>,
    /// Sample rate, Hz, when the time stamps are uniform (deviation below
    /// 1e-3 of a sample interval); `None` otherwise.
    pub fs: Option<f64>,
    pub channels: Vec<Channel>,
}

/// How to read a CSV recording.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvOptions {
    /// Units of columns whose header states none, by column name.
    pub units: Vec<(String, String)>,
    /// Sample rate, Hz, for a file without a time column.
    pub fs: Option<f64>,
}

impl CsvOptions {
    /// Add the unit of a column whose header states none.
    #[must_use]
    pub fn with_unit(mut self, column: &str, unit: &str) -> Self {
        self.units.push((column.to_string(), unit.to_string()));
        self
    }
}

/// Unit conversion to SI: (unit as written, SI unit, factor).
const UNITS: &[(&str, &str, f64)] = &[
    ("s", "s", 1.0),
    ("ms", "s", 1e-3),
    ("us", "s", 1e-6),
    ("Hz", "Hz", 1.0),
    ("kHz", "Hz", 1e3),
    ("rad", "rad", 1.0),
    ("deg", "rad", std::f64::consts::PI / 180.0),
    ("rev", "rad", 2.0 * std::f64::consts::PI),
    ("rad/s", "rad/s", 1.0),
    ("rad_s", "rad/s", 1.0),
    ("rpm", "rad/s", std::f64::consts::PI / 30.0),
    ("rad/s^2", "rad/s^2", 1.0),
    ("rad/s2", "rad/s^2", 1.0),
    ("N", "N", 1.0),
    ("kN", "N", 1e3),
    ("Nm", "N m", 1.0),
    ("N m", "N m", 1.0),
    ("N·m", "N m", 1.0),
    ("N.m", "N m", 1.0),
    ("kNm", "N m", 1e3),
    ("Nmm", "N m", 1e-3),
    ("N mm", "N m", 1e-3),
    ("m", "m", 1.0),
    ("mm", "m", 1e-3),
    ("um", "m", 1e-6),
    ("µm", "m", 1e-6),
    ("m/s", "m/s", 1.0),
    ("m_s", "m/s", 1.0),
    ("m/s^2", "m/s^2", 1.0),
    ("m/s2", "m/s^2", 1.0),
    ("m_s2", "m/s^2", 1.0),
    ("V", "V", 1.0),
    ("A", "A", 1.0),
    ("kg", "kg", 1.0),
    ("Pa", "Pa", 1.0),
    ("bar", "Pa", 1e5),
    ("kPa", "Pa", 1e3),
    ("mV", "V", 1e-3),
    ("mA", "A", 1e-3),
    ("W", "W", 1.0),
    ("kW", "W", 1e3),
    ("deg/s", "rad/s", std::f64::consts::PI / 180.0),
    ("mm/s", "m/s", 1e-3),
    ("mrad", "rad", 1e-3),
    ("min", "s", 60.0),
    ("1", "1", 1.0),
    ("%", "1", 0.01),
];

/// SI unit and factor of a unit string from the table (brackets around
/// it, `[s]` or `(rpm)`, are removed); `None` for a unit clonk does not
/// convert.
fn si_unit(unit: &str) -> Option<(String, f64)> {
    let u = strip_brackets(unit);
    UNITS
        .iter()
        .find(|(w, _, _)| *w == u)
        .map(|(_, si, f)| (si.to_string(), *f))
}

/// `[u]` or `(u)` → `u`, trimmed.
fn strip_brackets(unit: &str) -> &str {
    let u = unit.trim().trim_matches('"').trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let Some(inner) = u.strip_prefix(open).and_then(|r| r.strip_suffix(close)) {
            return inner.trim();
        }
    }
    u
}

/// The units clonk converts, as written in files, for messages.
fn known_units() -> String {
    UNITS
        .iter()
        .map(|(w, _, _)| *w)
        .collect::<Vec<_>>()
        .join(", ")
}

/// SI unit and factor of a unit stated in a file, or the message saying
/// that clonk cannot convert it (`what` names the column or dataset).
fn to_si_checked(unit: &str, what: &str) -> std::result::Result<(String, f64), String> {
    si_unit(unit).ok_or_else(|| {
        format!(
            "unit {:?} of {what} is not one clonk converts to SI (known: {})",
            strip_brackets(unit),
            known_units()
        )
    })
}

/// Split a column header into name and unit: `torque [N m]` (any unit in
/// brackets: an unknown one is refused later), `torque (Nm)` (only a unit
/// from the table, so that `wall (radial)` stays a name), or `torque_Nm`
/// (a suffix from the table); `None` when the header states no unit.
fn split_header(h: &str) -> (String, Option<String>) {
    let h = h.trim().trim_matches('"').trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let (Some(a), true) = (h.rfind(open), h.ends_with(close)) {
            let name = h[..a].trim();
            let unit = h[a + 1..h.len() - 1].trim();
            if !name.is_empty() && !unit.is_empty() && (open == '[' || si_unit(unit).is_some()) {
                return (name.to_string(), Some(unit.to_string()));
            }
        }
    }
    // Suffix form: try the last two `_` tokens (rad_s, m_s2), then the last.
    let parts: Vec<&str> = h.split('_').collect();
    for take in [2usize, 1] {
        if parts.len() > take {
            let suffix = parts[parts.len() - take..].join("_");
            if UNITS.iter().any(|(w, _, _)| *w == suffix) {
                return (parts[..parts.len() - take].join("_"), Some(suffix));
            }
        }
    }
    (h.to_string(), None)
}

/// A comment line (`#` first, after white space).
fn is_comment(l: &str) -> bool {
    l.trim_start().starts_with('#')
}

/// Field separator of a header line: `,`, else `;`, else tab, else `,`.
fn separator(header: &str) -> char {
    if header.contains(',') {
        ','
    } else if header.contains(';') {
        ';'
    } else if header.contains('\t') {
        '\t'
    } else {
        ','
    }
}

/// Whether the first field of a line (split at any separator) is a number:
/// the line is data, not a header.
fn starts_with_number(l: &str) -> bool {
    l.split([',', ';', '\t'])
        .next()
        .is_some_and(|f| f.trim().trim_matches('"').parse::<f64>().is_ok())
}

/// Whether a comment line can be the header of the data line below it: it
/// has as many fields as the data line (so that `# generated by X` above
/// headerless data is not taken for a one-column header).
fn comment_fits(comment: &str, data: &str) -> bool {
    if !is_comment(comment) {
        return false;
    }
    let h = comment.trim_start().trim_start_matches('#').trim();
    let sep = separator(h);
    !h.is_empty() && h.split(sep).count() == data.split(sep).count()
}

/// Whether a row below the header is a row of units (`s,rad/s,N m`,
/// `[s],[rpm]`): some field is not a number, and either every field is
/// empty or a unit from the table, or some field is in brackets, or the
/// first (time) field is a time unit. A data row with text in it (`0,abc`)
/// is none of these, and is refused as data.
fn is_units_row(fields: &[&str]) -> bool {
    let clean = |f: &&str| f.trim().trim_matches('"').trim().to_string();
    let any_text = fields
        .iter()
        .map(clean)
        .any(|f| !f.is_empty() && f.parse::<f64>().is_err());
    if !any_text {
        return false;
    }
    let unitish = |f: &&str| {
        let f = clean(f);
        f.is_empty() || si_unit(&f).is_some()
    };
    let bracketed = |f: &&str| {
        let f = clean(f);
        (f.starts_with('[') && f.ends_with(']')) || (f.starts_with('(') && f.ends_with(')'))
    };
    fields.iter().all(unitish)
        || fields.iter().any(bracketed)
        || fields
            .first()
            .and_then(|f| si_unit(&clean(f)))
            .is_some_and(|(si, _)| si == "s")
}

/// A sidecar unit table `REC.units.toml` beside a CSV recording: the
/// file and its `channel = "unit"` entries.
type Sidecar = (PathBuf, Vec<(String, String)>);

/// The sidecar of `csv`: `<stem>.units.toml`, else `<file name>.units.toml`
/// (`run.units.toml` or `run.csv.units.toml` for `run.csv`); `None` when
/// neither exists.
fn read_sidecar(csv: &Path) -> Result<Option<Sidecar>> {
    let dir = csv.parent().unwrap_or(Path::new(""));
    let mut candidates = Vec::new();
    if let Some(stem) = csv.file_stem() {
        candidates.push(dir.join(format!("{}.units.toml", stem.to_string_lossy())));
    }
    if let Some(name) = csv.file_name() {
        candidates.push(dir.join(format!("{}.units.toml", name.to_string_lossy())));
    }
    let Some(file) = candidates.into_iter().find(|c| c.is_file()) else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(&file).map_err(|source| SignalError::Io {
        file: file.clone(),
        action: "read",
        source,
    })?;
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| SignalError::Layout {
            file: file.clone(),
            reason: format!("not a TOML table of `channel = \"unit\"`: {}", e.message()),
        })?;
    let mut units = Vec::new();
    for (k, v) in table {
        let Some(u) = v.as_str() else {
            return Err(SignalError::Layout {
                file,
                reason: format!("entry {k:?} is not a string (expected `{k} = \"unit\"`)"),
            });
        };
        units.push((k, u.to_string()));
    }
    Ok(Some((file, units)))
}

/// Sample index and reason of the first defect of a time base: a stamp
/// that is not finite, repeats or goes back, or (with `gaps`) a step
/// longer than [`GAP_FACTOR`] times the median step.
fn time_defect(t: &[f64], gaps: bool) -> Option<(usize, String)> {
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Some((i, format!("time stamp {} is not a finite number", t[i])));
    }
    for i in 1..t.len() {
        if t[i] == t[i - 1] {
            return Some((i, format!("time {} s repeats the previous stamp", t[i])));
        }
        if t[i] < t[i - 1] {
            return Some((
                i,
                format!(
                    "time {} s goes back from the previous stamp {} s (time must increase)",
                    t[i],
                    t[i - 1]
                ),
            ));
        }
    }
    if gaps && t.len() >= 3 {
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let m = steps.len();
        let median = if m % 2 == 1 {
            steps[m / 2]
        } else {
            0.5 * (steps[m / 2 - 1] + steps[m / 2])
        };
        if let Some(i) = t.windows(2).position(|w| w[1] - w[0] > GAP_FACTOR * median) {
            let step = t[i + 1] - t[i];
            return Some((
                i + 1,
                format!(
                    "gap in time: step of {step} s from {} s to {} s is {:.1} times the median step {median} s",
                    t[i],
                    t[i + 1],
                    step / median
                ),
            ));
        }
    }
    None
}

/// A time step longer than this many median steps is a gap (samples
/// missing), and the recording is refused.
pub const GAP_FACTOR: f64 = 1.5;

fn parse_err(file: &Path, line: usize, column: usize, reason: impl Into<String>) -> SignalError {
    SignalError::Parse {
        file: file.to_path_buf(),
        line,
        column,
        reason: reason.into(),
    }
}

impl Recording {
    /// Read a recording, choosing the format by extension: `.csv`/`.txt`,
    /// `.wav`, `.uff`/`.unv`, `.h5`/`.hdf5`.
    pub fn read(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "csv" | "txt" => Self::from_csv(path, &CsvOptions::default()),
            "wav" => Self::from_wav(path),
            "uff" | "unv" => Self::from_uff58(path),
            "h5" | "hdf5" => Self::from_h5(path),
            _ => Err(SignalError::UnknownFormat {
                file: path.to_path_buf(),
                extension: ext,
            }),
        }
    }

    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Result<&Channel> {
        self.channels
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| SignalError::UnknownChannel {
                file: self.source.clone(),
                name: name.to_string(),
                available: self.channels.iter().map(|c| c.name.clone()).collect(),
            })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    fn new(source: &Path, time: Vec<f64>, channels: Vec<Channel>) -> Self {
        let fs = uniform_rate(&time);
        Self {
            source: source.to_path_buf(),
            time,
            fs,
            channels,
        }
    }

    /// Read a CSV file, with the units of a sidecar `<stem>.units.toml`
    /// (or `<file name>.units.toml`) beside it when there is one: a TOML
    /// table `channel = "unit"`. A sidecar unit that contradicts the
    /// header or the units row, or names no column, is refused.
    pub fn from_csv(path: &Path, opts: &CsvOptions) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| SignalError::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        let sidecar = read_sidecar(path)?;
        parse_csv(&text, path, opts, sidecar.as_ref())
    }

    /// Parse CSV text; `path` names the source in errors (no sidecar is
    /// looked for).
    ///
    /// Format: optional `#` comment lines; one header line of column names
    /// (with units as `name [unit]`, `name (unit)` or `name_unit`), which
    /// may itself be the last `#` comment before the data (numpy
    /// `savetxt(header=...)`); an optional row of units below it
    /// (`s,rad/s,N m` or `[s],[rpm]`, also as a comment line below a
    /// commented header); then one row of numbers per sample. Separator
    /// `,`, or `;` or tab when the header has no comma. A column named
    /// `time` or `t` is the time base; without one, `opts.fs` gives the
    /// sample rate.
    ///
    /// Refused, with file, line, column and reason: rows of another field
    /// count, text or empty fields where numbers belong, NaN or infinite
    /// values, time that repeats, goes back or has a gap (a step above
    /// [`GAP_FACTOR`] × the median step), units clonk does not convert.
    pub fn from_csv_str(text: &str, path: &Path, opts: &CsvOptions) -> Result<Self> {
        parse_csv(text, path, opts, None)
    }

    /// Read a RIFF/WAVE file: PCM 8/16/24/32-bit integer or IEEE float
    /// 32/64-bit, plain or WAVE_FORMAT_EXTENSIBLE. Channels are named
    /// `ch1`, `ch2`, … with unit `"1"` (fraction of full scale, in [−1, 1)).
    pub fn from_wav(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| SignalError::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_wav_bytes(&bytes, path)
    }

    /// Parse WAV bytes; `path` names the source in errors.
    pub fn from_wav_bytes(b: &[u8], path: &Path) -> Result<Self> {
        let err = |offset: usize, reason: String| SignalError::Binary {
            file: path.to_path_buf(),
            offset: offset as u64,
            reason,
        };
        let u16_at = |o: usize| -> Result<u16> {
            b.get(o..o + 2)
                .map(|s| u16::from_le_bytes([s[0], s[1]]))
                .ok_or_else(|| err(o, "file ends inside a header field".into()))
        };
        let u32_at = |o: usize| -> Result<u32> {
            b.get(o..o + 4)
                .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
                .ok_or_else(|| err(o, "file ends inside a header field".into()))
        };
        if b.len() < 12 || &b[0..4] != b"RIFF" || &b[8..12] != b"WAVE" {
            return Err(err(0, "not a RIFF/WAVE file".into()));
        }
        let mut at = 12;
        let mut fmt: Option<(u16, u16, u32, u16)> = None; // tag, channels, rate, bits
        loop {
            if at + 8 > b.len() {
                return Err(err(at, "no data chunk".into()));
            }
            let id = &b[at..at + 4];
            let size = u32_at(at + 4)? as usize;
            let body = at + 8;
            if id == b"fmt " {
                if size < 16 {
                    return Err(err(at, format!("fmt chunk of {size} bytes < 16")));
                }
                let mut tag = u16_at(body)?;
                let channels = u16_at(body + 2)?;
                let rate = u32_at(body + 4)?;
                let bits = u16_at(body + 14)?;
                if tag == 0xFFFE {
                    if size < 40 {
                        return Err(err(
                            at,
                            "WAVE_FORMAT_EXTENSIBLE fmt chunk < 40 bytes".into(),
                        ));
                    }
                    tag = u16_at(body + 24)?; // first two bytes of the sub-format GUID
                }
                fmt = Some((tag, channels, rate, bits));
            } else if id == b"data" {
                let (tag, channels, rate, bits) =
                    fmt.ok_or_else(|| err(at, "data chunk before the fmt chunk".into()))?;
                if channels == 0 || rate == 0 {
                    return Err(err(at, format!("{channels} channels at {rate} Hz")));
                }
                let width = match (tag, bits) {
                    (1, 8 | 16 | 24 | 32) | (3, 32 | 64) => bits as usize / 8,
                    _ => {
                        return Err(err(
                            at,
                            format!("unsupported sample format (tag {tag}, {bits} bits): PCM 8/16/24/32 or float 32/64"),
                        ))
                    }
                };
                if body + size > b.len() {
                    return Err(err(
                        body,
                        format!(
                            "data chunk truncated: header says {size} bytes, {} present",
                            b.len() - body
                        ),
                    ));
                }
                let frame = width * channels as usize;
                let frames = size / frame;
                let mut chans: Vec<Vec<f64>> = vec![Vec::with_capacity(frames); channels as usize];
                for i in 0..frames {
                    for (c, ch) in chans.iter_mut().enumerate() {
                        let o = body + i * frame + c * width;
                        let s = &b[o..o + width];
                        let v = match (tag, width) {
                            (1, 1) => (f64::from(s[0]) - 128.0) / 128.0,
                            (1, 2) => f64::from(i16::from_le_bytes([s[0], s[1]])) / 32768.0,
                            (1, 3) => {
                                f64::from(i32::from_le_bytes([0, s[0], s[1], s[2]]) >> 8)
                                    / 8_388_608.0
                            }
                            (1, 4) => {
                                f64::from(i32::from_le_bytes([s[0], s[1], s[2], s[3]]))
                                    / 2_147_483_648.0
                            }
                            (3, 4) => f64::from(f32::from_le_bytes([s[0], s[1], s[2], s[3]])),
                            _ => {
                                f64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]])
                            }
                        };
                        if !v.is_finite() {
                            return Err(err(
                                o,
                                format!("channel {} frame {i}: {v} is not a finite sample", c + 1),
                            ));
                        }
                        ch.push(v);
                    }
                }
                let fs = f64::from(rate);
                let time = (0..frames).map(|i| i as f64 / fs).collect();
                let channels = chans
                    .into_iter()
                    .enumerate()
                    .map(|(i, values)| Channel {
                        name: format!("ch{}", i + 1),
                        unit: "1".to_string(),
                        values,
                    })
                    .collect();
                let mut r = Self::new(path, time, channels);
                r.fs = Some(fs);
                return Ok(r);
            }
            at = body + size + (size & 1); // chunks are padded to even length
        }
    }

    /// Read the time histories (UFF dataset 58, ASCII, and 58b, binary,
    /// mixed freely in one file) of a Universal File. All of them must
    /// share their abscissa; each becomes a channel named by its ID line 1
    /// (or `node<N>_dir<D>` when that is `NONE`), with the unit of its
    /// ordinate label. A complex history becomes two channels,
    /// `<name>.re` and `<name>.im`.
    pub fn from_uff58(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| SignalError::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_uff58_bytes(&bytes, path)
    }

    /// Parse Universal File text; `path` names the source in errors.
    pub fn from_uff58_str(text: &str, path: &Path) -> Result<Self> {
        Self::from_uff58_bytes(text.as_bytes(), path)
    }

    /// Parse Universal File bytes (ASCII datasets and binary 58b);
    /// `path` names the source in errors.
    ///
    /// A 58b dataset has the 11 ASCII header records of dataset 58, then
    /// its values as raw floats in the byte order and size its ID line
    /// and record 7 give (4 bytes for ordinate types 2 and 5, 8 for 4 and
    /// 6; IEEE 754 only), directly followed by the closing `    -1`. The
    /// byte count is the one the header records imply; a different count
    /// on the 58b line is accepted only when the closing delimiter follows
    /// the implied count (pyuff 2.5.8 writes half the bytes of a complex
    /// dataset there).
    pub fn from_uff58_bytes(b: &[u8], path: &Path) -> Result<Self> {
        let mut sc = Lines { b, pos: 0, line: 0 };
        let mut time: Option<(Vec<f64>, usize)> = None; // abscissa, line of its dataset
        let mut channels = Vec::new();
        let mut started = false;
        while let Some((n, l)) = sc.next_line() {
            if l.trim_ascii() != b"-1" {
                if !started && !l.trim_ascii().is_empty() {
                    return Err(parse_err(
                        path,
                        n,
                        1,
                        "expected a dataset delimiter `    -1`",
                    ));
                }
                continue;
            }
            started = true;
            let before = (sc.pos, sc.line);
            let Some((kn, kl)) = sc.next_line() else {
                break;
            };
            if kl.trim_ascii() == b"-1" {
                // An empty dataset, or a stray delimiter: the next one starts here.
                (sc.pos, sc.line) = before;
                continue;
            }
            let kind_line = ascii_line(kl, kn, path)?;
            let kind = kind_line.split_whitespace().next().unwrap_or("");
            if kind != "58" && kind != "58b" {
                // Another dataset: skip to its closing delimiter.
                loop {
                    let Some((_, l)) = sc.next_line() else {
                        return Err(parse_err(path, n, 1, "dataset has no closing `    -1`"));
                    };
                    if l.trim_ascii() == b"-1" {
                        break;
                    }
                }
                continue;
            }
            let mut header = Vec::with_capacity(11);
            for _ in 0..11 {
                match sc.next_line() {
                    Some((hn, hl)) if hl.trim_ascii() != b"-1" => {
                        header.push(ascii_line(hl, hn, path)?)
                    }
                    _ => {
                        return Err(parse_err(
                            path,
                            kn,
                            1,
                            "dataset 58 shorter than its 11 header records",
                        ))
                    }
                }
            }
            let h = parse_uff58_header(&header, kn + 1, path)?;
            let nums = if kind == "58b" {
                read_58b(&mut sc, &kind_line, kn, &h, path)?
            } else {
                read_58_records(&mut sc, kn, &h, path)?
            };
            let (x, ch) = h.assemble(&nums, kn, path)?;
            match &time {
                None => time = Some((x, kn)),
                Some((t, l)) => {
                    let same = t.len() == x.len()
                        && t.iter()
                            .zip(&x)
                            .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(1e-6));
                    if !same {
                        return Err(parse_err(
                            path,
                            kn,
                            1,
                            format!("abscissa differs from the dataset at line {l}; one recording needs one time base"),
                        ));
                    }
                }
            }
            channels.extend(ch);
        }
        let (time, line) = time.ok_or_else(|| {
            parse_err(
                path,
                1,
                1,
                "no dataset 58 (function at nodal DOF) in the file",
            )
        })?;
        // Uneven abscissae are declared so by the file: no gap check.
        if let Some((i, reason)) = time_defect(&time, false) {
            return Err(parse_err(
                path,
                line,
                1,
                format!("abscissa sample {}: {reason}", i + 1),
            ));
        }
        Ok(Self::new(path, time, channels))
    }

    /// Read an HDF5 recording: a clonk run file (`/run/time` and every
    /// dataset of `/run/sensors`, docs/hdf5-schema.md), or a plain file as
    /// h5py writes it: a 1-D dataset `time` (or `t`) and one 1-D numeric
    /// dataset per channel beside it, at the root or in one group, units in
    /// a string attribute `units` or `unit` (converted to SI; time in s
    /// when it has none). Channels are in the order of the group's `order`
    /// attribute if there is one, else by name. Objects of a plain file
    /// that clonk's HDF5 layer does not read (scalar or 3-D datasets,
    /// compound types, boolean attributes) are skipped
    /// ([`H5File::read_lenient`]). A valid HDF5 file with neither layout is
    /// refused naming the datasets it holds.
    pub fn from_h5(path: &Path) -> Result<Self> {
        let (f, skipped) = H5File::read_lenient(path)?;
        if f.root.attrs.contains_key(clonk_h5::SCHEMA_ATTR) {
            // A clonk file: the strict reader's checks (schema version,
            // units and descriptions, nothing outside the subset).
            let ok_version = matches!(
                f.root.attrs.get(clonk_h5::SCHEMA_ATTR),
                Some(clonk_h5::Attr::I64(v)) if (1..=clonk_h5::SCHEMA_VERSION).contains(v)
            );
            if ok_version && skipped.is_empty() && f.validate().is_ok() {
                return Self::from_clonk_h5(&f, path);
            }
            return Self::from_clonk_h5(&H5File::read(path)?, path);
        }
        from_plain_h5(&f, &skipped, path)
    }

    fn from_clonk_h5(f: &H5File, path: &Path) -> Result<Self> {
        let obj = |object: &str, reason: String| {
            SignalError::H5(clonk_h5::H5Error::Object {
                file: path.to_path_buf(),
                object: object.to_string(),
                reason,
            })
        };
        let (time, _) = f
            .f64("run/time")
            .map_err(|e| obj("/run/time", e.to_string()))?;
        let sensors = f
            .group("run/sensors")
            .map_err(|e| obj("/run/sensors", e.to_string()))?;
        // Channel order as written (`order` attribute), else by name.
        let order: Vec<String> = match sensors.attrs.get("order") {
            Some(clonk_h5::Attr::Strs(v)) => v.clone(),
            Some(clonk_h5::Attr::Str(v)) => vec![v.clone()],
            _ => sensors.datasets.keys().cloned().collect(),
        };
        let mut channels = Vec::new();
        for name in &order {
            let d = sensors.datasets.get(name).ok_or_else(|| {
                obj(
                    "/run/sensors",
                    format!("attribute `order` names {name:?}, which is not a dataset here"),
                )
            })?;
            let values = match &d.data {
                clonk_h5::Data::F64(v) => v.clone(),
                _ => return Err(obj(&format!("/run/sensors/{name}"), "not f64".into())),
            };
            if values.len() != time.len() {
                return Err(obj(
                    &format!("/run/sensors/{name}"),
                    format!("{} samples, /run/time has {}", values.len(), time.len()),
                ));
            }
            channels.push(Channel {
                name: name.clone(),
                unit: d.unit().unwrap_or(UNIT_UNKNOWN).to_string(),
                values,
            });
        }
        Ok(Self::new(path, time.to_vec(), channels))
    }

    /// Values of every channel at the instants `times` (any order), by
    /// linear interpolation between the neighbouring samples: one vector
    /// per channel, in the order of [`Recording::channels`]. An instant
    /// outside the recording's span `[time[0], time[n-1]]`, or not finite,
    /// is refused (no extrapolation); so is a recording of fewer than two
    /// samples.
    pub fn resample_to(&self, times: &[f64]) -> Result<Vec<Vec<f64>>> {
        let n = self.time.len();
        if n < 2 {
            return Err(crate::error::invalid(
                "resample_to",
                format!(
                    "{}: {n} sample(s); interpolation needs at least two",
                    self.source.display()
                ),
            ));
        }
        let (t0, t1) = (self.time[0], self.time[n - 1]);
        let mut at = Vec::with_capacity(times.len()); // (interval, weight)
        for (k, &t) in times.iter().enumerate() {
            if !(t >= t0 && t <= t1) {
                return Err(crate::error::invalid(
                    "resample_to",
                    format!(
                        "instant {k} ({t} s) lies outside {} ({t0} s to {t1} s); extrapolation is refused",
                        self.source.display()
                    ),
                ));
            }
            let i = self.time.partition_point(|&x| x <= t).clamp(1, n - 1) - 1;
            // The last sample lies at the end of the last interval: w = 1
            // exactly (the division could round it off 1).
            let w = if t == self.time[i + 1] {
                1.0
            } else {
                (t - self.time[i]) / (self.time[i + 1] - self.time[i])
            };
            at.push((i, w));
        }
        Ok(self
            .channels
            .iter()
            .map(|c| {
                at.iter()
                    .map(|&(i, w)| {
                        let (a, b) = (c.values[i], c.values[i + 1]);
                        if w == 0.0 {
                            a
                        } else if w == 1.0 {
                            b
                        } else {
                            a + w * (b - a)
                        }
                    })
                    .collect()
            })
            .collect())
    }

    /// Add this recording to `file` as `{group}/time` and
    /// `{group}/sensors/<channel>` (the run-file layout).
    pub fn add_to_h5(&self, file: &mut H5File, group: &str) -> Result<()> {
        let n = self.time.len();
        file.add_f64(
            &format!("{group}/time"),
            &self.time,
            &[n],
            "s",
            "sample instants",
        )?;
        for c in &self.channels {
            file.add_f64(
                &format!("{group}/sensors/{}", c.name),
                &c.values,
                &[n],
                &c.unit,
                &format!("channel {} of {}", c.name, self.source.display()),
            )?;
        }
        let order = self.channels.iter().map(|c| c.name.clone()).collect();
        file.set_attr(
            &format!("{group}/sensors"),
            "order",
            clonk_h5::Attr::Strs(order),
        )?;
        Ok(())
    }
}

/// The CSV reader behind [`Recording::from_csv`] and
/// [`Recording::from_csv_str`].
fn parse_csv(
    text: &str,
    path: &Path,
    opts: &CsvOptions,
    sidecar: Option<&Sidecar>,
) -> Result<Recording> {
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    let first = lines
        .iter()
        .position(|(_, l)| !is_comment(l))
        .ok_or_else(|| parse_err(path, 1, 1, "empty file: no header line"))?;
    let uncomment = |l: &str| l.trim_start().trim_start_matches('#').trim().to_string();
    // The header: the first line that is not a comment, unless that is
    // already data and a comment stands before it (numpy savetxt).
    let mut units_row: Option<(usize, String)> = None;
    let (header_line, header, mut data_from) = if starts_with_number(lines[first].1)
        && first > 0
        && comment_fits(lines[first - 1].1, lines[first].1)
    {
        let (n, l) = lines[first - 1];
        let last = uncomment(l);
        let sep = separator(&last);
        let fields: Vec<&str> = last.split(sep).collect();
        // `# time,x` / `# s,V`: the last comment is the units row.
        if first > 1 && is_comment(lines[first - 2].1) && is_units_row(&fields) {
            let (hn, hl) = lines[first - 2];
            units_row = Some((n, last.clone()));
            (hn, uncomment(hl), first)
        } else {
            (n, last, first)
        }
    } else {
        (lines[first].0, lines[first].1.to_string(), first + 1)
    };
    let sep = separator(&header);
    let ncol = header.split(sep).count();
    // A units row below an uncommented header.
    if units_row.is_none() {
        if let Some(&(n, l)) = lines[data_from..].iter().find(|(_, l)| !is_comment(l)) {
            let fields: Vec<&str> = l.split(sep).collect();
            if is_units_row(&fields) {
                units_row = Some((n, l.to_string()));
                data_from = lines
                    .iter()
                    .position(|&(m, _)| m == n)
                    .map_or(data_from, |k| k + 1);
            }
        }
    }
    let row_units: Vec<Option<String>> = match &units_row {
        Some((n, l)) => {
            let f: Vec<&str> = l.split(sep).collect();
            if f.len() != ncol {
                return Err(parse_err(
                    path,
                    *n,
                    f.len().min(ncol) + 1,
                    format!("units row has {} fields, the header has {ncol}", f.len()),
                ));
            }
            f.iter()
                .map(|u| {
                    let u = strip_brackets(u);
                    (!u.is_empty()).then(|| u.to_string())
                })
                .collect()
        }
        None => vec![None; ncol],
    };
    let mut names: Vec<String> = Vec::new();
    let mut units = Vec::new();
    let mut factors = Vec::new();
    for (c, h) in header.split(sep).enumerate() {
        let (name, head_unit) = split_header(h);
        if name.is_empty() {
            return Err(parse_err(path, header_line, c + 1, "empty column name"));
        }
        if name.parse::<f64>().is_ok() {
            return Err(parse_err(
                path,
                header_line,
                c + 1,
                format!("header expected, found the number {name:?}"),
            ));
        }
        if names.contains(&name) {
            return Err(parse_err(
                path,
                header_line,
                c + 1,
                format!("column name {name:?} appears twice"),
            ));
        }
        let side_unit =
            sidecar.and_then(|(_, u)| u.iter().find(|(n, _)| *n == name).map(|(_, u)| u.clone()));
        // Stated units must agree (compared after conversion to SI).
        let stated: Vec<(&str, String, usize)> = [
            ("the header", head_unit, header_line),
            (
                "the units row",
                row_units[c].clone(),
                units_row.as_ref().map_or(0, |r| r.0),
            ),
            ("the sidecar", side_unit, 0),
        ]
        .into_iter()
        .filter_map(|(w, u, l)| u.map(|u| (w, u, l)))
        .collect();
        let is_time = c == 0 && matches!(name.to_ascii_lowercase().as_str(), "time" | "t");
        let what = format!("column {name:?}");
        let mut chosen: Option<(String, String, f64)> = None; // as written, SI, factor
        for (w, u, l) in &stated {
            let at = |reason: String| -> SignalError {
                match (w, sidecar) {
                    (&"the sidecar", Some((f, _))) => SignalError::Layout {
                        file: f.clone(),
                        reason,
                    },
                    _ => parse_err(path, *l, c + 1, reason),
                }
            };
            let (si, f) = to_si_checked(u, &what).map_err(at)?;
            if let Some((u0, si0, f0)) = &chosen {
                if *si0 != si || *f0 != f {
                    return Err(at(format!(
                        "{w} gives {what} the unit {u:?}, which contradicts {u0:?} stated before"
                    )));
                }
            } else {
                chosen = Some((u.clone(), si, f));
            }
        }
        let (unit, si, f) = match chosen {
            Some(c) => c,
            None => match opts.units.iter().find(|(n, _)| *n == name) {
                Some((_, u)) => {
                    let (si, f) = to_si_checked(u, &what)
                        .map_err(|r| parse_err(path, header_line, c + 1, r))?;
                    (u.clone(), si, f)
                }
                None if is_time => ("s".into(), "s".into(), 1.0),
                None => (UNIT_UNKNOWN.into(), UNIT_UNKNOWN.into(), 1.0),
            },
        };
        if is_time && si != "s" {
            return Err(parse_err(
                path,
                header_line,
                c + 1,
                format!("time column in {unit:?}, which is not a time unit"),
            ));
        }
        names.push(name);
        units.push(si);
        factors.push(f);
    }
    if let Some((file, entries)) = sidecar {
        if let Some((n, _)) = entries.iter().find(|(n, _)| !names.contains(n)) {
            return Err(SignalError::Layout {
                file: file.clone(),
                reason: format!(
                    "names channel {n:?}, which {} does not have (columns: {})",
                    path.display(),
                    names.join(", ")
                ),
            });
        }
    }
    let has_time = matches!(names[0].to_ascii_lowercase().as_str(), "time" | "t");
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); ncol];
    let mut row_lines = Vec::new();
    for &(line, l) in lines[data_from..].iter().filter(|(_, l)| !is_comment(l)) {
        let row = row_lines.len() + 1;
        let mut count = 0;
        for (c, field) in l.split(sep).enumerate() {
            count += 1;
            if c >= ncol {
                continue;
            }
            let f = field.trim().trim_matches('"');
            if f.is_empty() {
                return Err(parse_err(
                    path,
                    line,
                    c + 1,
                    format!("empty field in column {:?}", names[c]),
                ));
            }
            let v: f64 = f.parse().map_err(|_| {
                parse_err(
                    path,
                    line,
                    c + 1,
                    format!("cannot read {f:?} as a number (column {:?})", names[c]),
                )
            })?;
            if !v.is_finite() {
                return Err(parse_err(
                    path,
                    line,
                    c + 1,
                    format!(
                        "{f} in column {:?} (data row {row}): values must be finite numbers",
                        names[c]
                    ),
                ));
            }
            cols[c].push(v * factors[c]);
        }
        if count != ncol {
            return Err(parse_err(
                path,
                line,
                count.min(ncol) + 1,
                format!("{count} fields, the header has {ncol}"),
            ));
        }
        row_lines.push(line);
    }
    if row_lines.is_empty() {
        let after = units_row.as_ref().map_or(header_line, |r| r.0);
        return Err(parse_err(
            path,
            after + 1,
            1,
            "no data rows after the header",
        ));
    }
    let (time, first) = if has_time {
        let t = std::mem::take(&mut cols[0]);
        if let Some((i, reason)) = time_defect(&t, true) {
            return Err(parse_err(path, row_lines[i], 1, reason));
        }
        (t, 1)
    } else {
        let fs = opts.fs.ok_or_else(|| {
            parse_err(
                path,
                header_line,
                1,
                "no time column (first column `time` or `t`) and no sample rate given",
            )
        })?;
        let n = cols[0].len();
        ((0..n).map(|i| i as f64 / fs).collect(), 0)
    };
    let channels = names
        .into_iter()
        .zip(units)
        .zip(cols)
        .skip(first)
        .map(|((name, unit), values)| Channel { name, unit, values })
        .collect();
    Ok(Recording::new(path, time, channels))
}

/// Every dataset of a tree, as `/path [shape] kind`, for messages.
fn list_datasets(g: &clonk_h5::Group, prefix: &str, out: &mut Vec<String>) {
    for (name, d) in &g.datasets {
        out.push(format!("{prefix}/{name} {:?} {}", d.shape, d.data.kind()));
    }
    for (name, sub) in &g.groups {
        list_datasets(sub, &format!("{prefix}/{name}"), out);
    }
}

/// Groups (path, group) holding a 1-D dataset named `time` or `t`.
fn groups_with_time<'a>(
    g: &'a clonk_h5::Group,
    prefix: &str,
    out: &mut Vec<(String, &'a clonk_h5::Group)>,
) {
    if time_name(g).is_some() {
        out.push((prefix.to_string(), g));
    }
    for (name, sub) in &g.groups {
        groups_with_time(sub, &format!("{prefix}/{name}"), out);
    }
}

/// The name of a group's time dataset (`time`, `t`, any case), if it has
/// a 1-D one.
fn time_name(g: &clonk_h5::Group) -> Option<&str> {
    g.datasets
        .iter()
        .find(|(n, d)| {
            matches!(n.to_ascii_lowercase().as_str(), "time" | "t") && d.shape.len() == 1
        })
        .map(|(n, _)| n.as_str())
}

/// The `units` or `unit` string attribute of a dataset.
fn h5_unit(d: &clonk_h5::Dataset) -> Option<&str> {
    ["units", "unit"]
        .iter()
        .find_map(|k| d.attrs.get(*k).and_then(clonk_h5::Attr::as_str))
        .map(str::trim)
        .filter(|u| !u.is_empty())
}

/// Numbers of a numeric dataset as f64.
fn h5_numbers(d: &clonk_h5::Dataset) -> Option<Vec<f64>> {
    match &d.data {
        clonk_h5::Data::F64(v) => Some(v.clone()),
        clonk_h5::Data::I64(v) => Some(v.iter().map(|&x| x as f64).collect()),
        clonk_h5::Data::U32(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
        clonk_h5::Data::Str(_) => None,
    }
}

/// A plain HDF5 recording (see [`Recording::from_h5`]).
fn from_plain_h5(f: &H5File, skipped: &[String], path: &Path) -> Result<Recording> {
    let data_err = |place: String, reason: String| SignalError::Data {
        file: path.to_path_buf(),
        place,
        reason,
    };
    let mut found = Vec::new();
    groups_with_time(&f.root, "", &mut found);
    let (gpath, g) = match found.len() {
        0 => {
            let mut names = Vec::new();
            list_datasets(&f.root, "", &mut names);
            let mut names = if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            };
            if !skipped.is_empty() {
                names.push_str(&format!(
                    "; skipped (outside what clonk reads): {}",
                    skipped.join("; ")
                ));
            }
            return Err(SignalError::Layout {
                file: path.to_path_buf(),
                reason: format!(
                    "valid HDF5, but no recording layout clonk knows: neither a clonk run file \
                     (root attribute clonk_schema) nor a 1-D `time` dataset with one 1-D dataset \
                     per channel beside it (at the root or in one group); datasets found: {names}"
                ),
            });
        }
        1 => found.remove(0),
        _ if found[0].0.is_empty() => found.remove(0), // the root's wins
        _ => {
            let paths: Vec<String> = found.iter().map(|(p, _)| p.clone()).collect();
            return Err(SignalError::Layout {
                file: path.to_path_buf(),
                reason: format!(
                    "several groups hold a `time` dataset ({}); one recording per file",
                    paths.join(", ")
                ),
            });
        }
    };
    let tname = time_name(g).unwrap_or("time");
    let tpath = format!("{gpath}/{tname}");
    let td = &g.datasets[tname];
    let mut time =
        h5_numbers(td).ok_or_else(|| data_err(tpath.clone(), "strings, not time stamps".into()))?;
    if let Some(u) = h5_unit(td) {
        let (si, k) = to_si_checked(u, &tpath).map_err(|r| data_err(tpath.clone(), r))?;
        if si != "s" {
            return Err(data_err(tpath, format!("unit {u:?} is not a time unit")));
        }
        time.iter_mut().for_each(|t| *t *= k);
    }
    if let Some((i, reason)) = time_defect(&time, true) {
        return Err(data_err(format!("{tpath}[{i}]"), reason));
    }
    let order: Vec<String> = match g.attrs.get("order") {
        Some(clonk_h5::Attr::Strs(v)) => v.clone(),
        _ => g.datasets.keys().filter(|n| *n != tname).cloned().collect(),
    };
    let mut channels = Vec::new();
    for name in &order {
        let p = format!("{gpath}/{name}");
        let d = g.datasets.get(name).ok_or_else(|| {
            data_err(
                if gpath.is_empty() {
                    "/".into()
                } else {
                    gpath.clone()
                },
                format!("attribute `order` names {name:?}, which is not a dataset here"),
            )
        })?;
        let Some(values) = h5_numbers(d) else {
            continue; // string datasets are labels, not channels
        };
        if d.shape.len() != 1 {
            return Err(data_err(
                p,
                format!("shape {:?}: a channel is a 1-D dataset", d.shape),
            ));
        }
        if values.len() != time.len() {
            return Err(data_err(
                p,
                format!("{} samples, {tpath} has {}", values.len(), time.len()),
            ));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(data_err(
                format!("{p}[{i}]"),
                format!("{} is not a finite number", values[i]),
            ));
        }
        let (unit, k) = match h5_unit(d) {
            Some(u) => to_si_checked(u, &p).map_err(|r| data_err(p.clone(), r))?,
            None => (UNIT_UNKNOWN.to_string(), 1.0),
        };
        channels.push(Channel {
            name: name.clone(),
            unit,
            values: values.into_iter().map(|v| v * k).collect(),
        });
    }
    if channels.is_empty() {
        return Err(SignalError::Layout {
            file: path.to_path_buf(),
            reason: format!("{tpath} has no numeric 1-D dataset beside it: no channels"),
        });
    }
    Ok(Recording::new(path, time, channels))
}

/// Uniform sample rate of a time base, if its stamps deviate from the
/// uniform grid by less than [`UNIFORM_TOLERANCE`] of an interval.
fn uniform_rate(t: &[f64]) -> Option<f64> {
    if t.len() < 2 {
        return None;
    }
    let n = t.len();
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    if dt <= 0.0 {
        return None;
    }
    let worst = t
        .iter()
        .enumerate()
        .map(|(i, &v)| (v - (t[0] + i as f64 * dt)).abs())
        .fold(0.0, f64::max);
    (worst <= UNIFORM_TOLERANCE * dt).then(|| 1.0 / dt)
}

/// Fixed-width slice of a line by character columns (Fortran records).
fn field(line: &str, from: usize, to: usize) -> &str {
    let start = line
        .char_indices()
        .nth(from)
        .map(|(i, _)| i)
        .unwrap_or(line.len());
    let end = line
        .char_indices()
        .nth(to)
        .map(|(i, _)| i)
        .unwrap_or(line.len());
    &line[start..end]
}

fn fortran_f64(s: &str) -> Option<f64> {
    s.trim().replace(['D', 'd'], "E").parse().ok()
}

/// Lines of a byte buffer (`\n` or `\r\n` ends), with 1-based numbers; a
/// binary block is stepped over by [`Lines::skip`].
struct Lines<'a> {
    b: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    /// The next line (without its end) and its number.
    fn next_line(&mut self) -> Option<(usize, &'a [u8])> {
        if self.pos >= self.b.len() {
            return None;
        }
        let rest = &self.b[self.pos..];
        let end = rest.iter().position(|&c| c == b'\n');
        let (l, adv) = match end {
            Some(e) => (&rest[..e], e + 1),
            None => (rest, rest.len()),
        };
        self.pos += adv;
        self.line += 1;
        Some((self.line, l.strip_suffix(b"\r").unwrap_or(l)))
    }

    /// Step over `n` bytes of binary data, counting the line ends in them.
    fn skip(&mut self, n: usize) {
        let end = (self.pos + n).min(self.b.len());
        self.line += self.b[self.pos..end]
            .iter()
            .filter(|&&c| c == b'\n')
            .count();
        self.pos = end;
    }
}

/// A header or data record as text (UFF ASCII records are ASCII/UTF-8).
fn ascii_line(l: &[u8], n: usize, path: &Path) -> Result<String> {
    std::str::from_utf8(l).map(str::to_string).map_err(|e| {
        parse_err(
            path,
            n,
            e.valid_up_to() + 1,
            "bytes that are not text in an ASCII record (binary data outside a 58b dataset?)",
        )
    })
}

/// What the 11 header records of a dataset 58 say.
struct Uff58Header {
    name: String,
    /// Ordinate data type: 2 real single, 4 real double, 5 complex single,
    /// 6 complex double.
    ord_type: i64,
    n: usize,
    even: bool,
    x0: f64,
    dx: f64,
    x_factor: f64,
    y_unit: String,
    y_factor: f64,
}

impl Uff58Header {
    fn complex(&self) -> bool {
        matches!(self.ord_type, 5 | 6)
    }
    /// Numbers per point in the data records: abscissa (uneven only) and
    /// one real or two (re, im) ordinate values.
    fn per_point(&self) -> usize {
        usize::from(!self.even) + if self.complex() { 2 } else { 1 }
    }
    /// Field widths of the ASCII data records, repeating.
    fn widths(&self) -> &'static [usize] {
        match (self.ord_type, self.even) {
            (2 | 5, _) => &[13],
            (4 | 6, true) => &[20],
            (4, false) => &[13, 20],
            _ => &[13, 20, 20],
        }
    }
    /// Bytes per number in binary data records.
    fn binary_width(&self) -> usize {
        if matches!(self.ord_type, 2 | 5) {
            4
        } else {
            8
        }
    }

    /// Abscissa and channel(s) from the numbers of the data records, in
    /// SI; the dataset starts at line `at`.
    fn assemble(&self, nums: &[f64], at: usize, path: &Path) -> Result<(Vec<f64>, Vec<Channel>)> {
        let pp = self.per_point();
        if let Some(k) = nums.iter().position(|v| !v.is_finite()) {
            return Err(SignalError::Data {
                file: path.to_path_buf(),
                place: format!(
                    "dataset 58 at line {at} ({:?}), point {}",
                    self.name,
                    k / pp + 1
                ),
                reason: format!("{} is not a finite number", nums[k]),
            });
        }
        let x: Vec<f64> = if self.even {
            (0..self.n)
                .map(|i| (self.x0 + i as f64 * self.dx) * self.x_factor)
                .collect()
        } else {
            nums.iter().step_by(pp).map(|v| v * self.x_factor).collect()
        };
        let first = usize::from(!self.even);
        let column = |k: usize| -> Vec<f64> {
            nums.iter()
                .skip(first + k)
                .step_by(pp)
                .map(|v| v * self.y_factor)
                .collect()
        };
        let chans = if self.complex() {
            vec![
                Channel {
                    name: format!("{}.re", self.name),
                    unit: self.y_unit.clone(),
                    values: column(0),
                },
                Channel {
                    name: format!("{}.im", self.name),
                    unit: self.y_unit.clone(),
                    values: column(1),
                },
            ]
        } else {
            vec![Channel {
                name: self.name.clone(),
                unit: self.y_unit.clone(),
                values: column(0),
            }]
        };
        Ok((x, chans))
    }
}

/// Parse the 11 header records of a dataset 58; `h[0]` (ID line 1) is
/// line `first` of the file.
fn parse_uff58_header(h: &[String], first: usize, path: &Path) -> Result<Uff58Header> {
    let line_no = |k: usize| first + k;
    let id1 = h[0].trim();
    let r6f: Vec<&str> = h[5].split_whitespace().collect();
    let func_type: i64 = r6f
        .first()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| parse_err(path, line_no(5), 1, "record 6: function type unreadable"))?;
    if func_type != 0 && func_type != 1 {
        return Err(parse_err(
            path,
            line_no(5),
            1,
            format!(
                "record 6: function type {func_type} is not a time response (1) or general (0)"
            ),
        ));
    }
    let r7f: Vec<&str> = h[6].split_whitespace().collect();
    let int = |k: usize, what: &str| -> Result<i64> {
        r7f.get(k).and_then(|s| s.parse().ok()).ok_or_else(|| {
            parse_err(
                path,
                line_no(6),
                k * 10 + 1,
                format!("record 7: {what} unreadable"),
            )
        })
    };
    let ord_type = int(0, "ordinate data type")?;
    let n = int(1, "number of points")?;
    let even = int(2, "abscissa spacing")? == 1;
    let flt = |k: usize, what: &str| -> Result<f64> {
        r7f.get(k).and_then(|s| fortran_f64(s)).ok_or_else(|| {
            parse_err(
                path,
                line_no(6),
                31 + (k - 3) * 13,
                format!("record 7: {what} unreadable"),
            )
        })
    };
    let x0 = flt(3, "abscissa minimum")?;
    let dx = flt(4, "abscissa increment")?;
    if n < 1 {
        return Err(parse_err(
            path,
            line_no(6),
            11,
            format!("record 7: {n} points"),
        ));
    }
    if !matches!(ord_type, 2 | 4 | 5 | 6) {
        return Err(parse_err(
            path,
            line_no(6),
            1,
            format!("record 7: ordinate data type {ord_type} unknown (2, 4 real; 5, 6 complex)"),
        ));
    }
    let r8 = &h[7];
    let abscissa_kind: i64 = r8
        .split_whitespace()
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    if abscissa_kind != 17 && abscissa_kind != 0 {
        return Err(parse_err(
            path,
            line_no(7),
            1,
            format!(
                "record 8: abscissa data type {abscissa_kind} is not time (17): not a time history"
            ),
        ));
    }
    let x_unit = field(r8, 47, 67).trim();
    let x_factor = if x_unit.is_empty() || x_unit == "NONE" {
        1.0
    } else {
        match si_unit(x_unit) {
            Some((si, f)) if si == "s" => f,
            _ => {
                return Err(parse_err(
                    path,
                    line_no(7),
                    48,
                    format!("record 8: abscissa unit {x_unit:?} is not a time unit"),
                ))
            }
        }
    };
    let y_unit_raw = field(&h[8], 47, 67).trim();
    let (y_unit, y_factor) = if y_unit_raw.is_empty() || y_unit_raw == "NONE" {
        (UNIT_UNKNOWN.to_string(), 1.0)
    } else {
        to_si_checked(y_unit_raw, &format!("the ordinate of {id1:?}"))
            .map_err(|r| parse_err(path, line_no(8), 48, format!("record 9: {r}")))?
    };
    let name = if id1.is_empty() || id1 == "NONE" {
        let node = r6f.get(5).copied().unwrap_or("0");
        let dir = r6f.get(6).copied().unwrap_or("0");
        format!("node{node}_dir{dir}")
    } else {
        id1.to_string()
    };
    Ok(Uff58Header {
        name,
        ord_type,
        n: n as usize,
        even,
        x0,
        dx,
        x_factor,
        y_unit,
        y_factor,
    })
}

/// The ASCII data records of a dataset 58 (fixed-width fields) up to its
/// closing delimiter; the dataset starts at line `at`.
fn read_58_records(
    sc: &mut Lines<'_>,
    at: usize,
    h: &Uff58Header,
    path: &Path,
) -> Result<Vec<f64>> {
    let widths = h.widths();
    let want = h.n * h.per_point();
    let mut nums = Vec::with_capacity(want);
    loop {
        let Some((k, raw)) = sc.next_line() else {
            return Err(parse_err(path, at, 1, "dataset has no closing `    -1`"));
        };
        if raw.trim_ascii() == b"-1" {
            if nums.len() != want {
                return Err(parse_err(
                    path,
                    k,
                    1,
                    format!(
                        "{} values in the data records, record 7 announces {} points ({want} values)",
                        nums.len(),
                        h.n
                    ),
                ));
            }
            return Ok(nums);
        }
        let line = ascii_line(raw, k, path)?;
        let len = line.chars().count();
        let mut col = 0;
        let mut w = 0;
        while col < len {
            let width = widths[w % widths.len()];
            let s = field(&line, col, col + width);
            if s.trim().is_empty() {
                break;
            }
            let v = fortran_f64(s).ok_or_else(|| {
                parse_err(
                    path,
                    k,
                    col + 1,
                    format!("cannot read {:?} as a number", s.trim()),
                )
            })?;
            nums.push(v);
            col += width;
            w += 1;
        }
    }
}

/// The binary data of a dataset 58b whose ID line (`    58b ...`, line
/// `at`) is `id`, and its closing delimiter.
fn read_58b(
    sc: &mut Lines<'_>,
    id: &str,
    at: usize,
    h: &Uff58Header,
    path: &Path,
) -> Result<Vec<f64>> {
    // Format (I6,1A1,I6,I6,I12,I12,...): `58`, `b`, byte order, float format,
    // ASCII lines, bytes.
    let f: Vec<&str> = id
        .trim_start()
        .trim_start_matches("58b")
        .split_whitespace()
        .collect();
    let num = |k: usize, what: &str| -> Result<i64> {
        f.get(k).and_then(|s| s.parse().ok()).ok_or_else(|| {
            parse_err(
                path,
                at,
                1,
                format!("58b ID line: {what} unreadable in {:?}", id.trim()),
            )
        })
    };
    let order = num(0, "byte ordering")?;
    let format = num(1, "floating-point format")?;
    let ascii_lines = num(2, "number of ASCII lines")?;
    let stated = num(3, "number of bytes")?;
    let little = match order {
        1 => true,
        2 => false,
        o => {
            return Err(parse_err(
                path,
                at,
                7,
                format!(
                "58b ID line: byte ordering {o} is neither 1 (little endian) nor 2 (big endian)"
            ),
            ))
        }
    };
    if format != 2 {
        let name = match format {
            1 => "DEC VMS",
            3 => "IBM 5/370",
            _ => "unknown",
        };
        return Err(parse_err(
            path,
            at,
            13,
            format!(
                "58b ID line: floating-point format {format} ({name}); only 2 (IEEE 754) is read"
            ),
        ));
    }
    if ascii_lines != 11 {
        return Err(parse_err(
            path,
            at,
            19,
            format!("58b ID line: {ascii_lines} ASCII lines; dataset 58 has 11"),
        ));
    }
    let width = h.binary_width();
    let count = h.n * h.per_point();
    let need = count * width;
    let start = sc.pos;
    let Some(data) = sc.b.get(start..start + need) else {
        return Err(SignalError::Data {
            file: path.to_path_buf(),
            place: format!("dataset 58b at line {at} ({:?})", h.name),
            reason: format!(
                "file ends inside the binary data: {} points need {need} bytes, {} remain",
                h.n,
                sc.b.len() - start
            ),
        });
    };
    let nums: Vec<f64> = data
        .chunks_exact(width)
        .map(|c| match (width, little) {
            (4, true) => f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
            (4, false) => f64::from(f32::from_be_bytes([c[0], c[1], c[2], c[3]])),
            (_, true) => f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]),
            (_, false) => f64::from_be_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]),
        })
        .collect();
    sc.skip(need);
    // The closing delimiter follows the data (a line end between them is
    // tolerated).
    let mut closing = sc.next_line();
    if matches!(closing, Some((_, l)) if l.trim_ascii().is_empty()) {
        closing = sc.next_line();
    }
    match closing {
        Some((_, l)) if l.trim_ascii() == b"-1" => Ok(nums),
        _ => Err(SignalError::Data {
            file: path.to_path_buf(),
            place: format!("dataset 58b at line {at} ({:?})", h.name),
            reason: format!(
                "no closing `    -1` after the {need} bytes of binary data that record 7 implies ({} points × {} values × {width} bytes); the ID line states {stated} bytes",
                h.n,
                h.per_point()
            ),
        }),
    }
}
