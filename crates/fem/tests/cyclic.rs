//! The harmonic (cyclic-symmetry) solver against the general sparse solver
//! on the same tube, and its refusal of systems that are not periodic.
//!
//! Reference: the block-circulant decomposition is an exact change of
//! basis (D. L. Thomas, "Dynamics of rotationally periodic structures",
//! Int. J. Numer. Meth. Eng. 14 (1979) 81–102): K u = λ M u of the whole
//! tube and the N/2 + 1 harmonic problems have the same spectrum, so the
//! two solvers must agree to their convergence tolerance (10⁻¹² on the
//! Ritz residual; 10⁻⁹ relative on λ is asserted), and the static solution
//! through the harmonics must equal the sparse Cholesky solution to
//! round-off. The harmonic index of each mode is, by construction, its
//! circumferential wavenumber n, which the independent shape-based
//! classification must find again.

#[path = "support/tube_modes.rs"]
mod tube_modes;

use clonk_fem::classify::{classify_all, Cylinder};
use clonk_fem::cyclic::{Cyclic, NotCyclic};
use clonk_fem::eigen::{csc_matvec_into, solve, EigenOptions, Want};
use clonk_fem::mesh::tube::{generate, TubeSpec};
use clonk_fem::{Assembly, Reduction, ShellModel, ShellSection};
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::{Mat, Side};
use nalgebra::Vector3;
use tube_modes::{clamp_by_rbe2, STEEL, THICKNESS};

const R: f64 = 38.62e-3;
const L: f64 = 0.589;

struct Tube {
    model: ShellModel,
    red: Reduction,
    k: SparseColMat<usize, f64>,
    m: SparseColMat<usize, f64>,
}

/// The front tube of the data sheet, coarse: `around` × `along` quads,
/// end rings tied by RBE2 to clamped centre masters (seed 001 sec. 3.1).
fn clamped_tube(around: usize, along: usize, perturb: Option<(usize, f64)>) -> Tube {
    clamped_tube_of_order(1, around, along, perturb)
}

fn clamped_tube_of_order(
    order: usize,
    around: usize,
    along: usize,
    perturb: Option<(usize, f64)>,
) -> Tube {
    let spec = TubeSpec {
        order,
        ..TubeSpec::new(R, L, around, along)
    };
    let mut mesh = generate(&spec).unwrap();
    if let Some((node, dr)) = perturb {
        let p = &mut mesh.nodes[node];
        let r = p[1].hypot(p[2]);
        p[1] *= (r + dr) / r;
        p[2] *= (r + dr) / r;
    }
    let (c, _) = clamp_by_rbe2(&mut mesh).unwrap();
    let model = ShellModel::new(mesh, ShellSection::new(STEEL, THICKNESS));
    let asm = Assembly::new(&model).unwrap();
    let k = asm.stiffness(&model).unwrap();
    let m = asm.mass(&model).unwrap();
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    let k = red.reduce_matrix(&k).unwrap();
    let m = red.reduce_matrix(&m).unwrap();
    Tube { model, red, k, m }
}

fn detect(t: &Tube) -> Result<Cyclic, NotCyclic> {
    Cyclic::detect(
        t.k.as_ref(),
        t.m.as_ref(),
        t.red.dofs(),
        &t.model.mesh.nodes,
    )
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn harmonic_modes_equal_the_general_solve() {
    let t = clamped_tube(24, 30, None);
    let cyc = detect(&t).expect("a generated tube with clamped RBE2 rings is cyclic");
    assert_eq!(cyc.sectors(), 24);
    assert_eq!(cyc.slots() * 24, t.red.nreduced());
    assert!(cyc.mismatch < 1e-12, "circulant mismatch {}", cyc.mismatch);

    let want = Want::First(40);
    let general = solve(t.k.as_ref(), t.m.as_ref(), &EigenOptions::new(want)).unwrap();
    let harmonic = cyc.solve(&EigenOptions::new(want)).unwrap();
    let lam = &harmonic.modes.eigenvalues;
    assert_eq!(lam.len(), 40);
    for (j, (a, b)) in lam.iter().zip(&general.eigenvalues).enumerate() {
        assert!(rel(*a, *b) < 1e-9, "mode {j}: {a} vs {b}");
    }

    // Full-space residuals and M-orthonormality of the expanded vectors.
    let n = t.red.nreduced();
    let phi = &harmonic.modes.vectors;
    let mut kx = vec![0.0; n];
    let mut mx = vec![0.0; n];
    let mut mphi = Mat::<f64>::zeros(n, 40);
    for j in 0..40 {
        let x: Vec<f64> = phi.col(j).iter().copied().collect();
        csc_matvec_into(t.k.as_ref(), &x, &mut kx);
        csc_matvec_into(t.m.as_ref(), &x, &mut mx);
        let r: f64 = kx
            .iter()
            .zip(&mx)
            .map(|(a, b)| (a - lam[j] * b).powi(2))
            .sum::<f64>()
            .sqrt();
        let s: f64 = kx.iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!(r / s < 1e-7, "mode {j}: full-space residual {}", r / s);
        for i in 0..n {
            mphi[(i, j)] = mx[i];
        }
    }
    let gram = phi.transpose() * &mphi;
    for i in 0..40 {
        for j in 0..40 {
            let e = (gram[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs();
            assert!(e < 1e-10, "ΦᵀMΦ[{i},{j}] off by {e}");
        }
    }

    // The harmonic index is the circumferential wavenumber the shapes show.
    let mut shapes = Mat::<f64>::zeros(t.red.nfull(), 40);
    for j in 0..40 {
        let x: Vec<f64> = phi.col(j).iter().copied().collect();
        for (i, u) in t.red.expand(&x).unwrap().into_iter().enumerate() {
            shapes[(i, j)] = u;
        }
    }
    let freqs = harmonic.modes.frequencies_hz();
    let cyl = Cylinder {
        origin: Vector3::zeros(),
        axis: Vector3::x(),
    };
    let classes = classify_all(&t.model.mesh.nodes, &cyl, &freqs, shapes.as_ref(), 1e-3).unwrap();
    for (c, &h) in classes.iter().zip(&harmonic.harmonic) {
        assert_eq!(c.class.n, h, "mode {} at {:.1} Hz", c.index, c.frequency);
    }

    // All modes below a bound: the same set as the general solver's.
    let bound = 0.5 * (lam[29] + lam[30]);
    let below = cyc.solve(&EigenOptions::new(Want::Below(bound))).unwrap();
    let gen_below = solve(
        t.k.as_ref(),
        t.m.as_ref(),
        &EigenOptions::new(Want::Below(bound)),
    )
    .unwrap();
    assert_eq!(below.modes.eigenvalues.len(), gen_below.eigenvalues.len());
    for (a, b) in below.modes.eigenvalues.iter().zip(&gen_below.eigenvalues) {
        assert!(rel(*a, *b) < 1e-9, "{a} vs {b}");
    }
}

/// A 9-node mesh: its rings hold 2N nodes (corners and mid-edge nodes
/// alternate), but only a turn by two node spacings maps the elements onto
/// themselves. Detection must find N = 12 sectors, not 24, and the harmonic
/// solve must equal the general one (the same references as above: the
/// general solver's eigenvalues to 1e-9, harmonic index = classified n).
#[test]
fn harmonic_modes_equal_the_general_solve_mitc9() {
    let t = clamped_tube_of_order(2, 12, 15, None);
    let cyc = detect(&t).expect("a 9-node tube with clamped RBE2 rings is cyclic");
    assert_eq!(cyc.sectors(), 12);
    assert_eq!(cyc.slots() * 12, t.red.nreduced());
    let want = Want::First(30);
    let general = solve(t.k.as_ref(), t.m.as_ref(), &EigenOptions::new(want)).unwrap();
    let harmonic = cyc.solve(&EigenOptions::new(want)).unwrap();
    let lam = &harmonic.modes.eigenvalues;
    assert_eq!(lam.len(), 30);
    for (j, (a, b)) in lam.iter().zip(&general.eigenvalues).enumerate() {
        assert!(rel(*a, *b) < 1e-9, "mode {j}: {a} vs {b}");
    }
    let phi = &harmonic.modes.vectors;
    let mut shapes = Mat::<f64>::zeros(t.red.nfull(), 30);
    for j in 0..30 {
        let x: Vec<f64> = phi.col(j).iter().copied().collect();
        for (i, u) in t.red.expand(&x).unwrap().into_iter().enumerate() {
            shapes[(i, j)] = u;
        }
    }
    let freqs = harmonic.modes.frequencies_hz();
    let cyl = Cylinder {
        origin: Vector3::zeros(),
        axis: Vector3::x(),
    };
    let classes = classify_all(&t.model.mesh.nodes, &cyl, &freqs, shapes.as_ref(), 1e-3).unwrap();
    for (c, &h) in classes.iter().zip(&harmonic.harmonic) {
        assert_eq!(c.class.n, h, "mode {} at {:.1} Hz", c.index, c.frequency);
    }
}

#[test]
fn harmonic_static_solve_equals_sparse_cholesky() {
    let t = clamped_tube(16, 12, None);
    let cyc = detect(&t).unwrap();
    let n = t.red.nreduced();
    // Column 0: a lateral inertia load (harmonic 1 only); column 1: a
    // pseudo-random load that excites every harmonic.
    let mut f = Mat::<f64>::zeros(n, 2);
    let ones_y: Vec<f64> = t
        .red
        .dofs()
        .iter()
        .map(|d| if d.component == 1 { 1.0 } else { 0.0 })
        .collect();
    let mut my = vec![0.0; n];
    csc_matvec_into(t.m.as_ref(), &ones_y, &mut my);
    let mut s = 0x1234_5678u64;
    for i in 0..n {
        f[(i, 0)] = my[i];
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        f[(i, 1)] = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    }
    let x = cyc.static_solver().solve(f.as_ref()).unwrap();
    let llt = t.k.sp_cholesky(Side::Lower).unwrap();
    let xr = llt.solve(&f);
    for j in 0..2 {
        let num: f64 = (0..n)
            .map(|i| (x[(i, j)] - xr[(i, j)]).powi(2))
            .sum::<f64>()
            .sqrt();
        let den: f64 = (0..n).map(|i| xr[(i, j)].powi(2)).sum::<f64>().sqrt();
        assert!(
            num / den < 1e-10,
            "column {j}: relative difference {}",
            num / den
        );
    }
}

#[test]
fn a_broken_symmetry_falls_back() {
    // One wall node moved 10 µm outward: the nodes are no longer evenly
    // spaced on their ring (detected from the geometry).
    let t = clamped_tube(16, 8, Some((16 * 4 + 3, 1e-5)));
    let e = detect(&t).unwrap_err();
    assert!(
        matches!(e, NotCyclic::Uneven { .. } | NotCyclic::Matrix { .. }),
        "{e}"
    );

    // Geometry periodic, matrix not: one element twice as thick.
    let mut t = clamped_tube(16, 8, None);
    t.model.mesh.elements[37].property = 7;
    t.model
        .sections
        .insert(7, ShellSection::new(STEEL, 2.0 * THICKNESS));
    let asm = Assembly::new(&t.model).unwrap();
    let k = t
        .red
        .reduce_matrix(&asm.stiffness(&t.model).unwrap())
        .unwrap();
    let e =
        Cyclic::detect(k.as_ref(), t.m.as_ref(), t.red.dofs(), &t.model.mesh.nodes).unwrap_err();
    match e {
        NotCyclic::Matrix { matrix, mismatch } => {
            assert_eq!(matrix, "K");
            assert!(mismatch > 1e-3, "{mismatch}");
        }
        other => panic!("expected a matrix mismatch, got {other}"),
    }
}

/// Pseudo-random numbers in [−1, 1) (SplitMix64), so the fields below are
/// generic.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn dotv(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The harmonic algebra that the Craig–Bampton reduction runs on, against
/// its definitions in full space on a 24-sector tube (odd and even
/// harmonics, the real ones h = 0 and N/2 included):
/// - expansion and dual transform: `uᵀ g = Σ_h ẑ_hᵀ ǧ_h`;
/// - the block-diagonal form of M and K: `uᵀ A v = Σ_h c_h ẑ_uᵀ A_h ẑ_v`
///   (Thomas 1979: the harmonic blocks diagonalise a block-circulant
///   matrix);
/// - `e × u` node by node equals the expansion of the harmonic cross
///   product (h → h, h ± 1) for e along the axis, across it and oblique;
/// - static solves in coefficients equal the sparse Cholesky solution.
///
/// All to round-off (1e-12 relative).
#[test]
fn harmonic_algebra_matches_full_space() {
    // Even N (real harmonics 0 and N/2) and odd N (only h = 0 real; h + 1
    // folds back onto h at the top).
    algebra_case(24, 12, &[0, 1, 2, 5, 11, 12]);
    algebra_case(15, 8, &[0, 1, 2, 6, 7]);
}

fn algebra_case(around: usize, along: usize, cross_harmonics: &[usize]) {
    use clonk_fem::cyclic::Operator;
    let t = clamped_tube(around, along, None);
    let cyc = detect(&t).unwrap();
    assert_eq!(cyc.sectors(), around);
    let nd = t.red.nreduced();
    let nh = cyc.harmonic_count();
    assert_eq!(nh, around / 2 + 1);
    let mut rng = Rng(7);
    let random_field = |rng: &mut Rng| -> Vec<Vec<f64>> {
        (0..nh)
            .map(|h| (0..cyc.harmonic_dim(h)).map(|_| rng.next()).collect())
            .collect()
    };
    let expand = |z: &[Vec<f64>]| -> Vec<f64> {
        let mut u = vec![0.0; nd];
        for (h, zh) in z.iter().enumerate() {
            cyc.expand_add(h, zh, &mut u);
        }
        u
    };
    let zu = random_field(&mut rng);
    let zv = random_field(&mut rng);
    let (u, v) = (expand(&zu), expand(&zv));
    // The coefficients are recovered from the values (dual / c_h).
    let back = cyc.dual(&u);
    for h in 0..nh {
        let w = cyc.harmonic_weight(h);
        for (a, b) in back[h].iter().zip(&zu[h]) {
            assert!(
                (a / w - b).abs() < 1e-12,
                "h {h}: coefficient {a} / {w} vs {b}"
            );
        }
    }
    // uᵀ g for a generic g.
    let g: Vec<f64> = (0..nd).map(|_| rng.next()).collect();
    let gd = cyc.dual(&g);
    let lhs = dotv(&u, &g);
    let rhs: f64 = (0..nh).map(|h| dotv(&zu[h], &gd[h])).sum();
    assert!(
        (lhs - rhs).abs() < 1e-12 * lhs.abs().max(1.0),
        "uᵀg {lhs} vs {rhs}"
    );
    // uᵀ A v.
    for (op, a) in [(Operator::Stiffness, &t.k), (Operator::Mass, &t.m)] {
        let mut av = vec![0.0; nd];
        csc_matvec_into(a.as_ref(), &v, &mut av);
        let full = dotv(&u, &av);
        let mut sum = 0.0;
        for h in 0..nh {
            let b = cyc.harmonic_block(op, h);
            let mut bz = vec![0.0; zv[h].len()];
            csc_matvec_into(b.as_ref(), &zv[h], &mut bz);
            sum += cyc.harmonic_weight(h) * dotv(&zu[h], &bz);
        }
        assert!(rel(sum, full) < 1e-12, "{op:?}: {sum} vs {full}");
    }
    // e × u, per harmonic of u.
    let dofs = t.red.dofs();
    let mut index = std::collections::HashMap::new();
    for (i, d) in dofs.iter().enumerate() {
        index.insert((d.node, d.component), i);
    }
    for e in [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.3, -0.5, 0.8],
    ] {
        for &h in cross_harmonics {
            let mut uh = vec![0.0; nd];
            cyc.expand_add(h, &zu[h], &mut uh);
            let mut direct = vec![0.0; nd];
            for d in dofs {
                if d.component % 3 != 0 {
                    continue;
                }
                let vv = [0, 1, 2].map(|j| uh[index[&(d.node, d.component + j as u8)]]);
                let x = [
                    e[1] * vv[2] - e[2] * vv[1],
                    e[2] * vv[0] - e[0] * vv[2],
                    e[0] * vv[1] - e[1] * vv[0],
                ];
                for (j, xj) in x.iter().enumerate() {
                    direct[index[&(d.node, d.component + j as u8)]] = *xj;
                }
            }
            let mut via = vec![0.0; nd];
            for (g, y) in cyc.cross(e, h, &zu[h]) {
                assert!(g.abs_diff(h) <= 1, "h {h} → {g}");
                cyc.expand_add(g, &y, &mut via);
            }
            let scale = direct.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let err = direct
                .iter()
                .zip(&via)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                err < 1e-12 * scale,
                "e {e:?}, h {h}: |e×u − harmonic| {err:e} of {scale:e}"
            );
        }
    }
    // Static solve in coefficients.
    let mut kinv = Mat::<f64>::zeros(nd, 1);
    let llt = t.k.sp_cholesky(Side::Lower).unwrap();
    for i in 0..nd {
        kinv[(i, 0)] = g[i];
    }
    let x = llt.solve(&kinv);
    let st = cyc.static_solver();
    let mut via = vec![0.0; nd];
    for (h, gh) in gd.iter().enumerate() {
        let rhs = Mat::from_fn(gh.len(), 1, |i, _| gh[i]);
        let z = st.solve_coefficients(h, rhs.as_ref()).unwrap();
        let zz: Vec<f64> = z.col(0).iter().copied().collect();
        cyc.expand_add(h, &zz, &mut via);
    }
    let scale = x.col(0).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = (0..nd).fold(0.0f64, |m, i| m.max((x[(i, 0)] - via[i]).abs()));
    assert!(err < 1e-10 * scale, "static solve {err:e} of {scale:e}");
}

/// The clamped tube of `clamped_tube` with every coordinate replaced by
/// `round(x)` (the value a reader gets back from the text a writer put).
fn rounded_tube(around: usize, along: usize, round: &dyn Fn(f64) -> f64) -> Tube {
    let mut mesh = generate(&TubeSpec::new(R, L, around, along)).unwrap();
    for p in &mut mesh.nodes {
        for v in p.iter_mut() {
            *v = round(*v);
        }
    }
    let (c, _) = clamp_by_rbe2(&mut mesh).unwrap();
    let model = ShellModel::new(mesh, ShellSection::new(STEEL, THICKNESS));
    let asm = Assembly::new(&model).unwrap();
    let red = Reduction::new(&model.mesh.nodes, &c).unwrap();
    let k = red.reduce_matrix(&asm.stiffness(&model).unwrap()).unwrap();
    let m = red.reduce_matrix(&asm.mass(&model).unwrap()).unwrap();
    Tube { model, red, k, m }
}

/// A coordinate as an 8-character NASTRAN small field holds it, the way
/// gmsh writes it: the most decimals that fit ("-0.03862", "0.014779").
fn small_field(v: f64) -> f64 {
    let t = (0..=7)
        .rev()
        .map(|d| format!("{v:.d$}"))
        .find(|t| t.len() <= 8)
        .unwrap();
    clonk_fem::mesh::nastran::parse_real(&t).unwrap()
}

#[test]
fn periodic_to_the_precision_of_the_file() {
    // Reference: the exactly generated tube (coordinates to the last bit),
    // solved by the harmonic solver. Rewritten with 8 significant digits
    // (`{:.7e}`, what a NASTRAN deck of 8-digit reals gives back), the
    // rings are periodic only to ~5e-8 relative; detection must still find
    // the same 16 sectors, and the lowest frequencies must agree to 1e-6
    // relative (the geometry changes by ~1e-8, the frequencies by as much).
    let (around, along) = (16, 8);
    let exact = clamped_tube(around, along, None);
    let exact_cyc = detect(&exact).unwrap();
    assert_eq!(exact_cyc.sectors(), around);
    let want = Want::First(12);
    let f_exact = exact_cyc.solve(&EigenOptions::new(want)).unwrap();
    let eight = |v: f64| format!("{v:.7e}").parse::<f64>().unwrap();
    type Rounding<'a> = &'a dyn Fn(f64) -> f64;
    let cases: [(&str, Rounding, f64); 2] = [
        ("8 significant digits", &eight, 1e-6),
        // Small field as gmsh writes it keeps 4 to 6 digits (5e-6 m on a
        // 38.62 mm radius, 1.3e-4 relative): frequencies to 1e-3.
        ("8-character small field", &small_field, 1e-3),
    ];
    for (what, round, ftol) in cases {
        let t = rounded_tube(around, along, round);
        // The rounding did change the geometry (else the case proves nothing).
        let moved = (t.model.mesh.nodes.iter().zip(&exact.model.mesh.nodes))
            .filter(|(a, b)| a != b)
            .count();
        assert!(moved > around * along, "{what}: only {moved} nodes moved");
        let cyc = detect(&t).unwrap_or_else(|e| panic!("{what}: not detected periodic: {e}"));
        assert_eq!(cyc.sectors(), around, "{what}");
        let f = cyc.solve(&EigenOptions::new(want)).unwrap();
        for (j, (a, b)) in f
            .modes
            .eigenvalues
            .iter()
            .zip(&f_exact.modes.eigenvalues)
            .enumerate()
        {
            // ω = √λ: frequencies agree to half the eigenvalue's difference.
            let df = rel(a.sqrt(), b.sqrt());
            assert!(
                df < ftol,
                "{what}: mode {j}: f off by {df:.2e} (mismatch {:.2e})",
                cyc.mismatch
            );
        }
    }
}
