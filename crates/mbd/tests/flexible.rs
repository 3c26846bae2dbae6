//! Floating-frame modal flexible bodies: derivative checks, a free tube
//! spinning at 1500 rpm (energy and angular momentum), and the spin-up
//! beam of Kane, Ryan & Banerjee (1987) with and without geometric
//! stiffening. The modal data are built analytically from Euler–Bernoulli
//! beam modes by Gauss–Legendre quadrature (no dependence on `cms`).

use clonk_mbd::dae::{Dae, DaePoint};
use clonk_mbd::fdcheck::check_constraint_jacobian;
use clonk_mbd::law::TimeLaw;
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::sparse::Stamp;
use clonk_mbd::{
    FlexibleBody, GenAlpha, IntegratorOptions, JointKind, MatrixFactors, PrescribedRotation,
    RigidBody, System,
};

use clonk_mbd::problems::beam::{beam_data, CANTILEVER, FREE_FREE};

/// Derivative checks of the flexible body layer.
///
/// Reference: central differences (the shared `fdcheck` checker, and the
/// same rule applied to the residual in v̇). (1) Φ_q of joints on
/// interface-node markers against differences of Φ along every tangent
/// direction including the modal coordinates, at a deformed, unassembled
/// state; tolerance 1e-7 relative as for the rigid joints (truncation
/// O(h²) ≈ 1e-12, round-off ≈ 1e-10). (2) The stamped mass matrix against
/// ∂r/∂v̇ of the residual (which is linear in v̇, so central differences are
/// exact up to round-off; tolerance 1e-8 relative): the inertia coupling
/// written in the residual and in the Newton matrix must be the same.
#[test]
fn flexible_derivatives_match_finite_differences() {
    let data = beam_data(
        "tube",
        -0.3,
        0.6,
        3.0,
        5.9e4,
        0.038,
        &FREE_FREE[..2],
        &[1, 2],
        true,
        false,
    );
    let n = data.n_modes();
    let mut sys = System::new(V3::new(0.0, 0.0, -9.81));
    let fb = sys
        .add_flexible_body(
            FlexibleBody::new(data)
                .at(
                    V3::new(0.1, -0.2, 0.3),
                    Quat::from_euler_angles(0.3, -0.4, 0.8),
                )
                .moving(V3::new(0.5, -0.2, 0.1), V3::new(3.0, -2.0, 150.0))
                .deformed(
                    (0..n).map(|k| 1e-3 * (k as f64 + 1.0)).collect(),
                    (0..n).map(|k| 0.2 - 0.1 * k as f64).collect(),
                ),
        )
        .unwrap();
    let b = sys
        .add_body(RigidBody::new("yoke", 1.5, [0.01, 0.012, 0.02]).at(
            V3::new(0.45, -0.1, 0.35),
            Quat::from_euler_angles(0.1, 0.2, -0.3),
        ))
        .unwrap();
    let tip = sys
        .flex_node_marker(fb, "tip", Quat::from_euler_angles(0.2, 0.1, 0.0))
        .unwrap();
    let root = sys.flex_node_marker(fb, "root", Quat::identity()).unwrap();
    let frame = sys
        .flex_frame_marker(fb, V3::new(0.05, 0.0, 0.0), Quat::identity())
        .unwrap();
    let mb = sys
        .body_marker(
            b,
            V3::new(-0.05, 0.02, 0.0),
            Quat::from_euler_angles(0.0, 0.3, 0.1),
        )
        .unwrap();
    let g = sys.ground_marker(V3::new(-0.25, 0.0, 0.3), Quat::identity());
    for (name, kind, i, j) in [
        ("u", JointKind::Universal, tip, mb),
        ("f", JointKind::Fixed, g, root),
        ("c", JointKind::Cylindrical, frame, mb),
    ] {
        sys.add_joint(name, kind, i, j).unwrap();
    }
    let (q, v) = sys.initial_state();
    let rep = check_constraint_jacobian(&sys, 0.0, &q, 1e-6).unwrap();
    eprintln!("flexible joints Φ_q: rel err {:.2e}", rep.relative());
    assert!(rep.max_entry > 1e-2 && rep.relative() < 1e-7, "{rep:?}");
    // Mass matrix against ∂r/∂v̇.
    let s = sys.sizes();
    let mut st = Stamp::new(s.n_v);
    let vdot: Vec<f64> = (0..s.n_v).map(|k| 0.3 * (k as f64).sin()).collect();
    let lam = vec![0.0; s.n_c];
    let x = DaePoint {
        t: 0.0,
        q: &q,
        v: &v,
        vdot: &vdot,
        lambda: &lam,
    };
    let f = MatrixFactors {
        mass: 1.0,
        damping: 0.0,
        stiffness: 0.0,
    };
    sys.tangent_matrix(&x, f, &mut st);
    st.finish_recording().unwrap();
    st.begin_values();
    sys.tangent_matrix(&x, f, &mut st);
    st.end_values().unwrap();
    let m = st.to_dense();
    let (mut rp, mut rm) = (vec![0.0; s.n_v], vec![0.0; s.n_v]);
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for j in 0..s.n_v {
        let mut vp = vdot.clone();
        vp[j] += 1.0;
        sys.residual_into(&DaePoint { vdot: &vp, ..x }, &mut rp);
        vp[j] -= 2.0;
        sys.residual_into(&DaePoint { vdot: &vp, ..x }, &mut rm);
        for i in 0..s.n_v {
            let fd = (rp[i] - rm[i]) / 2.0;
            worst = worst.max((fd - m[(i, j)]).abs());
            scale = scale.max(m[(i, j)].abs());
        }
    }
    eprintln!("mass matrix vs ∂r/∂v̇: max err {worst:.2e} (scale {scale:.2e})");
    assert!(worst < 1e-8 * scale, "{worst:e}");
}

/// Free, undamped flexible tube (free–free bending modes in two planes)
/// spinning at 1500 rpm about its axis with a coning component and an
/// initial whirl vibration.
///
/// Reference: conservation laws of the continuous model — with no applied
/// forces the total energy T + ½ ηᵀKη and the angular momentum about the
/// world origin are invariants of the floating-frame equations (Shabana,
/// *Dynamics of Multibody Systems*, §5.5, whose equations are Lagrange's
/// for the kinetic energy ½ vᵀM(η)v). Units: J, N m s. Modal data:
/// Euler–Bernoulli free–free modes β_k L = 4.730, 7.853 (Blevins Table
/// 8-1) of a steel tube r = 38 mm, t = 1.65 mm, L = 0.6 m (ρA = 3.08 kg/m,
/// EI = 5.9e4 N m², first bending 1.37 kHz). Tolerance 1e-6 relative over
/// 1 s (the brief's), met with a factor ≈ 2 of margin (measured ΔE 4.5e-7,
/// ΔH 4.9e-7): ρ∞ = 1 (no numerical dissipation of the elastic modes),
/// h = 7e-6 s (ΔH is the O(h²) phase error of the coning, 1.3e-5 at
/// h = 2e-5 s with four times the coning), and a Newton tolerance of 1e-14:
/// with the default 1e-10 the max-norm test, dominated by the spin angle
/// per step, leaves a Newton remainder in the stiff modal coordinates that
/// shows as an energy drift ∝ h (8e-5 at h = 2e-5 s, 4e-5 at 1e-5 s),
/// which vanishes without spin or without vibration. A missing Coriolis or
/// centrifugal coupling term breaks the invariants at the 1e-3 level
/// whatever the step.
#[test]
fn spinning_flexible_tube_conserves_energy_and_momentum() {
    let data = beam_data(
        "tube",
        -0.3,
        0.6,
        3.076,
        5.88e4,
        0.0378,
        &FREE_FREE[..2],
        &[1, 2],
        true,
        false,
    );
    let n = data.n_modes();
    let w = 1500.0 * std::f64::consts::TAU / 60.0;
    let mut sys = System::new(V3::zeros());
    let eta0: Vec<f64> = (0..n).map(|k| if k == 0 { 2e-4 } else { 0.0 }).collect();
    let etad0: Vec<f64> = (0..n).map(|k| if k == 2 { 1.5 } else { 0.0 }).collect();
    sys.add_flexible_body(
        FlexibleBody::new(data)
            .at(
                V3::new(0.0, 0.1, 0.0),
                Quat::from_euler_angles(0.1, 0.2, 0.0),
            )
            .moving(V3::new(0.2, 0.0, 0.0), V3::new(w, 0.005 * w, -0.0025 * w))
            .deformed(eta0, etad0),
    )
    .unwrap();
    let (q0, v0) = sys.initial_state();
    let e0 = sys.kinetic_energy_at(&q0, &v0) + sys.strain_energy(&q0);
    let h0 = sys.angular_momentum(&q0, &v0);
    let u0 = sys.strain_energy(&q0);
    let opts = IntegratorOptions {
        rho_inf: 1.0,
        h: 7e-6,
        newton_tol: 1e-14,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    let (mut de, mut dh, mut umax) = (0.0f64, 0.0f64, 0.0f64);
    let probe = {
        let d = beam_data(
            "tube",
            -0.3,
            0.6,
            3.076,
            5.88e4,
            0.0378,
            &FREE_FREE[..2],
            &[1, 2],
            true,
            false,
        );
        let mut p = System::new(V3::zeros());
        p.add_flexible_body(FlexibleBody::new(d)).unwrap();
        p
    };
    int.run(&mut sys, 1.0, |s| {
        let u = probe.strain_energy(s.q);
        umax = umax.max(u);
        let e = probe.kinetic_energy_at(s.q, s.v) + u;
        de = de.max((e - e0).abs() / e0);
        dh = dh.max((probe.angular_momentum(s.q, s.v) - h0).norm() / h0.norm());
    })
    .unwrap();
    eprintln!(
        "flexible tube 1500 rpm, 1 s: E0 = {e0:.6} J (strain {u0:.3e}, max {umax:.3e}), max rel ΔE = {de:.3e}, \
         max rel ΔH = {dh:.3e}; {:?}",
        int.stats()
    );
    assert!(umax > 1e-3 * e0, "the elastic modes must carry energy");
    assert!(de < 1e-6, "energy drift {de:e}");
    assert!(dh < 1e-6, "momentum drift {dh:e}");
}

/// Hub angle of the spin-up manoeuvre (dae-references.md §4.2):
/// θ = (Ωs/T)[t²/2 + (T/2π)²(cos(2πt/T) − 1)] for t ≤ T, Ωs (t − T/2) after.
#[derive(Debug)]
struct SpinUp {
    omega_s: f64,
    t_ramp: f64,
}

impl TimeLaw for SpinUp {
    fn value(&self, t: f64) -> f64 {
        let (w, tr) = (self.omega_s, self.t_ramp);
        if t <= tr {
            let c = tr / std::f64::consts::TAU;
            w / tr * (0.5 * t * t + c * c * ((t / c).cos() - 1.0))
        } else {
            w * (t - 0.5 * tr)
        }
    }
    fn rate(&self, t: f64) -> f64 {
        let (w, tr) = (self.omega_s, self.t_ramp);
        if t <= tr {
            let c = tr / std::f64::consts::TAU;
            w / tr * (t - c * (t / c).sin())
        } else {
            w
        }
    }
}

/// Runs the spin-up beam to `t_end`, returning (t, tip deflection in the hub
/// frame) at every step.
fn spin_up(kg: bool, t_end: f64) -> Vec<(f64, f64)> {
    let (l, ei, rho_a) = (10.0, 1.4e4, 1.2);
    let r = (2e-7f64 / 4e-4).sqrt();
    let data = beam_data("beam", 0.0, l, rho_a, ei, r, &CANTILEVER, &[1], false, kg);
    let mut sys = System::new(V3::zeros());
    let fb = sys.add_flexible_body(FlexibleBody::new(data)).unwrap();
    let g = sys.ground_marker(V3::zeros(), Quat::identity());
    let hub = sys
        .flex_frame_marker(fb, V3::zeros(), Quat::identity())
        .unwrap();
    let tip = sys.flex_node_marker(fb, "tip", Quat::identity()).unwrap();
    sys.add_joint("hub", JointKind::Revolute, g, hub).unwrap();
    sys.add_constraint(Box::new(PrescribedRotation::new(
        "spin_up",
        g,
        hub,
        Box::new(SpinUp {
            omega_s: 6.0,
            t_ramp: 15.0,
        }),
    )))
    .unwrap();
    let (q0, v0) = sys.initial_state();
    let opts = IntegratorOptions {
        rho_inf: 0.9,
        h: 0.01,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    let mut out = Vec::new();
    let mut probe = System::new(V3::zeros());
    let pf = probe
        .add_flexible_body(FlexibleBody::new(beam_data(
            "beam",
            0.0,
            l,
            rho_a,
            ei,
            r,
            &CANTILEVER,
            &[1],
            false,
            false,
        )))
        .unwrap();
    let ptip = probe.flex_node_marker(pf, "tip", Quat::identity()).unwrap();
    let _ = tip;
    int.run(&mut sys, t_end, |s| {
        let p = probe.marker_state(ptip, s.q, s.v).pose.p;
        let rot = probe.flexible_body_rotation(pf, s.q);
        let local = rot.transpose() * (p - V3::new(s.q[0], s.q[1], s.q[2]));
        out.push((s.t, local.y));
    })
    .unwrap();
    out
}

/// Spin-up of a flexible beam (Kane, Ryan & Banerjee, J. Guidance 10 (1987)
/// 139–151; L = 10 m, EI = 1.4e4 N m², ρA = 1.2 kg/m, Ωs = 6 rad/s reached
/// over T = 15 s), six cantilever modes with geometric stiffening.
///
/// Reference: dae-references.md §4.2, column "modal + K_g (6 modes)"
/// (M q̈ + [K + Ω²(K_g − M)] q = −Ω̇ p, computed independently) and the
/// nonlinear Richardson peak −0.57375 m at t ≈ 6.76 s. Units: m. With
/// transverse modes only, the floating-frame equations reduce exactly to
/// that model, so the remaining difference is the time discretisation:
/// at h = 0.01 s gen-α (ρ∞ = 0.9) is within 1.3e-5 / 3.1e-5 / 3.6e-5 m at
/// t = 7 / 15 / 20 s (§4.2), hence the 1e-4 m tolerance on the table, and
/// the brief's 2 % on the peak lag (met by far).
#[test]
fn spin_up_beam_with_geometric_stiffening() {
    let hist = spin_up(true, 20.0);
    let table = [
        (1.0, -0.020543),
        (3.0, -0.217286),
        (5.0, -0.468781),
        (7.0, -0.571832),
        (9.0, -0.460405),
        (11.0, -0.257272),
        (13.0, -0.069177),
        (15.0, 0.001294),
        (17.0, -0.002517),
        (20.0, 0.000757),
    ];
    let at = |t: f64| {
        hist.iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap()
            .1
    };
    let mut worst = 0.0f64;
    for (t, v) in table {
        let e = (at(t) - v).abs();
        eprintln!(
            "t = {t:5.1}: v_tip = {:+.6} m (ref {v:+.6}), err {e:.2e}",
            at(t)
        );
        worst = worst.max(e);
    }
    let (tp, vp) = hist
        .iter()
        .fold((0.0, 0.0), |m, &(t, v)| if v < m.1 { (t, v) } else { m });
    let rel = (vp - -0.57375) / 0.57375;
    eprintln!("peak lag {vp:.5} m at t = {tp:.2} s (nonlinear ref −0.57375 at 6.76 s: {:.2} %; modal ref −0.57437)", 100.0 * rel.abs());
    assert!(worst < 1e-4, "max table error {worst:e} m");
    assert!(rel.abs() < 0.02, "peak lag {vp} m");
    assert!(
        (vp - -0.57437).abs() < 2e-4 && (tp - 6.762).abs() < 0.03,
        "{vp} at {tp}"
    );
}

/// The same beam without geometric stiffening: Ωs = 6 rad/s exceeds the
/// first cantilever frequency 3.7977 rad/s, so the effective stiffness
/// ω1² − Ω² turns negative and the response diverges.
///
/// Reference: dae-references.md §4.2, column "modal, no K_g" (−0.5218 m at
/// t = 5 s, −2.127 m at t = 8 s, −72.0 m at t = 10 s). Tolerance 1 %
/// relative: the diverging solution amplifies the O(h²) time error.
#[test]
fn spin_up_beam_without_stiffening_diverges() {
    let hist = spin_up(false, 10.0);
    let at = |t: f64| {
        hist.iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap()
            .1
    };
    for (t, v) in [(5.0, -0.5218), (8.0, -2.127), (10.0, -72.0)] {
        eprintln!("no K_g: t = {t}: v_tip = {:.4} (ref {v})", at(t));
        assert!(((at(t) - v) / v).abs() < 0.01, "t = {t}: {} vs {v}", at(t));
    }
}

/// Cantilever under its own weight, found by `assembly::static_equilibrium`.
///
/// Reference: Euler–Bernoulli cantilever under a uniform load q = ρA g,
/// tip deflection w(L) = q L⁴/(8 EI) (Timoshenko & Gere, *Mechanics of
/// Materials*, Table G-1, case 1); L = 1 m, EI = 100 N m², ρA = 1 kg/m,
/// g = 9.81 m/s² ⇒ w = 12.2625 mm. Units: m. Tolerance 1e-4 relative: with
/// six cantilever modes the truncated modal series Σ φ_k(L)∫qφ_k/ω_k² misses
/// terms decaying like k⁻⁵ (measured truncation 6e-6); a wrong sign or a
/// missing gravity coupling of the modes fails by O(1).
#[test]
fn cantilever_static_deflection_under_gravity() {
    let data = beam_data(
        "beam",
        0.0,
        1.0,
        1.0,
        100.0,
        0.01,
        &CANTILEVER,
        &[1],
        false,
        false,
    );
    let mut sys = System::new(V3::new(0.0, -9.81, 0.0));
    let fb = sys.add_flexible_body(FlexibleBody::new(data)).unwrap();
    let g = sys.ground_marker(V3::zeros(), Quat::identity());
    let root = sys
        .flex_frame_marker(fb, V3::zeros(), Quat::identity())
        .unwrap();
    let tip = sys.flex_node_marker(fb, "tip", Quat::identity()).unwrap();
    sys.add_joint("clamp", JointKind::Fixed, g, root).unwrap();
    let (mut q, v) = sys.initial_state();
    let mut lambda = vec![0.0; sys.sizes().n_c];
    let it =
        clonk_mbd::assembly::static_equilibrium(&sys, 0.0, &mut q, &mut lambda, 1e-10, 20).unwrap();
    let w = sys.marker_state(tip, &q, &v).pose.p.y;
    let exact = -9.81 / (8.0 * 100.0);
    eprintln!(
        "cantilever tip {w:.9} m (exact {exact:.9}), {it} Newton iterations, η = {:?}",
        sys.modal_coordinates(fb, &q)
    );
    assert!(((w - exact) / exact).abs() < 1e-4, "{w} vs {exact}");
}

/// The closed-form velocity and configuration derivatives of the
/// flexible-body inertia terms (`FlexDyn::tangent_nonlinear`) against
/// central differences of the residual.
///
/// Reference: ∂r/∂v and ∂r/∂q (tangent perturbation q ⊕ δ) of
/// `Dae::residual_into` by central differences with step 1e-6 (truncation
/// O(δ²) relative ≈ 1e-12 on these at most cubic terms, round-off ≈ 1e-10
/// relative), at a spinning, deformed, accelerating state of a free tube
/// under gravity whose modes carry geometric stiffness of a spin, a
/// cross-spin and a linear-acceleration load case (all three code paths).
/// Tolerance 1e-7 relative to the largest entry of each matrix (measured
/// 8.7e-9 and 4e-13).
#[test]
fn flexible_tangent_closed_form_matches_finite_differences() {
    use clonk_mbd::{GeometricStiffness, InertialLoad};
    let mut data = beam_data(
        "tube",
        -0.3,
        0.6,
        3.0,
        5.9e4,
        0.038,
        &FREE_FREE[..2],
        &[1, 2],
        true,
        true,
    );
    let n = data.n_modes();
    for (load, s) in [(InertialLoad::SpinXY, 0.3), (InertialLoad::AccelY, -0.7)] {
        let matrix = (0..n * n)
            .map(|k| s * (1.0 + ((k / n) as f64 - (k % n) as f64).abs()).recip())
            .collect();
        data.geometric_stiffness
            .push(GeometricStiffness { load, matrix });
    }
    // No linear modal stiffness: the check sees the nonlinear terms only
    // (with K η ≈ 6e5 in the residual, the round-off of the differences
    // would be 6e-5 absolute).
    data.omega2.iter_mut().for_each(|w| *w = 0.0);
    let mut sys = System::new(V3::new(0.3, -9.81, 0.5));
    sys.add_flexible_body(
        FlexibleBody::new(data)
            .at(
                V3::new(0.1, -0.2, 0.3),
                Quat::from_euler_angles(0.3, -0.4, 0.8),
            )
            .moving(V3::new(0.5, -0.2, 0.1), V3::new(3.0, -2.0, 150.0))
            .deformed(
                (0..n).map(|k| 1e-3 * (k as f64 + 1.0)).collect(),
                (0..n).map(|k| 0.2 - 0.1 * k as f64).collect(),
            ),
    )
    .unwrap();
    let (q, v) = sys.initial_state();
    let s = sys.sizes();
    let vdot: Vec<f64> = (0..s.n_v).map(|k| 30.0 * (k as f64 + 0.5).sin()).collect();
    let x = DaePoint {
        t: 0.0,
        q: &q,
        v: &v,
        vdot: &vdot,
        lambda: &[],
    };
    let dense = |f: MatrixFactors| {
        let mut st = Stamp::new(s.n_v);
        sys.tangent_matrix(&x, f, &mut st);
        st.finish_recording().unwrap();
        st.begin_values();
        sys.tangent_matrix(&x, f, &mut st);
        st.end_values().unwrap();
        st.to_dense()
    };
    let c = dense(MatrixFactors {
        mass: 0.0,
        damping: 1.0,
        stiffness: 0.0,
    });
    let k = dense(MatrixFactors {
        mass: 0.0,
        damping: 0.0,
        stiffness: 1.0,
    });
    let h = 1e-6;
    let (mut rp, mut rm) = (vec![0.0; s.n_v], vec![0.0; s.n_v]);
    let (mut wc, mut sc_, mut wk, mut sk) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut qp = q.clone();
    for j in 0..s.n_v {
        let mut vp = v.clone();
        vp[j] += h;
        sys.residual_into(&DaePoint { v: &vp, ..x }, &mut rp);
        vp[j] -= 2.0 * h;
        sys.residual_into(&DaePoint { v: &vp, ..x }, &mut rm);
        for i in 0..s.n_v {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            wc = wc.max((fd - c[(i, j)]).abs());
            sc_ = sc_.max(fd.abs());
        }
        let mut d = vec![0.0; s.n_v];
        d[j] = h;
        sys.retract_into(&q, &d, &mut qp);
        sys.residual_into(&DaePoint { q: &qp, ..x }, &mut rp);
        d[j] = -h;
        sys.retract_into(&q, &d, &mut qp);
        sys.residual_into(&DaePoint { q: &qp, ..x }, &mut rm);
        for i in 0..s.n_v {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            wk = wk.max((fd - k[(i, j)]).abs());
            sk = sk.max(fd.abs());
        }
    }
    eprintln!(
        "closed-form flexible tangent vs FD: ∂r/∂v {:.2e} (scale {sc_:.2e}), ∂r/∂q {:.2e} (scale {sk:.2e})",
        wc / sc_,
        wk / sk
    );
    assert!(wc < 1e-7 * sc_, "∂r/∂v: {wc:e} of {sc_:e}");
    assert!(wk < 1e-7 * sk, "∂r/∂q: {wk:e} of {sk:e}");
}
