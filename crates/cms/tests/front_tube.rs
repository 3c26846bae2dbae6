//! The front driveshaft tube (seed 001 Table 3: superelement with 91
//! modes) reduced by Craig–Bampton, checked against the full shell model.
//!
//! Mesh: the front tube geometry (R = 38.62 mm, L = 589 mm, tests/table1.rs)
//! generated at 24 around × 40 along (6 k DOFs) so that the suite stays
//! inside a minute in the test profile (the full-model eigen solves of the
//! references dominate); the reduced-versus-full comparison is a property
//! of the reduction, valid on any mesh. The committed mesh
//! (meshes/front_tube.msh, 58 k DOFs) is reduced by `clonk reduce
//! models/front_tube.toml` and by `benches/reduce.rs`.
//!
//! References, per test:
//! - frequencies: the full fem model (clonk_fem::eigen, shift-invert
//!   Lanczos with Sturm check), free–free and clamped at both masters;
//! - invariants: direct integration of the shell's mass distribution (areal
//!   density ρt, rotary inertia ρt³/12 on all three rotations, as
//!   crates/fem/src/shell/mod.rs states) with 3 × 3 Gauss points per quad;
//! - static stiffness: the full model's static solve (sparse Cholesky);
//! - orthonormality: the definitions M̂ = I, K̂ = diag(ω²) (eq. 7–9).

mod common;

use std::sync::OnceLock;

use clonk_cms::{
    reduce, reduce_with_basis, BasisReduction, CraigBampton, ModeSelection, ReduceStats,
    Superelement,
};
use clonk_fem::eigen::{solve, EigenOptions, Want};
use clonk_fem::static_solve::solve_spd;
use clonk_fem::{Assembly, Constraints, Reduction, ShellModel};
use faer::{Mat, Side};

struct Case {
    model: ShellModel,
    a: usize,
    b: usize,
    se: Superelement,
    stats: ReduceStats,
    cb: CraigBampton,
}

fn case() -> &'static Case {
    static CASE: OnceLock<Case> = OnceLock::new();
    CASE.get_or_init(|| {
        let (model, a, b) = common::generated(0.03862, 0.589, 24, 40);
        let opts = common::options("front_tube", a, b, ModeSelection::Count(91));
        let BasisReduction {
            superelement: se,
            stats,
            craig_bampton: cb,
        } = reduce_with_basis(&model, &opts).unwrap();
        eprintln!(
            "reduction: {} modes, fixed-interface {} (up to {:.1} Hz), highest {:.1} Hz; times: assembly {:.2} s, constraint modes {:.2} s, eigen {:.2} s, projection {:.2} s, orthonormalisation {:.2} s, invariants {:.2} s, total {:.2} s",
            se.modes(),
            se.selection.fixed_interface_modes,
            se.selection.fixed_interface_hz.last().unwrap(),
            se.selection.highest_hz,
            stats.assembly.as_secs_f64(),
            stats.constraint_modes.as_secs_f64(),
            stats.eigen.as_secs_f64(),
            stats.projection.as_secs_f64(),
            stats.orthonormalisation.as_secs_f64(),
            stats.invariants.as_secs_f64(),
            stats.total.as_secs_f64()
        );
        Case {
            model,
            a,
            b,
            se,
            stats,
            cb,
        }
    })
}

/// Full K_r, M_r with the RBE2 ties and the given masters clamped.
fn full(
    model: &ShellModel,
    clamp: &[usize],
) -> (
    Reduction,
    faer::sparse::SparseColMat<usize, f64>,
    faer::sparse::SparseColMat<usize, f64>,
) {
    let asm = Assembly::new(model).unwrap();
    let k = asm.stiffness(model).unwrap();
    let m = asm.mass(model).unwrap();
    let mut c = Constraints::from_mesh(&model.mesh).unwrap();
    for &n in clamp {
        c.clamp(n);
    }
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    let kr = red.reduce_matrix(&k).unwrap();
    let mr = red.reduce_matrix(&m).unwrap();
    (red, kr, mr)
}

fn hz(l: f64) -> f64 {
    l.max(0.0).sqrt() / std::f64::consts::TAU
}

/// Dense K x = λ M x (M SPD), eigenvalues ascending.
fn dense_eigenvalues(k: &Mat<f64>, m: &Mat<f64>) -> Vec<f64> {
    let l = m.llt(Side::Lower).unwrap().L().to_owned();
    let mut x = k.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.as_ref(),
        x.as_mut(),
        faer::Par::Seq,
    );
    let mut a = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.as_ref(),
        a.as_mut(),
        faer::Par::Seq,
    );
    let a = Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    a.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

/// Free–free comparison of `se` with the full model `model`: returns the
/// largest relative error of the modes below `f_max`, asserting the
/// Rayleigh–Ritz upper bound and that no mode is missing or spurious.
fn free_free_errors(model: &ShellModel, se: &Superelement, f_max: f64) -> f64 {
    let (_, kr, mr) = full(model, &[]);
    let modes = solve(
        kr.as_ref(),
        mr.as_ref(),
        &EigenOptions::new(Want::below_hz(f_max)),
    )
    .unwrap();
    let full_hz = modes.frequencies_hz();
    let rigid = full_hz.iter().filter(|f| f.abs() < 1.0).count();
    assert_eq!(
        rigid,
        6,
        "full model rigid modes: {:?}",
        &full_hz[..8.min(full_hz.len())]
    );
    let elastic: Vec<f64> = full_hz[6..].to_vec();
    let red_hz = se.frequencies_hz();
    let mut worst: f64 = 0.0;
    for (j, &f) in elastic.iter().enumerate() {
        let e = red_hz[j] / f - 1.0;
        worst = worst.max(e.abs());
        // Rayleigh–Ritz: the reduced value is an upper bound (up to the
        // accuracy of the two Lanczos solves on degenerate pairs, ~1e-7)
        assert!(e > -1e-6, "mode {}: reduced below full ({e:e})", j + 1);
    }
    assert_eq!(red_hz.iter().filter(|&&f| f < f_max).count(), elastic.len());
    eprintln!(
        "{}: {} modes kept, free-free: {} elastic modes below {f_max} Hz, max error {:.4} %",
        se.selection.rule.describe(),
        se.modes(),
        elastic.len(),
        100.0 * worst
    );
    worst
}

/// Seed 001 §3.1 / issue 4 asks for every free–free mode below 6 kHz of
/// the reduced model within 0.5 % of the full fem model (the full
/// free–free spectrum without its six rigid modes). A plain Craig–Bampton
/// basis of 91 modes (85 fixed-interface) met it for the breathing modes
/// (n ≥ 2, 1e-7) but not for the modes that move the rigid end rings
/// (torsion +0.44 %, n = 1 pairs +0.62 % and +0.97 %; a 12 kHz basis gave
/// the same, the torsion and axial families having only three or four
/// fixed-interface modes below 12 kHz). With the 12 residual inertia
/// vectors in place of the 12 highest fixed-interface modes (same count,
/// 91) the worst mode below 6 kHz is measured at 0.042 %.
#[test]
fn free_free_frequencies_below_6_khz_match_full_model() {
    let c = case();
    let e91 = free_free_errors(&c.model, &c.se, 6000.0);
    assert!(e91 < 0.005, "91 modes: {:.3} %", 100.0 * e91);
}

/// Clamped–clamped modes below 6 kHz: both interfaces clamped on the
/// superelement's own data (floating-frame mass from the invariants,
/// interface shapes), as the multibody solver would see it, against the
/// full fem model clamped at both masters; within 0.5 % (the CB basis
/// contains the fixed-interface modes, so the agreement is to round-off).
#[test]
fn clamped_frequencies_below_6_khz_match_full_model() {
    let c = case();
    let f_max = 6000.0;
    // clamped–clamped from the superelement data
    let se = &c.se;
    let nq = se.modes();
    let inv = &se.invariants;
    let nz = 6 + nq;
    let mut mz = Mat::<f64>::zeros(nz, nz);
    let s = inv.first_moment;
    let st = [[0.0, -s[2], s[1]], [s[2], 0.0, -s[0]], [-s[1], s[0], 0.0]];
    for a in 0..3 {
        mz[(a, a)] = inv.mass;
        for b in 0..3 {
            mz[(a, 3 + b)] = -st[a][b];
            mz[(3 + a, b)] = st[a][b];
            mz[(3 + a, 3 + b)] = inv.inertia[a][b];
        }
        for j in 0..nq {
            mz[(a, 6 + j)] = inv.i3[a * nq + j];
            mz[(6 + j, a)] = inv.i3[a * nq + j];
            mz[(3 + a, 6 + j)] = inv.i4[a * nq + j];
            mz[(6 + j, 3 + a)] = inv.i4[a * nq + j];
        }
    }
    let mut kz = Mat::<f64>::zeros(nz, nz);
    for j in 0..nq {
        for k in 0..nq {
            mz[(6 + j, 6 + k)] = inv.i6[j * nq + k];
        }
        kz[(6 + j, 6 + j)] = se.omega2[j];
    }
    // constraints: motion of each master = R_i α + Φ_i q = 0
    let mut cm = Mat::<f64>::zeros(12, nz);
    for (ii, itf) in se.interfaces.iter().enumerate() {
        let p = itf.position;
        for a in 0..3 {
            cm[(6 * ii + a, a)] = 1.0;
            cm[(6 * ii + 3 + a, 3 + a)] = 1.0;
        }
        // v + ω × p: the ω coefficients are −p̃
        let pt = [[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]];
        for a in 0..3 {
            for b in 0..3 {
                cm[(6 * ii + a, 3 + b)] = -pt[a][b];
            }
        }
        for comp in 0..6 {
            for j in 0..nq {
                cm[(6 * ii + comp, 6 + j)] = itf.shape(comp, j);
            }
        }
    }
    // null space of cm: right singular vectors of cm beyond its rank 12
    let svd = cm.svd().unwrap();
    let v = svd.V();
    let z = Mat::from_fn(nz, nz - 12, |i, j| v[(i, 12 + j)]);
    let kc = z.transpose() * &kz * &z;
    let mc = z.transpose() * &mz * &z;
    let clamped_red: Vec<f64> = dense_eigenvalues(&kc, &mc).into_iter().map(hz).collect();
    let (_, kc_full, mc_full) = full(&c.model, &[c.a, c.b]);
    let cmodes = solve(
        kc_full.as_ref(),
        mc_full.as_ref(),
        &EigenOptions::new(Want::below_hz(f_max)),
    )
    .unwrap();
    let clamped_full = cmodes.frequencies_hz();
    assert!(!clamped_full.is_empty());
    let mut worst_c: f64 = 0.0;
    for (j, &f) in clamped_full.iter().enumerate() {
        let e = clamped_red[j] / f - 1.0;
        worst_c = worst_c.max(e.abs());
        assert!(
            e.abs() < 0.005,
            "clamped mode {}: reduced {:.2} Hz, full {f:.2} Hz",
            j + 1,
            clamped_red[j]
        );
    }
    eprintln!(
        "clamped: {} modes below 6 kHz, max error {:.2e} %",
        clamped_full.len(),
        100.0 * worst_c
    );
}

/// Eq. 7–9: the final basis is orthonormal, M̂ = I and K̂ = diag(ω²), to
/// 1e-10; the Craig–Bampton model of the free tube has six and only six
/// rigid-body modes (a rigid body has six, the tube no mechanism).
#[test]
fn orthonormal_basis_and_six_rigid_modes() {
    let c = case();
    assert!(
        c.stats.orthonormality_mass < 1e-10,
        "{:e}",
        c.stats.orthonormality_mass
    );
    assert!(
        c.stats.orthonormality_stiffness < 1e-10,
        "{:e}",
        c.stats.orthonormality_stiffness
    );
    // independently from the returned matrices
    let n = &c.cb.elastic_modes;
    let mm = n.transpose() * &c.cb.m_hat * n;
    let kk = n.transpose() * &c.cb.k_hat * n;
    let w2max = c.se.omega2.last().copied().unwrap();
    for i in 0..mm.nrows() {
        for j in 0..mm.ncols() {
            let tm = if i == j { 1.0 } else { 0.0 };
            let tk = if i == j { c.se.omega2[i] } else { 0.0 };
            assert!(
                (mm[(i, j)] - tm).abs() < 1e-10,
                "M̂({i},{j}) = {}",
                mm[(i, j)]
            );
            assert!(
                (kk[(i, j)] - tk).abs() < 1e-10 * w2max,
                "K̂({i},{j}) = {}",
                kk[(i, j)]
            );
        }
    }
    assert_eq!(c.se.modes(), 91);
    // 91 = 6 relative boundary motions + 12 residual inertia vectors + 73
    // fixed-interface modes.
    assert_eq!(c.se.selection.residual_vectors, 12);
    assert_eq!(c.se.selection.fixed_interface_modes, 73);
    // six rigid modes of the undeflated CB model: eigenvalues below
    // 1e-6 of the first elastic one (≈ 0 up to round-off)
    let lam = dense_eigenvalues(&c.cb.k_hat, &c.cb.m_hat);
    let first = c.se.omega2[0];
    let zero = lam.iter().filter(|l| l.abs() < 1e-6 * first).count();
    eprintln!("CB spectrum: lowest 8 {:?} rad²/s²", &lam[..8]);
    assert_eq!(zero, 6);
    assert!(
        (lam[6] / first - 1.0).abs() < 1e-8,
        "λ7 {} vs first elastic {first}",
        lam[6]
    );
}

/// Mass, first moment and inertia tensor of the superelement against a
/// direct integration over the mesh (3 × 3 Gauss points per bilinear quad:
/// exact for these flat quads), to 1e-9 relative; the modes satisfy the
/// mean-axis conditions (I3 = I4 = 0) and I6 = I.
#[test]
fn invariants_equal_direct_integration() {
    let c = case();
    let mesh = &c.model.mesh;
    let mat = common::steel();
    let (rho, t) = (mat.rho, common::T);
    let g = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
    let w = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
    let mut mass = 0.0;
    let mut s = [0.0; 3];
    let mut second = [[0.0; 3]; 3];
    let mut area = 0.0;
    for el in &mesh.elements {
        let x: Vec<[f64; 3]> = el.nodes.iter().map(|&n| mesh.nodes[n]).collect();
        for (i, &r) in g.iter().enumerate() {
            for (j, &q) in g.iter().enumerate() {
                let h = [
                    (1.0 - r) * (1.0 - q) / 4.0,
                    (1.0 + r) * (1.0 - q) / 4.0,
                    (1.0 + r) * (1.0 + q) / 4.0,
                    (1.0 - r) * (1.0 + q) / 4.0,
                ];
                let hr = [
                    -(1.0 - q) / 4.0,
                    (1.0 - q) / 4.0,
                    (1.0 + q) / 4.0,
                    -(1.0 + q) / 4.0,
                ];
                let hs = [
                    -(1.0 - r) / 4.0,
                    -(1.0 + r) / 4.0,
                    (1.0 + r) / 4.0,
                    (1.0 - r) / 4.0,
                ];
                let mut p = [0.0; 3];
                let mut xr = [0.0; 3];
                let mut xs = [0.0; 3];
                for k in 0..4 {
                    for d in 0..3 {
                        p[d] += h[k] * x[k][d];
                        xr[d] += hr[k] * x[k][d];
                        xs[d] += hs[k] * x[k][d];
                    }
                }
                let cr = [
                    xr[1] * xs[2] - xr[2] * xs[1],
                    xr[2] * xs[0] - xr[0] * xs[2],
                    xr[0] * xs[1] - xr[1] * xs[0],
                ];
                let da = w[i] * w[j] * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
                area += da;
                mass += rho * t * da;
                for a in 0..3 {
                    s[a] += rho * t * p[a] * da;
                    for b in 0..3 {
                        second[a][b] += rho * t * p[a] * p[b] * da;
                    }
                }
            }
        }
    }
    let tr = second[0][0] + second[1][1] + second[2][2];
    let rot = rho * t.powi(3) / 12.0 * area;
    let inv = &c.se.invariants;
    let rel = |a: f64, b: f64, scale: f64| (a - b).abs() / scale;
    assert!(
        rel(inv.mass, mass, mass) < 1e-9,
        "mass {} vs {mass}",
        inv.mass
    );
    let lref = mesh
        .nodes
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
        .fold(0.0, f64::max);
    for (a, (&got, &want)) in inv.first_moment.iter().zip(&s).enumerate() {
        assert!(rel(got, want, mass * lref) < 1e-9, "S[{a}] {got} vs {want}");
    }
    let jscale = tr;
    let mut worst: f64 = 0.0;
    for (a, (got_row, second_row)) in inv.inertia.iter().zip(&second).enumerate() {
        for (b, (&got, &sab)) in got_row.iter().zip(second_row).enumerate() {
            let jref = if a == b { tr - sab + rot } else { -sab };
            let e = rel(got, jref, jscale);
            worst = worst.max(e);
            assert!(e < 1e-9, "J[{a}][{b}] {got} vs {jref}");
        }
    }
    eprintln!(
        "mass {:.6} kg (rel. err {:.1e}), inertia max rel. err {worst:.1e}",
        inv.mass,
        rel(inv.mass, mass, mass)
    );
    // mean-axis conditions and unit modal mass
    let nq = c.se.modes();
    let sq = inv.mass.sqrt();
    for v in &inv.i3 {
        assert!(v.abs() < 1e-9 * sq, "I3 entry {v}");
    }
    for v in &inv.i4 {
        assert!(v.abs() < 1e-9 * sq * lref, "I4 entry {v}");
    }
    for j in 0..nq {
        for k in 0..nq {
            let tgt = if j == k { 1.0 } else { 0.0 };
            assert!((inv.i6[j * nq + k] - tgt).abs() < 1e-10);
        }
    }
    // I5 is antisymmetric in (j, k); I9 is symmetric
    for j in 0..nq {
        for a in 0..3 {
            for k in 0..nq {
                let v = inv.i5[(3 * j + a) * nq + k] + inv.i5[(3 * k + a) * nq + j];
                assert!(v.abs() < 1e-9, "I5 not antisymmetric: {v}");
            }
        }
    }
}

/// Constraint modes are exact statically (Craig & Bampton 1968): the
/// torsional stiffness of end_b about the tube axis with end_a clamped,
/// from the superelement's modal data, equals the full model's static
/// solve to 1e-9 relative; so do the bending and axial compliances.
#[test]
fn static_stiffness_between_interfaces_equals_full_model() {
    let c = case();
    let (red, kr, _) = full(&c.model, &[c.a]);
    let cfull = {
        let mut out = [[0.0; 6]; 6];
        for comp in 0..6u8 {
            let mut f = vec![0.0; red.nreduced()];
            f[red.reduced_index(c.b, comp).unwrap()] = 1.0;
            let u = solve_spd(&kr, &f).unwrap();
            for r in 0..6u8 {
                out[r as usize][comp as usize] = u[red.reduced_index(c.b, r).unwrap()];
            }
        }
        out
    };
    let cred = c.se.interface_compliance("end_a", "end_b").unwrap();
    let k_full = 1.0 / cfull[3][3];
    let k_red = 1.0 / cred[3][3];
    let e = k_red / k_full - 1.0;
    eprintln!("torsional stiffness: reduced {k_red:.9e} N m/rad, full {k_full:.9e} N m/rad, rel. diff {e:.2e}");
    assert!(e.abs() < 1e-9, "{e:e}");
    for d in 0..6 {
        let e = cred[d][d] / cfull[d][d] - 1.0;
        assert!(e.abs() < 1e-9, "compliance {d}: {e:e}");
    }
}

/// The harmonic path (used above: the generated tube is rotationally
/// periodic) against the general sparse path on the same tube. Reference:
/// the block-circulant decomposition is an exact change of basis (Thomas,
/// Int. J. Numer. Meth. Eng. 14 (1979) 81–102), so the superelement's
/// frequencies and its rigid-body invariants must agree to the solvers'
/// tolerance; the bases may differ inside degenerate pairs only.
#[test]
fn harmonic_and_general_paths_give_the_same_superelement() {
    let c = case();
    assert_eq!(
        c.stats.cyclic_sectors,
        Some(24),
        "{:?}",
        c.stats.cyclic_fallback
    );
    let (model, a, b) = common::generated(0.03862, 0.589, 24, 40);
    let mut opts = common::options("front_tube", a, b, ModeSelection::Count(91));
    opts.cyclic = false;
    let (se, stats) = reduce(&model, &opts).unwrap();
    assert_eq!(stats.cyclic_sectors, None);
    assert_eq!(se.omega2.len(), c.se.omega2.len());
    for (j, (x, y)) in c.se.omega2.iter().zip(&se.omega2).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * y,
            "mode {j}: ω² {x} (harmonic) vs {y} (general)"
        );
    }
    for (j, (x, y)) in
        c.se.selection
            .fixed_interface_hz
            .iter()
            .zip(&se.selection.fixed_interface_hz)
            .enumerate()
    {
        // The general solver leaves the second member of a few degenerate
        // pairs at 2e-7 relative (its Ritz test is on the shift-inverted
        // operator); the harmonic path gets both members from one block.
        assert!(
            (x - y).abs() <= 1e-6 * y,
            "fixed-interface mode {j}: {x} vs {y} Hz"
        );
    }
    // An axisymmetric mesh makes the n ≥ 1 pairs exactly degenerate: the
    // harmonic path returns them equal to round-off.
    let f = &c.se.selection.fixed_interface_hz;
    let mut pairs = 0;
    for w in f.windows(2) {
        if (w[1] - w[0]).abs() < 1e-6 * w[0] {
            assert!(
                (w[1] - w[0]).abs() <= 1e-11 * w[0],
                "pair {} / {} Hz",
                w[0],
                w[1]
            );
            pairs += 1;
        }
    }
    assert!(
        pairs >= 20,
        "{pairs} degenerate pairs among {} modes",
        f.len()
    );
    let (p, q) = (&c.se.invariants, &se.invariants);
    assert!((p.mass - q.mass).abs() <= 1e-12 * q.mass);
    for i in 0..3 {
        for k in 0..3 {
            assert!((p.inertia[i][k] - q.inertia[i][k]).abs() <= 1e-12 * q.inertia[0][0]);
        }
    }
}

/// The invariants of the harmonic path (formed harmonic by harmonic, with
/// the slave rings as a linear map of the masters) against their
/// definition: the bilinear forms of the full-field modes with the full
/// sparse mass matrix (crates/cms DESIGN.md, "Invariants as M-bilinear
/// forms"), computed from the same modes. All nine, I9 included, and an
/// output node on the wall so that the shapes pass through the expansion.
/// Reference: the block-circulant decomposition is an exact change of
/// basis (Thomas 1979), so the two must agree to round-off (1e-10 of each
/// invariant's largest entry is asserted).
#[test]
fn harmonic_invariants_equal_the_full_field_products() {
    let (model, a, b) = common::generated(0.03862, 0.589, 24, 40);
    let wall = model
        .mesh
        .nodes
        .iter()
        .position(|p| (p[0] - 0.2945).abs() < 8e-3 && p[1] > 0.03)
        .unwrap();
    // An RBE2 ring slave, and an interface master listed again as an
    // output: both paths to the node shapes must handle them.
    let slave = model
        .mesh
        .nodes
        .iter()
        .position(|p| p[0].abs() < 1e-9 && p[1].hypot(p[2]) > 0.03)
        .unwrap();
    let mut opts = common::options("front_tube", a, b, ModeSelection::Count(91));
    opts.outputs = vec![
        ("mid".into(), wall),
        ("ring".into(), slave),
        ("end_a again".into(), a),
    ];
    opts.check_invariants = true;
    let (se, stats) = reduce(&model, &opts).unwrap();
    assert_eq!(stats.cyclic_sectors, Some(24));
    let d = stats.invariant_check.expect("checked on the harmonic path");
    eprintln!("harmonic vs full-field invariants: max relative difference {d:.2e}");
    assert!(d < 1e-10, "invariants differ by {d:e}");
    // Without the check only the wanted rows of the full field are formed.
    opts.check_invariants = false;
    let (fast, _) = reduce(&model, &opts).unwrap();
    let pairs = se
        .interfaces
        .iter()
        .zip(&fast.interfaces)
        .chain(se.outputs.iter().zip(&fast.outputs));
    for (x, y) in pairs {
        let scale = x.shapes.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.0, "{}: no motion", x.name);
        let err = x
            .shapes
            .iter()
            .zip(&y.shapes)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(
            err <= 1e-12 * scale,
            "{}: rows differ by {err:e} of {scale:e}",
            x.name
        );
    }
    // The repeated master gives the interface's shapes.
    assert_eq!(fast.outputs[2].shapes, fast.interfaces[0].shapes);
    // The output node's shapes against the general path's for the
    // non-degenerate modes below 6 kHz (torsion, axial: harmonic 0): equal
    // up to sign. (Above, the bases differ: where the mode count splits a
    // degenerate fixed-interface pair, each path keeps a different member.)
    opts.cyclic = false;
    opts.check_invariants = false;
    let (sg, _) = reduce(&model, &opts).unwrap();
    let ne = se.modes();
    let mut compared = 0;
    for j in 0..ne {
        let w = se.omega2[j];
        if w.sqrt() / std::f64::consts::TAU > 6000.0 {
            break;
        }
        let isolated = (j == 0 || (se.omega2[j - 1] - w).abs() > 1e-6 * w)
            && (j + 1 == ne || (se.omega2[j + 1] - w).abs() > 1e-6 * w);
        if !isolated {
            continue;
        }
        let col = |s: &clonk_cms::Superelement| -> Vec<f64> {
            (0..6).map(|c| s.outputs[0].shapes[c * ne + j]).collect()
        };
        let (x, y) = (col(&se), col(&sg));
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let sign = if x.iter().zip(&y).map(|(p, q)| p * q).sum::<f64>() < 0.0 {
            -1.0
        } else {
            1.0
        };
        let err = x
            .iter()
            .zip(&y)
            .fold(0.0f64, |m, (p, q)| m.max((sign * p - q).abs()));
        assert!(
            err <= 1e-8 * scale,
            "mode {j}: output shape differs by {err:e} of {scale:e}"
        );
        compared += 1;
    }
    assert!(compared >= 3, "only {compared} isolated modes");
}
