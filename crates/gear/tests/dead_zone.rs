//! Reference: the backlash dead zone of seed 001 §3.2 (h(x) = x − b,
//! 0, x + b; 2b the total backlash) and seed 000 eq. (4)-(5) (k = k34
//! outside the lash δ34, zero inside; force offset F* = 0.5 k δ sgn(x),
//! i.e. F = k x − 0.5 k δ sgn x). Units: m, N. Tolerances: exactly zero
//! inside the lash (no force may leak); 1e-12 relative where the law is a
//! product of exact inputs; continuity at the edges checked by the bound
//! |F| ≤ 2 k ε at penetration ε for ε → 0 at any closing speed, which
//! holds only if the damping vanishes at contact entry.

use clonk_gear::{ContactLaw, ContactMemory, ContactState, GearMesh, MeshInput, MeshOutput};

const K: f64 = 3.28e8; // N/m, mean k of the second set (tests/seed_sets.rs)
const LASH: f64 = 80.6e-6; // m, j_bt of the second set
const R: [f64; 2] = [0.0291, 0.0404]; // m, base radii of the second set

fn mesh(law: ContactLaw) -> GearMesh {
    GearMesh::lash_by_radii(R, K, LASH, law).unwrap()
}

fn eval(m: &GearMesh, x: f64, xd: f64, mem: &ContactMemory) -> MeshOutput {
    // Put the whole relative motion on the pinion: φ1 = x/R1, ω1 = ẋ/R1.
    let input = MeshInput {
        phi: [x / R[0], 0.0],
        omega: [xd / R[0], 0.0],
    };
    let mut out = MeshOutput::default();
    m.evaluate_into(&input, mem, &mut out);
    out
}

fn damped_law() -> ContactLaw {
    ContactLaw {
        restitution: 0.5,
        reference_impact_speed: 0.05,
        mesh_damping: 2000.0,
        damping_ramp: 2e-6,
    }
}

#[test]
fn zero_force_anywhere_inside_the_backlash() {
    // Seed 001 §3.2: h(x) = 0 for |x| < b, so F = k h = 0 at any speed
    // (seed 000 eq. 4: k = 0 inside the lash). Asserted exactly (== 0 N).
    let b = 0.5 * LASH;
    for law in [ContactLaw::default(), damped_law()] {
        let m = mesh(law);
        let mem = ContactMemory::default();
        for i in 0..=1000 {
            let x = -b + 2.0 * b * i as f64 / 1000.0;
            for xd in [-2.0, -0.01, 0.0, 0.01, 2.0] {
                let o = eval(&m, x * (1.0 - 1e-12), xd, &mem);
                assert_eq!(o.force, 0.0, "x = {x}, xd = {xd}");
                assert_eq!(o.torque, [0.0, 0.0]);
                assert_eq!(o.dtorque_dphi, [[0.0; 2]; 2]);
                assert_eq!(o.state, ContactState::Lash);
            }
        }
    }
}

#[test]
fn quasi_static_force_is_seed000_offset_form() {
    // ẋ = 0: F = k x − 0.5 k δ sgn x (seed 000 eq. 5) on both flanks.
    let m = mesh(damped_law());
    let mem = ContactMemory::default();
    for &x in &[41e-6, 45e-6, 60e-6, 1e-4, -41e-6, -60e-6, -1e-4] {
        let o = eval(&m, x, 0.0, &mem);
        let seed = K * x - 0.5 * K * LASH * x.signum();
        assert!(
            (o.force - seed).abs() <= 1e-12 * seed.abs().max(1.0),
            "x={x}: {} vs {seed}",
            o.force
        );
        assert_eq!(
            o.state,
            if x > 0.0 {
                ContactState::Drive
            } else {
                ContactState::Coast
            }
        );
        // T1 = −R1 F, T2 = R2 F.
        assert_eq!(o.torque, [-R[0] * o.force, R[1] * o.force]);
    }
}

#[test]
fn continuous_at_the_edges_at_any_closing_speed() {
    // Reference: the law's own bound (header) — both damping terms are
    // proportional to p or p², so F → 0 as p → 0 at any ṗ (N).
    let b = 0.5 * LASH;
    for law in [ContactLaw::default(), damped_law()] {
        let m = mesh(law);
        let mem = ContactMemory {
            impact_speed: 0.3,
            ..ContactMemory::default()
        };
        for &eps in &[1e-9, 1e-11, 1e-13] {
            for &speed in &[0.01, 0.3, 3.0] {
                let drive = eval(&m, b + eps, speed, &mem);
                let coast = eval(&m, -b - eps, -speed, &mem);
                // Bound: k ε (1 + χ ṗ/v_i) + c_m ṗ S(ε/p_d), S ≤ 3 (ε/p_d)².
                let bound = K * eps * (1.0 + m.hunt_crossley_factor * speed / 0.3)
                    + law.mesh_damping * speed * 3.0 * (eps / law.damping_ramp).powi(2);
                assert!(drive.force > 0.0 && drive.force <= bound * (1.0 + 1e-9));
                assert!(coast.force < 0.0 && -coast.force <= bound * (1.0 + 1e-9));
                // and the bound itself → 0 with ε: at ε = 1e-13 it is < 1 mN.
                if eps == 1e-13 {
                    assert!(bound < 1e-3, "bound {bound}");
                }
            }
        }
    }
}

#[test]
fn never_pulls() {
    // Reference: the law's clip [·]⁺ (ContactLaw docs: no adhesion). Exactly 0 N.
    // Fast separation: Hunt–Crossley's (1 + χ ṗ/v_i) goes negative, the
    // force is clipped to zero (no adhesion, ContactLaw docs).
    let b = 0.5 * LASH;
    let m = mesh(damped_law());
    let mem = ContactMemory {
        impact_speed: 0.05,
        ..ContactMemory::default()
    };
    let o = eval(&m, b + 1e-6, -1.0, &mem);
    assert_eq!(o.force, 0.0);
    assert_eq!(o.state, ContactState::Lash);
    let o = eval(&m, -b - 1e-6, 1.0, &mem);
    assert_eq!(o.force, 0.0);
}
