//! Reference: the correction factors of ISO 6336-1:2019 method B,
//! evaluated by hand:
//! C_R = 1 + ln(b_s/b) / (5 exp(s_R / (5 m_n))), b_s/b clamped to
//! [0.2, 1.2], s_R/m_n ≥ 1; material factor E/206 GPa with
//! E = 2E1E2/(E1+E2); light load c′ · [(F_t K_A / b)/100 N/mm]^0.25 below
//! 100 N/mm. Each hand value is exact to double rounding, so the
//! tolerance is 1e-12 relative.

mod common;
use clonk_gear::canonical::seed001_second;
use clonk_gear::{GearError, GearPairGeometry, MeshStiffness};
use common::assert_rel;

#[test]
fn gear_blank_factor() {
    let base = MeshStiffness::compute(&seed001_second()).unwrap();
    let g = GearPairGeometry {
        web_ratio: 0.5,
        rim_ratio: 2.0,
        ..seed001_second()
    };
    let s = MeshStiffness::compute(&g).unwrap();
    // 1 + ln 0.5 / (5 e^0.4) = 1 − 0.693147.../7.459123... = 0.907074...
    let hand = 1.0 + 0.5_f64.ln() / (5.0 * 0.4_f64.exp());
    assert_rel("C_R", s.c_r, hand, 1e-12);
    assert_rel("c' scales with C_R", s.c_prime, base.c_prime * hand, 1e-12);
    // Clamping: b_s/b = 0.05 acts as 0.2, s_R/m_n = 0.3 acts as 1.
    let g = GearPairGeometry {
        web_ratio: 0.05,
        rim_ratio: 0.3,
        ..seed001_second()
    };
    let s = MeshStiffness::compute(&g).unwrap();
    let hand = 1.0 + 0.2_f64.ln() / (5.0 * 0.2_f64.exp());
    assert_rel("C_R clamped", s.c_r, hand, 1e-12);
}

#[test]
fn material_and_light_load_factors() {
    let base = MeshStiffness::compute(&seed001_second()).unwrap();
    // Steel on a 103 GPa partner: E = 2·206·103/309 GPa = 137.33 GPa → 2/3.
    let g = GearPairGeometry {
        young_modulus: [206e9, 103e9],
        ..seed001_second()
    };
    let s = MeshStiffness::compute(&g).unwrap();
    assert_rel("material factor", s.material_factor, 2.0 / 3.0, 1e-12);
    // Light load: choose T1 so that F_t K_A / b = 25 N/mm, F_t = 2 T1 / d1.
    let d1 = base.reference_diameter[0];
    let t1 = 25.0 * 20.0 * d1 / 2.0; // 25 N/mm · 20 mm · d1/2
    let g = GearPairGeometry {
        pinion_torque: Some(t1),
        ..seed001_second()
    };
    let s = MeshStiffness::compute(&g).unwrap();
    assert_rel(
        "light-load factor",
        s.light_load_factor,
        0.25_f64.powf(0.25),
        1e-12,
    );
    assert_rel(
        "c' light load",
        s.c_prime,
        base.c_prime * 0.25_f64.powf(0.25),
        1e-12,
    );
    // 145 N·m on the pinion (seed 001 Table 4) is far above 100 N/mm.
    let g = GearPairGeometry {
        pinion_torque: Some(145.0),
        ..seed001_second()
    };
    assert_eq!(MeshStiffness::compute(&g).unwrap().light_load_factor, 1.0);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    // A tip diameter below the base circle: the reference is the definition
    // of an involute (it starts at the base circle), so this is rejected.
    let g = GearPairGeometry {
        tip_diameter: Some([40e-3, 91.7e-3]),
        ..seed001_second()
    };
    match MeshStiffness::compute(&g) {
        Err(GearError::InvalidInput { item, value, .. }) => {
            assert_eq!(item, "tip_diameter[0]");
            assert_eq!(value, 40e-3);
        }
        other => panic!("expected InvalidInput, got {other:?}"),
    }
    // Tips cut to the reference diameters: ε_α falls below 1 (g_α small).
    let s = MeshStiffness::compute(&seed001_second()).unwrap();
    let g = GearPairGeometry {
        tip_diameter: Some([
            s.reference_diameter[0] + 1e-3,
            s.reference_diameter[1] + 1e-3,
        ]),
        ..seed001_second()
    };
    assert!(matches!(
        MeshStiffness::compute(&g),
        Err(GearError::ContactRatioBelowOne { eps_alpha, .. }) if eps_alpha < 1.0
    ));
}
