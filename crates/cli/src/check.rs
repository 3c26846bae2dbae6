//! `clonk check MODEL`: validation and Gruebler–Kutzbach bookkeeping.

use crate::Outcome;
use clonk_model::Bookkeeping;
use std::path::Path;

pub fn run(path: &Path) -> anyhow::Result<Outcome> {
    let model = match clonk_model::load_with_warnings(path) {
        Ok((m, warnings)) => {
            for w in &warnings {
                eprintln!("warning: {w}");
            }
            m
        }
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
    if superelements(&model) > 0 {
        eprintln!(
            "{}: a superelement file named by the model cannot be read; the model cannot be run",
            path.display()
        );
        return Ok(Outcome::BadInput);
    }
    Ok(Outcome::Ok)
}

/// Seed 001 issue 4: each flexible part's superelement (if its file is
/// there) against the part's rigid-body values (Table 1). A missing file
/// is a note (the count above needs none, and `clonk simulate` reduces
/// it); a file that is there but cannot be read is an error, counted in
/// the result.
fn superelements(model: &clonk_model::Model) -> usize {
    let mut errors = 0;
    for p in &model.parts {
        let Some(c) = p.component else { continue };
        let exists = model.components[c]
            .superelement
            .as_ref()
            .is_some_and(|f| f.exists());
        match clonk_sim::build::load_superelement(model, c) {
            Err(e) if exists => {
                eprintln!("error: {e}");
                errors += 1;
            }
            Err(e) => println!("note: {e}"),
            Ok((file, se)) => {
                let inv = &se.invariants;
                let pi = inv.principal_inertia();
                let mut table = [p.inertia[0][0], p.inertia[1][1], p.inertia[2][2]];
                table.sort_by(f64::total_cmp);
                let pct = |a: f64, b: f64| 100.0 * (a / b - 1.0);
                println!(
                    "superelement of part `{}` ({}, {} modes):",
                    p.name,
                    file.display(),
                    se.modes()
                );
                println!(
                    "  mass               {:.4} kg      part {:.4} kg ({:+.2} %)",
                    inv.mass,
                    p.mass,
                    pct(inv.mass, p.mass)
                );
                println!(
                    "  principal inertia  {:.4e} {:.4e} {:.4e} kg m^2   part {:.4e} {:.4e} {:.4e} ({:+.2} %, {:+.2} %, {:+.2} %)",
                    pi[0],
                    pi[1],
                    pi[2],
                    table[0],
                    table[1],
                    table[2],
                    pct(pi[0], table[0]),
                    pct(pi[1], table[1]),
                    pct(pi[2], table[2])
                );
            }
        }
    }
    errors
}
