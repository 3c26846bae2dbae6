//! Mode classification on analytic cylinder mode fields.
//!
//! Reference: the displacement fields of a circular cylindrical shell in
//! Leissa, *Vibration of Shells*, NASA SP-288 (1973), ch. 2: radial
//! u_r = cos(nθ) sin(mπx/L) (shell modes, n circumferential waves, m axial
//! half-waves), torsion u_θ = sin(mπx/L) (n = 0), axial u_x = sin(mπx/L)
//! (n = 0), beam bending u = sin(mπx/L) e_y (n = 1: u_r = cos θ ·,
//! u_θ = −sin θ ·). The fields are sampled exactly on a generated tube
//! mesh, so classification must recover kind, n and m exactly; the purity
//! and fit figures are asserted ≥ 0.999 (the sampled fields are pure up to
//! rounding; the sine fit on 21 rings is exact for the generating m).

use clonk_fem::classify::Cylinder;
use clonk_fem::classify::{classify, classify_all, ModeKind};
use clonk_fem::mesh::tube::{generate, TubeSpec};
use faer::Mat;
use nalgebra::Vector3;

const R: f64 = 0.03862; // m, front tube (Gnanakumarr et al. 2005, Table 1)
const L: f64 = 0.589; // m

fn mesh() -> clonk_fem::Mesh {
    generate(&TubeSpec {
        centre_nodes: true, // masters on the axis must be ignored
        ..TubeSpec::new(R, L, 32, 20)
    })
    .unwrap()
}

fn axis() -> Cylinder {
    Cylinder {
        origin: Vector3::zeros(),
        axis: Vector3::x(),
    }
}

/// (u_r, u_θ, u_x) as a function of (θ, x).
type Field = dyn Fn(f64, f64) -> (f64, f64, f64);

/// Shape from (u_r, u_θ, u_x) as functions of (θ, x).
fn field(nodes: &[[f64; 3]], f: impl Fn(f64, f64) -> (f64, f64, f64)) -> Vec<f64> {
    let mut s = vec![0.0; 6 * nodes.len()];
    for (i, p) in nodes.iter().enumerate() {
        let r = (p[1] * p[1] + p[2] * p[2]).sqrt();
        if r < 1e-9 {
            continue;
        }
        let th = p[2].atan2(p[1]);
        let (ur, ut, ux) = f(th, p[0]);
        s[6 * i] = ux;
        s[6 * i + 1] = ur * th.cos() - ut * th.sin();
        s[6 * i + 2] = ur * th.sin() + ut * th.cos();
    }
    s
}

fn axial(m: usize, x: f64) -> f64 {
    (m as f64 * std::f64::consts::PI * x / L).sin()
}

#[test]
fn shell_modes_recover_n_and_m() {
    let mesh = mesh();
    for n in 2..=6 {
        for m in 1..=4 {
            let s = field(&mesh.nodes, |th, x| {
                ((n as f64 * th).cos() * axial(m, x), 0.0, 0.0)
            });
            let c = classify(&mesh.nodes, &axis(), &s).unwrap();
            assert_eq!(c.kind, ModeKind::Shell, "n={n} m={m}");
            assert_eq!((c.n, c.m), (n, m));
            assert!(c.purity > 0.999 && c.fit > 0.999, "{c:?}");
        }
    }
}

#[test]
fn n0_kinds_and_bending() {
    let mesh = mesh();
    let cases: [(ModeKind, usize, Box<Field>); 4] = [
        (
            ModeKind::Torsional,
            1,
            Box::new(|_, x| (0.0, axial(1, x), 0.0)),
        ),
        (ModeKind::Axial, 2, Box::new(|_, x| (0.0, 0.0, axial(2, x)))),
        (
            ModeKind::Radial,
            1,
            Box::new(|_, x| (axial(1, x), 0.0, 0.0)),
        ),
        (
            ModeKind::Bending,
            3,
            Box::new(|th, x| (th.cos() * axial(3, x), -th.sin() * axial(3, x), 0.0)),
        ),
    ];
    for (kind, m, f) in cases {
        let s = field(&mesh.nodes, f);
        let c = classify(&mesh.nodes, &axis(), &s).unwrap();
        assert_eq!(c.kind, kind);
        assert_eq!(c.m, m, "{kind:?}");
        assert_eq!(c.n, if kind == ModeKind::Bending { 1 } else { 0 });
        assert!(c.purity > 0.999, "{c:?}");
    }
}

#[test]
fn free_free_profiles_use_cosines() {
    // Free–free axial mode m = 1: u_x = cos(πx/L) (one half-wave).
    let mesh = mesh();
    let s = field(&mesh.nodes, |_, x| {
        (0.0, 0.0, (std::f64::consts::PI * x / L).cos())
    });
    let c = classify(&mesh.nodes, &axis(), &s).unwrap();
    assert_eq!((c.kind, c.n, c.m), (ModeKind::Axial, 0, 1));
}

#[test]
fn degenerate_pairs_are_reported() {
    // cos 2θ and sin 2θ shells at the same frequency (2304 Hz, the front
    // tube breathing mode of seed 001) pair; a torsion mode does not.
    let mesh = mesh();
    let a = field(&mesh.nodes, |th, x| {
        ((2.0 * th).cos() * axial(1, x), 0.0, 0.0)
    });
    let b = field(&mesh.nodes, |th, x| {
        ((2.0 * th).sin() * axial(1, x), 0.0, 0.0)
    });
    let t = field(&mesh.nodes, |_, x| (0.0, axial(1, x), 0.0));
    let nd = a.len();
    let shapes = Mat::from_fn(nd, 3, |i, j| [&a, &b, &t][j][i]);
    let out = classify_all(
        &mesh.nodes,
        &axis(),
        &[2304.0, 2304.0 * (1.0 + 1e-7), 2671.0],
        shapes.as_ref(),
        1e-5,
    )
    .unwrap();
    assert_eq!(out[0].partner, Some(1));
    assert_eq!(out[1].partner, Some(0));
    assert_eq!(out[2].partner, None);
    assert_eq!(out[2].class.kind, ModeKind::Torsional);
    // A rotated pair member (phase 30°) is still n = 2, m = 1.
    let rot = field(&mesh.nodes, |th, x| {
        (
            (2.0 * th + std::f64::consts::FRAC_PI_6).cos() * axial(1, x),
            0.0,
            0.0,
        )
    });
    let c = classify(&mesh.nodes, &axis(), &rot).unwrap();
    assert_eq!((c.n, c.m), (2, 1));
}
