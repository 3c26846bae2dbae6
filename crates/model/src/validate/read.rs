//! Reading a TOML file into its serde type, with syntax errors located.

use crate::diag::{Diagnostic, LoadError, Source};
use serde::de::DeserializeOwned;
use std::path::Path;

/// The largest model, component or gear file read (bytes). Real files are
/// a few kB; the cap keeps a reference to `/dev/zero` or a huge file from
/// exhausting memory.
pub const MAX_TOML_BYTES: u64 = 16 << 20;

/// Reads a text file of at most `cap` bytes: a directory, device, FIFO or
/// socket is refused before reading (`/dev/zero` never ends), a larger
/// file after reading `cap + 1` bytes, and a UTF-8 byte-order mark is
/// dropped.
pub fn read_text_capped(path: &Path, cap: u64) -> Result<String, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a device, FIFO or socket)"
        };
        return Err(format!("is {what}; a regular file is needed"));
    }
    let f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    f.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > cap {
        return Err(format!(
            "is larger than the limit of {} MiB for this kind of file",
            cap >> 20
        ));
    }
    let bytes = match bytes.strip_prefix("\u{feff}".as_bytes()) {
        Some(rest) => rest.to_vec(),
        None => bytes,
    };
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Reads and parses a TOML file into `T`; a parse error points into it.
pub(crate) fn read_toml<T: DeserializeOwned>(path: &Path) -> Result<(T, Source), LoadError> {
    let text = read_text_capped(path, MAX_TOML_BYTES).map_err(|reason| LoadError::Read {
        file: path.to_path_buf(),
        reason,
    })?;
    let src = Source::new(path, text);
    match toml::from_str::<T>(&src.text) {
        Ok(v) => Ok((v, src)),
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            let (line, col) = if span == (0..0) {
                (0, 0)
            } else {
                src.line_col(span.start)
            };
            Err(LoadError::Syntax(Diagnostic {
                file: path.to_path_buf(),
                line,
                col,
                item: enclosing_item(&src.text, line),
                message: e.message().trim().to_string(),
            }))
        }
    }
}

/// The item around a line, for syntax errors that serde reports without
/// one: the nearest table header above it and the `name` given in that
/// table (``part `link` ``), or the header alone.
fn enclosing_item(text: &str, line: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    if line == 0 || line > lines.len() {
        return String::new();
    }
    let mut start = 0;
    let mut header = None;
    for i in (0..line).rev() {
        let l = lines[i].trim();
        if l.starts_with('[') {
            header = Some(l.trim_matches(|c| c == '[' || c == ']').to_string());
            start = i;
            break;
        }
    }
    let Some(header) = header else {
        return String::new();
    };
    let kind = header
        .rsplit('.')
        .next()
        .unwrap_or(&header)
        .replace('_', " ");
    let end = (start + 1..lines.len())
        .find(|&i| lines[i].trim().starts_with('['))
        .unwrap_or(lines.len());
    let name = lines[start + 1..end].iter().find_map(|l| {
        let (k, v) = l.split_once('=')?;
        (k.trim() == "name").then(|| v.trim().trim_matches('"').to_string())
    });
    match name {
        Some(n) => format!("{kind} `{n}`"),
        None => format!("[{header}]"),
    }
}
