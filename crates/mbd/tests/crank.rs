//! Simeon's flexible slider–crank (Bari IVP test set, problem "crank"):
//! a rigid crank driven at Ω = 150 rad/s, an elastic connecting rod as a
//! floating-frame modal body, a rigid slider on the rod end.
//!
//! Reference: [Simeon 1996] and [IVP test set] (docs/references.md) — B. Simeon,
//! *Modelling a flexible slider crank mechanism by a mixed system of DAEs
//! and PDEs*, Math. Modelling of Systems 2 (1996) 1–18; test-set code
//! `Ex_crank.f` (subroutine `RESMBS`), reference solution at t = 0.1 s by
//! MEBDFI at atol = rtol = 1e-14, defaults (linear stiffness, no damping),
//! initial values ini = 1.
//!
//! The rod model of the test set, rebuilt here as `ModalBodyData`
//! (material coordinate s = ξ/L2 ∈ [0, 1] along the rod, floating frame
//! at the crank pin with x along the chord to the rod end):
//! - lateral `u_y = q1 sin(πs) + q2 sin(2πs)`,
//! - longitudinal quadratic element `u_x = q3 4s(1 − s) + q4 s(2s − 1)`
//!   (middle node q3, end node q4),
//!
//! with the test set's FE matrices and vectors (c1, c2, c12, c21, B, M_q,
//! K_q, with its π = 3.1415927). Two facts of that model matter:
//! (1) its longitudinal mass block `ρAL (8, 1; 1, 2)` is 15 times the
//! consistent mass of the quadratic element (`ρAL (8, 1; 1, 2)/15`, which
//! the other vectors do follow — checked below by quadrature); the
//! reference's eigenfrequencies 6840.8 and 24612.7 rad/s are those of the
//! heavier block, so clonk's rod carries it too; (2) q3 and q4 are
//! coupled in M_q and K_q, while `ModalBodyData` takes mass-orthogonal
//! modes with `K = diag(ω² m)`: the two longitudinal shape functions are
//! replaced by the M_q-orthonormal eigenvectors of the 2 × 2 pencil
//! (K_q, M_q) (all invariants transformed alike), and the results are
//! compared in the original coordinates q = T η.

// The test set's 7-digit π and its published 16-digit reference values are
// kept as printed; the invariants are index-heavy tensor loops.
#![allow(
    clippy::approx_constant,
    clippy::excessive_precision,
    clippy::needless_range_loop
)]

use clonk_mbd::assembly::{rank_check, remove_redundant};
use clonk_mbd::law::Linear;
use clonk_mbd::problems::beam::quadrature;
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{
    FlexibleBody, GenAlpha, IntegratorOptions, JointKind, MassPoint, ModalBodyData, ModalNode,
    PrescribedRotation, RigidBody, System,
};

/// The test set's π (`PARAMETER (PI = 3.1415927D0)` in `RESMBS`).
const PI7: f64 = 3.1415927;

// Parameters of `crankpar` (dae-references.md §4.1).
const M1: f64 = 0.36;
const L1: f64 = 0.15;
const J1: f64 = 0.002727;
const M2: f64 = 0.151104;
const L2: f64 = 0.30;
const J2: f64 = 0.0045339259;
const M3: f64 = 0.075552;
const BB: f64 = 0.008;
const HH: f64 = 0.008;
const EE: f64 = 2.0e11;
const RHO: f64 = 7870.0;
const OMEGA: f64 = 150.0;

/// The rod's data in the original coordinates (q1, q2, q3, q4), as the
/// test set writes it: (c1, c2, c12, c21, B, M_q, K_q), the vectors without
/// the factor ρ (as in `RESMBS`), M_q with it.
struct RodFe {
    c1: [f64; 4],
    c2: [f64; 4],
    c12: [f64; 4],
    c21: [f64; 4],
    b: [[f64; 4]; 4],
    mq: [[f64; 4]; 4],
    kq: [[f64; 4]; 4],
}

fn rod_fe() -> RodFe {
    let facm = RHO * BB * HH * L2;
    let fack = EE * BB * HH / L2;
    let facb = BB * HH * L2;
    let p3 = PI7.powi(3);
    let mut b = [[0.0; 4]; 4];
    b[0][2] = -facb * 16.0 / p3;
    b[0][3] = facb * (8.0 / p3 - 1.0 / PI7);
    b[1][3] = facb * 0.5 / PI7;
    b[2][0] = facb * 16.0 / p3;
    b[3][0] = -facb * (8.0 / p3 - 1.0 / PI7);
    b[3][1] = -facb * 0.5 / PI7;
    let mut mq = [[0.0; 4]; 4];
    mq[0][0] = facm * 0.5;
    mq[1][1] = facm * 0.5;
    mq[2][2] = facm * 8.0;
    mq[2][3] = facm;
    mq[3][2] = facm;
    mq[3][3] = facm * 2.0;
    let mut kq = [[0.0; 4]; 4];
    let hl2 = (HH / L2) * (HH / L2);
    kq[0][0] = fack * PI7.powi(4) / 24.0 * hl2;
    kq[1][1] = fack * PI7.powi(4) * 2.0 / 3.0 * hl2;
    kq[2][2] = fack * 16.0 / 3.0;
    kq[2][3] = -fack * 8.0 / 3.0;
    kq[3][2] = -fack * 8.0 / 3.0;
    kq[3][3] = fack * 7.0 / 3.0;
    RodFe {
        c1: [0.0, 0.0, facb * 2.0 / 3.0, facb / 6.0],
        c2: [facb * 2.0 / PI7, 0.0, 0.0, 0.0],
        c12: [0.0, 0.0, L2 * facb / 3.0, L2 * facb / 6.0],
        c21: [L2 * facb / PI7, -L2 * facb * 0.5 / PI7, 0.0, 0.0],
        b,
        mq,
        kq,
    }
}

/// Displacement field of the original coordinates at s = ξ/L2 (true π).
fn shapes(s: f64) -> [[f64; 3]; 4] {
    let pi = std::f64::consts::PI;
    [
        [0.0, (pi * s).sin(), 0.0],
        [0.0, (2.0 * pi * s).sin(), 0.0],
        [4.0 * s * (1.0 - s), 0.0, 0.0],
        [s * (2.0 * s - 1.0), 0.0, 0.0],
    ]
}

/// The longitudinal basis change: columns of `v` are the (K_q, M_q)
/// eigenvectors of the (q3, q4) block, M_q-orthonormal, with ω².
fn longitudinal_modes(fe: &RodFe) -> ([[f64; 2]; 2], [f64; 2]) {
    let (m, k) = (
        [[fe.mq[2][2], fe.mq[2][3]], [fe.mq[3][2], fe.mq[3][3]]],
        [[fe.kq[2][2], fe.kq[2][3]], [fe.kq[3][2], fe.kq[3][3]]],
    );
    // det(K − λM) = a λ² + b λ + c.
    let a = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let b = -(k[0][0] * m[1][1] + k[1][1] * m[0][0] - k[0][1] * m[1][0] - k[1][0] * m[0][1]);
    let c = k[0][0] * k[1][1] - k[0][1] * k[1][0];
    let d = (b * b - 4.0 * a * c).sqrt();
    let lam = [(-b - d) / (2.0 * a), 2.0 * c / (-b - d)];
    let mut v = [[0.0; 2]; 2];
    for (j, &l) in lam.iter().enumerate() {
        // Row 1 of (K − λM) x = 0 (its entries do not vanish here).
        let x = [-(k[0][1] - l * m[0][1]), k[0][0] - l * m[0][0]];
        let mm =
            x[0] * (m[0][0] * x[0] + m[0][1] * x[1]) + x[1] * (m[1][0] * x[0] + m[1][1] * x[1]);
        let s = 1.0 / mm.sqrt();
        v[0][j] = x[0] * s;
        v[1][j] = x[1] * s;
    }
    (v, lam)
}

/// `q = T η`: identity on (q1, q2), the longitudinal eigenvectors on (q3, q4).
fn basis(v: &[[f64; 2]; 2]) -> [[f64; 4]; 4] {
    let mut t = [[0.0; 4]; 4];
    t[0][0] = 1.0;
    t[1][1] = 1.0;
    for a in 0..2 {
        for b in 0..2 {
            t[2 + a][2 + b] = v[a][b];
        }
    }
    t
}

/// The rod as `ModalBodyData` in the modal coordinates η (q = T η), with
/// its end node "end" at (L2, 0, 0).
fn rod_data(fe: &RodFe, t: &[[f64; 4]; 4], omega2: [f64; 4]) -> ModalBodyData {
    // Invariants in the original coordinates (body axes x along the rod,
    // y lateral in the plane, z normal to it).
    let mut s1 = [[0.0; 3]; 4];
    let mut q = [[[0.0; 3]; 3]; 4];
    let mut w = [[[[0.0; 3]; 3]; 4]; 4];
    for j in 0..4 {
        s1[j] = [RHO * fe.c1[j], RHO * fe.c2[j], 0.0];
        q[j][0][0] = RHO * fe.c12[j];
        q[j][0][1] = RHO * fe.c21[j];
    }
    for j in 0..4 {
        for l in 0..4 {
            let lateral = |i: usize| i < 2;
            match (lateral(j), lateral(l)) {
                (true, true) => w[j][l][1][1] = fe.mq[j][l],
                (false, false) => w[j][l][0][0] = fe.mq[j][l],
                // ∫ρ Φ_j,x Φ_l,y for j longitudinal, l lateral: ρ B(j, l).
                (false, true) => w[j][l][0][1] = RHO * fe.b[j][l],
                // ∫ρ Φ_j,y Φ_l,x = ρ B(l, j).
                (true, false) => w[j][l][1][0] = RHO * fe.b[l][j],
            }
        }
    }
    // End node: translation (0, sin kπ = 0 as in RESMBS, KV = 0; q4 axial),
    // rotation about z = ∂u_y/∂ξ.
    let end: [[f64; 6]; 4] = [
        [0.0, 0.0, 0.0, 0.0, 0.0, -PI7 / L2],
        [0.0, 0.0, 0.0, 0.0, 0.0, 2.0 * PI7 / L2],
        [0.0; 6],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ];
    // Transform: Φ'_a = Σ_j T_ja Φ_j.
    let mut s1t = vec![[0.0; 3]; 4];
    let mut qt = vec![[[0.0; 3]; 3]; 4];
    let mut wt = vec![[[0.0; 3]; 3]; 16];
    let mut endt = vec![[0.0; 6]; 4];
    for a in 0..4 {
        for j in 0..4 {
            let c = t[j][a];
            if c == 0.0 {
                continue;
            }
            for x in 0..3 {
                s1t[a][x] += c * s1[j][x];
                for y in 0..3 {
                    qt[a][x][y] += c * q[j][x][y];
                }
            }
            for x in 0..6 {
                endt[a][x] += c * end[j][x];
            }
            for b in 0..4 {
                for l in 0..4 {
                    let cc = c * t[l][b];
                    if cc == 0.0 {
                        continue;
                    }
                    for x in 0..3 {
                        for y in 0..3 {
                            wt[a * 4 + b][x][y] += cc * w[j][l][x][y];
                        }
                    }
                }
            }
        }
    }
    // Rigid part: J2 about the pin about z is i0_xx + i0_yy (i0_xx = M2 L2²/3
    // of the line, i0_yy the cross-section's share M2 h²/12 of J2).
    let ixx = M2 * L2 * L2 / 3.0;
    ModalBodyData {
        name: "rod".into(),
        mass: M2,
        s0: [M2 * L2 / 2.0, 0.0, 0.0],
        i0: [
            [ixx, 0.0, 0.0],
            [0.0, J2 - ixx, 0.0],
            [0.0, 0.0, M2 * BB * BB / 12.0],
        ],
        s1: s1t,
        q: qt,
        w: wt,
        omega2: omega2.to_vec(),
        damping_ratio: vec![0.0; 4],
        geometric_stiffness: Vec::new(),
        nodes: vec![ModalNode {
            name: "end".into(),
            position: [L2, 0.0, 0.0],
            shape: endt,
        }],
    }
}

fn mat_vec(t: &[[f64; 4]; 4], x: &[f64]) -> [f64; 4] {
    let mut y = [0.0; 4];
    for i in 0..4 {
        for j in 0..4 {
            y[i] += t[i][j] * x[j];
        }
    }
    y
}

/// `T⁻¹ x` (T is block diagonal: identity and the 2 × 2 eigenvector block).
fn inv_vec(v: &[[f64; 2]; 2], x: &[f64; 4]) -> Vec<f64> {
    let det = v[0][0] * v[1][1] - v[0][1] * v[1][0];
    vec![
        x[0],
        x[1],
        (v[1][1] * x[2] - v[0][1] * x[3]) / det,
        (-v[1][0] * x[2] + v[0][0] * x[3]) / det,
    ]
}

/// The rebuilt rod data agree with the test set's: quadrature of the shape
/// functions reproduces c1, c2, c12, c21, B and the lateral M_q (to the
/// 1.5e-8 relative of the 7-digit π, 1.1e-7 in B(1, 4) ∝ 8/π³ − 1/π by
/// cancellation; tolerance 3e-7), the longitudinal M_q is 15 × the consistent
/// mass, and the eigenfrequencies are those of dae-references.md §4.1
/// (1276.7, 5106.7, 6840.8, 24612.7 rad/s, computed independently there).
#[test]
fn crank_rod_data_match_the_test_set() {
    let fe = rod_fe();
    let (v, lam) = longitudinal_modes(&fe);
    let om2 = [
        fe.kq[0][0] / fe.mq[0][0],
        fe.kq[1][1] / fe.mq[1][1],
        lam[0],
        lam[1],
    ];
    let freq: Vec<f64> = om2.iter().map(|x| x.sqrt()).collect();
    eprintln!("rod eigenfrequencies {freq:.1?} rad/s");
    for (f, r) in freq.iter().zip([1276.7, 5106.7, 6840.8, 24612.7]) {
        assert!((f - r).abs() < 0.06, "{f} vs {r}");
    }
    // Independent integrals: 20 five-point Gauss panels, unit density line.
    let rho_a = RHO * BB * HH;
    let pts: Vec<MassPoint> = quadrature(0.0, L2, 20)
        .into_iter()
        .map(|(x, wq)| MassPoint {
            mass: rho_a * wq,
            position: [x, 0.0, 0.0],
            shape: shapes(x / L2).to_vec(),
        })
        .collect();
    let quad = ModalBodyData::from_mass_points("quad", &pts, vec![0.0; 4], vec![0.0; 4], vec![]);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-30);
    let mut worst = 0.0f64;
    for j in 0..4 {
        for (got, want) in [
            (quad.s1[j][0], RHO * fe.c1[j]),
            (quad.s1[j][1], RHO * fe.c2[j]),
            (quad.q[j][0][0], RHO * fe.c12[j]),
            (quad.q[j][0][1], RHO * fe.c21[j]),
        ] {
            if want != 0.0 {
                worst = worst.max(rel(got, want));
            } else {
                assert!(got.abs() < 1e-12, "{got}");
            }
        }
        for l in 0..4 {
            let wq = quad.w[j * 4 + l];
            // B(j, l) = ∫ (Φ_j,x Φ_l,y − Φ_j,y Φ_l,x).
            let b = wq[0][1] - wq[1][0];
            if fe.b[j][l] != 0.0 {
                worst = worst.max(rel(b, RHO * fe.b[j][l]));
            }
            let m = wq[0][0] + wq[1][1];
            if j < 2 && l < 2 && fe.mq[j][l] != 0.0 {
                worst = worst.max(rel(m, fe.mq[j][l]));
            }
            if j >= 2 && l >= 2 {
                assert!(rel(15.0 * m, fe.mq[j][l]) < 1e-12, "{j}{l}: {m}");
            }
        }
    }
    eprintln!("test-set FE vectors vs quadrature: max rel {worst:.2e}");
    assert!(worst < 3e-7, "{worst:e}");
    // The transformed body is mass-orthogonal (ModalBodyData::validate).
    let data = rod_data(&fe, &basis(&v), om2);
    data.validate().unwrap();
}

/// Angle of the rod's floating frame about z (world).
fn frame_angle(sys: &System, rod: clonk_mbd::FlexBodyId, q: &[f64]) -> f64 {
    let r = sys.flexible_body_rotation(rod, q);
    r[(1, 0)].atan2(r[(0, 0)])
}

/// Runs the crank to t = 0.1 s at step h; returns (φ2, x3, q1..q4, Newton
/// iterations per step).
fn run_crank(h: f64, rho_inf: f64, group_tangent: bool) -> ([f64; 6], f64) {
    let fe = rod_fe();
    let (v, lam) = longitudinal_modes(&fe);
    let om2 = [
        fe.kq[0][0] / fe.mq[0][0],
        fe.kq[1][1] / fe.mq[1][1],
        lam[0],
        lam[1],
    ];
    let t = basis(&v);
    let data = rod_data(&fe, &t, om2);
    // Initial values ini = 1 (dae-references.md §4.1).
    let x3 = 0.450016933;
    let q0 = [0.0, 0.0, 0.103339863e-4, 0.169327969e-4];
    let (w1, w2, x3d) = (150.0, -74.9957670, -0.268938672e-5);
    let qd0 = [
        0.444896105,
        0.463434311e-2,
        -0.178591076e-5,
        -0.268938672e-5,
    ];
    let mut sys = System::new(V3::zeros());
    // Crank: a bar from the pivot (origin) to the pin (L1, 0, 0); frame at
    // its centre of mass, J1 about the pivot.
    let izz = J1 - M1 * L1 * L1 / 4.0;
    let crank = sys
        .add_body(
            RigidBody::new("crank", M1, [1e-5, izz, izz])
                .at(V3::new(L1 / 2.0, 0.0, 0.0), Quat::identity())
                .moving(V3::new(0.0, w1 * L1 / 2.0, 0.0), V3::new(0.0, 0.0, w1)),
        )
        .unwrap();
    let rod = sys
        .add_flexible_body(
            FlexibleBody::new(data)
                .at(V3::new(L1, 0.0, 0.0), Quat::identity())
                .moving(V3::new(0.0, w1 * L1, 0.0), V3::new(0.0, 0.0, w2))
                .deformed(inv_vec(&v, &q0), inv_vec(&v, &qd0)),
        )
        .unwrap();
    let slider = sys
        .add_body(
            RigidBody::new("slider", M3, [1e-5, 1e-5, 1e-5])
                .at(V3::new(x3, 0.0, 0.0), Quat::identity())
                .moving(V3::new(x3d, 0.0, 0.0), V3::zeros()),
        )
        .unwrap();
    let ground = sys.ground_marker(V3::zeros(), Quat::identity());
    let pivot = sys
        .body_marker(crank, V3::new(-L1 / 2.0, 0.0, 0.0), Quat::identity())
        .unwrap();
    let pin = sys
        .body_marker(crank, V3::new(L1 / 2.0, 0.0, 0.0), Quat::identity())
        .unwrap();
    let rod_pin = sys
        .flex_frame_marker(rod, V3::zeros(), Quat::identity())
        .unwrap();
    let rod_end = sys.flex_node_marker(rod, "end", Quat::identity()).unwrap();
    let slider_c = sys
        .body_marker(slider, V3::zeros(), Quat::identity())
        .unwrap();
    // Slideway along world x: marker z axes along x.
    let along_x = Quat::from_axis_angle(&V3::y_axis(), std::f64::consts::FRAC_PI_2);
    let way = sys.ground_marker(V3::zeros(), along_x);
    let slider_way = sys.body_marker(slider, V3::zeros(), along_x).unwrap();
    sys.add_joint("pivot", JointKind::Revolute, ground, pivot)
        .unwrap();
    sys.add_constraint(Box::new(PrescribedRotation::new(
        "drive",
        ground,
        pivot,
        Box::new(Linear {
            offset: 0.0,
            slope: OMEGA,
        }),
    )))
    .unwrap();
    sys.add_joint("pin", JointKind::Revolute, pin, rod_pin)
        .unwrap();
    // The slider on the rod end (axial deflection included through the
    // node marker); in 3-D the out-of-plane equation of this closed loop is
    // redundant and is switched off by the rank check.
    sys.add_joint("end", JointKind::Spherical, rod_end, slider_c)
        .unwrap();
    sys.add_joint("slideway", JointKind::Translational, way, slider_way)
        .unwrap();
    let (qs, vs) = sys.initial_state();
    let rep = rank_check(&sys, 0.0, &qs, 1e-9).unwrap();
    assert_eq!(rep.redundant.len(), 1, "{rep:?}");
    assert_eq!(rep.dof, 4, "4 modal degrees of freedom remain: {rep:?}");
    remove_redundant(&mut sys, &rep).unwrap();
    let opts = IntegratorOptions {
        rho_inf,
        h,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&sys, 0.0, &qs, &vs, opts).unwrap();
    int.set_group_tangent(group_tangent);
    int.run(&mut sys, 0.1, |_| {}).unwrap();
    let st = int.state();
    let eta = sys.modal_coordinates(rod, st.q);
    let q = mat_vec(&t, eta);
    let (sq, _) = sys.body_offsets(slider);
    let stats = int.stats();
    (
        [
            frame_angle(&sys, rod, st.q),
            st.q[sq],
            q[0],
            q[1],
            q[2],
            q[3],
        ],
        stats.newton_iterations as f64 / stats.steps as f64,
    )
}

/// Reference at t = 0.1 s (dae-references.md §4.1, MEBDFI 1e-14).
const REF: [f64; 6] = [
    -0.3311734988256260,
    0.1697373328427860,
    0.1893192899613509e-3,
    0.2375751249879174e-4,
    -0.5323896770569702e-5,
    -0.8363313279112129e-5,
];

/// Simeon's slider–crank at h = 1e-4 s against the test-set reference.
///
/// Tolerances (dae-references.md §4.1, "Index-3 gen-α on this problem",
/// computed independently): φ2 and x3 within 1e-6 (index-3 gen-α reaches
/// 1.3e-8 / 1.2e-8 at h = 1e-4), the elastic q1..q4 within 2 % relative
/// (q1 3.7e-3, q4 1.3e-3 there): the reference carries undamped vibrations
/// of the stiff longitudinal modes (6.8e3, 2.5e4 rad/s, ωh = 0.7 and 2.5),
/// whose phase error the scheme accumulates, so the elastic coordinates
/// converge only slowly and not monotonically in h.
#[test]
fn flexible_slider_crank_matches_the_test_set_reference() {
    let ([phi2, x3, q1, q2, q3, q4], nit) = run_crank(1e-4, 0.9, true);
    let names = ["φ2", "x3", "q1", "q2", "q3", "q4"];
    let got = [phi2, x3, q1, q2, q3, q4];
    for k in 0..6 {
        eprintln!(
            "{}: {:+.10e} (ref {:+.10e}), abs err {:.2e}, rel {:.2e}",
            names[k],
            got[k],
            REF[k],
            (got[k] - REF[k]).abs(),
            ((got[k] - REF[k]) / REF[k]).abs()
        );
    }
    eprintln!("{nit:.2} Newton iterations per step");
    assert!((phi2 - REF[0]).abs() < 1e-6, "φ2 {phi2}");
    assert!((x3 - REF[1]).abs() < 1e-6, "x3 {x3}");
    for k in 2..6 {
        let rel = ((got[k] - REF[k]) / REF[k]).abs();
        assert!(
            rel < 0.02,
            "{}: {} vs {} ({rel:.2e})",
            names[k],
            got[k],
            REF[k]
        );
    }
}

/// The Newton matrix with the SO(3) tangent operator in its configuration
/// columns (the exact Jacobian of the step equations) against the identity
/// approximation, on the crank (rotation increments up to hΩ = 0.015 rad per
/// step at h = 1e-4 s).
///
/// Reference: both iterate to the same solution of the same step equations
/// (Newton tolerance 1e-10 of the step displacement, so the two runs agree
/// to ≈ 1e-10 after 1000 steps; tolerance 1e-9 on φ2, x3 and 1e-6 relative
/// on q); the exact Jacobian must not need more iterations.
#[test]
fn crank_group_tangent_keeps_the_solution_and_saves_iterations() {
    let (exact, n_exact) = run_crank(1e-4, 0.9, true);
    let (ident, n_ident) = run_crank(1e-4, 0.9, false);
    eprintln!("Newton iterations per step: tangent operator {n_exact:.2}, identity {n_ident:.2}");
    for k in 0..6 {
        let tol = if k < 2 { 1e-9 } else { 1e-6 * REF[k].abs() };
        assert!(
            (exact[k] - ident[k]).abs() < tol,
            "{k}: {} vs {}",
            exact[k],
            ident[k]
        );
    }
    assert!(n_exact <= n_ident, "{n_exact} vs {n_ident}");
}
