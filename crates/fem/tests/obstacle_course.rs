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
use clonk_fem::shell::{mitc3, mitc4, surface_load_into, ElementGeometry, ShellSection};
use clonk_fem::static_solve::solve_spd;
use clonk_fem::{Assembly, Element, ElementKind, Material, Mesh, Reduction, ShellModel};
use faer::{Mat, Side};

/// A cylindrical patch about the y axis: angle φ from the +z axis
/// (x = R sin φ, z = R cos φ), φ ∈ [0, phi], y ∈ [0, len]; `nphi × ny`
/// quads, or twice as many triangles. Node (i, j) has index `j (nphi+1) + i`.
fn cylinder_patch(r: f64, phi: f64, len: f64, nphi: usize, ny: usize, kind: ElementKind) -> Mesh {
    let mut mesh = Mesh::default();
    for j in 0..=ny {
        for i in 0..=nphi {
            let a = phi * i as f64 / nphi as f64;
            let y = len * j as f64 / ny as f64;
            mesh.nodes.push([r * a.sin(), y, r * a.cos()]);
            mesh.node_ids.push(mesh.nodes.len() as u64);
        }
    }
    let id = |i: usize, j: usize| j * (nphi + 1) + i;
    for j in 0..ny {
        for i in 0..nphi {
            // counter-clockwise about the outward normal
            let q = [id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)];
            match kind {
                ElementKind::Quad4 => mesh.elements.push(Element {
                    kind,
                    nodes: q,
                    property: 0,
                    id: mesh.elements.len() as u64 + 1,
                }),
                ElementKind::Tri3 => {
                    for t in [[q[0], q[1], q[2], 0], [q[0], q[2], q[3], 0]] {
                        mesh.elements.push(Element {
                            kind,
                            nodes: t,
                            property: 0,
                            id: mesh.elements.len() as u64 + 1,
                        });
                    }
                }
            }
        }
    }
    mesh
}

/// Scordelis–Lo roof, quarter model, `n × n` mesh: returns the downward
/// displacement of the free-edge midpoint.
fn scordelis_lo(n: usize, kind: ElementKind) -> f64 {
    let (r, len, t) = (25.0, 50.0, 0.25);
    let phi = 40f64.to_radians();
    let mesh = cylinder_patch(r, phi, 0.5 * len, n, n, kind);
    let section = ShellSection::new(
        Material {
            e: 4.32e8,
            nu: 0.0,
            rho: 1.0,
        },
        t,
    );
    let model = ShellModel::new(mesh, section);
    let asm = Assembly::new(&model).unwrap();
    let k = asm.stiffness(&model).unwrap();
    let mut c = Constraints::new();
    let id = |i: usize, j: usize| j * (n + 1) + i;
    for i in 0..=n {
        // diaphragm at y = 0: ux = uz = ry = 0
        c.fix(id(i, 0), &[0, 2, 4]).unwrap();
        // symmetry y = L/2: uy = rx = rz = 0
        c.fix(id(i, n), &[1, 3, 5]).unwrap();
    }
    for j in 0..=n {
        // symmetry x = 0 (crown): ux = ry = rz = 0
        c.fix(id(0, j), &[0, 4, 5]).unwrap();
    }
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    let mut f = vec![0.0; model.ndof()];
    let mut fe = [0.0; 24];
    for (e, el) in model.mesh.elements.iter().enumerate() {
        let nn = if el.kind == ElementKind::Quad4 { 4 } else { 3 };
        let fe = &mut fe[..6 * nn];
        fe.fill(0.0);
        surface_load_into(el.kind, asm.geometry(e), [0.0, 0.0, -90.0], fe).unwrap();
        for a in 0..nn {
            for d in 0..6 {
                f[6 * el.nodes[a] + d] += fe[6 * a + d];
            }
        }
    }
    let kr = red.reduce_matrix(&k).unwrap();
    let ur = solve_spd(&kr, &red.reduce_vector(&f).unwrap()).unwrap();
    let u = red.expand(&ur).unwrap();
    -u[6 * id(n, n) + 2]
}

/// Pinched cylinder with end diaphragms, octant model, `n × n` mesh:
/// returns the inward displacement under the load (full load P = 1).
fn pinched_cylinder(n: usize) -> f64 {
    let (r, len, t) = (300.0, 600.0, 3.0);
    let mesh = cylinder_patch(r, std::f64::consts::FRAC_PI_2, 0.5 * len, n, n, ElementKind::Quad4);
    let section = ShellSection::new(
        Material {
            e: 3.0e6,
            nu: 0.3,
            rho: 1.0,
        },
        t,
    );
    let model = ShellModel::new(mesh, section);
    let asm = Assembly::new(&model).unwrap();
    let k = asm.stiffness(&model).unwrap();
    let mut c = Constraints::new();
    let id = |i: usize, j: usize| j * (n + 1) + i;
    for i in 0..=n {
        // symmetry y = 0 (load plane): uy = rx = rz = 0
        c.fix(id(i, 0), &[1, 3, 5]).unwrap();
        // diaphragm y = L/2: ux = uz = ry = 0
        c.fix(id(i, n), &[0, 2, 4]).unwrap();
    }
    for j in 0..=n {
        // symmetry x = 0: ux = ry = rz = 0
        c.fix(id(0, j), &[0, 4, 5]).unwrap();
        // symmetry z = 0: uz = rx = ry = 0
        c.fix(id(n, j), &[2, 3, 4]).unwrap();
    }
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    let mut f = vec![0.0; model.ndof()];
    f[6 * id(0, 0) + 2] = -0.25;
    let kr = red.reduce_matrix(&k).unwrap();
    let ur = solve_spd(&kr, &red.reduce_vector(&f).unwrap()).unwrap();
    let u = red.expand(&ur).unwrap();
    -u[6 * id(0, 0) + 2]
}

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
    let x = [[0.0, 0.0, 0.0], [0.03, 0.002, 0.0], [0.034, 0.027, 0.0024], [-0.004, 0.025, 0.0]];
    let mut g = ElementGeometry::flat(&x, 4);
    let tilt: [[f64; 3]; 4] = [[0.05, 0.0, 1.0], [0.0, -0.04, 1.0], [-0.03, 0.02, 1.0], [0.02, 0.03, 1.0]];
    for (d, t) in g.director.iter_mut().zip(tilt) {
        let l = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        *d = [t[0] / l, t[1] / l, t[2] / l];
    }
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
    eprintln!("MITC4 smallest eigenvalues / max: {:?}", ev[..8].iter().map(|l| l / max).collect::<Vec<_>>());
    assert_eq!(zero, 6, "MITC4 eigenvalues / max: {:?}", ev.iter().map(|l| l / max).collect::<Vec<_>>());
    assert!(ev[6] > 1e-9 * max, "seventh eigenvalue {:e}", ev[6] / max);

    let x = [[0.0, 0.0, 0.0], [0.03, 0.004, 0.001], [0.008, 0.026, -0.002]];
    let mut k3 = vec![0.0; 324];
    mitc3::stiffness_into(&ElementGeometry::flat(&x, 3), &s, &mut k3).unwrap();
    let ev = eigenvalues(&k3, 18);
    let max = ev[17];
    let zero = ev.iter().filter(|l| l.abs() < 1e-12 * max).count();
    eprintln!("MITC3 smallest eigenvalues / max: {:?}", ev[..8].iter().map(|l| l / max).collect::<Vec<_>>());
    assert_eq!(zero, 6, "MITC3 eigenvalues / max: {:?}", ev.iter().map(|l| l / max).collect::<Vec<_>>());
    assert!(ev[6] > 1e-9 * max);
}

/// Σ_ij of the translational mass entries of one direction equals ρ t A
/// (exact for 2×2 Gauss on a bilinear quad; A by the same rule, checked
/// here on a flat parallelogram, where A = |a × b| exactly). Tolerance
/// 1e-12 relative: round-off only.
#[test]
fn consistent_mass_sums_to_rho_t_area() {
    let s = steel();
    let x = [[0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.04, 0.02, 0.0], [0.01, 0.02, 0.0]];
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
        assert!((sum / expected - 1.0).abs() < 1e-12, "direction {c}: {sum} vs {expected}");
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
    let w = scordelis_lo(16, ElementKind::Quad4);
    let err = w / 0.3024 - 1.0;
    eprintln!("Scordelis-Lo MITC4 16x16: {w:.5} ({:+.3} %)", 100.0 * err);
    assert!(err.abs() < 0.02, "w = {w}, error {:.3} %", 100.0 * err);
}

/// Scordelis–Lo roof, MITC3 (two triangles per quad cell, 24×24 cells):
/// same reference. Tolerance 3 %: triangles converge from below and more
/// slowly than quads; the figure is the measured 24-cell error with margin.
#[test]
fn scordelis_lo_roof_mitc3() {
    let w = scordelis_lo(24, ElementKind::Tri3);
    let err = w / 0.3024 - 1.0;
    eprintln!("Scordelis-Lo MITC3 24x24x2: {w:.5} ({:+.3} %)", 100.0 * err);
    assert!(err.abs() < 0.03, "w = {w}, error {:.3} %", 100.0 * err);
}

/// Pinched cylinder with end diaphragms, MITC4, 32×32 on the octant:
/// Belytschko et al.'s reference 1.8248e-5. Tolerance 2 %.
#[test]
fn pinched_cylinder_mitc4() {
    let w = pinched_cylinder(32);
    let err = w / 1.8248e-5 - 1.0;
    eprintln!("pinched cylinder MITC4 32x32: {w:.5e} ({:+.3} %)", 100.0 * err);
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
    assert!(k1.val().iter().zip(k2.val()).all(|(a, b)| a.to_bits() == b.to_bits()));
    // clamping everything leaves no DOF
    let mut c = Constraints::new();
    for n in 0..model.mesh.nodes.len() {
        c.clamp(n);
    }
    assert_eq!(Reduction::new(&model.mesh.nodes, &c).unwrap().nreduced(), 0);
}
