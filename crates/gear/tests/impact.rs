//! Reference: a linear contact between two free inertias meeting at closing
//! speed v0 (m_eff ẍ = −F): undamped (e = 1) it lasts exactly
//! π·sqrt(m_eff/k) and returns −v0 (half a period of the linear
//! oscillator). With the Hunt–Crossley term the rebound speed must be
//! e·v0 (the definition of the coefficient of restitution; energy
//! dissipated (1 − e²)·½ m_eff v0²). The dimensionless contact time of the
//! calibrated linear Hunt–Crossley law exceeds π by 0.47 % at e = 0.8 and
//! 4.6 % at e = 0.5 (a second-order effect of χ, from a separate
//! RK4 integration of y″ + y(1 + χ y′) = 0), hence the duration tolerances.
//! Data: k = 3.28e8 N/m (mean k = c_γα b of the second set,
//! tests/seed_sets.rs), radii
//! of the second set (29.1, 40.4 mm), J = 0.08 kg·m² each: M_i = J_i/R_i²
//! = 94.47, 49.01 kg, m_eff = 32.27 kg, T_c = π·sqrt(m_eff/k) = 0.985 ms,
//! at the short end of the 1-5 ms impacts of Gnanakumarr et al. 2005
//! (seed 001, Table 4).
//!
//! Integration: classical RK4 with a fixed step of T_c/4000. The force is
//! C⁰ at contact entry and exit (that is what the law guarantees) and
//! smooth in between, so RK4 loses its order only in the two steps that
//! straddle an edge, where the local error is O(k h² · v0 h) — with 4000
//! steps per contact the energy error is ~1e-7, far below the 2 %
//! tolerance on e. Momentum J1ω1/R1 + J2ω2/R2 is conserved exactly by the
//! torque pair (T1 = −R1 F, T2 = R2 F), which RK4 keeps to rounding.

use clonk_gear::{
    ContactLaw, ContactMemory, ContactState, GearMesh, IsoMeshOptions, MeshInput, MeshOutput,
};

const K: f64 = 3.28e8;
const R: [f64; 2] = [0.0291, 0.0404];
const J: [f64; 2] = [0.08, 0.08];
const LASH: f64 = 80.6e-6;

struct Impact {
    restitution: f64,
    duration: f64,
    contact_time_scale: f64,
    momentum_drift: f64,
    energy_ratio: f64,
    /// Energy lost over ½ m_eff v0² (1 − e_measured²): 1 if the loss is
    /// exactly that of the relative motion.
    loss_ratio: f64,
    /// Peak |F| recorded by ContactMemory over v0 sqrt(k m_eff).
    peak_ratio: f64,
    impacts: u64,
}

fn law(e: f64) -> ContactLaw {
    ContactLaw {
        restitution: e,
        reference_impact_speed: 1e-3,
        mesh_damping: 0.0,
        damping_ramp: 1e-6,
    }
}

fn impact(e: f64, v0: f64) -> Impact {
    let m = GearMesh::lash_by_radii(R, K, LASH, law(e)).unwrap();
    impact_with(&m, K, v0, 0.0)
}

/// Two free inertias J on mesh `m` (mean stiffness `k`), the wheel turning
/// at `omega2` and the pinion faster so that they close at v0, starting in
/// the middle of the lash.
fn impact_with(m: &GearMesh, k: f64, v0: f64, omega2: f64) -> Impact {
    let [r1, r2] = m.radius;
    let meff = m.effective_mass(J);
    let tc = std::f64::consts::PI * (meff / k).sqrt();
    let h = tc / 4000.0;
    let mut y = [0.0, 0.0, (v0 + r2 * omega2) / r1, omega2]; // φ1, φ2, ω1, ω2
    let mut mem = ContactMemory::default();
    let mut out = MeshOutput::default();
    let rhs = |s: &[f64; 4], mem: &ContactMemory, out: &mut MeshOutput| -> [f64; 4] {
        m.evaluate_into(
            &MeshInput {
                phi: [s[0], s[1]],
                omega: [s[2], s[3]],
            },
            mem,
            out,
        );
        [s[2], s[3], out.torque[0] / J[0], out.torque[1] / J[1]]
    };
    let momentum = |s: &[f64; 4]| J[0] * s[2] / r1 + J[1] * s[3] / r2;
    let p0 = momentum(&y);
    let energy = |s: &[f64; 4]| 0.5 * (J[0] * s[2] * s[2] + J[1] * s[3] * s[3]);
    let e0 = energy(&y);
    let (mut t, mut t_in, mut t_out) = (0.0, f64::NAN, f64::NAN);
    // Free flight over b = LASH/2 takes (LASH/2)/v0; the contact ends well within 4 T_c.
    let t_end = 0.5 * LASH / v0 + 4.0 * tc;
    let mut drift: f64 = 0.0;
    while t < t_end {
        let add = |a: &[f64; 4], k: &[f64; 4], s: f64| {
            [
                a[0] + s * k[0],
                a[1] + s * k[1],
                a[2] + s * k[2],
                a[3] + s * k[3],
            ]
        };
        let k1 = rhs(&y, &mem, &mut out);
        let k2 = rhs(&add(&y, &k1, 0.5 * h), &mem, &mut out);
        let k3 = rhs(&add(&y, &k2, 0.5 * h), &mem, &mut out);
        let k4 = rhs(&add(&y, &k3, h), &mem, &mut out);
        for i in 0..4 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
        rhs(&y, &mem, &mut out);
        let was = mem.state;
        mem.observe(&out);
        if was == ContactState::Lash && mem.state != ContactState::Lash && t_in.is_nan() {
            t_in = t;
        }
        if was != ContactState::Lash && mem.state == ContactState::Lash && t_out.is_nan() {
            t_out = t;
        }
        drift = drift.max((momentum(&y) - p0).abs() / p0.abs());
        if !t_out.is_nan() {
            // Free flight from here on (the rebound would cross the lash
            // and strike the coast flank, a second impact not studied here).
            break;
        }
    }
    // After the impact: relative speed ẋ = R1 ω1 − R2 ω2.
    let xd = r1 * y[2] - r2 * y[3];
    Impact {
        restitution: -xd / v0,
        duration: t_out - t_in,
        contact_time_scale: tc,
        momentum_drift: drift,
        energy_ratio: energy(&y) / e0,
        loss_ratio: (e0 - energy(&y)) / (0.5 * meff * v0 * v0 * (1.0 - (xd / v0).powi(2))),
        peak_ratio: mem.peak_force / (v0 * (k * meff).sqrt()),
        impacts: mem.impacts,
    }
}

#[test]
fn elastic_impact_lasts_half_a_linear_period() {
    // Linear oscillator, half period π·sqrt(m_eff/k), rebound −v0, peak
    // force v0·sqrt(k m_eff) (file header), e = 1.
    let r = impact(1.0, 0.2);
    assert_eq!(r.impacts, 1);
    // e = 1: rebound −v0 to the integration error (1e-6).
    assert!((r.restitution - 1.0).abs() < 1e-6, "e = {}", r.restitution);
    // Duration from state transitions at step resolution: ± 2 steps of
    // T_c/4000, i.e. 5e-4 relative.
    let ratio = r.duration / r.contact_time_scale;
    assert!((ratio - 1.0).abs() < 5e-4, "T/T_c = {ratio}");
    assert!(
        r.momentum_drift < 1e-12,
        "momentum drift {}",
        r.momentum_drift
    );
    // Two free inertias, e = 1: kinetic energy back to its start.
    assert!((r.energy_ratio - 1.0).abs() < 1e-6);
    // Peak force of the undamped linear contact k·δ_max = v0 sqrt(k m_eff);
    // sampled at accepted steps (T_c/4000 apart): 1 − cos(π/4000) < 1e-6.
    assert!(
        (r.peak_ratio - 1.0).abs() < 1e-5,
        "peak ratio {}",
        r.peak_ratio
    );
}

#[test]
fn rebound_has_the_set_restitution() {
    // Definition of e (rebound e·v0) within 2 % (the brief's tolerance;
    // measured 1e-5), duration within the Hunt–Crossley lengthening of the
    // header (0.47 % at e = 0.8, 4.6 % at e = 0.5), loss ½ m_eff v0² (1 − e²).
    for (e, v0, dur_tol) in [
        (0.8, 0.2, 0.01),
        (0.8, 1.5, 0.01),
        (0.5, 0.3, 0.06),
        (0.95, 0.05, 0.005),
    ] {
        let r = impact(e, v0);
        assert_eq!(r.impacts, 1);
        assert!(
            (r.restitution - e).abs() <= 0.02 * e,
            "e set {e}, measured {} at v0 = {v0}",
            r.restitution
        );
        let ratio = r.duration / r.contact_time_scale;
        assert!((ratio - 1.0).abs() <= dur_tol, "e {e}: T/T_c = {ratio}");
        assert!(
            (r.contact_time_scale - 0.985e-3).abs() < 0.5e-6,
            "T_c {}",
            r.contact_time_scale
        );
        assert!(r.momentum_drift < 1e-12);
        // Dissipated energy: KE = P²/2(M1+M2) + ½ m_eff ẋ² (two-body split
        // with M_i = J_i/R_i²), P conserved, so the loss is exactly
        // ½ m_eff v0² (1 − e²): checked to the integration error 1e-5.
        assert!(
            (r.loss_ratio - 1.0).abs() < 1e-5,
            "loss ratio {}",
            r.loss_ratio
        );
        assert!(r.energy_ratio < 1.0);
        eprintln!(
            "e = {e}, v0 = {v0}: measured e = {:.5}, T/T_c = {ratio:.5}",
            r.restitution
        );
    }
}

#[test]
fn rebound_with_contact_line_stiffness_at_speed() {
    // The fourth set with k(θ1) from its contact lines (L varies −2.2 %
    // … +4.4 % about L̄) while the gears turn at 2000 min⁻¹ of the wheel
    // (mesh period 1.3 ms against a 1.1 ms contact): χ is calibrated for
    // constant k, so the rebound is only approximately e. The stiffness
    // change during the impact, a few percent, alters the stored energy by
    // about as much; bound: within 3 % of e (measured: 0.8135, 0.7920,
    // 0.5938, i.e. ≤ 1.7 %). Duration within 4 % of π·sqrt(m_eff/k̄): the
    // Hunt–Crossley lengthening (≤ 2.5 % at e = 0.6, see the header) plus
    // the stiffness offset from k̄ at the contact phase. Reference as
    // above: the definition of e and the linear contact time.
    use clonk_gear::canonical::seed001_fourth;
    use clonk_gear::{HelixHand, MeshStiffness, StiffnessVariation};
    let s = MeshStiffness::compute(&seed001_fourth()).unwrap();
    let omega2 = 2000.0 * std::f64::consts::TAU / 60.0;
    for (e, phase) in [(0.8, 0.0), (0.8, 0.4), (0.6, 0.7)] {
        let m = GearMesh::from_iso(
            &s,
            &IsoMeshOptions {
                variation: StiffnessVariation::ContactLines,
                roll_phase: phase,
                hand: HelixHand::Right,
                law: law(e),
            },
        )
        .unwrap();
        let r = impact_with(&m, s.k_mean, 0.3, omega2);
        eprintln!(
            "contact lines, e = {e}, u0 = {phase}: measured e = {:.5}, T/T_c = {:.5}",
            r.restitution,
            r.duration / r.contact_time_scale
        );
        assert_eq!(r.impacts, 1);
        assert!(
            (r.restitution - e).abs() <= 0.03 * e,
            "e {e}: measured {}",
            r.restitution
        );
        assert!(
            (r.duration / r.contact_time_scale - 1.0).abs() <= 0.03 + 0.05 * (0.8 - e).max(0.0)
        );
        assert!(r.momentum_drift < 1e-12);
    }
}
