//! Recordings: named channels with units on a common time base, read from
//! CSV, WAV, UFF dataset 58 (ASCII) and clonk HDF5 run files.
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
];

/// SI unit and factor of a unit string; unknown units are kept as written
/// with factor 1.
fn to_si(unit: &str) -> (String, f64) {
    let u = unit.trim();
    UNITS
        .iter()
        .find(|(w, _, _)| *w == u)
        .map(|(_, si, f)| (si.to_string(), *f))
        .unwrap_or_else(|| (u.to_string(), 1.0))
}

/// Split a column header into name and unit: `torque [N m]`,
/// `torque (Nm)`, or `torque_Nm` (a suffix from the unit table); `None`
/// when the header states no unit.
fn split_header(h: &str) -> (String, Option<String>) {
    let h = h.trim().trim_matches('"').trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let (Some(a), true) = (h.rfind(open), h.ends_with(close)) {
            let name = h[..a].trim();
            let unit = h[a + 1..h.len() - 1].trim();
            if !name.is_empty() && !unit.is_empty() {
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

    /// Read a CSV file.
    pub fn from_csv(path: &Path, opts: &CsvOptions) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| SignalError::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_csv_str(&text, path, opts)
    }

    /// Parse CSV text; `path` names the source in errors.
    ///
    /// Format: optional `#` comment lines, one header line of column names
    /// (with units as `name [unit]`, `name (unit)` or `name_unit`), then
    /// one row of numbers per sample. Separator `,`, or `;` or tab when the
    /// header has no comma. A column named `time` or `t` is the time base;
    /// without one, `opts.fs` gives the sample rate.
    pub fn from_csv_str(text: &str, path: &Path, opts: &CsvOptions) -> Result<Self> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let (header_line, header) = lines
            .next()
            .ok_or_else(|| parse_err(path, 1, 1, "empty file: no header line"))?;
        let sep = if header.contains(',') {
            ','
        } else if header.contains(';') {
            ';'
        } else if header.contains('\t') {
            '\t'
        } else {
            ','
        };
        let mut names = Vec::new();
        let mut units = Vec::new();
        let mut factors = Vec::new();
        for (c, h) in header.split(sep).enumerate() {
            let (name, unit) = split_header(h);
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
            let is_time = c == 0 && matches!(name.to_ascii_lowercase().as_str(), "time" | "t");
            let unit = unit
                .or_else(|| {
                    opts.units
                        .iter()
                        .find(|(n, _)| *n == name)
                        .map(|(_, u)| u.clone())
                })
                .unwrap_or_else(|| {
                    if is_time {
                        "s".to_string()
                    } else {
                        UNIT_UNKNOWN.to_string()
                    }
                });
            let (si, f) = to_si(&unit);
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
        let has_time = matches!(names[0].to_ascii_lowercase().as_str(), "time" | "t");
        let ncol = names.len();
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); ncol];
        let mut row_lines = Vec::new();
        for (line, l) in lines {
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
            return Err(parse_err(
                path,
                header_line + 1,
                1,
                "no data rows after the header",
            ));
        }
        let (time, first) = if has_time {
            let t = std::mem::take(&mut cols[0]);
            if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
                return Err(parse_err(
                    path,
                    row_lines[i + 1],
                    1,
                    format!(
                        "time {} s does not increase (previous {} s)",
                        t[i + 1],
                        t[i]
                    ),
                ));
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
        Ok(Self::new(path, time, channels))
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

    /// Read the real time histories (UFF dataset 58, ASCII) of a Universal
    /// File. All of them must share their abscissa; each becomes a channel
    /// named by its ID line 1 (or `node<N>_dir<D>` when that is `NONE`),
    /// with the unit of its ordinate label.
    pub fn from_uff58(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| SignalError::Io {
            file: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_uff58_str(&text, path)
    }

    /// Parse Universal File text; `path` names the source in errors.
    pub fn from_uff58_str(text: &str, path: &Path) -> Result<Self> {
        let lines: Vec<&str> = text.lines().map(|l| l.trim_end_matches('\r')).collect();
        let mut time: Option<(Vec<f64>, usize)> = None; // abscissa, line of its dataset
        let mut channels = Vec::new();
        let mut i = 0;
        while i < lines.len() {
            if lines[i].trim() != "-1" {
                if channels.is_empty() && time.is_none() && !lines[i].trim().is_empty() {
                    return Err(parse_err(
                        path,
                        i + 1,
                        1,
                        "expected a dataset delimiter `    -1`",
                    ));
                }
                i += 1;
                continue;
            }
            let Some(kind_line) = lines.get(i + 1) else {
                break;
            };
            let kind = kind_line.split_whitespace().next().unwrap_or("");
            // Find the closing delimiter.
            let end = (i + 2..lines.len())
                .find(|&j| lines[j].trim() == "-1")
                .ok_or_else(|| parse_err(path, i + 1, 1, "dataset has no closing `    -1`"))?;
            if kind == "58b" {
                return Err(parse_err(
                    path,
                    i + 2,
                    1,
                    "binary dataset 58b is not supported; export ASCII dataset 58",
                ));
            }
            if kind == "58" {
                let (x, ch) = parse_uff58(&lines, i + 2, end, path)?;
                match &time {
                    None => time = Some((x, i + 2)),
                    Some((t, l)) => {
                        let same = t.len() == x.len()
                            && t.iter()
                                .zip(&x)
                                .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(1e-6));
                        if !same {
                            return Err(parse_err(
                                path,
                                i + 2,
                                1,
                                format!("abscissa differs from the dataset at line {l}; one recording needs one time base"),
                            ));
                        }
                    }
                }
                channels.push(ch);
            }
            i = end + 1;
        }
        let (time, _) = time.ok_or_else(|| {
            parse_err(
                path,
                1,
                1,
                "no dataset 58 (function at nodal DOF) in the file",
            )
        })?;
        if let Some(k) = time.windows(2).position(|w| w[1] <= w[0]) {
            return Err(parse_err(
                path,
                1,
                1,
                format!("abscissa does not increase at sample {}", k + 1),
            ));
        }
        Ok(Self::new(path, time, channels))
    }

    /// Read a clonk HDF5 run file: `/run/time` and every dataset of
    /// `/run/sensors` (see docs/hdf5-schema.md).
    pub fn from_h5(path: &Path) -> Result<Self> {
        let f = H5File::read(path)?;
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

/// Parse one dataset 58 whose first record (ID line 1) is `lines[first]`
/// and whose closing delimiter is `lines[end]`.
fn parse_uff58(
    lines: &[&str],
    first: usize,
    end: usize,
    path: &Path,
) -> Result<(Vec<f64>, Channel)> {
    if first + 11 > end {
        return Err(parse_err(
            path,
            first,
            1,
            "dataset 58 shorter than its 11 header records",
        ));
    }
    let line_no = |k: usize| k + 1;
    let id1 = lines[first].trim();
    let r6 = lines[first + 5];
    let r6f: Vec<&str> = r6.split_whitespace().collect();
    let func_type: i64 = r6f.first().and_then(|s| s.parse().ok()).ok_or_else(|| {
        parse_err(
            path,
            line_no(first + 5),
            1,
            "record 6: function type unreadable",
        )
    })?;
    if func_type != 0 && func_type != 1 {
        return Err(parse_err(
            path,
            line_no(first + 5),
            1,
            format!(
                "record 6: function type {func_type} is not a time response (1) or general (0)"
            ),
        ));
    }
    let r7 = lines[first + 6];
    let r7f: Vec<&str> = r7.split_whitespace().collect();
    let int = |k: usize, what: &str| -> Result<i64> {
        r7f.get(k).and_then(|s| s.parse().ok()).ok_or_else(|| {
            parse_err(
                path,
                line_no(first + 6),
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
                line_no(first + 6),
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
            line_no(first + 6),
            11,
            format!("record 7: {n} points"),
        ));
    }
    let n = n as usize;
    let r8 = lines[first + 7];
    let abscissa_kind: i64 = r8
        .split_whitespace()
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    if abscissa_kind != 17 && abscissa_kind != 0 {
        return Err(parse_err(
            path,
            line_no(first + 7),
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
        let (si, f) = to_si(x_unit);
        if si != "s" {
            return Err(parse_err(
                path,
                line_no(first + 7),
                48,
                format!("record 8: abscissa unit {x_unit:?} is not a time unit"),
            ));
        }
        f
    };
    let r9 = lines[first + 8];
    let y_unit_raw = field(r9, 47, 67).trim();
    let (y_unit, y_factor) = if y_unit_raw.is_empty() || y_unit_raw == "NONE" {
        (UNIT_UNKNOWN.to_string(), 1.0)
    } else {
        to_si(y_unit_raw)
    };
    // Field widths of the data records.
    let widths: &[usize] = match (ord_type, even) {
        (2, _) => &[13],
        (4, true) => &[20],
        (4, false) => &[13, 20],
        (5 | 6, _) => {
            return Err(parse_err(
                path,
                line_no(first + 6),
                1,
                "complex ordinate data (type 5/6) is not a time history",
            ))
        }
        _ => {
            return Err(parse_err(
                path,
                line_no(first + 6),
                1,
                format!("record 7: ordinate data type {ord_type} unknown"),
            ))
        }
    };
    let per_point = if even { 1 } else { 2 };
    let mut nums = Vec::with_capacity(n * per_point);
    for (k, line) in lines.iter().enumerate().take(end).skip(first + 11) {
        let len = line.chars().count();
        let mut col = 0;
        let mut w = 0;
        while col < len {
            let width = widths[w % widths.len()];
            let s = field(line, col, col + width);
            if s.trim().is_empty() {
                break;
            }
            let v = fortran_f64(s).ok_or_else(|| {
                parse_err(
                    path,
                    line_no(k),
                    col + 1,
                    format!("cannot read {:?} as a number", s.trim()),
                )
            })?;
            nums.push(v);
            col += width;
            w += 1;
        }
    }
    if nums.len() != n * per_point {
        return Err(parse_err(
            path,
            line_no(end),
            1,
            format!(
                "{} values in the data records, record 7 announces {n} points ({} values)",
                nums.len(),
                n * per_point
            ),
        ));
    }
    let (x, y): (Vec<f64>, Vec<f64>) = if even {
        (
            (0..n).map(|i| (x0 + i as f64 * dx) * x_factor).collect(),
            nums.iter().map(|v| v * y_factor).collect(),
        )
    } else {
        (
            nums.iter().step_by(2).map(|v| v * x_factor).collect(),
            nums.iter()
                .skip(1)
                .step_by(2)
                .map(|v| v * y_factor)
                .collect(),
        )
    };
    let name = if id1.is_empty() || id1 == "NONE" {
        let node = r6f.get(5).copied().unwrap_or("0");
        let dir = r6f.get(6).copied().unwrap_or("0");
        format!("node{node}_dir{dir}")
    } else {
        id1.to_string()
    };
    Ok((
        x,
        Channel {
            name,
            unit: y_unit,
            values: y,
        },
    ))
}
