//! Names that go into HDF5 object paths and file names.
//!
//! Part, sensor and channel names become HDF5 link names (`run/sensors/<name>`)
//! and parts of file names (`spectrogram_<name>.png`). A name is accepted
//! only if it is valid in both, unchanged, so that a name the model file
//! accepts is never refused or rewritten later.

/// Longest accepted name in bytes (the usual file-name limit).
pub const MAX_NAME_BYTES: usize = 200;

/// Checks that `name` can be an HDF5 link name and part of a file name:
/// non-empty, at most [`MAX_NAME_BYTES`] bytes, not `.` or `..`, no `/`,
/// `\`, NUL or control character, no leading or trailing white space.
///
/// ```
/// use clonk_h5::check_name;
/// assert!(check_name("front_tube_wall").is_ok());
/// assert!(check_name("wall 1 (radial)").is_ok());
/// assert!(check_name("drive/shaft").unwrap_err().contains("`/`"));
/// assert!(check_name("").is_err());
/// ```
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("a name must not be empty".into());
    }
    if name == "." || name == ".." {
        return Err(format!("{name:?} is not a usable name"));
    }
    if name.len() > MAX_NAME_BYTES {
        return Err(format!(
            "name of {} bytes is longer than {MAX_NAME_BYTES}",
            name.len()
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| matches!(c, '/' | '\\') || c.is_control())
    {
        let shown = match c {
            '/' => "`/`".to_string(),
            '\\' => "`\\`".to_string(),
            c => format!("the control character U+{:04X}", c as u32),
        };
        return Err(format!(
            "name {name:?} contains {shown}, which cannot stand in an HDF5 path or a file name"
        ));
    }
    if name.trim() != name {
        return Err(format!("name {name:?} begins or ends with white space"));
    }
    Ok(())
}

/// File-name stems for `names`, one each, all distinct: a name that
/// [`check_name`] accepts is kept as it is; any other is made usable
/// (unusable characters become `_`) and, if that collides with another
/// stem, numbered (`name~2`). Recordings bring names the model never
/// checked; this keeps every output file of theirs.
///
/// ```
/// let s = clonk_h5::unique_file_stems(&["a.b", "a_b", "a/b", "a?b"]);
/// assert_eq!(s, ["a.b", "a_b", "a_b~2", "a?b"]);
/// ```
pub fn unique_file_stems<S: AsRef<str>>(names: &[S]) -> Vec<String> {
    let mut taken = std::collections::HashSet::new();
    let mut out = Vec::with_capacity(names.len());
    // Accepted names first, so that they keep their own spelling.
    let usable: Vec<bool> = names
        .iter()
        .map(|n| check_name(n.as_ref()).is_ok())
        .collect();
    let mut stems = vec![String::new(); names.len()];
    for (k, n) in names.iter().enumerate() {
        if usable[k] && taken.insert(n.as_ref().to_string()) {
            stems[k] = n.as_ref().to_string();
        }
    }
    for (k, n) in names.iter().enumerate() {
        if !stems[k].is_empty() {
            continue;
        }
        let base: String = n
            .as_ref()
            .trim()
            .chars()
            .map(|c| {
                if matches!(c, '/' | '\\') || c.is_control() {
                    '_'
                } else {
                    c
                }
            })
            .take(MAX_NAME_BYTES / 4)
            .collect();
        let base = if base.is_empty() || base == "." || base == ".." {
            "channel".to_string()
        } else {
            base
        };
        let mut stem = base.clone();
        let mut i = 2;
        while !taken.insert(stem.clone()) {
            stem = format!("{base}~{i}");
            i += 1;
        }
        stems[k] = stem;
    }
    out.extend(stems);
    out
}
