//! Rigid-body mechanism tests on the full 6-DOF body / marker / joint layer:
//! Hooke joint kinematics, a torque-free spinning body, a torsional chain's
//! linearised eigenfrequencies, a gear-ratio coupler, and a four-bar
//! built with revolutes only (redundant constraints). Each test states its
//! reference at its top.

use clonk_mbd::assembly::{project_velocities, rank_check, remove_redundant};
use clonk_mbd::dae::{Dae, DaePoint};
use clonk_mbd::force::{AppliedTorque, RotationalSpringDamper};
use clonk_mbd::law::{Constant, Linear};
use clonk_mbd::linear::linearize;
use clonk_mbd::rotation::{Quat, M3, V3};
use clonk_mbd::{GenAlpha, IntegratorOptions, JointKind, PrescribedRotation, RigidBody, System};

fn quat_from_axes(x: V3, y: V3, z: V3) -> Quat {
    let m = M3::from_columns(&[x, y, z]);
    Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
}

/// Hooke (Cardan) joint at bend angle b = 4.5°, input driven at constant
/// speed ω_in.
///
/// Reference: closed-form Cardan kinematics, dae-references.md §3,
/// convention (B) (θ = 0 with the input fork perpendicular to the plane of
/// the two shafts): ω_out/ω_in = cos b / (1 − sin²b sin²θ). Units: ratio
/// (dimensionless). Tolerance 1e-6 over one revolution (the brief's): the
/// positions are exact to the Newton tolerance; the integrated velocities of
/// index-3 generalized-α carry an O(h²) error, here ~ (h·2ω)²·b²/12 ≈ 1e-9 at
/// h = 2e-4 s, ω = 10 rad/s, and the kinematically projected velocities
/// (Φ_q v = −Φ_t) are exact to the constraint tolerance. The output's speed
/// fluctuation b²/2 ≈ 3e-3 is 3000 times the tolerance, so a wrong
/// convention or sign fails at once.
#[test]
fn hooke_joint_speed_ratio() {
    let b = 4.5f64.to_radians();
    let w_in = 10.0;
    let z_out = V3::new(b.sin(), 0.0, b.cos());
    let mut sys = System::new(V3::zeros());
    let a = sys
        .add_body(
            RigidBody::new("input", 2.0, [0.02, 0.02, 0.01])
                .at(V3::new(0.0, 0.0, -0.5), Quat::identity()),
        )
        .unwrap();
    let yj = V3::new(b.cos(), 0.0, -b.sin());
    let xj = yj.cross(&z_out);
    let q_out = quat_from_axes(xj, yj, z_out);
    let o = sys
        .add_body(RigidBody::new("output", 3.0, [0.03, 0.03, 0.015]).at(z_out * 0.5, q_out))
        .unwrap();
    let ga = sys.ground_marker(V3::new(0.0, 0.0, -0.5), Quat::identity());
    let ma = sys
        .body_marker_world(a, V3::new(0.0, 0.0, -0.5), Quat::identity())
        .unwrap();
    let gb = sys.ground_marker(z_out * 0.5, q_out);
    let mb = sys.body_marker_world(o, z_out * 0.5, q_out).unwrap();
    // Input fork along world y at θ = 0 (perpendicular to the x–z plane of the shafts).
    let fork_in = Quat::from_axis_angle(&V3::z_axis(), std::f64::consts::FRAC_PI_2);
    let ui = sys.body_marker_world(a, V3::zeros(), fork_in).unwrap();
    let uj = sys.body_marker_world(o, V3::zeros(), q_out).unwrap();
    sys.add_joint("bearing_in", JointKind::Revolute, ga, ma)
        .unwrap();
    sys.add_joint("bearing_out", JointKind::Revolute, gb, mb)
        .unwrap();
    sys.add_joint("cardan", JointKind::Universal, ui, uj)
        .unwrap();
    sys.add_constraint(Box::new(PrescribedRotation::new(
        "drive",
        ga,
        ma,
        Box::new(Linear {
            offset: 0.0,
            slope: w_in,
        }),
    )))
    .unwrap();
    let (q0, mut v0) = sys.initial_state();
    let rep = rank_check(&sys, 0.0, &q0, 1e-9).unwrap();
    // The cardan centre lies on both bearing axes: its three offset
    // equations repeat what the bearings already fix.
    assert_eq!(rep.redundant.len(), 3, "{rep:?}");
    assert_eq!(rep.dof, 0);
    remove_redundant(&mut sys, &rep).unwrap();
    project_velocities(&sys, 0.0, &q0, &mut v0).unwrap();
    let h = 2e-4;
    let opts = IntegratorOptions {
        rho_inf: 0.9,
        h,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    let t_end = 2.0 * std::f64::consts::PI / w_in;
    let mut worst = 0.0f64;
    let mut worst_proj = 0.0f64;
    let (mut rmin, mut rmax) = (f64::INFINITY, 0.0f64);
    int.run(&mut sys, t_end, |s| {
        let th = w_in * s.t;
        let exact = b.cos() / (1.0 - (b.sin() * th.sin()).powi(2));
        let ratio_of = |v: &[f64]| {
            let r_out = sys2_rotation(s.q, 1);
            let w = r_out * V3::new(v[9], v[10], v[11]);
            w.dot(&z_out) / w_in
        };
        let r = ratio_of(s.v);
        rmin = rmin.min(r);
        rmax = rmax.max(r);
        worst = worst.max((r - exact).abs());
    })
    .unwrap();
    // Projected (purely kinematic) velocities at the final state.
    let st = int.state();
    let mut vp = st.v.to_vec();
    project_velocities(&sys, st.t, st.q, &mut vp).unwrap();
    let th = w_in * st.t;
    let exact = b.cos() / (1.0 - (b.sin() * th.sin()).powi(2));
    let w = sys2_rotation(st.q, 1) * V3::new(vp[9], vp[10], vp[11]);
    worst_proj = worst_proj.max((w.dot(&z_out) / w_in - exact).abs());
    eprintln!(
        "Hooke 4.5°: max |ratio − closed form| = {worst:.3e} (integrated), {worst_proj:.3e} (projected, end); \
         range [{rmin:.8}, {rmax:.8}]; {:?}",
        int.stats()
    );
    assert!(worst < 1e-6, "speed ratio error {worst:e}");
    assert!(worst_proj < 1e-9, "projected ratio error {worst_proj:e}");
    // Extremes of the closed form: cos b and 1/cos b (§3 table: 0.99691733, 1.00309220).
    assert!(
        (rmin - 0.996_917_33).abs() < 2e-6 && (rmax - 1.003_092_20).abs() < 2e-6,
        "{rmin} {rmax}"
    );
}

fn sys2_rotation(q: &[f64], body: usize) -> M3 {
    clonk_mbd::marker::body_rotation(q, 7 * body)
}

/// Torque-free rigid body spinning at 1500 rpm with nutation.
///
/// Reference: Euler's equations conserve the kinetic energy ½ ΩᵀJΩ and the
/// world angular momentum R J Ω exactly (Goldstein, *Classical Mechanics*,
/// §5.6). Units: J, N m s. Tolerance 1e-6 relative over 1 s (the brief's).
/// The momentum error is the O(h²) phase error of the nutation: measured
/// 2.26e-5 at h = 1e-4 s and 9.0e-7 at h = 2e-5 s (ratio 25.0 for a step
/// ratio 5, i.e. order 2.0), so h = 1.25e-5 s gives ≈ 3.5e-7 with margin;
/// the energy error is ~1e-9. An error in the gyroscopic term or the SO(3)
/// update shows as O(1e-2) drift within the first nutation period.
#[test]
fn free_spinning_body_conserves_energy_and_momentum() {
    let w = 1500.0 * std::f64::consts::TAU / 60.0;
    let mut sys = System::new(V3::zeros());
    sys.add_body(
        RigidBody::new("rotor", 4.0, [0.02, 0.03, 0.05])
            .at(
                V3::new(0.1, 0.2, 0.3),
                Quat::from_euler_angles(0.3, -0.2, 0.5),
            )
            .moving(V3::new(1.0, 0.0, -0.5), V3::new(0.05 * w, -0.03 * w, w)),
    )
    .unwrap();
    let (q0, v0) = sys.initial_state();
    let e0 = sys.kinetic_energy(&v0);
    let h0 = sys.angular_momentum(&q0, &v0);
    let opts = IntegratorOptions {
        rho_inf: 0.9,
        h: 1.25e-5,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    let mut de = 0.0f64;
    let mut dh = 0.0f64;
    let mut shadow = System::new(V3::zeros());
    shadow
        .add_body(RigidBody::new("rotor", 4.0, [0.02, 0.03, 0.05]))
        .unwrap();
    int.run(&mut sys, 1.0, |s| {
        de = de.max((shadow.kinetic_energy(s.v) - e0).abs() / e0);
        dh = dh.max((shadow.angular_momentum(s.q, s.v) - h0).norm() / h0.norm());
    })
    .unwrap();
    eprintln!(
        "free spin 1500 rpm, 1 s: max rel ΔE = {de:.3e}, max rel ΔH = {dh:.3e}; {:?}",
        int.stats()
    );
    assert!(de < 1e-6, "energy drift {de:e}");
    assert!(dh < 1e-6, "momentum drift {dh:e}");
}

/// Torsional chain ground–k–J–k–J–…–J (fixed–free), N = 5 disks on revolute
/// joints, coupled by rotational springs.
///
/// Reference: the eigenvalues of the fixed–free spring–mass chain,
/// ω_r = 2 √(k/J) sin((2r − 1)π / (2(2N + 1))), r = 1…N (e.g. Meirovitch,
/// *Fundamentals of Vibrations*, ch. 7, lumped systems). Units: rad/s.
/// Tolerance 1e-6 relative: the linearisation's central differences
/// (h = 1e-6) are accurate to ~1e-10 on this smooth residual and the
/// constraint elimination is exact, so the tolerance only allows for the
/// dense eigen solver's round-off; a wrong joint axis or a missing spring
/// changes the frequencies by O(1).
#[test]
fn torsional_chain_eigenfrequencies() {
    let (n, j, k) = (5usize, 0.1, 1000.0);
    let mut sys = System::new(V3::new(0.0, 0.0, -9.81));
    let mut prev = sys.ground_marker(V3::zeros(), Quat::identity());
    for i in 0..n {
        let p = V3::new(0.0, 0.0, 0.1 * (i + 1) as f64);
        let b = sys
            .add_body(
                RigidBody::new(format!("disk{i}"), 1.0, [0.05, 0.05, j]).at(p, Quat::identity()),
            )
            .unwrap();
        let g = sys.ground_marker(p, Quat::identity());
        let m = sys.body_marker(b, V3::zeros(), Quat::identity()).unwrap();
        sys.add_joint(&format!("bearing{i}"), JointKind::Revolute, g, m)
            .unwrap();
        sys.add_force(Box::new(RotationalSpringDamper::new(
            format!("shaft{i}"),
            prev,
            m,
            k,
            0.0,
        )))
        .unwrap();
        prev = m;
    }
    let (q, v) = sys.initial_state();
    // Static equilibrium under gravity: the bearings carry the weight, so the
    // multipliers are non-zero and the linearisation includes them.
    let mut lambda = vec![0.0; sys.sizes().n_c];
    let mut q = q;
    clonk_mbd::assembly::static_equilibrium(&sys, 0.0, &mut q, &mut lambda, 1e-9, 20).unwrap();
    let zero = vec![0.0; v.len()];
    let lin = linearize(
        &sys,
        &DaePoint {
            t: 0.0,
            q: &q,
            v: &v,
            vdot: &zero,
            lambda: &lambda,
        },
    )
    .unwrap();
    assert_eq!(lin.n_dof, n);
    let mut worst = 0.0f64;
    for (r, mode) in lin.modes.iter().enumerate() {
        let exact = 2.0
            * (k / j).sqrt()
            * (((2 * r + 1) as f64) * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64)).sin();
        eprintln!(
            "mode {}: {:.9} rad/s (analytic {exact:.9}), ζ = {:.1e}",
            r + 1,
            mode.omega_n,
            mode.zeta
        );
        worst = worst.max((mode.omega_n - exact).abs() / exact);
        assert!(mode.zeta.abs() < 1e-8);
    }
    assert_eq!(lin.modes.len(), n);
    assert!(worst < 1e-6, "relative frequency error {worst:e}");
}

/// Gear coupler of ratio n between two shafts on revolute joints, torque τ
/// on shaft a.
///
/// Reference: exact rigid gear kinematics (dae-references.md §6, "gear
/// coupler quick check"): θ_b − θ_b0 = n (θ_a − θ_a0), ω_b = n ω_a, and
/// α_a = τ / (J_a + n² J_b) from the power balance. Units: rad, rad/s,
/// rad/s². Tolerances: the coupler equation holds to the Newton tolerance
/// (1e-10 relative to a step's displacement), so the ratio of the angles is
/// tested to 1e-9; under constant acceleration the Newmark formulas are
/// exact, so θ_a(t) = ½ α_a t² is tested to 1e-9 relative.
#[test]
fn coupler_transmits_ratio() {
    let ratio = -3.7;
    let (ja, jb, tau) = (0.02, 0.05, 5.0);
    let mut sys = System::new(V3::zeros());
    let a = sys
        .add_body(RigidBody::new("pinion", 1.0, [0.01, 0.01, ja]))
        .unwrap();
    let pb = V3::new(0.3, 0.0, 0.0);
    let qb = Quat::from_axis_angle(&V3::z_axis(), 0.4);
    let b = sys
        .add_body(RigidBody::new("wheel", 2.0, [0.03, 0.03, jb]).at(pb, qb))
        .unwrap();
    let ga = sys.ground_marker(V3::zeros(), Quat::identity());
    let ma = sys.body_marker(a, V3::zeros(), Quat::identity()).unwrap();
    let gb = sys.ground_marker(pb, Quat::identity());
    let mb = sys.body_marker_world(b, pb, Quat::identity()).unwrap();
    sys.add_joint("pinion_bearing", JointKind::Revolute, ga, ma)
        .unwrap();
    sys.add_joint("wheel_bearing", JointKind::Revolute, gb, mb)
        .unwrap();
    sys.add_coupler("mesh", [ga, ma], [gb, mb], ratio).unwrap();
    sys.add_force(Box::new(AppliedTorque::new(
        "drive",
        ma,
        V3::z(),
        Box::new(Constant { value: tau }),
    )))
    .unwrap();
    let (q0, v0) = sys.initial_state();
    let opts = IntegratorOptions {
        h: 1e-3,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    let alpha = tau / (ja + ratio * ratio * jb);
    let mut angle_a = 0.0f64;
    let mut angle_b = 0.0f64;
    let (mut worst_speed, mut worst_angle, mut worst_law) = (0.0f64, 0.0f64, 0.0f64);
    let mut last = (0.0, 0.0);
    let mut sysr = sys;
    int.run(&mut sysr, 2.0, |s| {
        // Unwrapped joint angles from the body rotations about z.
        let ra = clonk_mbd::marker::body_rotation(s.q, 0);
        let rb = clonk_mbd::marker::body_rotation(s.q, 7);
        let ta = ra[(1, 0)].atan2(ra[(0, 0)]);
        let tb = rb[(1, 0)].atan2(rb[(0, 0)]) - 0.4;
        let wrap = |d: f64| {
            (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        angle_a += wrap(ta - last.0);
        angle_b += wrap(tb - last.1);
        last = (ta, tb);
        let (wa, wb) = (s.v[5], s.v[11]);
        worst_speed = worst_speed.max((wb - ratio * wa).abs() / wa.abs().max(1e-300));
        worst_angle =
            worst_angle.max((angle_b - ratio * angle_a).abs() / angle_a.abs().max(1e-300));
        let exact = 0.5 * alpha * s.t * s.t;
        worst_law = worst_law.max((angle_a - exact).abs() / exact);
    })
    .unwrap();
    eprintln!(
        "coupler n = {ratio}: max rel |ω_b − n ω_a| = {worst_speed:.2e}, |θ_b − n θ_a| = {worst_angle:.2e}, \
         |θ_a − ½αt²| = {worst_law:.2e} (θ_a(2 s) = {angle_a:.4} rad)"
    );
    assert!(angle_a > 10.0, "shaft a must turn several revolutions");
    assert!(
        worst_speed < 1e-9 && worst_angle < 1e-9,
        "{worst_speed:e} {worst_angle:e}"
    );
    assert!(worst_law < 1e-9, "{worst_law:e}");
}

/// Planar four-bar in 3-D built from four revolute joints.
///
/// Reference: Grübler–Kutzbach: 3 moving bodies × 6 − 4 revolutes × 5 = −2,
/// while the planar mobility is 1 (Hartenberg & Denavit, *Kinematic
/// Synthesis of Linkages*, ch. 2), so exactly 3 of the 20 equations are
/// redundant — the out-of-plane loop closure (one translation normal to the
/// plane, two rotations about in-plane axes). The rank check must name
/// three such equations; after switching them off the mechanism must run
/// under gravity, and the switched-off equations must still hold (to 1e-8,
/// the scale of the Newton tolerance on positions of 0.5 m links) because
/// they are implied by the others. Without the removal, the integrator must
/// return an error, not panic.
#[test]
fn four_bar_redundant_constraints_reported() {
    let (la, lb, lc, lg) = (0.2, 0.5, 0.4, 0.45);
    let th: f64 = 60f64.to_radians();
    let pa = V3::zeros();
    let pd = V3::new(lg, 0.0, 0.0);
    let pb = V3::new(la * th.cos(), la * th.sin(), 0.0);
    // C: intersection of |C − B| = lb and |C − D| = lc (upper branch).
    let d = (pd - pb).norm();
    let x = (lb * lb - lc * lc + d * d) / (2.0 * d);
    let yh = (lb * lb - x * x).sqrt();
    let e = (pd - pb) / d;
    let nrm = V3::new(-e.y, e.x, 0.0);
    let pc = pb + e * x + nrm * yh;
    let bar = |sys: &mut System, name: &str, p0: V3, p1: V3, len: f64| {
        let dir = (p1 - p0) / len;
        let q = Quat::from_axis_angle(&V3::z_axis(), dir.y.atan2(dir.x));
        let m = 1.0 * len;
        sys.add_body(
            RigidBody::new(name, m, [1e-4, m * len * len / 12.0, m * len * len / 12.0])
                .at((p0 + p1) * 0.5, q),
        )
        .unwrap()
    };
    let build = || {
        let mut sys = System::new(V3::new(0.0, -9.81, 0.0));
        let crank = bar(&mut sys, "crank", pa, pb, la);
        let coupler = bar(&mut sys, "coupler", pb, pc, lb);
        let rocker = bar(&mut sys, "rocker", pd, pc, lc);
        let id = Quat::identity();
        let g_a = sys.ground_marker(pa, id);
        let g_d = sys.ground_marker(pd, id);
        let m = |sys: &mut System, b, p| sys.body_marker_world(b, p, id).unwrap();
        let (c_a, c_b) = (m(&mut sys, crank, pa), m(&mut sys, crank, pb));
        let (k_b, k_c) = (m(&mut sys, coupler, pb), m(&mut sys, coupler, pc));
        let (r_d, r_c) = (m(&mut sys, rocker, pd), m(&mut sys, rocker, pc));
        sys.add_joint("A", JointKind::Revolute, g_a, c_a).unwrap();
        sys.add_joint("B", JointKind::Revolute, c_b, k_b).unwrap();
        sys.add_joint("C", JointKind::Revolute, k_c, r_c).unwrap();
        sys.add_joint("D", JointKind::Revolute, g_d, r_d).unwrap();
        sys
    };
    let mut sys = build();
    let (q0, v0) = sys.initial_state();
    let mut phi = vec![0.0; sys.sizes().n_c];
    sys.constraints_into(0.0, &q0, &mut phi);
    assert!(phi.iter().all(|x| x.abs() < 1e-12), "assembled geometry");
    let rep = rank_check(&sys, 0.0, &q0, 1e-9).unwrap();
    for r in &rep.redundant {
        eprintln!(
            "redundant: joint {} equation {} ({})",
            r.name, r.equation, r.direction
        );
    }
    assert_eq!((rep.n_equations, rep.rank, rep.dof), (20, 17, 1), "{rep:?}");
    assert_eq!(rep.redundant.len(), 3);
    for r in &rep.redundant {
        assert!(["A", "B", "C", "D"].contains(&r.name.as_str()));
        assert!(
            [
                "translation z",
                "rotation about y (x_i ⊥ z_j)",
                "rotation about x (y_i ⊥ z_j)"
            ]
            .contains(&r.direction),
            "{r:?} is not an out-of-plane direction"
        );
    }
    // Unremoved: an error, not a panic.
    let opts = IntegratorOptions {
        h: 1e-3,
        ..IntegratorOptions::default()
    };
    let unremoved = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).and_then(|mut int| {
        let mut s = build();
        int.run(&mut s, 0.01, |_| {})
    });
    eprintln!("without removal: {unremoved:?}");
    assert!(unremoved.is_err());
    remove_redundant(&mut sys, &rep).unwrap();
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
    int.run(&mut sys, 1.0, |_| {}).unwrap();
    let st = int.state();
    let (q1, v1) = (st.q.to_vec(), st.v.to_vec());
    for r in &rep.redundant {
        sys.set_equation_active(r.constraint, r.equation, true)
            .unwrap();
    }
    let mut phi = vec![0.0; sys.sizes().n_c];
    sys.constraints_into(1.0, &q1, &mut phi);
    let worst = phi.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let crank_turn = clonk_mbd::marker::body_rotation(&q1, 0)[(1, 0)]
        .atan2(clonk_mbd::marker::body_rotation(&q1, 0)[(0, 0)]);
    eprintln!("four-bar after 1 s: max |Φ| of all 20 equations = {worst:.2e}, crank at {crank_turn:.4} rad, |v| {:.3}", v1.iter().map(|x| x * x).sum::<f64>().sqrt());
    assert!(worst < 1e-8, "{worst:e}");
    assert!(
        (crank_turn - th).abs() > 0.1,
        "the mechanism must have moved"
    );
}

/// Joint reaction of a body hanging at rest from a spherical joint, 0.2 m
/// below it, and of a revolute carrying a torque.
///
/// Reference: statics — the joint holds the weight, so the reaction on the
/// body's marker is +m g (upwards) with no torque about the joint centre
/// (the weight's line passes through it); a revolute joint about z holding
/// a body against an applied torque τ z reacts with −τ z on the body (the
/// joint's own rotation is free, so that torque must come from a
/// prescribed drive: here the driver's multiplier). Units: N, N m.
/// Tolerance 1e-9 relative: static equilibrium converges to 1e-12 N.
#[test]
fn joint_reactions_hold_the_load() {
    let m = 2.5;
    let mut sys = System::new(V3::new(0.0, -9.81, 0.0));
    let b = sys
        .add_body(
            RigidBody::new("bob", m, [0.01, 0.01, 0.01])
                .at(V3::new(0.0, -0.2, 0.0), Quat::identity()),
        )
        .unwrap();
    let g = sys.ground_marker(V3::zeros(), Quat::identity());
    let mb = sys
        .body_marker_world(b, V3::zeros(), Quat::identity())
        .unwrap();
    let joint = sys.add_joint("hook", JointKind::Spherical, g, mb).unwrap();
    let drive = sys
        .add_constraint(Box::new(PrescribedRotation::new(
            "hold",
            g,
            mb,
            Box::new(Constant { value: 0.0 }),
        )))
        .unwrap();
    let tau = 0.7;
    sys.add_force(Box::new(AppliedTorque::new(
        "twist",
        mb,
        V3::z(),
        Box::new(Constant { value: tau }),
    )))
    .unwrap();
    let (mut q, _) = sys.initial_state();
    let mut lambda = vec![0.0; sys.sizes().n_c];
    clonk_mbd::assembly::static_equilibrium(&sys, 0.0, &mut q, &mut lambda, 1e-12, 20).unwrap();
    let w = sys.constraint_reactions(joint, 0.0, &q, &lambda);
    let d = sys.constraint_reactions(drive, 0.0, &q, &lambda);
    eprintln!("hook on bob: {:?}; hold on bob: {:?}", w[1], d[1]);
    let weight = m * 9.81;
    assert!(
        (w[1].force - V3::new(0.0, weight, 0.0)).norm() < 1e-9 * weight,
        "{:?}",
        w[1]
    );
    assert!(w[1].torque.norm() < 1e-9 * weight, "{:?}", w[1]);
    assert!(
        (w[0].force + w[1].force).norm() < 1e-9 * weight,
        "action = reaction"
    );
    assert!(
        (d[1].torque - V3::new(0.0, 0.0, -tau)).norm() < 1e-9 * tau,
        "{:?}",
        d[1]
    );
}

/// A heavy top spinning at 1500 rpm on a spherical pivot, tilted 0.3 rad.
fn spinning_top(w_extra: V3) -> System {
    let w = 1500.0 * std::f64::consts::TAU / 60.0;
    let mut sys = System::new(V3::new(0.0, 0.0, -9.81));
    let tilt = Quat::from_euler_angles(0.3, 0.0, 0.0);
    let b = sys
        .add_body(
            RigidBody::new("top", 2.0, [0.01, 0.01, 0.015])
                .at(tilt * V3::new(0.0, 0.0, 0.1), tilt)
                .moving(V3::zeros(), V3::new(0.0, 0.0, w) + w_extra),
        )
        .unwrap();
    let g = sys.ground_marker(V3::zeros(), Quat::identity());
    let m = sys
        .body_marker(b, V3::new(0.0, 0.0, -0.1), Quat::identity())
        .unwrap();
    sys.add_joint("pivot", JointKind::Spherical, g, m).unwrap();
    sys
}

/// The generalized-α iteration matrix with the SO(3) tangent operator is
/// the exact Jacobian of the step equations.
///
/// Reference: central differences (step 1e-7) of the scaled step residual
/// `[r(q_n ⊕ (hΔq + δ), v + γ′δ, v̇ + β′δ, λ + β′δ_λ)/β′; Φ(q_n ⊕ (hΔq + δ))]`
/// with respect to (δ, δ_λ), at a rotation increment of 0.16 rad (1500 rpm,
/// h = 1e-3 s) with off-axis velocity components, against the matrix
/// stamped by `tangent_matrix_on_increment` and
/// `constraint_jacobian_on_increment` (with the mirrored Φ_qᵀ block).
/// Tolerance 1e-8 absolute on entries of order 0.1–1 (round-off of the
/// differences ≈ 1e-10); the identity approximation is off by
/// O(|hΔq|) ≈ 8e-3 in the constraint rows, which the same check shows.
#[test]
fn newton_matrix_with_tangent_operator_is_the_step_jacobian() {
    use clonk_mbd::{MatrixFactors, Stamp};
    let sys = spinning_top(V3::new(3.0, -2.0, 0.0));
    let (qn, v) = sys.initial_state();
    let s = sys.sizes();
    let n = s.n_v + s.n_c;
    let hdq: Vec<f64> = v.iter().map(|x| x * 1e-3).collect();
    let lam = [1.0, -2.0, 3.0];
    let vdot: Vec<f64> = (0..6).map(|k| 10.0 * (k as f64).sin()).collect();
    let (bp, gp) = (3.0e5, 1.5e3);
    let f = MatrixFactors {
        mass: 1.0,
        damping: gp / bp,
        stiffness: 1.0 / bp,
    };
    let step_residual = |d: &[f64]| -> Vec<f64> {
        let inc: Vec<f64> = (0..6).map(|i| hdq[i] + d[i]).collect();
        let mut q1 = qn.clone();
        sys.retract_into(&qn, &inc, &mut q1);
        let v1: Vec<f64> = (0..6).map(|i| v[i] + gp * d[i]).collect();
        let a1: Vec<f64> = (0..6).map(|i| vdot[i] + bp * d[i]).collect();
        let l1: Vec<f64> = (0..3).map(|i| lam[i] + bp * d[6 + i]).collect();
        let mut r = vec![0.0; 6];
        let x = DaePoint {
            t: 0.0,
            q: &q1,
            v: &v1,
            vdot: &a1,
            lambda: &l1,
        };
        sys.residual_into(&x, &mut r);
        let mut phi = vec![0.0; 3];
        sys.constraints_into(0.0, &q1, &mut phi);
        r.iter().map(|x| x / bp).chain(phi).collect()
    };
    let mut q1 = qn.clone();
    sys.retract_into(&qn, &hdq, &mut q1);
    let x = DaePoint {
        t: 0.0,
        q: &q1,
        v: &v,
        vdot: &vdot,
        lambda: &lam,
    };
    let mut worst = [0.0f64; 2];
    for (case, exact) in [(0, true), (1, false)] {
        let mut st = Stamp::new(n);
        for pass in 0..2 {
            if pass == 1 {
                st.begin_values();
            }
            st.set_block(0, 0, false);
            if exact {
                sys.tangent_matrix_on_increment(&x, &hdq, f, &mut st);
            } else {
                sys.tangent_matrix(&x, f, &mut st);
            }
            st.set_block(s.n_v, 0, true);
            if exact {
                sys.constraint_jacobian_on_increment(0.0, &q1, &hdq, &mut st);
            } else {
                sys.constraint_jacobian(0.0, &q1, &mut st);
            }
            if pass == 0 {
                st.finish_recording().unwrap();
            } else {
                st.end_values().unwrap();
            }
        }
        let a = st.to_dense();
        for j in 0..n {
            let mut d = vec![0.0; n];
            d[j] = 1e-7;
            let p = step_residual(&d);
            d[j] = -1e-7;
            let m = step_residual(&d);
            for i in 0..n {
                let fd = (p[i] - m[i]) / 2e-7;
                worst[case] = worst[case].max((fd - a[(i, j)]).abs());
            }
        }
    }
    eprintln!(
        "iteration matrix vs FD step Jacobian: tangent operator {:.2e}, identity {:.2e}",
        worst[0], worst[1]
    );
    assert!(worst[0] < 1e-8, "{}", worst[0]);
    assert!(
        worst[1] > 1e-3,
        "the identity approximation must show: {}",
        worst[1]
    );
}

/// With the exact step Jacobian Newton needs fewer iterations on the
/// spinning top at h = 1e-3 s (rotation increment 0.16 rad per step),
/// converging to the same solution.
///
/// Reference: the same run with the identity approximation
/// (`GenAlpha::set_group_tangent(false)`, the earlier behaviour): both
/// solve the same step equations to the Newton tolerance 1e-10 of the step
/// displacement, so the pivot-to-centre height agrees to 1e-8 m after
/// 0.5 s (measured 6e-9: 500 steps of Newton remainders); measured
/// 5.74 against 6.04 iterations per step and 251 against 344 matrix
/// factorisations. Asserted: no more iterations and fewer factorisations.
#[test]
fn spinning_top_converges_faster_with_the_tangent_operator() {
    let mut out = Vec::new();
    for on in [true, false] {
        let mut sys = spinning_top(V3::zeros());
        let (q0, mut v0) = sys.initial_state();
        project_velocities(&sys, 0.0, &q0, &mut v0).unwrap();
        let opts = IntegratorOptions {
            h: 1e-3,
            ..IntegratorOptions::default()
        };
        let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).unwrap();
        int.set_group_tangent(on);
        int.run(&mut sys, 0.5, |_| {}).unwrap();
        let s = int.stats();
        eprintln!(
            "top, tangent operator {on}: {:.2} Newton iterations per step, {} factorisations, z = {:.10}",
            s.newton_iterations as f64 / s.steps as f64,
            s.factorizations,
            int.state().q[2]
        );
        out.push((s, int.state().q[2]));
    }
    let ((a, za), (b, zb)) = (out[0], out[1]);
    assert!((za - zb).abs() < 1e-8, "{za} vs {zb}");
    assert!(a.newton_iterations <= b.newton_iterations, "{a:?} vs {b:?}");
    assert!(a.factorizations < b.factorizations, "{a:?} vs {b:?}");
}

/// Generalized-α at ρ∞ = 1 (α_m = α_f = γ = ½, β = ¼) on an undamped
/// torsional oscillator — a disk on a revolute bearing (five constraint
/// equations, so the algebraic components are exercised) held by a
/// rotational spring, J = 0.2 kg m², k = 1000 N m/rad, from θ = 0.1 rad at
/// rest — over 100 periods with adaptive steps.
///
/// Reference: closed form θ(t) = θ₀ cos ωt, ω = √(k/J) = 70.711 rad/s,
/// energy E = ½ k θ₀² = 5 J. With a ≡ v̇ (consistent start, α_m = α_f) the
/// scheme is the Newmark average-acceleration rule, which conserves the
/// energy of a linear undamped system exactly (Hughes, *The Finite Element
/// Method*, 2000, §9.1.3); what remains is the Newton tolerance and
/// rounding: |E/E₀ − 1| ≤ 1e-6 at every step. The period error of that
/// rule is (ωh)²/12 of the phase, so the end phase is checked against the
/// closed form within 2π·100·(ωh_max)²/12 ≈ 0.33 rad at h_max = T/40.
/// The run must end at the largest step, not with a collapsed step
/// (issue 20: 1e-154 s on the seed-000 rig).
#[test]
fn rho_inf_one_conserves_oscillator_energy() {
    let (j, k, th0): (f64, f64, f64) = (0.2, 1000.0, 0.1);
    let w = (k / j).sqrt();
    let period = 2.0 * std::f64::consts::PI / w;
    let mut sys = System::new(V3::zeros());
    let b = sys
        .add_body(RigidBody::new("disk", 1.0, [0.1, 0.1, j]).at(V3::zeros(), Quat::identity()))
        .unwrap();
    let g = sys.ground_marker(V3::zeros(), Quat::identity());
    let m = sys.body_marker(b, V3::zeros(), Quat::identity()).unwrap();
    sys.add_joint("bearing", JointKind::Revolute, g, m).unwrap();
    sys.add_force(Box::new(RotationalSpringDamper::new(
        "spring", g, m, k, 0.0,
    )))
    .unwrap();
    let (mut q, v) = sys.initial_state();
    // θ₀ about z: the body quaternion (scalar first after the position).
    let (o, _) = sys.body_offsets(b);
    let qz = Quat::from_axis_angle(&V3::z_axis(), th0);
    q[o + 3] = qz.w;
    q[o + 4] = qz.i;
    q[o + 5] = qz.j;
    q[o + 6] = qz.k;
    let h_max = period / 40.0;
    let opts = IntegratorOptions {
        rho_inf: 1.0,
        h: h_max / 10.0,
        control: clonk_mbd::StepControl::Adaptive {
            rtol: 1e-4,
            atol: 1e-6,
            h_min: 1e-12,
            h_max,
        },
        ..IntegratorOptions::default()
    };
    let mut gen = GenAlpha::new(&sys, 0.0, &q, &v, opts).unwrap();
    let e0 = 0.5 * k * th0 * th0;
    // θ from the quaternion (rotation about z only), ω_z the body rate.
    let (_, ov) = sys.body_offsets(b);
    let mut states: Vec<(f64, f64, f64, f64)> = Vec::new();
    let t_end = 100.0 * period;
    gen.run(&mut sys, t_end, |s| {
        let th = 2.0 * s.q[o + 6].atan2(s.q[o + 3]);
        states.push((s.t, th, s.v[ov + 5], s.h));
    })
    .unwrap();
    let mut worst = 0.0f64;
    for &(_, th, om, _) in &states {
        let e = 0.5 * j * om * om + 0.5 * k * th * th;
        worst = worst.max((e / e0 - 1.0).abs());
    }
    assert!(worst <= 1e-6, "energy drift {worst:.3e}");
    let &(t, th, _, h) = states.last().unwrap();
    assert!((t - t_end).abs() < 1e-9);
    // The steps stay at h_max: no collapse (only the start from h_max/10,
    // doubling: 4 steps, and the landing on t_end: 2, are shorter).
    let short = states.iter().filter(|s| s.3 < 0.5 * h_max).count();
    assert!(short <= 6, "{short} steps below h_max/2 (last h = {h:.3e})");
    // Phase: the closed form θ₀ cos ωt within the period error of the rule.
    let phase_tol = 2.0 * std::f64::consts::PI * 100.0 * (w * h_max).powi(2) / 12.0;
    let exact = th0 * (w * t).cos();
    assert!(
        (th - exact).abs() <= th0 * phase_tol,
        "θ(t_end) = {th:.6e}, closed form {exact:.6e}"
    );
}
