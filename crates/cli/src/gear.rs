//! `clonk gear FILE.toml`: the ISO 6336-1 method B figures of one gear
//! pair and its time-varying mesh stiffness over one mesh period.

use std::path::Path;

use clonk_gear::{
    write_stiffness_csv, GearReport, MeshStiffness, StiffnessCurve, StiffnessVariation,
};

use crate::Outcome;
use clonk_h5::write_atomic;

pub struct GearArgs<'a> {
    pub file: &'a Path,
    pub json: bool,
    pub curve: Option<&'a Path>,
    pub samples: usize,
}

pub fn run(a: &GearArgs<'_>) -> anyhow::Result<Outcome> {
    let pair = match clonk_model::load_gear_pair(a.file) {
        Ok(p) => p,
        Err(e) => {
            for d in e.diagnostics() {
                eprintln!("error: {d}");
            }
            return Ok(Outcome::BadInput);
        }
    };
    let g = match clonk_sim::build::gears::iso_geometry(&pair) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
    };
    let iso = match MeshStiffness::compute(&g) {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "error: {}: gear pair `{}`: {e}",
                a.file.display(),
                pair.name
            );
            return Ok(Outcome::BadInput);
        }
    };
    let r = GearReport::from_stiffness(&iso);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print_report(&pair.name, &r, &iso);
    }
    if let Some(out) = a.curve {
        let curve = StiffnessCurve {
            lines: iso.lines,
            k_mean: iso.k_mean,
            pinion_teeth: g.teeth[0],
            phase: 0.0,
            variation: StiffnessVariation::ContactLines,
        };
        let mut bytes = Vec::new();
        write_stiffness_csv(&curve, a.samples, &mut bytes)?;
        write_atomic(out, &bytes)?;
        if !a.json {
            println!(
                "wrote {} ({} samples over one mesh period, 2π/{} rad of pinion roll)",
                out.display(),
                a.samples,
                g.teeth[0]
            );
        }
    }
    Ok(Outcome::Ok)
}

fn print_report(name: &str, r: &GearReport, iso: &MeshStiffness) {
    println!("gear pair `{name}` (ISO 6336-1 method B)");
    let rows: [(&str, f64, &str); 12] = [
        ("z_n (pinion)", r.z_n[0], "virtual teeth"),
        ("z_n (wheel)", r.z_n[1], "virtual teeth"),
        ("q'", r.q_prime, "mm um/N"),
        ("c'_th", r.c_th, "N/(mm um)"),
        ("C_R", r.c_r, "gear blank factor"),
        ("C_B", r.c_b, "basic rack factor"),
        ("c'", r.c_prime, "N/(mm um), single-tooth stiffness"),
        ("eps_alpha", r.eps_alpha, "transverse contact ratio"),
        ("eps_beta", r.eps_beta, "overlap ratio"),
        (
            "c_gamma_alpha",
            r.c_gamma_alpha,
            "N/(mm um), mesh stiffness",
        ),
        ("c_gamma_beta", r.c_gamma_beta, "N/(mm um)"),
        ("L_mean", r.l_mean, "mm, mean contact-line length"),
    ];
    for (k, v, u) in rows {
        println!("  {k:<14} {v:>12.4}  {u}");
    }
    println!(
        "  {:<14} {:>12.4}  mm (closed form); L_max {:.4} mm",
        "L_min", r.l_min, r.l_max
    );
    println!(
        "  {:<14} {:>12.2}  N/um, mean mesh stiffness c_gamma_alpha b",
        "k_mean",
        iso.k_mean * 1e-6
    );
    println!(
        "  stiffness over a mesh period: {:.2} .. {:.2} N/um",
        iso.k_mean * r.l_min / r.l_mean * 1e-6,
        iso.k_mean * r.l_max / r.l_mean * 1e-6
    );
}
