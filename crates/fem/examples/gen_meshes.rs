//! Writes the committed tube meshes to `meshes/` (or the folder given as the
//! first argument): the three driveshaft tubes of seed 001 at the standard
//! density, and a coarser and a finer front tube for convergence studies.
//! Geometry: Gnanakumarr et al. 2005, Table 1 (R from Ixx, L from the
//! mass, for t = 1.65 mm steel); the density argument (converged to
//! 0.16 % below 12 kHz) is in crates/fem/DESIGN.md and
//! tests/tube_convergence.rs.
//!
//! Run: `cargo run -p clonk-fem --example gen_meshes`

use std::path::PathBuf;

use clonk_fem::mesh::gmsh;
use clonk_fem::mesh::tube::{generate, TubeSpec};

/// Axial element length of the standard meshes (m): the front tube's
/// 589 mm in 61 MITC9 elements. With 40 elements around (6.07 mm of arc on
/// the front tube) every mode below 12 kHz is within 0.2 % of the
/// converged value (fem DESIGN.md, convergence).
const STANDARD_DX: f64 = 0.589 / 61.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../meshes"));
    std::fs::create_dir_all(&out)?;
    let along = |l: f64| (l / STANDARD_DX).round() as usize;
    // (name, R, L, elements around, elements along); all 9-node MITC9.
    // The coarse and fine front tubes scale both sizes by 1.25 and 1/1.5.
    let tubes = [
        ("front_tube", 0.03862, 0.589, 40, along(0.589)),
        ("middle_tube", 0.03672, 0.432, 40, along(0.432)),
        ("rear_tube", 0.03680, 0.574, 40, along(0.574)),
        ("front_tube_coarse", 0.03862, 0.589, 32, 49),
        ("front_tube_fine", 0.03862, 0.589, 60, 91),
    ];
    for (name, r, l, around, along) in tubes {
        let spec = TubeSpec {
            order: 2,
            ..TubeSpec::new(r, l, around, along)
        };
        let mesh = generate(&spec)?;
        let path = out.join(format!("{name}.msh"));
        gmsh::write(&path, &mesh)?;
        let bytes = std::fs::metadata(&path)?.len();
        println!(
            "{}: R = {:.2} mm, L = {:.0} mm, {around} around × {along} along, {} nodes, {} 9-node quads, {:.2} MB",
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
