//! A gear pair on two revolute joints, loaded slowly (statics), transmits
//! torque in the ratio of its teeth.
//!
//! Reference: equilibrium of two gears in mesh. The mesh force F acts on
//! the line of action with lever arms equal to the base radii, so the
//! pinion carries T1 = R_b1 F and the wheel R_b2 F; the base radii are
//! z m_t cos α_t / 2, hence T2 / T1 = z2 / z1 exactly (35 / 23 for the
//! seed-001 fourth set). The wheel is held by a torsional spring k, so
//! k φ2 = T1 z2 / z1. Tolerance 1e-8 relative (the static Newton stops at
//! a residual of 1e-10 N m).

use clonk_gear::canonical::seed001_fourth;
use clonk_gear::{
    ContactLaw, GearMesh, GearPairElement, HelixHand, IsoMeshOptions, MeshStiffness,
    StiffnessVariation,
};
use clonk_mbd::assembly::static_equilibrium;
use clonk_mbd::force::{AppliedTorque, RotationalSpringDamper};
use clonk_mbd::law::Constant;
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{Dae, JointKind, RigidBody, System};

#[test]
fn torque_ratio_equals_the_tooth_ratio() {
    let iso = MeshStiffness::compute(&seed001_fourth()).unwrap();
    let mesh = GearMesh::from_iso(
        &iso,
        &IsoMeshOptions {
            variation: StiffnessVariation::ContactLines,
            roll_phase: 0.21,
            hand: HelixHand::Right,
            law: ContactLaw::default(),
        },
    )
    .unwrap();
    let [rb1, rb2] = mesh.radius;
    let b = mesh.half_backlash;
    let (t1, k_spring) = (120.0, 5.0e3);

    let mut sys = System::new(V3::zeros());
    let centre = [V3::zeros(), V3::new(0.075, 0.0, 0.0)];
    // The wheel runs the other way: its frame is turned half a turn about
    // x, so that both shaft angles are positive in their running sense.
    let frames = [
        Quat::identity(),
        Quat::from_axis_angle(&V3::x_axis(), std::f64::consts::PI),
    ];
    // Start in contact on the drive flank near the expected deflection.
    let phi2 = t1 * rb2 / rb1 / k_spring;
    let x0 = b + t1 / rb1 / iso.k_mean;
    let phi1 = (x0 + rb2 * phi2) / rb1;
    let mut m = Vec::new();
    for (g, (mass, j, phi)) in [(1.2, 6e-4, phi1), (2.5, 3e-3, phi2)]
        .into_iter()
        .enumerate()
    {
        let turn = frames[g] * Quat::from_axis_angle(&V3::z_axis(), phi);
        let body = sys
            .add_body(RigidBody::new(format!("gear{g}"), mass, [j, j, j]).at(centre[g], turn))
            .unwrap();
        let reference = sys.ground_marker(centre[g], frames[g]);
        // The body marker turns with the body: it starts φ ahead of the
        // reference, in contact on the drive flank.
        let on_body = sys
            .body_marker(body, V3::zeros(), Quat::identity())
            .unwrap();
        sys.add_joint(
            &format!("bearing{g}"),
            JointKind::Revolute,
            reference,
            on_body,
        )
        .unwrap();
        m.push((reference, on_body));
    }
    let el = GearPairElement::new("fourth", m[0].0, m[0].1, m[1].0, m[1].1, mesh);
    sys.add_force(Box::new(el)).unwrap();
    sys.add_force(Box::new(AppliedTorque::new(
        "drive",
        m[0].1,
        V3::z(),
        Box::new(Constant { value: t1 }),
    )))
    .unwrap();
    sys.add_force(Box::new(RotationalSpringDamper::new(
        "wheel_hold",
        m[1].0,
        m[1].1,
        k_spring,
        0.0,
    )))
    .unwrap();

    let (mut q, _) = sys.initial_state();
    let mut lambda = vec![0.0; sys.sizes().n_c];
    static_equilibrium(&sys, 0.0, &mut q, &mut lambda, 1e-10, 50).unwrap();

    let s = sys.marker_state(m[1].1, &q, &vec![0.0; sys.sizes().n_v]);
    let r = sys.marker_state(m[1].0, &q, &vec![0.0; sys.sizes().n_v]);
    let (xb, xr, yr) = (s.pose.axis(0), r.pose.axis(0), r.pose.axis(1));
    let phi_wheel = xb.dot(&yr).atan2(xb.dot(&xr));
    let t2 = k_spring * phi_wheel;
    let ratio = t2 / t1;
    let want = 35.0 / 23.0;
    assert!(
        ((ratio - want) / want).abs() < 1e-8,
        "T2/T1 = {ratio}, z2/z1 = {want}"
    );
}
