//! The gear sets of the driveline (models/gear_fourth.toml,
//! models/gear_second.toml) read as users' files are: through the model
//! crate (units, validation), the one mapping onto the ISO 6336 geometry
//! (clonk_sim::build::gears) and the gear crate's method B chain.
//!
//! Reference: the same data worked by hand through [ISO 6336-1] method B
//! (ε_α, ε_β, c′, c_γα, mean k = c_γα b, transverse backlash j_bt), and
//! seed 001 Table 3 for the backlash (63 µm, 75 µm) [Gnanakumarr 2005]. The
//! files use a_w = 75 mm and tips rounded to 0.01 mm where the hand
//! evaluation used the zero-backlash distance (74.998 mm) and exact tips,
//! which moves the figures by < 0.1 %: tolerance 1e-3 relative; k̄ and j_bt
//! are given to 3 digits, so half a unit of the last digit. The gear
//! crate's own kernel test checks the chain against ISO/TR 6336-30
//! Example 1.

use clonk_gear::{MeshStiffness, ISO_STIFFNESS_UNIT};
use clonk_sim::build::gears::iso_geometry;

use crate::support::*;

#[test]
fn gear_files_reproduce_the_hand_evaluated_iso_figures() {
    // (file, backlash µm, ε_α, ε_β, c′, c_γα, k̄ N/µm, j_bt µm)
    let table = [
        (
            "gear_fourth.toml",
            63.0,
            1.334,
            1.097,
            12.31,
            15.39,
            246.0,
            70.8,
        ),
        (
            "gear_second.toml",
            75.0,
            1.428,
            0.995,
            12.43,
            16.42,
            328.0,
            80.6,
        ),
    ];
    for (file, jbn, ea, eb, cp, cg, k, jbt) in table {
        let pair = clonk_model::load_gear_pair(&repo().join("models").join(file))
            .unwrap_or_else(|e| panic!("{file}: {:?}", e.diagnostics()));
        let g = iso_geometry(&pair).unwrap();
        let s = MeshStiffness::compute(&g).unwrap();
        let chk = |name: &str, a: f64, b: f64| {
            assert!((a - b).abs() <= 1e-3 * b, "{file} {name}: {a} vs {b}");
        };
        assert!(
            (g.backlash - jbn * 1e-6).abs() < 1e-15,
            "{file}: backlash from seed 001 Table 3"
        );
        chk("eps_alpha", s.eps_alpha, ea);
        chk("eps_beta", s.eps_beta, eb);
        chk("c'", s.c_prime / ISO_STIFFNESS_UNIT, cp);
        chk("c_gamma_alpha", s.c_gamma_alpha / ISO_STIFFNESS_UNIT, cg);
        assert!((s.k_mean * 1e-6 - k).abs() <= 0.5, "{file} k {}", s.k_mean);
        assert!(
            (s.backlash_transverse * 1e6 - jbt).abs() <= 0.05,
            "{file} j_bt {}",
            s.backlash_transverse
        );
    }
}

/// The project rule for models/: every number says where it came from (a
/// provenance comment on its line or the line above), and a gear file gives
/// all 13 keys of the `[gear_pair]` table of the design (nothing defaulted).
#[test]
fn every_gear_number_has_provenance() {
    for file in ["gear_fourth.toml", "gear_second.toml"] {
        let text = std::fs::read_to_string(repo().join("models").join(file)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let mut keys = 0;
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim();
            if t.is_empty() || t.starts_with('#') || t.starts_with('[') {
                continue;
            }
            keys += 1;
            let here = t.contains("# provenance:");
            let above = i > 0 && lines[i - 1].trim().starts_with("# provenance:");
            assert!(
                here || above,
                "{file} line {}: `{t}` has no provenance",
                i + 1
            );
        }
        assert_eq!(keys, 13, "{file}: the 13 keys of the [gear_pair] table");
    }
}
