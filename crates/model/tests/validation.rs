//! One broken model file per validation rule (tests/broken/*.toml).
//!
//! Reference: each fixture states on its first line the item and the words
//! its diagnostic must carry (`# expect: ITEM | MESSAGE`), and marks the
//! offending line with `#<-`; the diagnostic must point at exactly that
//! line (no marker: a file-level problem without a line). The expectation
//! comes from the rule, written by hand next to the broken text.

use std::path::{Path, PathBuf};

fn broken_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/broken")
}

struct Expect {
    item: String,
    message: String,
    line: usize,
}

fn expectation(path: &Path) -> Expect {
    let text = std::fs::read_to_string(path).unwrap();
    let first = text.lines().next().unwrap();
    let spec = first
        .strip_prefix("# expect:")
        .unwrap_or_else(|| panic!("{}: no `# expect:` line", path.display()));
    let (item, message) = spec.split_once('|').unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("#<-"))
        .map(|i| i + 1)
        .unwrap_or(0);
    Expect {
        item: item.trim().to_string(),
        message: message.trim().to_string(),
        line,
    }
}

#[test]
fn every_broken_file_is_refused_at_the_right_line_and_item() {
    let mut files: Vec<_> = std::fs::read_dir(broken_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(
        files.len() >= 25,
        "the suite has one file per rule; found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for f in &files {
        let want = expectation(f);
        let err = match clonk_model::load(f) {
            Ok(_) => {
                failures.push(format!("{}: accepted, but should be refused", f.display()));
                continue;
            }
            Err(e) => e,
        };
        let ds = err.diagnostics();
        let hit = ds.iter().any(|d| {
            d.line == want.line
                && d.item.contains(&want.item)
                && d.message.contains(&want.message)
                && d.file == *f
        });
        if !hit {
            let got: Vec<String> = ds.iter().map(|d| d.to_string()).collect();
            failures.push(format!(
                "{}: expected line {} item `{}` message containing `{}`; got:\n    {}",
                f.display(),
                want.line,
                want.item,
                want.message,
                got.join("\n    ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Several problems in one file are reported together, each at its line.
#[test]
fn several_errors_are_reported_in_one_run() {
    let text = r#"[model]
name = "many"

[[part]]
name = "ground"
ground = true

[[part]]
name = "a"
mass = "0 kg"
inertia = [1, 1, 3]

[[joint]]
name = "j"
kind = "revolute"
i = "b"
j = "ground"
axis = [0, 0, 0]
"#;
    let dir = std::env::temp_dir().join(format!("clonk-model-many-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("many.toml");
    std::fs::write(&path, text).unwrap();
    let ds = clonk_model::load(&path).unwrap_err().diagnostics();
    let lines: Vec<usize> = ds.iter().map(|d| d.line).collect();
    // mass (line 10), triangle inequality (11), unknown part (16), zero axis (18)
    for want in [10, 11, 16, 18] {
        assert!(
            lines.contains(&want),
            "no diagnostic at line {want}: {ds:?}"
        );
    }
    assert_eq!(ds.len(), 4, "{ds:#?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
