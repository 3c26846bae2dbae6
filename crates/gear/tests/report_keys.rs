//! Reference: the project DESIGN.md, "A gear pair": `clonk gear --json`
//! prints exactly z_n, q_prime, c_th, C_R, C_B, c_prime, eps_alpha,
//! eps_beta, c_gamma_alpha, c_gamma_beta, L_min, L_mean, L_max in ISO units.
//! Values checked against ISO/TR 6336-30 Example 1 (c′ = 12.37047
//! N/(mm·µm), as transcribed in iso_example.rs; tolerance 1e-5 as there).

use clonk_gear::canonical::iso_tr_6336_30_example_1;
use clonk_gear::{GearReport, MeshStiffness};

#[test]
fn json_keys_are_exactly_the_design_keys() {
    let s = MeshStiffness::compute(&iso_tr_6336_30_example_1()).unwrap();
    let v = serde_json::to_value(GearReport::from_stiffness(&s)).unwrap();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut want = vec![
        "z_n",
        "q_prime",
        "c_th",
        "C_R",
        "C_B",
        "c_prime",
        "eps_alpha",
        "eps_beta",
        "c_gamma_alpha",
        "c_gamma_beta",
        "L_min",
        "L_mean",
        "L_max",
    ];
    want.sort_unstable();
    assert_eq!(keys, want);
    let c = obj["c_prime"].as_f64().unwrap();
    assert!((c - 12.37047).abs() / 12.37047 < 1e-5, "c_prime {c}");
    let zn = obj["z_n"].as_array().unwrap();
    assert!((zn[0].as_f64().unwrap() - 18.905).abs() < 0.0005);
    assert!((zn[1].as_f64().unwrap() - 114.543).abs() < 0.0005);
}
