//! `clonk eigen` and `clonk simulate` end to end on the seed-000 rig.
//!
//! References: seed 000 Table 3 (mode 1 of Case 1 at 2.20 Hz, damping
//! 3.72 %; tolerance 2 % and 10 % as issue 7's acceptance) and Table 1
//! (Case 2 Run 9 clunks: the run log has an impact); the run file follows
//! docs/hdf5-schema.md (kind `run`, time to the case duration, 2 s).

use crate::support::*;

#[test]
fn eigen_json_gives_table3_mode1() {
    let out = clonk()
        .args(["eigen", "--case", "modal", "--json"])
        .arg(repo().join("models/clunk_rig_case1.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let m1 = &v["modes"][0];
    let f = m1["frequency"].as_f64().unwrap();
    let z = m1["damping_ratio"].as_f64().unwrap();
    assert!((f / 2.20 - 1.0).abs() < 0.02, "{f}");
    assert!((z / 0.0372 - 1.0).abs() < 0.10, "{z}");
}

/// `clonk simulate --case CASE` of `model` into a fresh directory; asserts
/// exit 0 and a run to the case duration (2 s); returns the directory and
/// the run file.
fn simulate(case: &str, model: &str) -> (std::path::PathBuf, clonk_h5::H5File) {
    let dir = std::env::temp_dir().join(format!("clonk_sim_{case}_{}", std::process::id()));
    let out = clonk()
        .args(["simulate", "--case", case, "--out"])
        .arg(&dir)
        .arg(repo().join(model))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let f = clonk_h5::H5File::read(&dir.join("run.h5")).unwrap();
    let (t, _) = f.f64("run/time").unwrap();
    assert!((t[t.len() - 1] - 2.0).abs() < 1e-9);
    (dir, f)
}

#[test]
fn simulate_run9_writes_run_file_with_an_impact() {
    let (dir, f) = simulate("run9", "models/clunk_rig_case2.toml");
    let kinds = f.strings("run/events/kind").unwrap();
    assert!(kinds.iter().any(|k| k == "impact"));
    assert!(dir.join("run.png").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Seed 000 Table 1: Case 1 Run 1 (released torque −158.8 N m) does not
/// clunk, so its run log holds no impact; the run file is still written,
/// with an empty event log (docs/hdf5-schema.md: e = 0).
#[test]
fn simulate_without_events_writes_an_empty_log() {
    let (dir, f) = simulate("run1", "models/clunk_rig_case1.toml");
    let kinds = f.strings("run/events/kind").unwrap_or_default();
    assert!(!kinds.iter().any(|k| k == "impact"), "{kinds:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unknown_case_is_bad_input() {
    let out = clonk()
        .args(["simulate", "--case", "nope"])
        .arg(repo().join("models/clunk_rig_case2.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
