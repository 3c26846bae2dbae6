//! Torsion of the front driveshaft tube of Gnanakumarr et al. 2005,
//! "Impact-induced vibration in vehicular driveline systems", Proc. IMechE
//! Part K 219 (sec. 3.1: 1.65 mm steel walls). Geometry from its Table 1
//! (front tube m = 1.85 kg, Ixx = 2.76e-3 kg m²): with t = 1.65 mm and
//! ρ = 7850 kg/m³, Ixx = m (2R² + t²/2) / 2 gives R = 38.62 mm and
//! m = 2π R t L ρ gives L = 589 mm; steel E = 210 GPa, ν = 0.3.
//!
//! References (analytic, thin-walled circular tube):
//! - First torsional mode of a clamped–clamped tube: the section rotates
//!   rigidly, φ(z) = sin(π z / L), and the shear wave speed is sqrt(G/ρ)
//!   (G J φ'' = ρ J φ̈ with the same J = 2π R³ t on both sides), so
//!   f = (1/2L) sqrt(G/ρ) = 2724.6 Hz.
//! - Static twist of a tube between rigid end rings: θ = T L / (G J),
//!   J = 2π R³ t (Bredt, thin wall).
//!
//! The faceted FE tube (n flat facets around) has known geometric errors,
//! which set how fine the mesh must be for the 0.5 % tolerance:
//! J_n / J = (sin x / x) cos² x and J_n / I_p,n = 1 / (1 + tan² x / 3),
//! x = π / n (regular polygon of chords, no warping). For n = 24 the mode
//! is lowered by 0.29 % and raised by 0.10 % by the consistent-mass
//! discretisation along (20 elements, (kh)²/24); for n = 96 the static
//! twist is raised by 0.13 %.

use clonk_fem::static_solve::solve_spd;
use clonk_fem::{
    Assembly, Constraints, Element, ElementKind, Material, Mesh, Rbe2, Reduction, ShellModel,
    ShellSection,
};
use faer::linalg::solvers::Solve;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::sparse::SparseColMat;
use faer::{Mat, Side};

const R: f64 = 38.62e-3;
const L: f64 = 0.589;
const T: f64 = 1.65e-3;

fn steel() -> Material {
    Material {
        e: 210e9,
        nu: 0.3,
        rho: 7850.0,
    }
}

/// Tube about the z axis, `n` quads around and `m` along; node (i, j) at
/// angle 2π i / n and z = L j / m has index `j n + i`. Elements are
/// counter-clockwise about the outward normal.
fn tube(n: usize, m: usize) -> Mesh {
    let mut mesh = Mesh::default();
    for j in 0..=m {
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            mesh.nodes
                .push([R * a.cos(), R * a.sin(), L * j as f64 / m as f64]);
            mesh.node_ids.push(mesh.nodes.len() as u64);
        }
    }
    for j in 0..m {
        for i in 0..n {
            let i1 = (i + 1) % n;
            mesh.elements.push(Element {
                kind: ElementKind::Quad4,
                nodes: clonk_fem::element_nodes(&[
                    j * n + i,
                    j * n + i1,
                    (j + 1) * n + i1,
                    (j + 1) * n + i,
                ]),
                property: 0,
                id: mesh.elements.len() as u64 + 1,
            });
        }
    }
    mesh
}

fn matvec(a: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a.nrows()];
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            y[ri[p]] += v[p] * x[j];
        }
    }
    y
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// First torsional mode, clamped–clamped, 24 around × 20 along, by a
/// dense generalized eigen solve (Cholesky of M, symmetric eigenvalues);
/// eigenvectors of the candidate modes below 1.2 f_ref by one sparse
/// shift-invert step each, to pick the torsional one (the mean
/// circumferential displacement of the rings carries > 90 % of the
/// translational norm) and to check the residual ‖Kφ − λMφ‖ ≤ 1e-6 ‖Kφ‖.
/// Tolerance 0.5 % (the brief's accuracy target; expected −0.19 %, see top).
#[test]
fn clamped_tube_first_torsional_mode() {
    let (n, m) = (24, 20);
    let model = ShellModel::new(tube(n, m), ShellSection::new(steel(), T));
    let asm = Assembly::new(&model).unwrap();
    let k = asm.stiffness(&model).unwrap();
    let mm = asm.mass(&model).unwrap();
    let mut c = Constraints::new();
    for i in 0..n {
        c.clamp(i);
        c.clamp(m * n + i);
    }
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    let kr = red.reduce_matrix(&k).unwrap();
    let mr = red.reduce_matrix(&mm).unwrap();
    assert_eq!(kr.symbolic().row_idx(), mr.symbolic().row_idx());
    let nr = red.nreduced();

    let md = mr.to_dense();
    let llt = md.llt(Side::Lower).unwrap();
    let l = llt.L();
    let par = faer::get_global_parallelism();
    let mut x = kr.to_dense();
    solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut a = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, a.as_mut(), par);
    let eigenvalues = a.self_adjoint_eigenvalues(Side::Lower).unwrap();

    let g = steel().shear_modulus();
    let f_ref = (g / steel().rho).sqrt() / (2.0 * L);
    let lam_max = (std::f64::consts::TAU * 1.2 * f_ref).powi(2);
    let mut torsional = None;
    for &lam in eigenvalues.iter().filter(|&&l| l < lam_max) {
        // one shift-invert step from a generic start vector
        let sigma = lam * (1.0 - 1e-9);
        let vals: Vec<f64> = kr
            .val()
            .iter()
            .zip(mr.val())
            .map(|(kv, mv)| kv - sigma * mv)
            .collect();
        let shifted = SparseColMat::new(kr.symbolic().to_owned().unwrap(), vals);
        let lu = shifted.sp_lu().unwrap();
        let mut v: Vec<f64> = (0..nr).map(|i| 1.0 + (i as f64 * 0.7).sin()).collect();
        for _ in 0..2 {
            let rhs = matvec(&mr, &v);
            let sol = lu.solve(Mat::from_fn(nr, 1, |i, _| rhs[i]));
            let s = norm(&(0..nr).map(|i| sol[(i, 0)]).collect::<Vec<_>>());
            v = (0..nr).map(|i| sol[(i, 0)] / s).collect();
        }
        let u = red.expand(&v).unwrap();
        let mut ring_mean = vec![0.0; m + 1];
        let mut total = 0.0;
        for (p, x) in model.mesh.nodes.iter().enumerate() {
            let (ux, uy) = (u[6 * p], u[6 * p + 1]);
            let rr = (x[0] * x[0] + x[1] * x[1]).sqrt();
            ring_mean[p / n] += (-x[1] * ux + x[0] * uy) / rr / n as f64;
            total += ux * ux + uy * uy + u[6 * p + 2] * u[6 * p + 2];
        }
        let torsion: f64 = ring_mean.iter().map(|t| n as f64 * t * t).sum();
        if torsion / total > 0.9 {
            let kv = matvec(&kr, &v);
            let mv = matvec(&mr, &v);
            let res: Vec<f64> = kv.iter().zip(&mv).map(|(a, b)| a - lam * b).collect();
            assert!(
                norm(&res) <= 1e-6 * norm(&kv),
                "residual {:e}",
                norm(&res) / norm(&kv)
            );
            torsional = Some(lam);
            break;
        }
    }
    let lam = torsional.expect("no torsional mode below 1.2 f_ref");
    let f = lam.sqrt() / std::f64::consts::TAU;
    let err = f / f_ref - 1.0;
    eprintln!(
        "torsional mode: {f:.2} Hz, reference {f_ref:.2} Hz, error {:.3} %",
        100.0 * err
    );
    assert!(
        err.abs() < 0.005,
        "f = {f} Hz vs {f_ref} Hz ({:.3} %)",
        100.0 * err
    );
}

/// RBE2: both end rings tied to master nodes at the ring centres (nodes on
/// no element), one master clamped, torque T_z = 100 N·m at the other;
/// twist of the free master against T L / (G J). 96 around × 10 along.
/// Tolerance 0.5 % (expected +0.13 % from the facets, see top).
#[test]
fn rbe2_tied_tube_twist() {
    let (n, m) = (96, 10);
    let mut mesh = tube(n, m);
    let a = mesh.nodes.len();
    mesh.nodes.push([0.0, 0.0, 0.0]);
    mesh.nodes.push([0.0, 0.0, L]);
    mesh.node_ids.extend([9001, 9002]);
    mesh.rbe2.push(Rbe2 {
        id: 1,
        master: a,
        slaves: (0..n).collect(),
    });
    mesh.rbe2.push(Rbe2 {
        id: 2,
        master: a + 1,
        slaves: (m * n..(m + 1) * n).collect(),
    });
    let model = ShellModel::new(mesh, ShellSection::new(steel(), T));
    let asm = Assembly::new(&model).unwrap();
    let k = asm.stiffness(&model).unwrap();
    let mut c = Constraints::from_mesh(&model.mesh).unwrap();
    c.clamp(a);
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    assert_eq!(red.nreduced(), 6 * ((m - 1) * n + 1));
    let torque = 100.0;
    let mut f = vec![0.0; model.ndof()];
    f[6 * (a + 1) + 5] = torque;
    let kr = red.reduce_matrix(&k).unwrap();
    let ur = solve_spd(&kr, &red.reduce_vector(&f).unwrap()).unwrap();
    let u = red.expand(&ur).unwrap();
    let theta = u[6 * (a + 1) + 5];
    let j = std::f64::consts::TAU * R.powi(3) * T;
    let theta_ref = torque * L / (steel().shear_modulus() * j);
    let err = theta / theta_ref - 1.0;
    eprintln!(
        "RBE2 twist: {theta:.6e} rad, reference {theta_ref:.6e} rad, error {:.3} %",
        100.0 * err
    );
    assert!(
        err.abs() < 0.005,
        "θ = {theta:e} vs {theta_ref:e} ({:.3} %)",
        100.0 * err
    );
    // every slave of the free ring follows the master rigidly,
    // u_s = u_m + θ_m × (x_s − x_m): exact to round-off (1e-12 θ R)
    let b = a + 1;
    let (um, th) = (
        [u[6 * b], u[6 * b + 1], u[6 * b + 2]],
        [u[6 * b + 3], u[6 * b + 4], u[6 * b + 5]],
    );
    for s in m * n..(m + 1) * n {
        let d: Vec<f64> = (0..3)
            .map(|i| model.mesh.nodes[s][i] - model.mesh.nodes[b][i])
            .collect();
        let rigid = [
            um[0] + th[1] * d[2] - th[2] * d[1],
            um[1] + th[2] * d[0] - th[0] * d[2],
            um[2] + th[0] * d[1] - th[1] * d[0],
        ];
        for i in 0..3 {
            assert!((u[6 * s + i] - rigid[i]).abs() < 1e-12 * theta * R);
            assert!((u[6 * s + 3 + i] - th[i]).abs() < 1e-12 * theta);
        }
    }
}
