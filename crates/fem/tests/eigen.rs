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
    assert!(m_orthonormality_error(&modes) < 1e-10);
}

#[test]
fn fixed_fixed_chain_first_n() {
    let n = 1000;
    let (k, m) = chains(&[(n, K, true)]);
    let modes = solve(k.as_ref(), m.as_ref(), &EigenOptions::new(Want::First(25))).unwrap();
    assert_eq!(modes.eigenvalues.len(), 25);
    // The Sturm check at the final bound counts exactly the 25 modes.
    assert_eq!(modes.stats.sturm_count, 25);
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
        ..EigenOptions::new(Want::Below(wb * wb))
    };
    let modes = solve(k.as_ref(), m.as_ref(), &opts).unwrap();
    assert!(modes.stats.runs >= 2, "runs = {}", modes.stats.runs);
    assert_eq!(modes.eigenvalues.len(), 60);
    for (j, &l) in modes.eigenvalues.iter().enumerate() {
        let w = fixed_omega(n, K, j + 1);
        assert!((l.sqrt() - w).abs() / w < 1e-10);
    }
}
