//! Degree-of-freedom bookkeeping against hand counts and seed 001.

use clonk_model::spec::JointKind;
use clonk_model::Bookkeeping;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn book(path: &Path) -> Bookkeeping {
    let m = clonk_model::load(path).unwrap_or_else(|e| panic!("{e}"));
    Bookkeeping::of(&m)
}

/// Seed 001 section 2: (91 + 60 + 85) + 6 (35 − 1) − 193 = 247, with
/// Table 2's 22 fixed (6), 11 revolute (5), 1 translational (5) and one
/// coupler (1) — counted from the model file's parts and joints.
#[test]
fn three_piece_driveline_has_247_dof() {
    let b = book(&repo().join("models/three_piece_driveline.toml"));
    assert_eq!(b.parts, 35);
    assert_eq!(b.moving_parts, 34);
    assert_eq!(b.joints[&JointKind::Fixed], (22, 132));
    assert_eq!(b.joints[&JointKind::Revolute], (11, 55));
    assert_eq!(b.joints[&JointKind::Translational], (1, 5));
    assert_eq!(b.couplers, 1);
    assert_eq!(b.constraint_equations, 193);
    let modes: Vec<_> = b.flexible.iter().map(|f| f.modes.unwrap()).collect();
    assert_eq!(modes, vec![91, 60, 85]);
    assert_eq!(b.dof, Some(247));
}

/// A pendulum: one moving part, one revolute: 6 − 5 = 1.
#[test]
fn pendulum_has_one_dof() {
    let b = book(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/models/pendulum.toml"));
    assert_eq!(b.dof, Some(1));
}

/// A four-bar linkage has one degree of freedom. Built as a spatial
/// R-S-U-R chain, Gruebler–Kutzbach counts it right: 6·3 − (5 + 3 + 4 + 5)
/// = 1. Built from four revolutes with parallel axes, the spatial count is
/// 6·3 − 4·5 = −2, while the planar count is 3·3 − 4·2 = 1: three of the
/// twenty equations are redundant (the out-of-plane ones repeat around the
/// loop), and the bookkeeping says so instead of reporting a locked
/// structure.
#[test]
fn four_bar_by_gruebler_and_its_redundant_planar_constraints() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/models");
    let rsur = book(&dir.join("four_bar_rsur.toml"));
    assert_eq!(rsur.dof, Some(1));
    assert!(rsur.note().is_none());
    let rrrr = book(&dir.join("four_bar_rrrr.toml"));
    assert_eq!(rrrr.dof, Some(-2));
    let note = rrrr.note().expect("a negative count must carry a note");
    assert!(note.contains("redundant"), "{note}");
}
