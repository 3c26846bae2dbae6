//! Canonical gear pairs shared by tests, benches and examples.

use crate::geometry::GearPairGeometry;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// ISO/TR 6336-30 Example 1: single helical case-carburised pair, z = 17/103,
/// m_n = 8 mm, α_n = 20°, β = 15.8°, x = 0.145/0, b = 100 mm, a_w = 500 mm,
/// basic rack ISO 53 type D (h_fP = 1.4 m_n), solid steel gears,
/// T1 = 9000 N·m, K_A = 1 (the data of ISO/TR 6336-30 Example 1, as
/// transcribed in the public repository gfsReboucas/Drivetrain,
/// `MATISO_6336.m`, `example_01`). Tips nominal.
pub fn iso_tr_6336_30_example_1() -> GearPairGeometry {
    GearPairGeometry {
        teeth: [17, 103],
        normal_module: 8e-3,
        pressure_angle: 20.0 * DEG,
        helix_angle: 15.8 * DEG,
        profile_shift: [0.145, 0.0],
        face_width: 100e-3,
        centre_distance: Some(500e-3),
        tip_diameter: None,
        addendum: 1.0,
        dedendum: 1.4,
        web_ratio: 1.0,
        rim_ratio: 5.0,
        young_modulus: [206e9, 206e9],
        backlash: 0.0,
        pinion_torque: Some(9000.0),
        application_factor: 1.0,
    }
}

/// The constant-mesh head set (the paper's "fourth gear set") of the
/// seed-001 gearbox, as the project proposes it (the paper gives only the
/// backlash, Gnanakumarr et al. 2005 Table 3; every other number is an
/// assumption whose provenance models/gear_fourth.toml records): z = 23/35,
/// m_n = 2.25 mm, β = 29°, b = 16 mm, x = +0.189/−0.011, a_w = 75 mm,
/// ISO 53 A rack, backlash 63 µm.
pub fn seed001_fourth() -> GearPairGeometry {
    GearPairGeometry {
        teeth: [23, 35],
        normal_module: 2.25e-3,
        helix_angle: 29.0 * DEG,
        profile_shift: [0.189, -0.011],
        face_width: 16e-3,
        backlash: 63e-6,
        ..GearPairGeometry::default()
    }
}

/// The second gear set of the seed-001 gearbox, from the same proposal:
/// z = 23/32, m_n = 2.5 mm, β = 23°, b = 20 mm, x = +0.163/−0.037,
/// a_w = 75 mm, ISO 53 A rack, backlash 75 µm (Gnanakumarr et al. 2005
/// Table 3). This is also `GearPairGeometry::default()`.
pub fn seed001_second() -> GearPairGeometry {
    GearPairGeometry::default()
}
