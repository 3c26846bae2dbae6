//! Reference: central finite differences of the kernel's own torques
//! (T1, T2) with respect to φ1, φ2, ω1, ω2, at states on both flanks, with
//! the contact-line stiffness of the seed-001 fourth set (so dk/dφ1 ≠ 0),
//! the Hunt–Crossley term and the mesh-damping ramp active. Step 1e-9 rad
//! in angle (x moves 3e-11 m against penetrations ≥ 1 µm) and 1e-6 rad/s in
//! speed; the force is a polynomial of degree ≤ 4 in the inputs between
//! kinks, so the truncation error h²f‴/6 is below 1e-9 of the entry and
//! rounding (1e-16·|T|/h ≈ 1e-7 of the entry) dominates; tolerance 1e-5 of
//! the largest entry of the block. States are placed away from the kinks
//! of L(u) and of the damping ramp (checked).

mod common;
use clonk_gear::canonical::seed001_fourth;
use clonk_gear::{
    ContactLaw, ContactMemory, ContactState, GearMesh, HelixHand, IsoMeshOptions, MeshInput,
    MeshOutput, MeshStiffness, StiffnessVariation,
};
use common::central_difference;

fn mesh() -> GearMesh {
    let s = MeshStiffness::compute(&seed001_fourth()).unwrap();
    let law = ContactLaw {
        restitution: 0.7,
        reference_impact_speed: 0.02,
        mesh_damping: 3000.0,
        damping_ramp: 4e-6,
    };
    GearMesh::from_iso(
        &s,
        &IsoMeshOptions {
            variation: StiffnessVariation::ContactLines,
            roll_phase: 0.21,
            hand: HelixHand::Right,
            law,
        },
    )
    .unwrap()
}

fn eval(m: &GearMesh, inp: &MeshInput, mem: &ContactMemory) -> MeshOutput {
    let mut o = MeshOutput::default();
    m.evaluate_into(inp, mem, &mut o);
    o
}

fn distance_to_kink(m: &GearMesh, phi1: f64) -> f64 {
    let clonk_gear::MeshStiffnessModel::Curve(c) = m.stiffness else {
        unreachable!("from_iso builds a curve")
    };
    let fr = |v: f64| v - v.floor();
    let u = fr(c.phase_at(phi1));
    let l = c.lines;
    [
        0.0,
        1.0,
        fr(l.eps_alpha),
        fr(l.eps_beta),
        fr(l.eps_alpha + l.eps_beta),
    ]
    .iter()
    .map(|k| (u - k).abs())
    .fold(f64::INFINITY, f64::min)
}

#[test]
fn jacobians_match_central_differences() {
    // Central differences of the kernel torques, 1e-5 of the block (header).
    let m = mesh();
    let mem = ContactMemory {
        impact_speed: 0.15,
        ..ContactMemory::default()
    };
    let [r1, r2] = m.radius;
    let b = m.half_backlash;
    let mut checked = 0;
    let mut varying = 0;
    // (pinion angle, penetration, penetration rate, flank sign)
    for &(phi1, pen, pen_rate, side) in &[
        // u = 0.38, 0.05, 0.40, 0.70, 0.07 with u0 = 0.21: L(u) rises on
        // (0, 0.097), falls on (0.333, 0.430), is flat elsewhere.
        (0.0464, 3e-6, 0.05, 1.0),   // inside the damping ramp, closing
        (0.2295, 12e-6, -0.02, 1.0), // full damping, opening
        (0.0519, 2.5e-6, -0.01, -1.0),
        (0.1339, 20e-6, 0.1, -1.0),
        (0.2350, 8e-6, 0.0, 1.0),
    ] {
        assert!(
            distance_to_kink(&m, phi1) > 1e-6,
            "phi1 {phi1} too near a kink of L(u)"
        );
        assert!((pen - m.law.damping_ramp).abs() > 1e-7);
        let x = side * (b + pen);
        let phi2 = (r1 * phi1 - x) / r2;
        let omega1 = 150.0;
        let omega2 = (r1 * omega1 - side * pen_rate) / r2;
        let base = MeshInput {
            phi: [phi1, phi2],
            omega: [omega1, omega2],
        };
        let o = eval(&m, &base, &mem);
        assert_ne!(o.state, ContactState::Lash);
        for j in 0..2 {
            let fd_phi = central_difference(
                |v| {
                    let mut i = base;
                    i.phi[j] = v;
                    eval(&m, &i, &mem).torque
                },
                base.phi[j],
                1e-9,
            );
            let fd_omega = central_difference(
                |v| {
                    let mut i = base;
                    i.omega[j] = v;
                    eval(&m, &i, &mem).torque
                },
                base.omega[j],
                1e-6,
            );
            let scale_phi = o
                .dtorque_dphi
                .iter()
                .flatten()
                .fold(0.0_f64, |a, v| a.max(v.abs()));
            let scale_omega = o
                .dtorque_domega
                .iter()
                .flatten()
                .fold(0.0_f64, |a, v| a.max(v.abs()));
            for i in 0..2 {
                let (a, f) = (o.dtorque_dphi[i][j], fd_phi[i]);
                assert!(
                    (a - f).abs() <= 1e-5 * scale_phi,
                    "dT{i}/dphi{j} at phi1={phi1}: {a} vs FD {f}"
                );
                let (a, f) = (o.dtorque_domega[i][j], fd_omega[i]);
                assert!(
                    (a - f).abs() <= 1e-5 * scale_omega,
                    "dT{i}/domega{j} at phi1={phi1}: {a} vs FD {f}"
                );
                checked += 2;
            }
        }
        // Count states where the stiffness-variation term dk/dφ1 enters.
        if m.stiffness.stiffness(phi1).1 != 0.0 {
            varying += 1;
        }
    }
    assert_eq!(checked, 40);
    assert!(varying >= 3, "only {varying} states exercise dk/dphi1");
}

#[test]
fn line_force_partials_match_central_differences() {
    // Central differences of GearMesh::line_force (the 3-D entry point)
    // in x (step 1e-11 m against penetrations ≥ 2.5 µm), ẋ (1e-6 m/s) and
    // θ1 (1e-9 rad), at the same states as above; tolerance 1e-5 relative
    // to |∂F| plus 1000 × the rounding estimate ε·|F|/h of the difference
    // (so a zero partial, e.g. ∂F/∂θ1 where L is flat, is checked too).
    let m = mesh();
    let mem = ContactMemory {
        impact_speed: 0.15,
        ..ContactMemory::default()
    };
    let b = m.half_backlash;
    for &(phi1, pen, pen_rate, side) in &[
        (0.0464, 3e-6, 0.05, 1.0),
        (0.2295, 12e-6, -0.02, 1.0),
        (0.0519, 2.5e-6, -0.01, -1.0),
        (0.1339, 20e-6, 0.1, -1.0),
    ] {
        let x = side * (b + pen);
        let xd = side * pen_rate;
        let lf = m.line_force(x, xd, phi1, &mem);
        let f = |x: f64, xd: f64, t: f64| [m.line_force(x, xd, t, &mem).force];
        let fx = central_difference(|v| f(v, xd, phi1), x, 1e-11)[0];
        let fxd = central_difference(|v| f(x, v, phi1), xd, 1e-6)[0];
        let ft = central_difference(|v| f(x, xd, v), phi1, 1e-9)[0];
        for (name, a, d, h) in [
            ("dF/dx", lf.dforce_dx, fx, 1e-11),
            ("dF/dxdot", lf.dforce_dx_rate, fxd, 1e-6),
            ("dF/dphi1", lf.dforce_dphi1, ft, 1e-9),
        ] {
            let tol = 1e-5 * a.abs() + 1e3 * f64::EPSILON * lf.force.abs() / h;
            assert!((a - d).abs() <= tol, "{name} at phi1={phi1}: {a} vs FD {d}");
        }
    }
}
