//! Finite-difference check of the closed-form constraint Jacobians of every
//! joint kind, the prescribed-rotation driver and the coupler.
//!
//! Reference: central differences of Φ along each tangent direction of the
//! Lie-group configuration (`clonk_mbd::fdcheck`, the one shared checker),
//! at a deliberately *unassembled* configuration (marker origins 0.1–0.3 m
//! apart, axes misaligned) so that every term of the gradients, including
//! the lever arms and the `a × d` terms, is exercised. Units: Φ in m or
//! dimensionless, Jacobian in m/m, m/rad, 1/rad. Tolerance: step h = 1e-6
//! gives truncation error O(h²) ≈ 1e-12 and round-off O(ε/h) ≈ 1e-10
//! relative; 1e-7 relative to the largest entry leaves three decades of
//! margin and fails for any wrong sign or missing term (those give O(1)).

use clonk_mbd::fdcheck::{check_constraint_jacobian, check_constraint_rate};
use clonk_mbd::law::Linear;
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{JointKind, MarkerId, PrescribedRotation, RigidBody, System};

fn two_bodies() -> (System, [MarkerId; 4]) {
    let mut sys = System::new(V3::new(0.0, 0.0, -9.81));
    let b1 = sys
        .add_body(RigidBody::new("b1", 1.2, [0.01, 0.02, 0.03]).at(
            V3::new(0.1, -0.2, 0.05),
            Quat::from_euler_angles(0.3, -0.2, 0.7),
        ))
        .unwrap();
    let b2 = sys
        .add_body(RigidBody::new("b2", 0.7, [0.02, 0.015, 0.01]).at(
            V3::new(0.35, 0.1, -0.1),
            Quat::from_euler_angles(-0.5, 0.4, 1.9),
        ))
        .unwrap();
    let m1 = sys
        .body_marker(
            b1,
            V3::new(0.05, 0.1, -0.02),
            Quat::from_euler_angles(0.1, 0.2, 0.3),
        )
        .unwrap();
    let m2 = sys
        .body_marker(
            b2,
            V3::new(-0.03, 0.02, 0.12),
            Quat::from_euler_angles(-0.3, 0.05, 0.6),
        )
        .unwrap();
    let g = sys.ground_marker(
        V3::new(0.2, 0.0, 0.1),
        Quat::from_euler_angles(0.2, 0.0, -0.4),
    );
    let m3 = sys
        .body_marker(
            b2,
            V3::new(0.02, -0.04, 0.0),
            Quat::from_euler_angles(0.0, 0.3, 0.0),
        )
        .unwrap();
    (sys, [m1, m2, g, m3])
}

const KINDS: [JointKind; 7] = [
    JointKind::Fixed,
    JointKind::Revolute,
    JointKind::Translational,
    JointKind::Cylindrical,
    JointKind::Spherical,
    JointKind::Universal,
    JointKind::Planar,
];

#[test]
fn every_joint_kind_matches_finite_differences() {
    for kind in KINDS {
        for ground in [false, true] {
            let (mut sys, m) = two_bodies();
            let (i, j) = if ground { (m[2], m[1]) } else { (m[0], m[1]) };
            sys.add_joint("j", kind, i, j).unwrap();
            let (q, _) = sys.initial_state();
            let rep = check_constraint_jacobian(&sys, 0.0, &q, 1e-6).unwrap();
            eprintln!("{kind:?} (ground {ground}): rel err {:.2e}", rep.relative());
            assert!(rep.max_entry > 1e-3, "{kind:?}: empty Jacobian");
            assert!(rep.relative() < 1e-7, "{kind:?} ground {ground}: {rep:?}");
        }
    }
}

#[test]
fn driver_and_coupler_match_finite_differences() {
    let (mut sys, m) = two_bodies();
    sys.add_constraint(Box::new(PrescribedRotation::new(
        "drive",
        m[0],
        m[1],
        Box::new(Linear {
            offset: 0.4,
            slope: 12.0,
        }),
    )))
    .unwrap();
    sys.add_coupler("coupler", [m[2], m[0]], [m[0], m[3]], 2.5)
        .unwrap();
    let (q, _) = sys.initial_state();
    let t = 0.07;
    let rep = check_constraint_jacobian(&sys, t, &q, 1e-6).unwrap();
    eprintln!("driver + coupler Φ_q: rel err {:.2e}", rep.relative());
    assert!(rep.relative() < 1e-7, "{rep:?}");
    // Φ_t of the driver against a central difference in time (h = 1e-6 s).
    let rate = check_constraint_rate(&sys, t, &q, 1e-6);
    eprintln!("driver Φ_t: rel err {:.2e}", rate.relative());
    assert!(rate.max_entry > 1.0 && rate.relative() < 1e-7, "{rate:?}");
}
