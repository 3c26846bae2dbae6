//! What the top-level suites share: the repository root, the `clonk`
//! binary of this build, scratch directories and command output.

#![allow(dead_code)] // each suite uses a different part of it

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root (models/, meshes/, docs/ are below it).
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `clonk` binary built with this test.
pub fn clonk() -> Command {
    Command::new(env!("CARGO_BIN_EXE_clonk"))
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clonk_test_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cmd`: (exit code, stdout, stderr).
pub fn run(cmd: &mut Command) -> (i32, String, String) {
    let out = cmd.output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
