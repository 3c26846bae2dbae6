//! Shared set-up: the committed tube meshes (meshes/, written by
//! `cargo run -p clonk-fem --example gen_meshes`; mean radius R from the
//! polar inertia and length L from the mass of Gnanakumarr et al. 2005
//! (seed 001) Table 1 by the thin-tube formulas of tests/table1.rs), steel,
//! 1.65 mm wall (seed 001 §3.1), RBE2 end rings tied to centre master
//! nodes.
#![allow(
    dead_code,
    reason = "each test binary uses its own subset of the shared set-up"
)]

use std::path::PathBuf;

use clonk_cms::{add_ring_interface, ModeSelection, ReduceOptions};
use clonk_fem::{Material, ShellModel, ShellSection};

pub const T: f64 = 1.65e-3;

pub fn steel() -> Material {
    Material {
        e: 210e9,
        nu: 0.3,
        rho: 7850.0,
    }
}

pub fn mesh_path(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../meshes")).join(format!("{name}.msh"))
}

/// The tube `name` with master nodes at both ring centres; returns the
/// model and the two master node indices.
pub fn tube(name: &str) -> (ShellModel, usize, usize) {
    let mut mesh = clonk_fem::mesh::read(&mesh_path(name)).unwrap();
    let a = add_ring_interface(&mut mesh, "end_a").unwrap();
    let b = add_ring_interface(&mut mesh, "end_b").unwrap();
    (ShellModel::new(mesh, ShellSection::new(steel(), T)), a, b)
}

pub fn options(name: &str, a: usize, b: usize, sel: ModeSelection) -> ReduceOptions {
    ReduceOptions::new(name, vec![("end_a".into(), a), ("end_b".into(), b)], sel)
}

/// A generated tube (clonk_fem::mesh::tube, the generator of the committed
/// meshes) of radius `r`, length `l`, `around` × `along` quads, with master
/// nodes at both ring centres.
pub fn generated(r: f64, l: f64, around: usize, along: usize) -> (ShellModel, usize, usize) {
    let mut mesh =
        clonk_fem::mesh::tube::generate(&clonk_fem::mesh::tube::TubeSpec::new(r, l, around, along))
            .unwrap();
    let a = add_ring_interface(&mut mesh, "end_a").unwrap();
    let b = add_ring_interface(&mut mesh, "end_b").unwrap();
    (ShellModel::new(mesh, ShellSection::new(steel(), T)), a, b)
}
