//! `clonk mesh tube`: a structured quadrilateral mesh of a thin tube,
//! written as Gmsh 4.1 with physical groups `wall`, `end_a`, `end_b`.

use std::path::Path;

use clonk_fem::mesh::tube::{write_tube, TubeSpec};
use clonk_model::units::Dim;

use crate::units::quantity;
use crate::Outcome;

pub struct TubeArgs<'a> {
    pub radius: &'a str,
    pub length: &'a str,
    pub around: usize,
    pub along: usize,
    pub order: usize,
    pub out: &'a Path,
}

/// The most nodes a generated mesh may have: ~10⁷ nodes are already
/// beyond what `clonk modes` and `clonk reduce` solve in memory.
const MAX_MESH_NODES: f64 = 1e7;

/// Refuses a mesh whose node count, estimated from the arguments, is over
/// [`MAX_MESH_NODES`], before anything is allocated or written (the
/// mesh generator checks the counts and the order themselves).
fn check_size(a: &TubeArgs<'_>) -> Result<(), String> {
    // Order 1: `around` nodes on each of `along + 1` rings; order 2 has
    // mid-side nodes, twice as many each way.
    let k = a.order as f64;
    let nodes = k * a.around as f64 * (k * a.along as f64 + 1.0);
    if nodes > MAX_MESH_NODES {
        return Err(format!(
            "--around {} --along {} (order {}) makes {nodes:.3e} nodes, more than the limit of {MAX_MESH_NODES:.0e}",
            a.around, a.along, a.order
        ));
    }
    Ok(())
}

pub fn tube(a: &TubeArgs<'_>) -> anyhow::Result<Outcome> {
    let parsed = quantity(a.radius, Dim::LENGTH, "--radius")
        .and_then(|r| Ok((r, quantity(a.length, Dim::LENGTH, "--length")?)));
    let (r, l) = match parsed {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
    };
    if let Err(e) = check_size(a) {
        eprintln!("error: {}: {e}", a.out.display());
        return Ok(Outcome::BadInput);
    }
    if let Some(dir) = a.out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)?;
        }
    }
    let spec = TubeSpec {
        order: a.order,
        ..TubeSpec::new(r, l, a.around, a.along)
    };
    match write_tube(&spec, a.out) {
        Ok(mesh) => {
            let h_around = std::f64::consts::TAU * r / a.around as f64;
            let h_along = l / a.along as f64;
            println!(
                "wrote {}: {} nodes, {} {}-node quads (R = {:.3} mm, L = {:.1} mm; element {:.2} × {:.2} mm, aspect {:.2})",
                a.out.display(),
                mesh.nodes.len(),
                mesh.elements.len(),
                if a.order == 2 { 9 } else { 4 },
                r * 1e3,
                l * 1e3,
                h_around * 1e3,
                h_along * 1e3,
                h_along.max(h_around) / h_along.min(h_around)
            );
            println!("physical groups: wall, end_a (x = 0), end_b (x = L)");
            Ok(Outcome::Ok)
        }
        Err(e) => {
            eprintln!("error: {e}");
            Ok(Outcome::BadInput)
        }
    }
}
