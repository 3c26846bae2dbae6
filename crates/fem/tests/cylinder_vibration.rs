//! Free vibration of a thin simply supported (shear-diaphragm) cylinder
//! against Sanders' shell theory, solved independently in this file.
//!
//! Reference: Sanders, "An improved first-approximation theory for thin
//! shells", NASA TR R-24 (1959), with the strain–displacement relations and
//! the simply supported solution form as collected in Leissa, *Vibration of
//! Shells*, NASA SP-288 (1973), ch. 1 (Sanders' equations) and ch. 2
//! (shear-diaphragm ends). With x axial, θ circumferential, u, v, w the
//! axial, tangential and outward radial displacements, R the mean radius:
//!
//! ```text
//! ε_x = u,x              ε_θ = (v,θ + w)/R        γ = v,x + u,θ/R
//! κ_x = −w,xx            κ_θ = (v,θ − w,θθ)/R²
//! τ   = (−w,xθ + ¾ v,x − u,θ/(4R)) / R
//! U = ½∫ Eh/(1−ν²) [ε_x² + ε_θ² + 2ν ε_x ε_θ + ½(1−ν) γ²]
//!   + ½∫ D [κ_x² + κ_θ² + 2ν κ_x κ_θ + 2(1−ν) τ²] dA,   D = Eh³/(12(1−ν²))
//! ```
//!
//! At shear-diaphragm ends (v = w = 0, N_x = M_x = 0) the exact mode shapes
//! are u = A cos(mπx/L) cos nθ, v = B sin(mπx/L) sin nθ,
//! w = C sin(mπx/L) cos nθ. Each strain is then one trigonometric product
//! times a linear form in (A, B, C), every product integrates to the same
//! πRL/2, so the energies reduce exactly to a 3 × 3 symmetric stiffness
//! K(m, n) and mass ρh I; its eigenvalues are the three ω² of the
//! characteristic determinant det(K − ω² ρh I) = 0 (Leissa ch. 2). The
//! lowest root is the flexural (breathing) branch. The implementation is
//! checked in `sanders_ring_limit` against the inextensional ring
//! (Rayleigh): ω² = D n²(n² − 1)² / (ρh R⁴ (n² + 1)).
//!
//! The FE model: the front driveshaft tube of seed 001 (R = 38.62 mm,
//! L = 589 mm, h = 1.65 mm, steel; Gnanakumarr et al. 2005, Table 1) meshed with MITC4,
//! 64 around × 40 along; end rings fixed in u_y, u_z (radial and
//! tangential, the tube axis is x) and r_x (rotation about the axis, zero
//! for v = w = 0 along the edge), u_x left free (one rigid axial mode at
//! 0 Hz, ignored). Tolerance 2 % (the issue's figure) for the lowest n = 2
//! and n = 3 modes picked by `classify`. Measured: n = 2 (m = 1) +0.42 %,
//! n = 3 (m = 1) +0.72 %. The error is set by the facets around (48 × 60:
//! +0.65 % / +1.47 %; 96 × 60: +0.19 % / +0.19 %; 48 × 120 as 48 × 60), so
//! the FE converges to Sanders' value, not to a nearby one.

use clonk_fem::classify::{classify_all, ClassifiedMode, Cylinder, ModeKind};
use clonk_fem::eigen::{solve, EigenOptions, Want};
use clonk_fem::mesh::tube::{generate, TubeSpec};
use clonk_fem::{Assembly, Constraints, Material, Reduction, ShellModel, ShellSection};
use faer::{Mat, Side};
use nalgebra::Vector3;

const R: f64 = 0.03862;
const L: f64 = 0.589;
const H: f64 = 1.65e-3;

fn steel() -> Material {
    Material {
        e: 210e9,
        nu: 0.3,
        rho: 7850.0,
    }
}

/// ω² (rad²/s²) of the three branches of Sanders' simply supported
/// cylinder for (m, n), ascending. `lambda` = mπ/L (1/m) may be 0 for the
/// plane-strain (infinitely long) limit.
fn sanders_omega2(mat: &Material, r: f64, h: f64, lambda: f64, n: f64) -> [f64; 3] {
    let nu = mat.nu;
    let cm = mat.e * h / (1.0 - nu * nu);
    let d = mat.e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    let l = lambda;
    // Linear forms in q = (A, B, C) of each strain's amplitude.
    let ex = [-l, 0.0, 0.0];
    let et = [0.0, n / r, 1.0 / r];
    let g = [-n / r, l, 0.0];
    let kx = [0.0, 0.0, l * l];
    let kt = [0.0, n / (r * r), n * n / (r * r)];
    let tw = [n / (4.0 * r * r), 0.75 * l / r, l * n / r];
    let mut k = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let membrane = ex[i] * ex[j]
                + et[i] * et[j]
                + nu * (ex[i] * et[j] + et[i] * ex[j])
                + 0.5 * (1.0 - nu) * g[i] * g[j];
            let bending = kx[i] * kx[j]
                + kt[i] * kt[j]
                + nu * (kx[i] * kt[j] + kt[i] * kx[j])
                + 2.0 * (1.0 - nu) * tw[i] * tw[j];
            k[i][j] = (cm * membrane + d * bending) / (mat.rho * h);
        }
    }
    let a = Mat::from_fn(3, 3, |i, j| k[i][j]);
    let ev = a.self_adjoint_eigenvalues(Side::Lower).unwrap();
    let mut out = [ev[0], ev[1], ev[2]];
    out.sort_by(f64::total_cmp);
    out
}

/// Lowest Sanders frequency (Hz) for circumferential wavenumber n over
/// m = 1..=20, with its m.
fn sanders_lowest(mat: &Material, n: usize) -> (f64, usize) {
    (1..=20)
        .map(|m| {
            let lambda = m as f64 * std::f64::consts::PI / L;
            let w2 = sanders_omega2(mat, R, H, lambda, n as f64)[0];
            (w2.sqrt() / std::f64::consts::TAU, m)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

/// The implementation of Sanders' 3 × 3 system against the inextensional
/// ring (Rayleigh, Love: ω² = D n²(n²−1)² / (ρh R⁴ (n²+1))) in the
/// plane-strain limit λ = 0. For a thin wall (h/R = 10⁻³) the extensional
/// correction is O((h/R)²): asserted to 10⁻⁵ relative in ω².
#[test]
fn sanders_ring_limit() {
    let mat = steel();
    let (r, h): (f64, f64) = (0.05, 5e-5);
    let d = mat.e * h.powi(3) / (12.0 * (1.0 - mat.nu * mat.nu));
    for n in 2..=6 {
        let nf = n as f64;
        let ring =
            d * nf * nf * (nf * nf - 1.0).powi(2) / (mat.rho * h * r.powi(4) * (nf * nf + 1.0));
        let w2 = sanders_omega2(&mat, r, h, 0.0, nf)[0];
        let rel = w2 / ring - 1.0;
        assert!(rel.abs() < 1e-5, "n = {n}: {w2} vs ring {ring} ({rel:e})");
    }
}

/// Lowest n = 2 and n = 3 modes of the simply supported front tube: MITC4
/// (64 × 40) by the sparse Lanczos solver, picked by `classify`, against
/// Sanders' theory (see top). Tolerance 2 %.
#[test]
fn simply_supported_cylinder_lowest_n2_n3() {
    simply_supported(1, 64, 40, 0.02);
}

/// The same with MITC9 on 24 × 20 elements (48 × 40 node intervals, 15 %
/// fewer nodes than the MITC4 mesh above). The biquadratic element is
/// curved and converges as h⁴ in frequency, so the tolerance is 0.5 %:
/// the margin covers the Reissner–Mindlin transverse shear that Sanders'
/// thin-shell theory leaves out (t/R = 0.043).
#[test]
fn simply_supported_cylinder_lowest_n2_n3_mitc9() {
    simply_supported(2, 24, 20, 0.005);
}

fn simply_supported(order: usize, around: usize, along: usize, tol: f64) {
    let mat = steel();
    let (f2, m2) = sanders_lowest(&mat, 2);
    let (f3, m3) = sanders_lowest(&mat, 3);

    let spec = TubeSpec {
        order,
        ..TubeSpec::new(R, L, around, along)
    };
    let mesh = generate(&spec).unwrap();
    let model = ShellModel::new(mesh, ShellSection::new(mat, H));
    let asm = Assembly::new(&model).unwrap();
    let k = asm.stiffness(&model).unwrap();
    let m = asm.mass(&model).unwrap();
    let mut c = Constraints::new();
    for end in ["end_a", "end_b"] {
        for &node in &model.mesh.group(end).unwrap().nodes {
            c.fix(node, &[1, 2, 3]).unwrap();
        }
    }
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    let kr = red.reduce_matrix(&k).unwrap();
    let mr = red.reduce_matrix(&m).unwrap();
    let opts = EigenOptions::new(Want::below_hz(1.05 * f2.max(f3)));
    let modes = solve(kr.as_ref(), mr.as_ref(), &opts).unwrap();
    let freqs = modes.frequencies_hz();
    let mut shapes = Mat::zeros(model.ndof(), freqs.len());
    for j in 0..freqs.len() {
        let v: Vec<f64> = (0..red.nreduced()).map(|i| modes.vectors[(i, j)]).collect();
        let u = red.expand(&v).unwrap();
        for (i, x) in u.into_iter().enumerate() {
            shapes[(i, j)] = x;
        }
    }
    let cyl = Cylinder {
        origin: Vector3::zeros(),
        axis: Vector3::x(),
    };
    let classes = classify_all(&model.mesh.nodes, &cyl, &freqs, shapes.as_ref(), 1e-3).unwrap();
    for cm in &classes {
        eprintln!(
            "  {:3} {:9.2} Hz {:?} n={} m={} purity {:.3}",
            cm.index, cm.frequency, cm.class.kind, cm.class.n, cm.class.m, cm.class.purity
        );
    }
    let lowest = |n: usize| -> ClassifiedMode {
        *classes
            .iter()
            .find(|c| c.frequency > 1.0 && c.class.kind == ModeKind::Shell && c.class.n == n)
            .unwrap_or_else(|| panic!("no n = {n} mode below the bound"))
    };
    for (n, f_ref, m_ref) in [(2, f2, m2), (3, f3, m3)] {
        let fe = lowest(n);
        let err = fe.frequency / f_ref - 1.0;
        eprintln!(
            "n = {n}: FE {:.2} Hz (m = {}), Sanders {f_ref:.2} Hz (m = {m_ref}), error {:+.3} %",
            fe.frequency,
            fe.class.m,
            100.0 * err
        );
        assert_eq!(fe.class.m, m_ref, "n = {n}: axial half-waves");
        assert!(fe.partner.is_some(), "n = {n}: degenerate partner missing");
        assert!(
            err.abs() < tol,
            "n = {n}: {} Hz vs {f_ref} Hz ({:+.3} %)",
            fe.frequency,
            100.0 * err
        );
    }
    eprintln!(
        "{} DOF, {} modes, solve {:.2} s",
        red.nreduced(),
        freqs.len(),
        modes.stats.time.as_secs_f64()
    );
}
