//! Unit conversion against the SI definitions (BIPM, The International
//! System of Units, 9th ed., 2019: prefixes table 7; non-SI units accepted
//! for use with the SI, table 8: min = 60 s, ° = π/180 rad; rpm is
//! 1 rev/min = 2π/60 rad/s; g is the gram, 1e-3 kg).
//! Tolerance: exact decimal scalings, so 1e-15 relative (one or two ulps).

use clonk_model::units::{parse_as, parse_quantity, Dim, UnitError};
use std::f64::consts::PI;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-15 * b.abs().max(1e-300)
}

#[test]
fn lengths_masses_angles_torques_speeds() {
    let cases: &[(&str, f64, Dim)] = &[
        ("1.65 mm", 1.65e-3, Dim::LENGTH),
        ("75 um", 75e-6, Dim::LENGTH),
        ("75 µm", 75e-6, Dim::LENGTH),
        ("589mm", 0.589, Dim::LENGTH),
        ("4.5 deg", 4.5 * PI / 180.0, Dim::ANGLE),
        ("145 N m", 145.0, Dim::TORQUE),
        ("145 Nm", 145.0, Dim::TORQUE),
        ("145 N*m", 145.0, Dim::TORQUE),
        ("1500 rpm", 1500.0 * 2.0 * PI / 60.0, Dim::ANGULAR_VELOCITY),
        ("250 g", 0.25, Dim::MASS),
        ("1.82 kg", 1.82, Dim::MASS),
        ("210 GPa", 210e9, Dim::PRESSURE),
        ("7850 kg/m^3", 7850.0, Dim::DENSITY),
        ("12 kHz", 12e3, Dim::FREQUENCY),
        ("140 ms", 0.14, Dim::TIME),
        ("9.16e-4 kg m^2", 9.16e-4, Dim::INERTIA),
        ("1 g0", 9.80665, Dim::ACCELERATION),
        ("0.5 %", 0.005, Dim::NONE),
        ("14 N/(mm um)", 14.0 / (1e-3 * 1e-6), Dim::new(1, -1, -2, 0)),
        ("5000 N m/rad", 5000.0, Dim::TORSIONAL_STIFFNESS),
        ("3 N m s/rad", 3.0, Dim::TORSIONAL_DAMPING),
        ("2 min", 120.0, Dim::TIME),
    ];
    for &(text, si, dim) in cases {
        let (v, d) = parse_quantity(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(d, dim, "{text}");
        assert!(close(v, si), "{text}: {v} != {si}");
    }
}

#[test]
fn unknown_units_are_refused() {
    for text in ["1 kgg", "3 furlong", "2 mmm", "5 Xm"] {
        match parse_quantity(text) {
            Err(UnitError::UnknownUnit { .. }) => {}
            other => panic!("{text}: expected an unknown-unit error, got {other:?}"),
        }
    }
    assert!(matches!(
        parse_quantity("mm"),
        Err(UnitError::NoNumber { .. })
    ));
    assert!(matches!(
        parse_quantity("1 N/(mm"),
        Err(UnitError::Malformed { .. })
    ));
}

#[test]
fn dimensionally_wrong_units_are_refused() {
    // A length where a mass is meant; rpm where Hz is meant (the radian is
    // kept as a dimension so that the factor 2π cannot slip in); a force
    // where a torque is meant.
    for (text, want) in [
        ("1 mm", Dim::MASS),
        ("1500 rpm", Dim::FREQUENCY),
        ("145 N", Dim::TORQUE),
        ("4.5 deg", Dim::NONE),
    ] {
        match parse_as(text, want) {
            Err(UnitError::WrongDimension { expected, .. }) => {
                assert_eq!(expected, want.describe())
            }
            other => panic!("{text}: expected a dimension error, got {other:?}"),
        }
    }
}
