//! Prints the `clonk gear --json` report of the seed-001 fourth set and its
//! stiffness curve over one mesh period as CSV (what the CLI will do).
//!
//! `cargo run -p clonk-gear --example gear_report`

use clonk_gear::canonical::seed001_fourth;
use clonk_gear::{write_stiffness_csv, GearReport, MeshStiffness, StiffnessVariation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let g = seed001_fourth();
    let iso = MeshStiffness::compute(&g)?;
    println!(
        "{}",
        serde_json::to_string_pretty(&GearReport::from_stiffness(&iso))?
    );
    let curve = iso.curve(StiffnessVariation::ContactLines, 0.0);
    write_stiffness_csv(&curve, 16, std::io::stdout().lock())?;
    Ok(())
}
