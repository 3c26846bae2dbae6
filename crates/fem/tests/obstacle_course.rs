//! The shell obstacle course: element invariants and the two classical
//! curved-shell benchmarks.
//!
//! References:
//! - R. H. MacNeal and R. L. Harder (1985), "A proposed standard set of
//!   problems to test finite element accuracy", Finite Elements in Analysis
//!   and Design 1, 3–20: Scordelis–Lo roof (fig. and table for the roof,
//!   reference vertical midside displacement 0.3024) and pinched cylinder.
//! - T. Belytschko, H. Stolarski, W. K. Liu, N. Carpenter and J. S.-J. Ong
//!   (1985), "Stress projection for membrane and shear locking in shell
//!   finite elements", Comput. Meth. Appl. Mech. Eng. 51, 221–258: pinched
//!   cylinder with end diaphragms, reference displacement under the load
//!   1.8248e-5 (consistent units).
//! - Rigid-body modes and mass: exact properties of any conforming
//!   isoparametric element (six zero-energy modes; Σ M_trans = ρ t A).

use clonk_fem::constraints::Constraints;
use clonk_fem::shell::canonical::{
    cylinder_patch, pinched_cylinder, pinched_cylinder_with, scordelis_lo,
};
use clonk_fem::shell::{mitc3, mitc4, mitc9, ElementGeometry, ShellSection, DEFAULT_DRILLING};
use clonk_fem::{Assembly, Directors, ElementKind, Material, Reduction, ShellModel};
use faer::{Mat, Side};
use nalgebra::Vector3;

fn steel() -> ShellSection {
    ShellSection::new(
        Material {
            e: 210e9,
            nu: 0.3,
            rho: 7850.0,
        },
        1.65e-3,
    )
}

/// A warped, skewed quad (corner 3 lifted out of plane by 8 % of its size)
/// with averaged-looking, non-parallel directors.
fn warped_quad() -> ElementGeometry {
    let x = [
        [0.0, 0.0, 0.0],
        [0.03, 0.002, 0.0],
        [0.034, 0.027, 0.0024],
        [-0.004, 0.025, 0.0],
    ];
    let mut g = ElementGeometry::flat(&x, 4);
    let tilt: [[f64; 3]; 4] = [
        [0.05, 0.0, 1.0],
        [0.0, -0.04, 1.0],
        [-0.03, 0.02, 1.0],
        [0.02, 0.03, 1.0],
    ];
    for (d, t) in g.director.iter_mut().zip(tilt) {
        let l = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        *d = Vector3::new(t[0] / l, t[1] / l, t[2] / l);
    }
    g
}

/// A curved, skewed 9-node element: a 40° × 30 mm patch of a cylinder of
/// radius 38.6 mm (the front tube's), corners sheared by 4 mm, mid-edge and
/// centre nodes on the cylinder, directors the surface normals at the
/// nodes.
fn curved_quad9() -> ElementGeometry {
    let r = 0.0386;
    let mut x = [[0.0; 3]; 9];
    for (k, &(a, b)) in mitc9::NODE_RS.iter().enumerate() {
        // a along the arc, b along the axis; the shear moves the arc with b
        let phi = 0.35 * a + 0.05 * b;
        x[k] = [0.015 * b + 0.002 * a * b, r * phi.cos(), r * phi.sin()];
    }
    let mut g = ElementGeometry::flat(&x, 9);
    let normals = g.node_normals(9);
    g.director[..9].copy_from_slice(&normals[..9]);
    g
}

fn eigenvalues(k: &[f64], n: usize) -> Vec<f64> {
    let m = Mat::from_fn(n, n, |i, j| k[i * n + j]);
    m.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

/// Six zero-energy modes, no more: an unsupported MITC4 (warped, skewed,
/// non-parallel directors) and an MITC3, steel, t = 1.65 mm on a 30 mm
/// element. "Zero" is |λ| < 1e-12 λ_max: round-off of a 24×24 eigen solve
/// is ~1e-16 λ_max, while the smallest genuine eigenvalue (bending of a
/// thin element, (t/h)² below the transverse shear that sets λ_max) is
/// measured at 5e-8 λ_max; the seventh must exceed 1e-9 λ_max.
#[test]
fn rigid_body_modes_are_exactly_six() {
    let s = steel();
    let mut k = vec![0.0; 576];
    mitc4::stiffness_into(&warped_quad(), &s, &mut k).unwrap();
    let ev = eigenvalues(&k, 24);
    let max = ev[23];
    let zero = ev.iter().filter(|l| l.abs() < 1e-12 * max).count();
    eprintln!(
        "MITC4 smallest eigenvalues / max: {:?}",
        ev[..8].iter().map(|l| l / max).collect::<Vec<_>>()
    );
    assert_eq!(
        zero,
        6,
        "MITC4 eigenvalues / max: {:?}",
        ev.iter().map(|l| l / max).collect::<Vec<_>>()
    );
    assert!(ev[6] > 1e-9 * max, "seventh eigenvalue {:e}", ev[6] / max);

    let x = [
        [0.0, 0.0, 0.0],
        [0.03, 0.004, 0.001],
        [0.008, 0.026, -0.002],
    ];
    let mut k3 = vec![0.0; 324];
    mitc3::stiffness_into(&ElementGeometry::flat(&x, 3), &s, &mut k3).unwrap();
    let ev = eigenvalues(&k3, 18);
    let max = ev[17];
    let zero = ev.iter().filter(|l| l.abs() < 1e-12 * max).count();
    eprintln!(
        "MITC3 smallest eigenvalues / max: {:?}",
        ev[..8].iter().map(|l| l / max).collect::<Vec<_>>()
    );
    assert_eq!(
        zero,
        6,
        "MITC3 eigenvalues / max: {:?}",
        ev.iter().map(|l| l / max).collect::<Vec<_>>()
    );
    assert!(ev[6] > 1e-9 * max);
}

/// Six zero-energy modes for the curved, skewed MITC9 element
/// ([`curved_quad9`]), with the same thresholds as MITC4 above.
#[test]
fn rigid_body_modes_are_exactly_six_mitc9() {
    let s = steel();
    let g = curved_quad9();
    // the directors are the outward surface normals
    for k in 0..9 {
        let d = g.director[k];
        let radial = [0.0, g.x[k][1], g.x[k][2]];
        let l = (radial[1] * radial[1] + radial[2] * radial[2]).sqrt();
        let c = (d[1] * radial[1] + d[2] * radial[2]) / l;
        assert!(c.abs() > 0.999, "node {k}: director {d:?}");
    }
    let mut k = vec![0.0; mitc9::NDOF * mitc9::NDOF];
    mitc9::stiffness_into(&g, &s, &mut k).unwrap();
    let ev = eigenvalues(&k, mitc9::NDOF);
    let max = ev[mitc9::NDOF - 1];
    let zero = ev.iter().filter(|l| l.abs() < 1e-12 * max).count();
    eprintln!(
        "MITC9 smallest eigenvalues / max: {:?}",
        ev[..8].iter().map(|l| l / max).collect::<Vec<_>>()
    );
    assert_eq!(zero, 6, "MITC9 eigenvalues / max: {:?}", &ev[..10]);
    assert!(ev[6] > 1e-9 * max, "seventh eigenvalue {:e}", ev[6] / max);
}

/// MITC9 mass on a flat parallelogram with straight-sided node placement:
/// Σ of one direction's translational entries is ρ t A and of one rotation
/// ρ t³/12 A (exact for the 3×3 rule; A = |a × b|). Round-off tolerance.
#[test]
fn consistent_mass_sums_to_rho_t_area_mitc9() {
    let s = steel();
    let (a, b) = ([0.03, 0.0, 0.0], [0.01, 0.02, 0.0]);
    let mut x = [[0.0; 3]; 9];
    for (k, &(r, t)) in mitc9::NODE_RS.iter().enumerate() {
        let (u, v) = (0.5 * (1.0 + r), 0.5 * (1.0 + t));
        x[k] = [u * a[0] + v * b[0], u * a[1] + v * b[1], 0.0];
    }
    let area = 0.03 * 0.02;
    let mut m = vec![0.0; mitc9::NDOF * mitc9::NDOF];
    mitc9::mass_into(&ElementGeometry::flat(&x, 9), &s, &mut m).unwrap();
    let expected = s.material.rho * s.thickness * area;
    let n = mitc9::NDOF;
    for c in 0..3 {
        let (mut sum, mut rot) = (0.0, 0.0);
        for p in 0..9 {
            for q in 0..9 {
                sum += m[(6 * p + c) * n + 6 * q + c];
                rot += m[(6 * p + 3 + c) * n + 6 * q + 3 + c];
            }
        }
        assert!((sum / expected - 1.0).abs() < 1e-12, "{sum} vs {expected}");
        let rot_expected = expected * s.thickness * s.thickness / 12.0;
        assert!((rot / rot_expected - 1.0).abs() < 1e-12);
    }
}

/// Σ_ij of the translational mass entries of one direction equals ρ t A
/// (exact for 2×2 Gauss on a bilinear quad; A by the same rule, checked
/// here on a flat parallelogram, where A = |a × b| exactly). Tolerance
/// 1e-12 relative: round-off only.
#[test]
fn consistent_mass_sums_to_rho_t_area() {
    let s = steel();
    let x = [
        [0.0, 0.0, 0.0],
        [0.03, 0.0, 0.0],
        [0.04, 0.02, 0.0],
        [0.01, 0.02, 0.0],
    ];
    let area = 0.03 * 0.02;
    let mut m = vec![0.0; 576];
    mitc4::mass_into(&ElementGeometry::flat(&x, 4), &s, &mut m).unwrap();
    let expected = s.material.rho * s.thickness * area;
    for c in 0..3 {
        let mut sum = 0.0;
        for a in 0..4 {
            for b in 0..4 {
                sum += m[(6 * a + c) * 24 + 6 * b + c];
            }
        }
        assert!(
            (sum / expected - 1.0).abs() < 1e-12,
            "direction {c}: {sum} vs {expected}"
        );
        let mut rot = 0.0;
        for a in 0..4 {
            for b in 0..4 {
                rot += m[(6 * a + 3 + c) * 24 + 6 * b + 3 + c];
            }
        }
        let rot_expected = expected * s.thickness * s.thickness / 12.0;
        assert!((rot / rot_expected - 1.0).abs() < 1e-12);
    }
    let xt = [[0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.01, 0.02, 0.0]];
    let mut m3 = vec![0.0; 324];
    mitc3::mass_into(&ElementGeometry::flat(&xt, 3), &s, &mut m3).unwrap();
    let mut sum = 0.0;
    for a in 0..3 {
        for b in 0..3 {
            sum += m3[(6 * a) * 18 + 6 * b];
        }
    }
    let expected = s.material.rho * s.thickness * 0.5 * 0.03 * 0.02;
    assert!((sum / expected - 1.0).abs() < 1e-12);
}

/// Scordelis–Lo roof, MITC4, 16×16 on the quarter: MacNeal & Harder's
/// reference 0.3024 (length units of the problem). Tolerance 2 %: the
/// usual acceptance for this mesh; the convergence table is in DESIGN.md.
#[test]
fn scordelis_lo_roof_mitc4() {
    let w = scordelis_lo(
        16,
        ElementKind::Quad4,
        Directors::default(),
        DEFAULT_DRILLING,
    )
    .unwrap();
    let err = w / 0.3024 - 1.0;
    eprintln!("Scordelis-Lo MITC4 16x16: {w:.5} ({:+.3} %)", 100.0 * err);
    assert!(err.abs() < 0.02, "w = {w}, error {:.3} %", 100.0 * err);
}

/// Scordelis–Lo roof, MITC3 (two triangles per quad cell, 24×24 cells):
/// same reference. Tolerance 3 %: triangles converge from below and more
/// slowly than quads; the figure is the measured 24-cell error with margin.
#[test]
fn scordelis_lo_roof_mitc3() {
    let w = scordelis_lo(
        24,
        ElementKind::Tri3,
        Directors::default(),
        DEFAULT_DRILLING,
    )
    .unwrap();
    let err = w / 0.3024 - 1.0;
    eprintln!("Scordelis-Lo MITC3 24x24x2: {w:.5} ({:+.3} %)", 100.0 * err);
    assert!(err.abs() < 0.03, "w = {w}, error {:.3} %", 100.0 * err);
}

/// Scordelis–Lo roof, MITC9, 8×8 on the quarter (17 × 17 nodes, about as
/// many as MITC4 16×16): reference 0.3024. Tolerance 1 %, half the MITC4
/// one: measured −0.52 % (4×4: −0.76 %, 16×16: −0.44 %, converging to the
/// shear-deformable value just below 0.3024).
#[test]
fn scordelis_lo_roof_mitc9() {
    let w = scordelis_lo(
        8,
        ElementKind::Quad9,
        Directors::default(),
        DEFAULT_DRILLING,
    )
    .unwrap();
    let err = w / 0.3024 - 1.0;
    eprintln!("Scordelis-Lo MITC9 8x8: {w:.5} ({:+.3} %)", 100.0 * err);
    assert!(err.abs() < 0.01, "w = {w}, error {:.3} %", 100.0 * err);
}

/// Pinched cylinder, MITC9, 16×16 on the octant: reference 1.8248e-5.
/// Tolerance 2 % (measured +0.95 %; 8×8 −0.02 %: the point load's
/// singularity and transverse shear take the converged Reissner–Mindlin
/// value slightly above the thin-shell reference).
#[test]
fn pinched_cylinder_mitc9() {
    let w = pinched_cylinder_with(
        16,
        ElementKind::Quad9,
        Directors::default(),
        DEFAULT_DRILLING,
    )
    .unwrap();
    let err = w / 1.8248e-5 - 1.0;
    eprintln!(
        "pinched cylinder MITC9 16x16: {w:.5e} ({:+.3} %)",
        100.0 * err
    );
    assert!(err.abs() < 0.02, "w = {w:e}, error {:.3} %", 100.0 * err);
}

/// Pinched cylinder with end diaphragms, MITC4, 32×32 on the octant:
/// Belytschko et al.'s reference 1.8248e-5. Tolerance 2 %.
#[test]
fn pinched_cylinder_mitc4() {
    let w = pinched_cylinder(32, Directors::default(), DEFAULT_DRILLING).unwrap();
    let err = w / 1.8248e-5 - 1.0;
    eprintln!(
        "pinched cylinder MITC4 32x32: {w:.5e} ({:+.3} %)",
        100.0 * err
    );
    assert!(err.abs() < 0.02, "w = {w:e}, error {:.3} %", 100.0 * err);
}

/// Determinism: assembling twice gives bit-identical K (the coloured
/// assembly fixes the summation order of every entry).
#[test]
fn assembly_is_bit_identical() {
    let mesh = cylinder_patch(0.0386, 1.0, 0.1, 12, 10, ElementKind::Quad4);
    let model = ShellModel::new(mesh, steel());
    let asm = Assembly::new(&model).unwrap();
    let k1 = asm.stiffness(&model).unwrap();
    let k2 = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| asm.stiffness(&model).unwrap());
    assert!(k1
        .val()
        .iter()
        .zip(k2.val())
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    // clamping everything leaves no DOF
    let mut c = Constraints::new();
    for n in 0..model.mesh.nodes.len() {
        c.clamp(n);
    }
    assert_eq!(Reduction::new(&model.mesh.nodes, &c).unwrap().nreduced(), 0);
}
