//! Eigen solver against analytic spring–mass chain spectra.
//!
//! Reference (derived here, standard result, e.g. Strang, *Introduction to
//! Applied Mathematics*, 1986, sec. 2.2 on second-difference matrices):
//!
//! * Fixed–fixed chain, N masses m (kg), N + 1 springs k (N/m):
//!   K = k·tridiag(−1, 2, −1), M = m·I. The vector uᵢ = sin(i j π/(N+1))
//!   satisfies −u_{i−1} + 2uᵢ − u_{i+1} = (2 − 2cos(jπ/(N+1))) uᵢ
//!   = 4 sin²(jπ/(2(N+1))) uᵢ, and sin vanishes at i = 0 and i = N + 1, so
//!   ω_j = 2 √(k/m) sin(jπ/(2(N+1))), j = 1..N (rad/s).
//! * Free–free chain, N masses, N − 1 springs: K has k on the two corner
//!   diagonal entries; uᵢ = cos((i − ½) j π/N) satisfies the same interior
//!   recurrence and the reflecting end conditions u₀ = u₁, u_N = u_{N+1},
//!   so ω_j = 2 √(k/m) sin(jπ/(2N)), j = 0..N−1, with one zero (rigid) mode.
//!
//! Tolerances: eigenvalues are computed in double precision from a
//! converged Lanczos projection (Ritz residual ≤ 10⁻¹⁰ |θ|, eigenvalue error
//! quadratic in it), so 10⁻¹⁰ relative in ω is a strict but attainable
//! bound; residuals ‖Kφ − ω²Mφ‖/‖Kφ‖ ≤ 10⁻⁸ allow for the condition of the
//! chain (λ_max/λ_min ≈ 10⁶ for N = 2000) times machine precision.

use clonk_fem::eigen::{solve, EigenOptions, Modes, Want};
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};

const K: f64 = 1.0e6; // N/m
const MASS: f64 = 0.1; // kg

/// A block-diagonal system of chains; each chain is (N, k, fixed ends).
fn chains(list: &[(usize, f64, bool)]) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let n: usize = list.iter().map(|c| c.0).sum();
    let mut kt = Vec::new();
    let mut mt = Vec::new();
    let mut off = 0;
    for &(nc, k, fixed) in list {
        for i in 0..nc {
            let g = off + i;
            let ends = if fixed {
                2.0
            } else {
                (if i > 0 { 1.0 } else { 0.0 }) + (if i + 1 < nc { 1.0 } else { 0.0 })
            };
            kt.push(Triplet::new(g, g, ends * k));
            if i + 1 < nc {
                kt.push(Triplet::new(g, g + 1, -k));
                kt.push(Triplet::new(g + 1, g, -k));
            }
            mt.push(Triplet::new(g, g, MASS));
        }
        off += nc;
    }
    (
        SparseColMat::try_new_from_triplets(n, n, &kt).unwrap(),
        SparseColMat::try_new_from_triplets(n, n, &mt).unwrap(),
    )
}

fn fixed_omega(n: usize, k: f64, j: usize) -> f64 {
    2.0 * (k / MASS).sqrt() * (j as f64 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0))).sin()
}

fn free_omega(n: usize, k: f64, j: usize) -> f64 {
    2.0 * (k / MASS).sqrt() * (j as f64 * std::f64::consts::PI / (2.0 * n as f64)).sin()
}

/// Print the measured accuracy and work figures (visible with
/// `--nocapture`); `omega(j)` is the reference ω of mode j (NaN: skip).
fn report(name: &str, modes: &Modes, omega: impl Fn(usize) -> f64) {
    let rel = modes
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(j, l)| (l.sqrt() - omega(j)).abs() / omega(j))
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    let res = modes.residuals.iter().copied().fold(0.0, f64::max);
    let s = &modes.stats;
    eprintln!(
        "{name}: {} modes, max rel ω error {rel:.2e}, max residual {res:.2e}, sturm {}, runs {}, factorizations {}, block steps {}, OP columns {}, {:.3} s",
        modes.eigenvalues.len(),
        s.sturm_count,
        s.runs,
        s.factorizations,
        s.block_steps,
        s.operator_columns,
        s.time.as_secs_f64()
    );
}

fn m_orthonormality_error(modes: &Modes) -> f64 {
    // M = m I here, so Φᵀ M Φ = m ΦᵀΦ.
    let v = modes.vectors.as_ref();
    let g = v.transpose() * v;
    let mut e: f64 = 0.0;
    for i in 0..g.nrows() {
        for j in 0..g.ncols() {
            let target = if i == j { 1.0 } else { 0.0 };
            e = e.max((MASS * g[(i, j)] - target).abs());
        }
    }
    e
}

#[test]
fn fixed_fixed_chain_all_modes_below_bound() {
    let n = 2000;
    let (k, m) = chains(&[(n, K, true)]);
    // Bound halfway (in j) between modes 60 and 61.
    let wb =
        2.0 * (K / MASS).sqrt() * (60.5 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0))).sin();
    let modes = solve(
        k.as_ref(),
        m.as_ref(),
        &EigenOptions::new(Want::Below(wb * wb)),
    )
    .unwrap();
    assert_eq!(modes.eigenvalues.len(), 60);
    assert_eq!(modes.stats.sturm_count, 60);
    for (j, &l) in modes.eigenvalues.iter().enumerate() {
        let w = fixed_omega(n, K, j + 1);
        let rel = (l.sqrt() - w).abs() / w;
        assert!(
            rel < 1e-10,
            "mode {}: ω = {} vs {} (rel {rel:e})",
            j + 1,
            l.sqrt(),
            w
        );
    }
    let worst = modes.residuals.iter().copied().fold(0.0, f64::max);
    assert!(worst < 1e-8, "worst residual {worst:e}");
    report("fixed-fixed N=2000", &modes, |j| fixed_omega(n, K, j + 1));
    assert!(m_orthonormality_error(&modes) < 1e-10);
}

#[test]
fn fixed_fixed_chain_first_n() {
    let n = 1000;
    let (k, m) = chains(&[(n, K, true)]);
    let modes = solve(k.as_ref(), m.as_ref(), &EigenOptions::new(Want::First(25))).unwrap();
    assert_eq!(modes.eigenvalues.len(), 25);
    // The first 25 are Sturm-checked at a bound in the gap after the 25th
    // locked mode (or above a later locked one when the check there fails):
    // the count equals the analytic count of ω_j² below it and holds the 25.
    let bound = modes.stats.sturm_bound;
    let analytic = (1..=n)
        .take_while(|&j| fixed_omega(n, K, j).powi(2) < bound)
        .count();
    assert_eq!(modes.stats.sturm_count, analytic);
    assert!(
        (25..=31).contains(&analytic),
        "{analytic} modes below the bound"
    );
    for (j, &l) in modes.eigenvalues.iter().enumerate() {
        let w = fixed_omega(n, K, j + 1);
        assert!((l.sqrt() - w).abs() / w < 1e-10);
    }
}

#[test]
fn free_free_chain_has_one_rigid_mode() {
    let n = 1500;
    let (k, m) = chains(&[(n, K, false)]);
    let wb = free_omega(n, K, 40) * (1.0 + 1e-3);
    let modes = solve(
        k.as_ref(),
        m.as_ref(),
        &EigenOptions::new(Want::Below(wb * wb)),
    )
    .unwrap();
    // j = 0..=40 lie below the bound.
    assert_eq!(modes.eigenvalues.len(), 41);
    assert_eq!(modes.stats.sturm_count, 41);
    // Rigid mode: |λ₀| ≤ 10⁻⁹ λ₁ (roundoff of the shift-invert projection).
    let l1 = free_omega(n, K, 1).powi(2);
    assert!(
        modes.eigenvalues[0].abs() < 1e-9 * l1,
        "λ₀ = {:e}",
        modes.eigenvalues[0]
    );
    // Rigid shape: all masses move alike, φ = 1/√(N m).
    let phi0 = modes.vectors.col(0);
    let expect = 1.0 / ((n as f64) * MASS).sqrt();
    for i in 0..n {
        assert!((phi0[i].abs() - expect).abs() < 1e-8 * expect);
    }
    report("free-free N=1500 (elastic)", &modes, |j| {
        if j == 0 {
            f64::NAN
        } else {
            free_omega(n, K, j)
        }
    });
    for j in 1..=40 {
        let w = free_omega(n, K, j);
        let rel = (modes.eigenvalues[j].sqrt() - w).abs() / w;
        assert!(rel < 1e-10, "mode {j}: rel {rel:e}");
    }
    assert!(m_orthonormality_error(&modes) < 1e-10);
}

#[test]
fn bound_between_clusters_with_exact_multiplicity() {
    // Three chains: two identical (exact double eigenvalues) and one 0.2 %
    // stiffer, so the spectrum is clusters of three; the bound lies in the
    // gap between cluster 20 and cluster 21 (gap ≈ 10 % of λ, cluster width
    // 0.2 %), so exactly 60 eigenvalues lie below it.
    let nc = 500;
    let k2 = K * 1.002;
    let (k, m) = chains(&[(nc, K, true), (nc, K, true), (nc, k2, true)]);
    let top20 = fixed_omega(nc, k2, 20);
    let bot21 = fixed_omega(nc, K, 21);
    let wb = (top20 * bot21).sqrt();
    let modes = solve(
        k.as_ref(),
        m.as_ref(),
        &EigenOptions::new(Want::Below(wb * wb)),
    )
    .unwrap();
    assert_eq!(modes.stats.sturm_count, 60);
    assert_eq!(modes.eigenvalues.len(), 60);
    let mut expect: Vec<f64> = (1..=20)
        .flat_map(|j| {
            [
                fixed_omega(nc, K, j),
                fixed_omega(nc, K, j),
                fixed_omega(nc, k2, j),
            ]
        })
        .collect();
    expect.sort_by(f64::total_cmp);
    report("3 chains × 500, clusters", &modes, |j| expect[j]);
    for (l, w) in modes.eigenvalues.iter().zip(&expect) {
        let rel = (l.sqrt() - w).abs() / w;
        assert!(rel < 1e-10, "ω = {} vs {w}: rel {rel:e}", l.sqrt());
    }
    assert!(m_orthonormality_error(&modes) < 1e-10);
}

#[test]
fn small_basis_forces_several_shifts() {
    // With a 30-column basis the 60 modes below the bound cannot converge in
    // one run; spectrum slicing must move the shift and still find all,
    // proven by the Sturm count. Reference as above.
    let n = 1200;
    let (k, m) = chains(&[(n, K, true)]);
    let wb =
        2.0 * (K / MASS).sqrt() * (60.5 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0))).sin();
    let opts = EigenOptions {
        max_basis: 30,
        tolerance: 1e-10,
        ..EigenOptions::new(Want::Below(wb * wb))
    };
    let modes = solve(k.as_ref(), m.as_ref(), &opts).unwrap();
    assert!(modes.stats.runs >= 2, "runs = {}", modes.stats.runs);
    report("N=1200, basis 30", &modes, |j| fixed_omega(n, K, j + 1));
    assert_eq!(modes.eigenvalues.len(), 60);
    for (j, &l) in modes.eigenvalues.iter().enumerate() {
        let w = fixed_omega(n, K, j + 1);
        assert!((l.sqrt() - w).abs() / w < 1e-10);
    }
}

#[test]
fn semidefinite_mass_against_dense_condensation() {
    // Reference: an independent dense computation. Massless DOFs b are
    // eliminated exactly (static condensation is exact when M_bb = 0):
    // K_red = K_aa − K_ab K_bb⁻¹ K_ba, then the standard symmetric problem
    // M_aa^{-1/2} K_red M_aa^{-1/2} is solved by faer's dense eigen solver.
    // Dense accuracy is ~ε λ_max ≈ 10⁻¹² relative to the lowest modes here,
    // so the sparse solver must agree to 10⁻⁹.
    let n = 300;
    let kk = |i: usize| K * (1.0 + 0.5 * (i as f64).sin());
    let mut kt = Vec::new();
    let mut dense_k = faer::Mat::<f64>::zeros(n, n);
    let mut add = |i: usize, j: usize, v: f64| {
        dense_k[(i, j)] += v;
    };
    for i in 0..=n {
        // spring i between DOF i−1 and i (ground at both ends)
        let k = kk(i);
        if i > 0 {
            add(i - 1, i - 1, k);
        }
        if i < n {
            add(i, i, k);
        }
        if i > 0 && i < n {
            add(i - 1, i, -k);
            add(i, i - 1, -k);
        }
    }
    for i in 0..n - 2 {
        // second-neighbour springs, 0.2 K
        let k = 0.2 * K;
        add(i, i, k);
        add(i + 2, i + 2, k);
        add(i, i + 2, -k);
        add(i + 2, i, -k);
    }
    for j in 0..n {
        for i in 0..n {
            if dense_k[(i, j)] != 0.0 {
                kt.push(Triplet::new(i, j, dense_k[(i, j)]));
            }
        }
    }
    let massive: Vec<usize> = (0..n).filter(|i| i % 3 != 2).collect();
    let massless: Vec<usize> = (0..n).filter(|i| i % 3 == 2).collect();
    let mass = |i: usize| MASS * (1.0 + 0.3 * (0.7 * i as f64).cos());
    let mt: Vec<_> = massive
        .iter()
        .map(|&i| Triplet::new(i, i, mass(i)))
        .collect();
    let k = SparseColMat::try_new_from_triplets(n, n, &kt).unwrap();
    let m = SparseColMat::try_new_from_triplets(n, n, &mt).unwrap();

    let (na, nb) = (massive.len(), massless.len());
    let sub = |r: &[usize], c: &[usize]| {
        faer::Mat::from_fn(r.len(), c.len(), |i, j| dense_k[(r[i], c[j])])
    };
    let kaa = sub(&massive, &massive);
    let kab = sub(&massive, &massless);
    let kbb = sub(&massless, &massless);
    let x = kbb.partial_piv_lu().solve(kab.transpose().to_owned());
    let kred = &kaa - &kab * &x;
    let s = faer::Mat::from_fn(na, na, |i, j| {
        kred[(i, j)] / (mass(massive[i]) * mass(massive[j])).sqrt()
    });
    let mut dense = s.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
    dense.sort_by(f64::total_cmp);
    assert_eq!(nb, 100);
    let bound = 0.5 * (dense[29] + dense[30]);
    let modes = solve(
        k.as_ref(),
        m.as_ref(),
        &EigenOptions::new(Want::Below(bound)),
    )
    .unwrap();
    assert_eq!(modes.stats.sturm_count, 30);
    assert_eq!(modes.eigenvalues.len(), 30);
    report("semidefinite M, N=300", &modes, |j| dense[j].sqrt());
    for (l, d) in modes.eigenvalues.iter().zip(&dense) {
        assert!((l - d).abs() / d < 1e-9, "{l} vs {d}");
    }
    assert!(modes.residuals.iter().all(|&r| r < 1e-8));
}

#[test]
fn missed_modes_are_reported_not_hidden() {
    // With one Lanczos run of a 12-column basis, 60 modes below the bound
    // (analytic count, fixed–fixed chain as above) cannot all be found; the
    // Sturm check must refuse the result and say how many are missing.
    let n = 800;
    let (k, m) = chains(&[(n, K, true)]);
    let wb =
        2.0 * (K / MASS).sqrt() * (60.5 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0))).sin();
    let opts = EigenOptions {
        max_basis: 12,
        max_runs: 1,
        ..EigenOptions::new(Want::Below(wb * wb))
    };
    let e = solve(k.as_ref(), m.as_ref(), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("Sturm check failed: 60 eigenvalues lie below"),
        "{e}"
    );
    assert!(e.ends_with("after 1 shifts"), "{e}");
}
