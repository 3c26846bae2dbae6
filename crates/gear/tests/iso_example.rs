//! Reference: ISO/TR 6336-30 Example 1 (single helical case-carburised pair),
//! as transcribed in the public repository gfsReboucas/Drivetrain
//! (`MATISO_6336.m`, `example_01`): z_n 18.905/114.543, c′_th 17.85584,
//! c′ 12.37047, c_γα 17.46485, c_γβ 14.84512 N/(mm·µm); α_t 20.7197°,
//! α_wt 21.0661°, β_b 14.8245°, p_bt 24.4302 mm, g_α 37.851 mm,
//! ε_β 1.0834. Units: ISO, mm and
//! N/(mm·µm). Tolerances: 1e-5 relative on c′_th and c′ (the reference gives
//! 7 significant digits and both follow from geometry without any tip
//! convention); 2e-4 on c_γα, c_γβ (the reference tips give ε_α = 1.54909,
//! nominal tips 1.5493: the 4th digit of ε_α differs by convention); the
//! derived geometry to half a unit of its last printed digit.

mod common;
use clonk_gear::canonical::iso_tr_6336_30_example_1;
use clonk_gear::{GearReport, MeshStiffness, ISO_STIFFNESS_UNIT};
use common::assert_rel;

fn iso() -> MeshStiffness {
    MeshStiffness::compute(&iso_tr_6336_30_example_1()).expect("valid example")
}

#[test]
fn virtual_teeth_and_single_stiffness() {
    // ISO/TR 6336-30 Ex. 1 (header): z_n, c′_th, c′, C_B.
    let s = iso();
    // z_n to 5 significant digits: half a unit in the last digit.
    assert_rel("z_n1", s.z_n[0], 18.905, 0.0005 / 18.905);
    assert_rel("z_n2", s.z_n[1], 114.543, 0.0005 / 114.543);
    assert_rel("c'_th", s.c_th / ISO_STIFFNESS_UNIT, 17.85584, 1e-5);
    assert_rel("c'", s.c_prime / ISO_STIFFNESS_UNIT, 12.37047, 1e-5);
    // Type D rack, h_fP = 1.4 m_n: C_B = 1 + 0.5 (1.2 − 1.4) = 0.9 exactly.
    assert_rel("C_B", s.c_b, 0.9, 1e-14);
    // Solid blank: C_R = 1 exactly; 1273 N/mm > 100 N/mm: no light-load factor.
    assert_eq!(s.c_r, 1.0);
    assert_eq!(s.light_load_factor, 1.0);
}

#[test]
fn contact_ratios_and_mesh_stiffness() {
    // ISO/TR 6336-30 Ex. 1 (header): ε_α (nominal tips), ε_β, c_γα, c_γβ.
    let s = iso();
    assert_rel(
        "eps_alpha (nominal tips)",
        s.eps_alpha,
        1.5493,
        0.00005 / 1.5493,
    );
    assert_rel("eps_beta", s.eps_beta, 1.0834, 0.00005 / 1.0834);
    assert_rel(
        "c_gamma_alpha",
        s.c_gamma_alpha / ISO_STIFFNESS_UNIT,
        17.46485,
        2e-4,
    );
    assert_rel(
        "c_gamma_beta",
        s.c_gamma_beta / ISO_STIFFNESS_UNIT,
        14.84512,
        2e-4,
    );
}

#[test]
fn derived_geometry() {
    // ISO/TR 6336-30 Ex. 1 derived geometry (header), degrees and mm.
    let s = iso();
    assert_rel(
        "alpha_t",
        s.alpha_t.to_degrees(),
        20.7197,
        0.00005 / 20.7197,
    );
    assert_rel(
        "alpha_wt",
        s.alpha_wt.to_degrees(),
        21.0661,
        0.00005 / 21.0661,
    );
    assert_rel("beta_b", s.beta_b.to_degrees(), 14.8245, 0.00005 / 14.8245);
    assert_rel("p_bt", s.base_pitch * 1e3, 24.4302, 0.00005 / 24.4302);
    assert_rel("g_alpha", s.path_of_contact * 1e3, 37.851, 0.0005 / 37.851);
}

#[test]
fn report_is_in_iso_units() {
    // Same reference, through the report's unit conversion.
    let r = GearReport::from_stiffness(&iso());
    assert_rel("report c_prime", r.c_prime, 12.37047, 1e-5);
    assert_rel("report c_th", r.c_th, 17.85584, 1e-5);
    assert_rel("report q_prime", r.q_prime, 1.0 / 17.85584, 1e-5);
    // L̄ = ε_α b / cos β_b = 1.5493 · 100 mm / cos 14.8245° (the mean of L(u)).
    let l_mean = 1.5493 * 100.0 / 14.8245_f64.to_radians().cos();
    assert_rel("report L_mean", r.l_mean, l_mean, 1e-4);
}
