//! `clonk check` end to end: output and exit codes (DESIGN.md: 0 valid,
//! 2 invalid). Reference for the count: seed 001 section 2, 247 DOF.

use crate::support::*;

#[test]
fn driveline_prints_247_and_exits_0() {
    let out = clonk()
        .arg("check")
        .arg(repo().join("models/three_piece_driveline.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.lines().any(|l| l == "degrees of freedom: 247"),
        "{stdout}"
    );
    assert!(
        stdout.contains("total equations") && stdout.contains("193"),
        "{stdout}"
    );
}

#[test]
fn invalid_model_exits_2_and_names_line_and_item() {
    let f = repo().join("crates/model/tests/broken/unknown_part.toml");
    let out = clonk().arg("check").arg(&f).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("unknown_part.toml:17:5: joint `u2`"),
        "{stderr}"
    );
    assert!(stderr.contains("did you mean `spider`?"), "{stderr}");
}

#[test]
fn missing_file_exits_2() {
    let out = clonk()
        .arg("check")
        .arg("no/such/model.toml")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/model.toml"));
}
