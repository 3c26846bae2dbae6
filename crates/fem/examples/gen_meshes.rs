//! Writes the committed tube meshes to `meshes/` (or the folder given as the
//! first argument): the three driveshaft tubes of seed 001 at the standard
//! density, and a coarser and a finer front tube for convergence studies.
//! Geometry: driveline-data.md sec. 1 (R from Ixx, L from the mass); the
//! density argument is in crates/fem/DESIGN-io.md.
//!
//! Run: `cargo run -p clonk-fem --example gen_meshes`

use std::path::PathBuf;

use clonk_fem::mesh::gmsh;
use clonk_fem::mesh::tube::{generate, TubeSpec};

/// Axial element length of the standard meshes (m): 16 elements on the
/// shortest axial wavelength (≈ 67 mm) of modes below 12 kHz.
const STANDARD_DX: f64 = 4.0e-3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../meshes"));
    std::fs::create_dir_all(&out)?;
    let along = |l: f64, dx: f64| (l / dx).ceil() as usize;
    let tubes = [
        ("front_tube", 0.03862, 0.589, 96, along(0.589, STANDARD_DX)),
        ("middle_tube", 0.03672, 0.432, 96, along(0.432, STANDARD_DX)),
        ("rear_tube", 0.03680, 0.574, 96, along(0.574, STANDARD_DX)),
        (
            "front_tube_coarse",
            0.03862,
            0.589,
            64,
            along(0.589, 6.0e-3),
        ),
        ("front_tube_fine", 0.03862, 0.589, 128, along(0.589, 3.0e-3)),
    ];
    for (name, r, l, around, along) in tubes {
        let mesh = generate(&TubeSpec::new(r, l, around, along))?;
        let path = out.join(format!("{name}.msh"));
        gmsh::write(&path, &mesh)?;
        let bytes = std::fs::metadata(&path)?.len();
        println!(
            "{}: R = {:.2} mm, L = {:.0} mm, {around} around × {along} along, {} nodes, {} quads, {:.2} MB",
            path.display(),
            r * 1e3,
            l * 1e3,
            mesh.nodes.len(),
            mesh.elements.len(),
            bytes as f64 / 1e6
        );
    }
    Ok(())
}
