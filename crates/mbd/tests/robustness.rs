//! Failure reporting and determinism.

use clonk_mbd::assembly::{rank_check, remove_redundant};
use clonk_mbd::law::Linear;
use clonk_mbd::problems::PendulumChain;
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{
    GenAlpha, IntegratorOptions, JointKind, MbdError, PrescribedRotation, RigidBody, System,
};

/// A non-Grashof four-bar (crank 0.3, coupler 0.3, rocker 0.3, ground
/// 0.45 m) whose crank is driven at 1 rad/s from 60°: it cannot turn past
/// the position where coupler and rocker are collinear.
///
/// Reference: planar four-bar geometry (Hartenberg & Denavit, *Kinematic
/// Synthesis of Linkages*, ch. 3): the limit is |B − D| = l_b + l_c, i.e.
/// cos θ* = (l_a² + l_g² − (l_b + l_c)²)/(2 l_a l_g) = −0.25, θ* = 104.4775°,
/// reached at t* = θ* − 60° = 0.776279 s. Units: s. The run must fail with
/// an error (not a panic) whose time lies within [t* − 0.02 s, t* + h] (the
/// Jacobian degenerates as the limit is approached), which names a joint of
/// the loop and a body, and the integrator must keep the last accepted state
/// (at a time before the failure) with every accepted step seen by the
/// observer.
#[test]
fn lock_up_error_says_when_where_and_why() {
    let (la, lb, lc, lg) = (0.3, 0.3, 0.3, 0.45);
    let th: f64 = 60f64.to_radians();
    let (pa, pd) = (V3::zeros(), V3::new(lg, 0.0, 0.0));
    let pb = V3::new(la * th.cos(), la * th.sin(), 0.0);
    let d = (pd - pb).norm();
    let x = (lb * lb - lc * lc + d * d) / (2.0 * d);
    let e = (pd - pb) / d;
    let pc = pb + e * x + V3::new(-e.y, e.x, 0.0) * (lb * lb - x * x).sqrt();
    let mut sys = System::new(V3::zeros());
    let id = Quat::identity();
    let bar = |sys: &mut System, name: &str, p0: V3, p1: V3| {
        let dir = p1 - p0;
        let q = Quat::from_axis_angle(&V3::z_axis(), dir.y.atan2(dir.x));
        sys.add_body(RigidBody::new(name, 0.3, [1e-4, 2.5e-3, 2.5e-3]).at((p0 + p1) * 0.5, q))
            .unwrap()
    };
    let crank = bar(&mut sys, "crank", pa, pb);
    let coupler = bar(&mut sys, "coupler", pb, pc);
    let rocker = bar(&mut sys, "rocker", pd, pc);
    let g_a = sys.ground_marker(pa, id);
    let g_d = sys.ground_marker(pd, id);
    let mut m = |b, p| sys.body_marker_world(b, p, id).unwrap();
    let (c_a, c_b, k_b, k_c, r_d, r_c) = (
        m(crank, pa),
        m(crank, pb),
        m(coupler, pb),
        m(coupler, pc),
        m(rocker, pd),
        m(rocker, pc),
    );
    for (name, i, j) in [
        ("A", g_a, c_a),
        ("B", c_b, k_b),
        ("C", k_c, r_c),
        ("D", g_d, r_d),
    ] {
        sys.add_joint(name, JointKind::Revolute, i, j).unwrap();
    }
    sys.add_constraint(Box::new(PrescribedRotation::new(
        "motor",
        g_a,
        c_a,
        Box::new(Linear {
            offset: 0.0,
            slope: 1.0,
        }),
    )))
    .unwrap();
    let (q0, v0) = sys.initial_state();
    let rep = rank_check(&sys, 0.0, &q0, 1e-9).unwrap();
    remove_redundant(&mut sys, &rep).unwrap();
    let mut v0 = v0;
    clonk_mbd::assembly::project_velocities(&sys, 0.0, &q0, &mut v0).unwrap();
    let h = 1e-3;
    let opts = IntegratorOptions {
        h,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    let mut seen = 0usize;
    let mut last_t = 0.0;
    let res = int.run(&mut sys, 1.0, |s| {
        seen += 1;
        last_t = s.t;
    });
    let t_star = (-0.25f64).acos() - th;
    let err = res.expect_err("the drive must lock up");
    let msg = err.to_string();
    eprintln!("t* = {t_star:.6} s; error: {msg}");
    let t_fail = match &err {
        MbdError::NewtonFailed { t, .. }
        | MbdError::SingularMatrix { t, .. }
        | MbdError::NonFinite { t, .. } => *t,
        other => panic!("unexpected error kind {other:?}"),
    };
    assert!(
        t_fail > t_star - 0.02 && t_fail <= t_star + h + 1e-12,
        "failed at {t_fail}, t* = {t_star}"
    );
    assert!(
        [
            "constraint A",
            "constraint B",
            "constraint C",
            "constraint D",
            "constraint motor"
        ]
        .iter()
        .any(|j| msg.contains(j)),
        "{msg}"
    );
    assert!(
        ["crank", "coupler", "rocker"]
            .iter()
            .any(|b| msg.contains(b)),
        "{msg}"
    );
    // Results up to the failure are kept.
    let st = int.state();
    assert_eq!(st.t, last_t);
    assert_eq!(seen, int.stats().steps);
    assert!(
        st.t < t_fail && st.t > t_star - 0.03,
        "kept state at {}",
        st.t
    );
}

/// Determinism: the same input gives the same bits.
///
/// Reference: the crate's contract (`Dae` evaluation is pure; the
/// integrator, the sparse LU and the flexible-body scratch reuse no state
/// that depends on earlier runs). Two runs of a 20-link chain (0.2 s,
/// 200 steps, with Jacobian reuse and refactorisations) from two separately
/// built systems must agree bit for bit in q, v, v̇, λ and the solver
/// statistics; tolerance zero.
#[test]
fn same_input_same_bits() {
    let run = || {
        let (mut sys, _) = PendulumChain::with_links(20).build().unwrap();
        let (q0, v0) = sys.initial_state();
        let opts = IntegratorOptions {
            h: 1e-3,
            ..IntegratorOptions::default()
        };
        let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
        int.run(&mut sys, 0.2, |_| {}).unwrap();
        let s = int.state();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        (
            bits(s.q),
            bits(s.v),
            bits(s.vdot),
            bits(s.lambda),
            int.stats(),
        )
    };
    let a = run();
    let b = run();
    eprintln!("chain 20 links, 0.2 s: {:?}", a.4);
    assert!(
        a.4.factorizations > 1,
        "the run must refactorise at least once"
    );
    assert_eq!(a, b);
}

/// Regression (Newton stagnation with a reused matrix, found by the chain
/// bench): a 10-link pendulum chain at h = 1e-3 s failed at t = 1.455 s
/// when the whipping free end made the reused matrix contract at θ ≈ 0.15,
/// too slowly for the iteration budget, and the refresh came only at the
/// last iteration. Now the matrix is refreshed when its rate cannot reach
/// the tolerance, and a failed attempt is retried once from the predictor
/// with a fresh matrix.
///
/// Reference: index-3 generalized-α keeps Φ(q) = 0 at every step to the
/// Newton tolerance (Arnold & Brüls 2007), so after 3 s all 50 joint
/// equations must hold to 1e-9 m (links of 0.1 m), and the released chain
/// must have fallen (the energy balance of a chain released from rest at
/// y = 0 forces the centre of mass below 0). Units: m.
#[test]
fn regression_chain_newton_stagnation() {
    use clonk_mbd::dae::Dae;
    let (mut sys, ids) = PendulumChain::with_links(10).build().unwrap();
    let (q0, v0) = sys.initial_state();
    let opts = IntegratorOptions {
        h: 1e-3,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    int.run(&mut sys, 3.0, |_| {}).unwrap();
    let s = int.state();
    let mut phi = vec![0.0; sys.sizes().n_c];
    sys.constraints_into(s.t, s.q, &mut phi);
    let worst = phi.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let ycm: f64 = ids
        .iter()
        .map(|&b| s.q[sys.body_offsets(b).0 + 1])
        .sum::<f64>()
        / ids.len() as f64;
    eprintln!(
        "chain 10 links, 3 s: max |Φ| = {worst:.2e} m, mean link height {ycm:.4} m; {:?}",
        int.stats()
    );
    assert!(worst < 1e-9, "{worst:e}");
    assert!(ycm < -0.1, "{ycm}");
}

/// A static solve that cannot converge says when, where and why: a free
/// body under gravity has no equilibrium (the residual stays m g = 19.62 N
/// in world z: nothing holds it), so the error must give the residual, its
/// tolerance and the body and direction that carry it.
/// Reference: Newton's second law at rest, g + Φ_qᵀλ = m g ≠ 0 with no
/// constraint (2 kg × 9.81 m/s²).
#[test]
fn static_failure_names_the_body_and_direction() {
    let mut sys = System::new(V3::new(0.0, 0.0, -9.81));
    sys.add_body(RigidBody::new("loose_mass", 2.0, [0.1, 0.1, 0.1]))
        .unwrap();
    let (mut q, _) = sys.initial_state();
    let mut lambda = vec![];
    let opts = clonk_mbd::assembly::StaticOptions {
        max_iter: 5,
        ..Default::default()
    };
    let err = clonk_mbd::assembly::static_equilibrium_scaled(&sys, 0.0, &mut q, &mut lambda, &opts)
        .unwrap_err();
    match &err {
        MbdError::StaticFailed {
            force_residual,
            force_tol,
            ..
        } => {
            assert!((force_residual - 19.62).abs() < 1e-9, "{err}");
            // 1e-10 of the applied 19.62 N plus the rounding floor 16 ε F.
            let expect = 1e-10 * 19.62 + 16.0 * f64::EPSILON * 19.62;
            assert!((force_tol - expect).abs() < 1e-15, "{err}");
        }
        e => panic!("wrong error {e}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("loose_mass, z"), "{msg}");
    assert!(msg.contains("t = 0"), "{msg}");
}
