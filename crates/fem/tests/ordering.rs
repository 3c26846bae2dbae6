//! Geometric nested dissection against its reference results.
//!
//! * Fill on a regular mesh: George, "Nested dissection of a regular finite
//!   element mesh", SIAM J. Numer. Anal. 10 (1973) 345–363. For the mesh of
//!   n × n square elements with N = (n + 1)² nodes and Aᵢⱼ ≠ 0 when nodes i
//!   and j share an element, nested dissection gives a factor with
//!   (31/4) n² log₂ n + O(n²) nonzeros and (829/84) n³ + O(n² log₂ n)
//!   multiplications, against O(n³) storage and O(n⁴) work of the banded
//!   (row by row) numbering.
//! * Eigenvalues: the five-point Laplacian on an a × b grid of interior
//!   points with Dirichlet ends, K = tridiag(−1, 2, −1) ⊗ I + I ⊗
//!   tridiag(−1, 2, −1), M = I, has eigenvectors sin(iπx/(a+1))·sin(jπy/(b+1))
//!   and eigenvalues 4 sin²(iπ/(2(a+1))) + 4 sin²(jπ/(2(b+1))) (the
//!   second-difference spectrum of each direction, Strang, *Introduction to
//!   Applied Mathematics*, 1986, sec. 2.2, summed for the Kronecker sum).

use std::sync::Arc;

use clonk_fem::eigen::{solve, EigenOptions, Ordering, Want};
use clonk_fem::ordering::{factor_fill, inverse, nested_dissection, DofPoints, Fill};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat, Triplet};
use faer::Side;

/// Lower-triangle pattern of the n × n element mesh (9-point coupling),
/// `dofs` DOFs per node (all coupled within a node and between neighbours),
/// and the DOF points.
fn element_mesh(n: usize, dofs: usize) -> (SymbolicSparseColMat<usize>, DofPoints) {
    let nodes = (n + 1) * (n + 1);
    let id = |i: usize, j: usize| i + (n + 1) * j;
    let mut cols: Vec<Vec<usize>> = vec![Vec::new(); nodes * dofs];
    for j in 0..=n {
        for i in 0..=n {
            let a = id(i, j);
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let (ii, jj) = (i as i64 + di, j as i64 + dj);
                    if ii < 0 || jj < 0 || ii > n as i64 || jj > n as i64 {
                        continue;
                    }
                    let b = id(ii as usize, jj as usize);
                    for p in 0..dofs {
                        for q in 0..dofs {
                            let (r, c) = (b * dofs + q, a * dofs + p);
                            if r >= c {
                                cols[c].push(r);
                            }
                        }
                    }
                }
            }
        }
    }
    let mut col_ptr = vec![0];
    let mut rows = Vec::new();
    for mut c in cols {
        c.sort_unstable();
        c.dedup();
        rows.extend(c);
        col_ptr.push(rows.len());
    }
    let dim = nodes * dofs;
    let pattern = SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, rows);
    let mut points = Vec::with_capacity(nodes);
    for j in 0..=n {
        for i in 0..=n {
            points.push([i as f64 * 0.01, j as f64 * 0.01, 0.0]);
        }
    }
    let node = (0..dim).map(|d| d / dofs).collect();
    (pattern, DofPoints { node, points })
}

fn fill_of(pattern: &SymbolicSparseColMat<usize>, ord: SymmetricOrdering<'_, usize>) -> Fill {
    let chol = factorize_symbolic_cholesky(
        pattern.as_ref(),
        Side::Lower,
        ord,
        CholeskySymbolicParams::default(),
    )
    .unwrap();
    factor_fill(&chol)
}

#[test]
fn nested_dissection_fill_on_a_regular_mesh() {
    let mut last: Option<Fill> = None;
    for n in [32usize, 64, 128] {
        let (pattern, points) = element_mesh(n, 1);
        let dim = pattern.ncols();
        let perm = nested_dissection(pattern.as_ref(), &points, Default::default()).unwrap();
        let inv = inverse(&perm).expect("a permutation of the rows");
        assert_eq!(perm.len(), dim);
        let nd = fill_of(
            &pattern,
            SymmetricOrdering::Custom(PermRef::new_checked(&perm, &inv, dim)),
        );
        let amd = fill_of(&pattern, SymmetricOrdering::Amd);
        let nf = n as f64;
        let george_nnz = 31.0 / 4.0 * nf * nf * nf.log2();
        let george_mul = 829.0 / 84.0 * nf.powi(3);
        eprintln!(
            "n = {n}: nnz(L) ND {} ({:.3} of George's leading term), AMD {}; multiply-adds ND {:.4e} ({:.3} of George), AMD {:.4e}",
            nd.nnz,
            nd.nnz as f64 / george_nnz,
            amd.nnz,
            nd.multiply_adds,
            nd.multiply_adds / george_mul,
            amd.multiply_adds
        );
        // George's leading terms, with the O(n²) (storage) and O(n² log n)
        // (work) remainders that the leading term does not hold.
        assert!(
            (nd.nnz as f64) < george_nnz,
            "n = {n}: nnz(L) {} above (31/4) n² log₂ n = {george_nnz:.0}",
            nd.nnz
        );
        assert!(
            nd.multiply_adds < george_mul,
            "n = {n}: {:.4e} multiply-adds above (829/84) n³ = {george_mul:.4e}",
            nd.multiply_adds
        );
        // Less work than minimum degree on this mesh.
        assert!(
            nd.multiply_adds < amd.multiply_adds,
            "n = {n}: ND {:.4e} vs AMD {:.4e} multiply-adds",
            nd.multiply_adds,
            amd.multiply_adds
        );
        // O(n³) work: doubling n multiplies it by about 8 (not 16, the
        // banded n⁴).
        if let Some(prev) = last {
            let r = nd.multiply_adds / prev.multiply_adds;
            assert!(
                (6.0..10.0).contains(&r),
                "n = {n}: work grew by {r:.2} from n/2"
            );
        }
        last = Some(nd);
    }
}

#[test]
fn dofs_of_a_node_stay_together() {
    let (pattern, points) = element_mesh(20, 6);
    let perm = nested_dissection(pattern.as_ref(), &points, Default::default()).unwrap();
    assert!(inverse(&perm).is_some());
    for chunk in perm.chunks(6) {
        let node = chunk[0] / 6;
        assert!(
            chunk.iter().enumerate().all(|(c, &d)| d == 6 * node + c),
            "DOFs {chunk:?} of one position block are not one node's six in order"
        );
    }
    // Bit-identical on a second run.
    let again = nested_dissection(pattern.as_ref(), &points, Default::default()).unwrap();
    assert_eq!(perm, again);
}

/// Two uncoupled five-point Laplacians (stiffness scales 1 and s2) on an
/// a × b grid, interleaved as two DOFs per node; M = I.
fn two_field_laplacian(
    a: usize,
    b: usize,
    s2: f64,
) -> (
    SparseColMat<usize, f64>,
    SparseColMat<usize, f64>,
    DofPoints,
) {
    let node = |i: usize, j: usize| i + a * j;
    let mut kt = Vec::new();
    let mut mt = Vec::new();
    for f in 0..2 {
        let s = if f == 0 { 1.0 } else { s2 };
        for j in 0..b {
            for i in 0..a {
                let r = 2 * node(i, j) + f;
                kt.push(Triplet::new(r, r, 4.0 * s));
                mt.push(Triplet::new(r, r, 1.0));
                if i + 1 < a {
                    let c = 2 * node(i + 1, j) + f;
                    kt.push(Triplet::new(r, c, -s));
                    kt.push(Triplet::new(c, r, -s));
                }
                if j + 1 < b {
                    let c = 2 * node(i, j + 1) + f;
                    kt.push(Triplet::new(r, c, -s));
                    kt.push(Triplet::new(c, r, -s));
                }
            }
        }
    }
    let n = 2 * a * b;
    let points = (0..b)
        .flat_map(|j| (0..a).map(move |i| [i as f64, j as f64, 0.0]))
        .collect();
    (
        SparseColMat::try_new_from_triplets(n, n, &kt).unwrap(),
        SparseColMat::try_new_from_triplets(n, n, &mt).unwrap(),
        DofPoints {
            node: (0..n).map(|d| d / 2).collect(),
            points,
        },
    )
}

#[test]
fn eigenvalues_with_nested_dissection_match_the_analytic_spectrum() {
    let (a, b, s2) = (31, 23, 2.7);
    let (k, m, points) = two_field_laplacian(a, b, s2);
    let sin2 = |i: usize, n: usize| {
        let s = (i as f64 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0))).sin();
        4.0 * s * s
    };
    let mut exact = Vec::new();
    for s in [1.0, s2] {
        for j in 1..=b {
            for i in 1..=a {
                exact.push(s * (sin2(i, a) + sin2(j, b)));
            }
        }
    }
    exact.sort_by(f64::total_cmp);
    let want = 30;
    assert!(
        exact[want] - exact[want - 1] > 1e-3 * exact[want],
        "the reference spectrum has no gap after mode {want}"
    );
    let mut opts = EigenOptions::new(Want::First(want));
    opts.ordering = Ordering::NestedDissection(Arc::new(points));
    let nd = solve(k.as_ref(), m.as_ref(), &opts).unwrap();
    let amd = solve(
        k.as_ref(),
        m.as_ref(),
        &EigenOptions::new(Want::First(want)),
    )
    .unwrap();
    assert_eq!(nd.eigenvalues.len(), want);
    for (j, (&l, &e)) in nd.eigenvalues.iter().zip(&exact).enumerate() {
        // Converged Ritz values (residual ≤ 10⁻¹² |θ|): 10⁻¹⁰ relative.
        assert!((l - e).abs() < 1e-10 * e, "mode {j}: {l} vs exact {e}");
        let la = amd.eigenvalues[j];
        assert!((l - la).abs() < 1e-10 * e, "mode {j}: ND {l} vs AMD {la}");
    }
    let worst = nd.residuals.iter().copied().fold(0.0, f64::max);
    assert!(worst < 1e-8, "worst residual {worst:e}");
    eprintln!(
        "nnz(L): ND {}, AMD {}; multiply-adds ND {:.3e}, AMD {:.3e}",
        nd.stats.factor_nnz, amd.stats.factor_nnz, nd.stats.factor_flops, amd.stats.factor_flops
    );
}
