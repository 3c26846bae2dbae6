//! `clonk check MODEL`: validation and Gruebler–Kutzbach bookkeeping.

use crate::Outcome;
use clonk_model::Bookkeeping;
use std::path::Path;

pub fn run(path: &Path) -> anyhow::Result<Outcome> {
    let model = match clonk_model::load(path) {
        Ok(m) => m,
        Err(e) => {
            let ds = e.diagnostics();
            for d in &ds {
                eprintln!("error: {d}");
            }
            eprintln!(
                "{}: {} problem{} found; the model is not valid",
                path.display(),
                ds.len(),
                if ds.len() == 1 { "" } else { "s" }
            );
            return Ok(Outcome::BadInput);
        }
    };
    println!("model `{}` ({})", model.name, path.display());
    if let Some(d) = &model.description {
        println!("  {}", d.trim());
    }
    println!(
        "{} parts, {} joints, {} couplers, {} gear pairs, {} force elements, {} sensors, {} load cases",
        model.parts.len(),
        model.joints.len(),
        model.couplers.len(),
        model.gear_pairs.len(),
        model.forces.len(),
        model.sensors.len(),
        model.load_cases.len()
    );
    for c in &model.components {
        if let Some(m) = &c.mesh {
            if !m.exists() {
                println!(
                    "note: component `{}`: mesh {} does not exist yet (needed by `clonk modes` and `clonk reduce`)",
                    c.name,
                    m.display()
                );
            }
        }
    }
    println!("{}", Bookkeeping::of(&model));
    Ok(Outcome::Ok)
}
