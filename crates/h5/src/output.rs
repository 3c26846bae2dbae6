//! The discipline every clonk output follows: a file appears complete or
//! not at all, an existing file is replaced only by a complete one, the
//! output place is checked before any computation, and a temporary file
//! left by an interrupted write is removed on the way out.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{H5Error, Result};

/// Temporary files being written now, removed by [`remove_temporaries`]
/// when the process is interrupted.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn io_err(action: &'static str, file: &Path) -> impl FnOnce(std::io::Error) -> H5Error {
    let file = file.to_path_buf();
    move |source| H5Error::Io {
        file,
        action,
        source,
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A temporary file beside an output path, for writers that need a path
/// of their own (a plotting library): registered for
/// [`remove_temporaries`], renamed over the target by [`TempFile::commit`],
/// removed when dropped uncommitted.
#[derive(Debug)]
pub struct TempFile {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl TempFile {
    /// `.NAME.tmpPID.EXT` beside `target` (the extension kept, for writers
    /// that choose the format by it).
    pub fn beside(target: &Path) -> Result<Self> {
        let file_name = target
            .file_name()
            .ok_or_else(|| H5Error::Io {
                file: target.to_path_buf(),
                action: "write (no file name)",
                source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
            })?
            .to_string_lossy()
            .into_owned();
        let ext = target
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let tmp = parent_dir(target).join(format!(".{file_name}.tmp{}{ext}", std::process::id()));
        register(&tmp);
        Ok(Self {
            tmp,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// The temporary path to write.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Flushes the temporary file to disk and renames it over the target.
    pub fn commit(mut self) -> Result<()> {
        let f = std::fs::File::open(&self.tmp).map_err(io_err("open", &self.tmp))?;
        f.sync_all().map_err(io_err("flush", &self.tmp))?;
        std::fs::rename(&self.tmp, &self.target)
            .map_err(io_err("rename into place", &self.target))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
        unregister(&self.tmp);
    }
}

/// Writes `bytes` to `path` atomically: a temporary file beside it
/// (`.NAME.tmpPID`) is written, flushed to disk and renamed over `path`. On
/// any failure the temporary file is removed and `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = TempFile::beside(path)?;
    std::fs::write(tmp.path(), bytes).map_err(io_err("write", tmp.path()))?;
    tmp.commit()
}

fn register(p: &Path) {
    if let Ok(mut v) = TEMPORARIES.lock() {
        v.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut v) = TEMPORARIES.lock() {
        v.retain(|x| x != p);
    }
}

/// Removes the temporary files of writes still in progress (for a signal
/// handler: the process is about to exit). Returns how many were removed.
pub fn remove_temporaries() -> usize {
    // try_lock: a handler must not wait on a writer it interrupted.
    match TEMPORARIES.try_lock() {
        Ok(v) => v.iter().filter(|p| std::fs::remove_file(p).is_ok()).count(),
        Err(_) => 0,
    }
}

/// Makes sure `dir` exists (created with its parents) and that files can
/// be created in it, by creating and removing a probe file. Call it before
/// any computation whose results go there.
pub fn prepare_output_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(H5Error::Io {
            file: dir.to_path_buf(),
            action: "use as the output directory (it is a file)",
            source: std::io::Error::from(std::io::ErrorKind::AlreadyExists),
        });
    }
    std::fs::create_dir_all(dir).map_err(io_err("create the output directory", dir))?;
    probe_writable(dir)
}

/// Makes sure, before any computation, that `path` can be written as an
/// output file: its directory exists (created with its parents if
/// missing) and is writable, and `path` is not a directory.
pub fn prepare_output_file(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(H5Error::Io {
            file: path.to_path_buf(),
            action: "write (it is a directory)",
            source: std::io::Error::from(std::io::ErrorKind::IsADirectory),
        });
    }
    if path.file_name().is_none() {
        return Err(H5Error::Io {
            file: path.to_path_buf(),
            action: "write (no file name)",
            source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
        });
    }
    prepare_output_dir(&parent_dir(path))
}

fn probe_writable(dir: &Path) -> Result<()> {
    let probe = dir.join(format!(".clonk-probe.tmp{}", std::process::id()));
    std::fs::File::create(&probe).map_err(io_err("create files in", dir))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The current UTC time as `YYYY-MM-DDThh:mm:ssZ` (the `started` attribute
/// of clonk files and the date of provenance notes).
pub fn utc_timestamp() -> String {
    let s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    timestamp_of(s)
}

/// `utc_timestamp` for `secs` seconds after 1970-01-01T00:00:00Z.
///
/// ```
/// assert_eq!(clonk_h5::output::timestamp_of(0), "1970-01-01T00:00:00Z");
/// assert_eq!(clonk_h5::output::timestamp_of(951_782_400), "2000-02-29T00:00:00Z");
/// assert_eq!(clonk_h5::output::timestamp_of(1_798_761_599), "2026-12-31T23:59:59Z");
/// ```
pub fn timestamp_of(secs: u64) -> String {
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Proleptic Gregorian date of `days` since 1970-01-01 (the era
/// decomposition of 400-year cycles of 146 097 days; Hinnant, "chrono-
/// compatible low-level date algorithms", 2013).
fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}
