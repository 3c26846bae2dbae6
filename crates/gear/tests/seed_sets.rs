//! Reference: the project's proposed seed-001 gear sets (assumptions whose
//! provenance models/gear_fourth.toml and models/gear_second.toml record)
//! with ε_α, ε_β, c′, c_γα, mean k and j_bt evaluated by hand with
//! ISO 6336-1:2019 method B (ISO 21771 geometry) when the sets were
//! proposed, at the zero-backlash centre distance (a_w from the profile
//! shifts, 74.998 mm), printed to 3-4 significant digits: the tolerance is
//! half a unit of the last printed digit. At the nominal a_w = 75 mm of the model
//! files the figures move by less than 0.1 %, checked separately. Also
//! Gnanakumarr et al. 2005 (seed 001) Table 3: backlash 63 µm (fourth
//! set), 75 µm (second set).

mod common;
use clonk_gear::canonical::{seed001_fourth, seed001_second};
use clonk_gear::{GearPairGeometry, MeshStiffness, ISO_STIFFNESS_UNIT};
use common::assert_rel;

struct Row {
    name: &'static str,
    g: GearPairGeometry,
    eps_alpha: f64,
    eps_beta: f64,
    c_prime: f64,
    c_gamma_alpha: f64,
    k_mean_n_per_um: f64,
    j_bt_um: f64,
}

fn rows() -> [Row; 2] {
    [
        Row {
            name: "fourth",
            g: seed001_fourth(),
            eps_alpha: 1.334,
            eps_beta: 1.097,
            c_prime: 12.31,
            c_gamma_alpha: 15.39,
            k_mean_n_per_um: 246.0,
            j_bt_um: 70.8,
        },
        Row {
            name: "second",
            g: seed001_second(),
            eps_alpha: 1.428,
            eps_beta: 0.995,
            c_prime: 12.43,
            c_gamma_alpha: 16.42,
            k_mean_n_per_um: 328.0,
            j_bt_um: 80.6,
        },
    ]
}

fn half_unit(v: f64, decimals: i32) -> f64 {
    0.5 * 10f64.powi(-decimals) / v
}

#[test]
fn proposed_sets_match_the_reference_table() {
    // The hand-evaluated figures of the header, half a unit of the last
    // printed digit.
    for r in rows() {
        let zero_backlash = GearPairGeometry {
            centre_distance: None,
            ..r.g.clone()
        };
        let s = MeshStiffness::compute(&zero_backlash).unwrap();
        let n = r.name;
        assert_rel(
            &format!("{n} eps_alpha"),
            s.eps_alpha,
            r.eps_alpha,
            half_unit(r.eps_alpha, 3),
        );
        assert_rel(
            &format!("{n} eps_beta"),
            s.eps_beta,
            r.eps_beta,
            half_unit(r.eps_beta, 3),
        );
        let u = ISO_STIFFNESS_UNIT;
        assert_rel(
            &format!("{n} c'"),
            s.c_prime / u,
            r.c_prime,
            half_unit(r.c_prime, 2),
        );
        assert_rel(
            &format!("{n} c_gamma_alpha"),
            s.c_gamma_alpha / u,
            r.c_gamma_alpha,
            half_unit(r.c_gamma_alpha, 2),
        );
        assert_rel(
            &format!("{n} k mean"),
            s.k_mean * 1e-6,
            r.k_mean_n_per_um,
            half_unit(r.k_mean_n_per_um, 0),
        );
        assert_rel(
            &format!("{n} j_bt"),
            s.backlash_transverse * 1e6,
            r.j_bt_um,
            half_unit(r.j_bt_um, 1),
        );

        // Nominal a_w = 75 mm: within 0.1 % of the zero-backlash figures.
        let nominal = MeshStiffness::compute(&r.g).unwrap();
        assert_rel(&format!("{n} a_w"), nominal.centre_distance, 75e-3, 1e-15);
        assert_rel(
            &format!("{n} eps_alpha @75"),
            nominal.eps_alpha,
            s.eps_alpha,
            1e-3,
        );
        assert_rel(
            &format!("{n} c_gamma_alpha @75"),
            nominal.c_gamma_alpha,
            s.c_gamma_alpha,
            1e-3,
        );
        // The zero-backlash distance itself is 75 mm to 2 µm (x chosen so).
        assert!(
            (s.centre_distance - 75e-3).abs() < 2e-6,
            "{n}: a_w0 = {}",
            s.centre_distance
        );
    }
}
