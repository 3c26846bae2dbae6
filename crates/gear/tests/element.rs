//! The mesh and mesh-friction force elements against central differences.
//!
//! Reference: `clonk_mbd::force::fd_wrench_jacobian` (central differences
//! of the element's own wrenches, step 1e-7); the closed-form Jacobian must
//! agree to 1e-5 relative to the largest entry (the FD truncation and
//! round-off of a step 1e-7 on O(1) states is ~1e-7 relative).
//! Also: seed 000 eq. 4-5 — the torque on the pinion is −r3 k (x − δ/2)
//! for x > δ/2 and zero inside the lash.

use clonk_gear::{ContactLaw, GearMesh, GearPairElement, GearSide, MeshFriction};
use clonk_mbd::force::{fd_wrench_jacobian, ForceElement};
use clonk_mbd::marker::{MarkerId, MarkerState, Pose};
use clonk_mbd::rotation::{Quat, V3};

fn state(p: [f64; 3], axis: V3, angle: f64, w: V3) -> MarkerState {
    MarkerState {
        pose: Pose::new(V3::from(p), Quat::from_scaled_axis(axis * angle)),
        vel: V3::zeros(),
        omega: w,
    }
}

fn mesh() -> GearMesh {
    let law = ContactLaw {
        restitution: 1.0,
        mesh_damping: 300.0,
        damping_ramp: 1e-5,
        ..ContactLaw::default()
    };
    GearMesh::lash_by_radii([0.02, 0.075], 2e8, 1e-3, law).unwrap()
}

fn states(theta_p: f64, theta_w: f64) -> Vec<MarkerState> {
    let z = V3::z();
    // References slightly tilted so that the axis-rotation terms matter.
    let tilt = Quat::from_scaled_axis(V3::new(0.01, -0.02, 0.0));
    let mut r0 = state([0.0, 0.0, 0.0], z, 0.0, V3::new(0.0, 0.0, 0.3));
    r0.pose.r = tilt.to_rotation_matrix().into_inner();
    let mut b0 = state([0.0, 0.0, 0.0], z, theta_p, V3::new(0.01, 0.0, 1.2));
    b0.pose.r = tilt.to_rotation_matrix().into_inner() * b0.pose.r;
    let r1 = state([0.1, 0.0, 0.0], z, 0.0, V3::zeros());
    let b1 = state([0.1, 0.0, 0.0], z, theta_w, V3::new(0.0, 0.02, -0.4));
    vec![r0, b0, r1, b1]
}

fn compare(el: &dyn ForceElement, s: &[MarkerState]) {
    let n = 24;
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n * n];
    for (ck, cc) in [(1.0, 0.0), (0.0, 1.0), (1.0, 0.5)] {
        el.jacobian(0.0, s, ck, cc, &mut a);
        fd_wrench_jacobian(el, 0.0, s, ck, cc, &mut b);
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0);
        let err = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(err <= 1e-5 * scale, "jacobian error {err:e} of {scale:e}");
    }
}

#[test]
fn mesh_jacobian_matches_central_differences() {
    let m = [MarkerId(0), MarkerId(1), MarkerId(2), MarkerId(3)];
    let el = GearPairElement::new("mesh", m[0], m[1], m[2], m[3], mesh());
    // x = 0.02·0.2 − 0.075·0.04 = 1e-3 > δ/2: drive flank in contact.
    compare(&el, &states(0.2, 0.04));
    // Coast flank.
    compare(&el, &states(-0.2, -0.04));
}

#[test]
fn mesh_torque_is_seed000_eq4_5() {
    let m = [MarkerId(0), MarkerId(1), MarkerId(2), MarkerId(3)];
    let el = GearPairElement::new("mesh", m[0], m[1], m[2], m[3], mesh());
    let mut s = states(0.2, 0.04);
    for st in &mut s {
        st.omega = V3::zeros();
        st.pose.r = clonk_mbd::rotation::M3::identity();
    }
    s[1].pose.r = Quat::from_scaled_axis(V3::z() * 0.2)
        .to_rotation_matrix()
        .into_inner();
    s[3].pose.r = Quat::from_scaled_axis(V3::z() * 0.04)
        .to_rotation_matrix()
        .into_inner();
    let mut w = [clonk_mbd::Wrench::default(); 4];
    el.wrenches(0.0, &s, &mut w);
    let x: f64 = 0.02 * 0.2 - 0.075 * 0.04;
    let f = 2e8 * (x - 0.5e-3);
    assert!((w[1].torque.z - (-0.02 * f)).abs() < 1e-9 * f);
    assert!((w[3].torque.z - 0.075 * f).abs() < 1e-9 * f);
    // Inside the lash: x = 0.02·0.01 < δ/2, no torque at all.
    s[1].pose.r = Quat::from_scaled_axis(V3::z() * 0.01)
        .to_rotation_matrix()
        .into_inner();
    s[3].pose.r = clonk_mbd::rotation::M3::identity();
    el.wrenches(0.0, &s, &mut w);
    assert_eq!(w[1].torque.norm(), 0.0);
}

#[test]
fn friction_jacobian_matches_central_differences() {
    let m = [MarkerId(0), MarkerId(1), MarkerId(2), MarkerId(3)];
    let el = MeshFriction::new("fd_friction", m, mesh(), GearSide::Wheel, 0.1, 0.5);
    compare(&el, &states(0.2, 0.04));
}
