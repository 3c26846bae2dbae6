//! A Craig–Bampton superelement as floating-frame modal data
//! (`clonk_sim::superelement::modal_body_data`), checked against the
//! shell model it came from.
//!
//! Component: a coarse steel tube (clonk_fem::mesh::tube, r = 38.62 mm,
//! L = 0.589 m, the front tube of models/front_tube.toml; 16 × 6 quads,
//! wall 1.65 mm), RBE2 end rings `end_a`, `end_b`, 12 elastic modes,
//! reduced in the test (about a second in the test profile). Every mesh node
//! is an output node, so the superelement carries the full-field modes.
//!
//! References, each independent of the invariant code of clonk_cms:
//! 1. mass, first moment and inertia: the superelement's own invariants
//!    I1, I2, I7 (the conversion must return them, 1e-12 relative: only
//!    round-off of the ½ tr(I7) 1 − I7 inversion);
//! 2. W_kl = ∫ρ φ_k φ_lᵀ: summed directly over the assembled consistent
//!    mass matrix of clonk_fem and the full-field modes at the output nodes
//!    (translations and rotary inertia of the nodal rotations), 1e-10
//!    relative to the modal mass (round-off of two different summation
//!    orders of ~10³ terms);
//! 3. a free-floating flexible body built from it (clonk_mbd, no gravity,
//!    at rest, a tilted pose): its stamped mass matrix is the identity on
//!    the modes with no frame coupling (1e-12, 1e-10 absolute: I6 and the
//!    round-off of I3, I4) and its residual at a modal displacement is
//!    ω_k² η_k alone (1e-12), so its linear model is exactly the
//!    superelement's; `clonk_mbd::linear` (the `clonk eigen` path) returns
//!    its non-rigid natural frequencies |s| as the superelement's ω_k to
//!    2e-7 relative: the dense eigen solve of the non-symmetric first-order
//!    form resolves the degenerate pairs of the axisymmetric tube to
//!    ~1e-7 (measured worst 7.7e-8, the others ≤ 2e-8; single modes 1e-10).

#![allow(clippy::needless_range_loop)] // mode, component and node indices run together

use clonk_cms::{add_ring_interface, reduce, ModeSelection, ReduceOptions, Superelement};
use clonk_fem::{Assembly, Material, ShellModel, ShellSection};
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{Dae, DaePoint, FlexibleBody, MatrixFactors, Stamp, System};
use clonk_sim::superelement::{modal_body_data, SuperelementError};

const NQ: usize = 12;

fn coarse_tube(outputs_everywhere: bool) -> (ShellModel, Superelement) {
    let mut mesh = clonk_fem::mesh::tube::generate(&clonk_fem::mesh::tube::TubeSpec::new(
        0.03862, 0.589, 16, 6,
    ))
    .unwrap();
    let n_mesh = mesh.nodes.len();
    let a = add_ring_interface(&mut mesh, "end_a").unwrap();
    let b = add_ring_interface(&mut mesh, "end_b").unwrap();
    let steel = Material {
        e: 210e9,
        nu: 0.3,
        rho: 7850.0,
    };
    let model = ShellModel::new(mesh, ShellSection::new(steel, 1.65e-3));
    let mut opts = ReduceOptions::new(
        "tube",
        vec![("end_a".into(), a), ("end_b".into(), b)],
        ModeSelection::Count(NQ),
    );
    if outputs_everywhere {
        opts.outputs = (0..n_mesh).map(|i| (format!("n{i}"), i)).collect();
    }
    let (se, _) = reduce(&model, &opts).unwrap();
    (model, se)
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

#[test]
fn superelement_invariants_become_the_modal_body_data() {
    let (model, se) = coarse_tube(true);
    let n = se.modes();
    assert_eq!(n, NQ);
    let d = modal_body_data(&se, "tube").unwrap();
    d.validate().unwrap();
    let inv = &se.invariants;

    // 1. Mass, first moment, inertia about the frame origin.
    assert!(rel(d.mass, inv.mass, inv.mass) < 1e-12);
    let s = inv.mass * 0.589;
    for a in 0..3 {
        assert!(rel(d.s0[a], inv.first_moment[a], s) < 1e-12);
    }
    let tr = d.i0[0][0] + d.i0[1][1] + d.i0[2][2];
    let jscale = inv.inertia[1][1];
    for a in 0..3 {
        for b in 0..3 {
            let j = if a == b { tr } else { 0.0 } - d.i0[a][b];
            assert!(
                rel(j, inv.inertia[a][b], jscale) < 1e-12,
                "J[{a}][{b}] {j} vs {}",
                inv.inertia[a][b]
            );
        }
    }
    let c = inv.centre_of_mass();
    assert!((c[0] - 0.2945).abs() < 1e-12, "centre of mass {c:?}");

    // 2. W against the fem mass matrix and the full-field modes.
    let asm = Assembly::new(&model).unwrap();
    let m = asm.mass(&model).unwrap();
    let nn = model.mesh.nodes.len();
    // Full field (6 per node) of mode k from the output nodes and the two
    // interface masters (the last two nodes).
    let mut phi = vec![vec![0.0; 6 * nn]; n];
    for node in se.interfaces.iter().chain(&se.outputs) {
        let p = if let Some(i) = node.name.strip_prefix('n') {
            i.parse::<usize>().unwrap()
        } else if node.name == "end_a" {
            nn - 2
        } else {
            nn - 1
        };
        for (k, f) in phi.iter_mut().enumerate() {
            for cc in 0..6 {
                f[6 * p + cc] = node.shape(cc, k);
            }
        }
    }
    let cp = m.symbolic().col_ptr();
    let ri = m.symbolic().row_idx();
    let val = m.val();
    // W_kl(a, b) = Σ_pq M[6p+o+a', 6q+o+b'] with the node blocks isotropic:
    // entries couple equal components only (checked here), so
    // ∫ρ φ_k,a φ_l,b = Σ_{pq, o ∈ {0, 3}} φ_k[6p+o+a] M[6p+o, 6q+o] φ_l[6q+o+b].
    let mut scalar = std::collections::HashMap::new();
    for col in 0..m.ncols() {
        for t in cp[col]..cp[col + 1] {
            let row = ri[t];
            if val[t] == 0.0 {
                continue;
            }
            assert_eq!(row % 3, col % 3, "mass matrix couples different components");
            let key = (row / 6, col / 6, (row % 6) / 3);
            let e = scalar.entry(key).or_insert(val[t]);
            assert!(
                (*e - val[t]).abs() <= 1e-12 * e.abs(),
                "non-isotropic block"
            );
        }
    }
    for k in 0..n {
        for l in 0..n {
            let mut wkl = [[0.0; 3]; 3];
            for (&(p, q, o), &mpq) in &scalar {
                for a in 0..3 {
                    for b in 0..3 {
                        wkl[a][b] += phi[k][6 * p + 3 * o + a] * mpq * phi[l][6 * q + 3 * o + b];
                    }
                }
            }
            for a in 0..3 {
                for b in 0..3 {
                    let got = d.w[k * n + l][a][b];
                    assert!(
                        (got - wkl[a][b]).abs() < 1e-10,
                        "W[{k}][{l}]({a},{b}) = {got:e}, from the mass matrix {:e}",
                        wkl[a][b]
                    );
                }
            }
        }
    }

    // 3. Free-floating body: linearised frequencies are the superelement's.
    let mut sys = System::new(V3::zeros());
    sys.add_flexible_body(FlexibleBody::new(d).at(
        V3::new(0.3, -0.1, 0.2),
        Quat::from_euler_angles(0.2, -0.4, 0.7),
    ))
    .unwrap();
    let (q, v) = sys.initial_state();
    let z = vec![0.0; v.len()];
    let nv = v.len();
    // The body's linear model is exactly (M = 1 on the modes, no coupling
    // to the frame beyond round-off of I3, I4; K = diag ω²): the stamped
    // mass matrix and the residual at unit-ish modal displacements.
    let mut st = Stamp::new(nv);
    let x0 = DaePoint {
        t: 0.0,
        q: &q,
        v: &v,
        vdot: &z,
        lambda: &[],
    };
    let fm = MatrixFactors {
        mass: 1.0,
        damping: 0.0,
        stiffness: 0.0,
    };
    sys.tangent_matrix(&x0, fm, &mut st);
    st.finish_recording().unwrap();
    st.begin_values();
    sys.tangent_matrix(&x0, fm, &mut st);
    st.end_values().unwrap();
    let mm = st.to_dense();
    let mut r = vec![0.0; nv];
    let mut qk = q.clone();
    for k in 0..n {
        for l in 0..n {
            let e = if k == l { 1.0 } else { 0.0 };
            assert!((mm[(6 + k, 6 + l)] - e).abs() < 1e-12, "M_ηη[{k}][{l}]");
        }
        for a in 0..6 {
            assert!(
                mm[(a, 6 + k)].abs() < 1e-10,
                "M frame–mode [{a}][{k}] = {:e}",
                mm[(a, 6 + k)]
            );
        }
        qk[7 + k] = 1e-3;
        sys.residual_into(&DaePoint { q: &qk, ..x0 }, &mut r);
        qk[7 + k] = 0.0;
        for (i, ri) in r.iter().enumerate() {
            let want = if i == 6 + k { se.omega2[k] * 1e-3 } else { 0.0 };
            assert!(
                (ri - want).abs() <= 1e-12 * se.omega2[k] * 1e-3,
                "K row {i} col {k}: {ri:e}"
            );
        }
    }
    let lin = clonk_mbd::linear::linearize(
        &sys,
        &DaePoint {
            t: 0.0,
            q: &q,
            v: &v,
            vdot: &z,
            lambda: &[],
        },
    )
    .unwrap();
    let mut w: Vec<f64> = lin
        .modes
        .iter()
        .filter(|m| m.omega_n > 1.0)
        .map(|m| m.omega_n)
        .collect();
    w.sort_by(f64::total_cmp);
    assert_eq!(w.len(), n, "elastic modes of the free body: {w:?}");
    let mut worst = 0.0f64;
    for (k, wk) in w.iter().enumerate() {
        let r = se.omega2[k].sqrt();
        worst = worst.max(rel(*wk, r, r));
    }
    eprintln!(
        "free tube: {n} modes {:.1} … {:.1} Hz, worst |ω_mbd/ω_se − 1| = {worst:.2e}",
        w[0] / std::f64::consts::TAU,
        w[n - 1] / std::f64::consts::TAU
    );
    assert!(worst < 2e-7, "worst {worst:e}");
}

/// Without I9 the conversion refuses, naming the superelement and the
/// reduction option.
#[test]
fn superelement_without_i9_is_refused() {
    let (_, mut se) = coarse_tube(false);
    se.invariants.i9.clear();
    let e = modal_body_data(&se, "tube").unwrap_err();
    assert!(matches!(e, SuperelementError::NoI9 { .. }));
    let text = e.to_string();
    assert!(
        text.contains("`tube`") && text.contains("second_order_invariants"),
        "{text}"
    );
}
