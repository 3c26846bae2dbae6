//! Reference: the hand-evaluated ISO 6336-1:2019 method B figures of the
//! project's proposed seed-001 gear sets (ε_α, ε_β, c′, c_γα, mean k, j_bt;
//! the same as tests/seed_sets.rs) and Gnanakumarr et al. 2005 Table 3
//! (backlash 63 µm, 75 µm). The model files models/gear_fourth.toml and
//! models/gear_second.toml must reproduce those figures: they use a_w = 75 mm
//! and tips rounded to 0.01 mm where the table used the zero-backlash
//! distance (74.998 mm) and exact tips, which moves the figures by < 0.1 %;
//! tolerance 1e-3 relative. Every number line carries a provenance comment
//! on it or on the line above (project rule for models/).

use clonk_gear::{GearPairGeometry, MeshStiffness, ISO_STIFFNESS_UNIT};

fn quantity(v: &toml::Value, unit: &str, scale: f64) -> f64 {
    let s = v.as_str().expect("quantity string");
    let num = s
        .strip_suffix(unit)
        .unwrap_or_else(|| panic!("{s}: expected unit {unit}"));
    num.trim().parse::<f64>().expect("number") * scale
}

fn read(path: &str) -> GearPairGeometry {
    let text = std::fs::read_to_string(path).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let g = doc["gear_pair"].as_table().unwrap();
    let pair = |k: &str| {
        let a = g[k].as_array().unwrap();
        [a[0].clone(), a[1].clone()]
    };
    let teeth = pair("teeth").map(|v| u32::try_from(v.as_integer().unwrap()).unwrap());
    let shift = pair("profile_shift").map(|v| v.as_float().unwrap());
    let tips = pair("tip_diameter").map(|v| quantity(&v, "mm", 1e-3));
    let deg = std::f64::consts::PI / 180.0;
    GearPairGeometry {
        teeth,
        normal_module: quantity(&g["normal_module"], "mm", 1e-3),
        pressure_angle: quantity(&g["pressure_angle"], "deg", deg),
        helix_angle: quantity(&g["helix_angle"], "deg", deg),
        profile_shift: shift,
        face_width: quantity(&g["face_width"], "mm", 1e-3),
        centre_distance: Some(quantity(&g["centre_distance"], "mm", 1e-3)),
        tip_diameter: Some(tips),
        dedendum: g["dedendum"].as_float().unwrap(),
        web_ratio: g["web_ratio"].as_float().unwrap(),
        rim_ratio: g["rim_ratio"].as_float().unwrap(),
        backlash: quantity(&g["backlash"], "um", 1e-6),
        ..GearPairGeometry::default()
    }
}

fn models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

#[test]
fn model_files_reproduce_the_reference_table() {
    // Hand-evaluated figures and seed 001 Table 3 backlash (file header), 1e-3.
    // (file, backlash µm, ε_α, ε_β, c′, c_γα, k̄ N/µm, j_bt µm)
    for (file, jbn, ea, eb, cp, cg, k, jbt) in [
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
    ] {
        let path = models_dir().join(file);
        let g = read(path.to_str().unwrap());
        let s = MeshStiffness::compute(&g).unwrap();
        let chk = |name: &str, a: f64, b: f64| {
            assert!((a - b).abs() <= 1e-3 * b, "{file} {name}: {a} vs {b}");
        };
        assert_eq!(
            g.backlash,
            jbn * 1e-6,
            "{file}: backlash from seed 001 Table 3"
        );
        chk("eps_alpha", s.eps_alpha, ea);
        chk("eps_beta", s.eps_beta, eb);
        chk("c'", s.c_prime / ISO_STIFFNESS_UNIT, cp);
        chk("c_gamma_alpha", s.c_gamma_alpha / ISO_STIFFNESS_UNIT, cg);
        // k̄ and j_bt are printed to 3 digits: half a unit of the last digit.
        assert!((s.k_mean * 1e-6 - k).abs() <= 0.5, "{file} k {}", s.k_mean);
        assert!(
            (s.backlash_transverse * 1e6 - jbt).abs() <= 0.05,
            "{file} j_bt {}",
            s.backlash_transverse
        );
    }
}

#[test]
fn every_number_has_provenance() {
    // Reference: the project rule for models/ (every number says where it
    // came from, header of this file) and DESIGN.md's 13 [gear_pair] keys.
    for file in ["gear_fourth.toml", "gear_second.toml"] {
        let text = std::fs::read_to_string(models_dir().join(file)).unwrap();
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
        assert_eq!(
            keys, 13,
            "{file}: the 13 keys of DESIGN.md's [gear_pair] table"
        );
    }
}
