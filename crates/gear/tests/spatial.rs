//! Reference: statics of a helical gear pair (e.g. ISO 21771 / textbook gear
//! forces): tangential force F_t = T1 / r_w1, radial F_r = F_t tan α_wt,
//! axial F_a = F_t tan β_w with tan β_w = tan β · d_w / d; action equals
//! reaction; the moments about the gear axes are the kernel's torques
//! −R1 F and +R2 F with R the base radii; a right-hand driving pinion is
//! pushed along +axis (screw into a nut). Units: N, N·m. These identities
//! are exact; tolerance 1e-12 relative (rounding).

mod common;
use clonk_gear::canonical::seed001_second;
use clonk_gear::{
    ContactLaw, ContactMemory, GearMesh, HelixHand, IsoMeshOptions, MeshInput, MeshOutput,
    MeshStiffness, MeshWrench, ParallelHelicalPair, SpatialMesh, StiffnessVariation,
};
use clonk_mbd::rotation::V3;
use common::assert_rel;

#[test]
fn helical_forces_follow_gear_statics() {
    // Textbook helical gear forces F_t, F_r = F_t tan α_wt, F_a = F_t tan β_w
    // (file header), seed-001 second set, both hands and flanks; 1e-12.
    let g = seed001_second();
    let s = MeshStiffness::compute(&g).unwrap();
    // A tilted frame, to exercise the general geometry.
    let axis = V3::new(0.0, 0.6, 0.8);
    let toward = V3::new(1.0, 0.3, 0.0);
    let rw = [0.5 * s.working_diameter[0], 0.5 * s.working_diameter[1]];
    for hand in [HelixHand::Right, HelixHand::Left] {
        let sm = SpatialMesh::parallel_helical(&ParallelHelicalPair {
            pinion_centre: V3::new(0.1, -0.2, 0.3),
            axis,
            toward_wheel: toward,
            working_radius: rw,
            alpha_wt: s.alpha_wt,
            beta_b: s.beta_b,
            hand,
        });
        for force in [1500.0, -700.0] {
            let mut w = MeshWrench::default();
            sm.wrench_into(force, &mut w);
            // Action = reaction.
            for k in 0..3 {
                assert!((w.force[0][k] + w.force[1][k]).abs() < 1e-12 * force.abs());
            }
            // Axial, radial, tangential components on the wheel.
            let a = sm.axis[0];
            let ec = (sm.centre[1] - sm.centre[0]).normalize();
            let f2 = w.force[1];
            // t = a × e_c
            let ft = f2.dot(&a.cross(&ec));
            let fr = f2.dot(&ec);
            let fa = f2.dot(&a);
            // Textbook: F_t = T1 / r_w1 with T1 = r_b1 F.
            let t1 = s.base_radius()[0] * force;
            assert_rel("F_t", ft, t1 / rw[0], 1e-12);
            // Radial: always separating (+e_c on the wheel), |F_t| tan α_wt.
            assert_rel("F_r", fr, ft.abs() * s.alpha_wt.tan(), 1e-12);
            // Axial on the wheel: tan β_w = tan β d_w1/d1, pinion pushed +a
            // when a right-hand pinion drives (force > 0).
            let tan_bw = g.helix_angle.tan() * s.working_diameter[0] / s.reference_diameter[0];
            let sign = match hand {
                HelixHand::Right => -1.0,
                HelixHand::Left => 1.0,
            };
            assert_rel("F_a", fa, sign * ft * tan_bw, 1e-12);
            // Moments about the axes are the kernel torques.
            assert_rel(
                "T1",
                w.moment[0].dot(&sm.axis[0]),
                -s.base_radius()[0] * force,
                1e-12,
            );
            assert_rel(
                "T2",
                w.moment[1].dot(&sm.axis[1]),
                s.base_radius()[1] * force,
                1e-12,
            );
            // Bearings carry the force and the tilting moment, not the torque.
            assert!(w.bearing_moment[0].dot(&sm.axis[0]).abs() < 1e-12 * t1.abs());
            assert!(w.bearing_moment[1].dot(&sm.axis[1]).abs() < 1e-12 * t1.abs());
            // Tilting moment of the axial force at the pitch radius: |F_a| r_w.
            let tilt = w.bearing_moment[0].dot(&w.bearing_moment[0]).sqrt();
            assert_rel("pinion tilt", tilt, fa.abs() * rw[0], 1e-12);
        }
    }
}

#[test]
fn kernel_bearing_forces_match_its_torques() {
    // The kernel's mesh-local wrench must carry the same F as its torques.
    let s = MeshStiffness::compute(&seed001_second()).unwrap();
    let m = GearMesh::from_iso(
        &s,
        &IsoMeshOptions {
            variation: StiffnessVariation::Mean,
            roll_phase: 0.0,
            hand: HelixHand::Right,
            law: ContactLaw::default(),
        },
    )
    .unwrap();
    let [r1, r2] = m.radius;
    let x = m.half_backlash + 10e-6;
    let mut o = MeshOutput::default();
    m.evaluate_into(
        &MeshInput {
            phi: [x / r1, 0.0],
            omega: [0.0; 2],
        },
        &ContactMemory::default(),
        &mut o,
    );
    // 10 µm at k̄ = c_γα b (quasi-static).
    assert_rel("F", o.force, s.k_mean * 10e-6, 1e-9);
    assert_rel(
        "T1 spatial",
        o.wrench.moment[0].dot(&m.spatial.axis[0]),
        o.torque[0],
        1e-12,
    );
    assert_rel(
        "T2 spatial",
        o.wrench.moment[1].dot(&m.spatial.axis[1]),
        o.torque[1],
        1e-12,
    );
    let _ = r2;
    // Bearing force on the pinion: |F_bn| = F / cos β_b in magnitude
    // (transverse F plus axial F tan β_b).
    let fb = o.wrench.bearing_force[0]
        .dot(&o.wrench.bearing_force[0])
        .sqrt();
    assert_rel("|F_bn|", fb, o.force / s.beta_b.cos(), 1e-12);
}
