//! A spinning mesh: the solver's shaft angles wrap at ±π, and the mesh
//! must not see the wrap.
//!
//! Reference: geometry. A full turn of either shaft brings every tooth back
//! to where a tooth was, so (φ1 + 2π, φ2), (φ1, φ2 + 2π) and the one-pitch
//! advance (φ1 + 2π/z1, φ2 + 2π/z2) are the same mesh state as (φ1, φ2):
//! same deflection, force and torques. The seed-001 fourth set (23/35
//! teeth, contact-line stiffness) is used so that k(φ1) varies too.
//! Tolerance 1e-9 relative: x is recomputed from angles of magnitude up to
//! 2π·R ≈ 0.2 m, where the rounding of f64 is ~1e-17 m against a deflection
//! of micrometres.

use clonk_gear::canonical::seed001_fourth;
use clonk_gear::{
    ContactLaw, ContactMemory, GearMesh, HelixHand, IsoMeshOptions, MeshInput, MeshOutput,
    MeshStiffness, StiffnessVariation,
};
use std::f64::consts::TAU;

fn eval(m: &GearMesh, phi: [f64; 2], omega: [f64; 2]) -> MeshOutput {
    let mut o = MeshOutput::default();
    m.evaluate_into(&MeshInput { phi, omega }, &ContactMemory::default(), &mut o);
    o
}

#[test]
fn full_turns_and_tooth_pitches_leave_the_mesh_unchanged() {
    let s = MeshStiffness::compute(&seed001_fourth()).unwrap();
    let law = ContactLaw {
        restitution: 0.7,
        reference_impact_speed: 0.02,
        mesh_damping: 3000.0,
        damping_ramp: 4e-6,
    };
    let m = GearMesh::from_iso(
        &s,
        &IsoMeshOptions {
            variation: StiffnessVariation::ContactLines,
            roll_phase: 0.21,
            hand: HelixHand::Right,
            law,
        },
    )
    .unwrap();
    let [r1, r2] = m.radius;
    let pitch = m.base_pitch().expect("a toothed mesh has a base pitch");
    assert!(
        (pitch - TAU * r2 / 35.0).abs() < 1e-12 * pitch,
        "both gears share the base pitch"
    );
    // Drive flank, 5 µm past the lash; and the coast flank.
    for x in [m.half_backlash + 5e-6, -m.half_backlash - 3e-6] {
        let phi2 = 0.4;
        let phi1 = (x + r2 * phi2) / r1;
        let omega = [150.0, 150.0 * r1 / r2 + 1e-3];
        let base = eval(&m, [phi1, phi2], omega);
        assert!(base.force.abs() > 0.0);
        for phi in [
            [phi1 + TAU, phi2],
            [phi1 - TAU, phi2],
            [phi1, phi2 + TAU],
            [phi1 - TAU, phi2 - TAU],
            [phi1 + TAU / 23.0, phi2 + TAU / 35.0],
        ] {
            let o = eval(&m, phi, omega);
            let rel = (o.force - base.force).abs() / base.force.abs();
            assert!(
                rel < 1e-9,
                "phi {phi:?}: force {} vs {} ({rel:e})",
                o.force,
                base.force
            );
            assert!((o.x - base.x).abs() < 1e-12, "x {} vs {}", o.x, base.x);
            for g in 0..2 {
                assert!((o.torque[g] - base.torque[g]).abs() <= 1e-9 * base.torque[g].abs());
            }
        }
    }
}
