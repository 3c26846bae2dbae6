//! The 6 × 6 block product of a symmetric sparse matrix against the
//! definition of the matrix product, (A X)ᵢⱼ = Σₖ Aᵢₖ Xₖⱼ, evaluated entry
//! by entry from the CSC storage (`csc_matvec_into`, one column at a time).

use clonk_fem::eigen::{csc_matvec_into, sym_mul_into, SymBlock6};
use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;

fn lcg(s: &mut u64) -> f64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

#[test]
fn block_product_equals_the_definition() {
    // 20 nodes of 6 DOFs, each coupled to its ring neighbours (a band
    // with wrap-around, like a tube ring) and some entries left out of the
    // blocks; both triangles stored.
    let n = 120;
    let mut s = 7u64;
    let mut trip = Vec::new();
    for p in 0..20 {
        for q in [p, (p + 1) % 20, (p + 7) % 20] {
            for r in 0..6 {
                for c in 0..6 {
                    if (r + c) % 5 == 4 && p != q {
                        continue;
                    }
                    let (i, j) = (6 * p + r, 6 * q + c);
                    if p == q && j < i {
                        continue;
                    }
                    let v = lcg(&mut s);
                    trip.push(Triplet::new(i, j, v));
                    if i != j {
                        trip.push(Triplet::new(j, i, v));
                    }
                }
            }
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).unwrap();
    // 8 columns and 3 more exercise the vector groups and the remainder.
    for b in [8usize, 11, 27] {
        let x = Mat::<f64>::from_fn(n, b, |_, _| lcg(&mut s));
        let mut y = Mat::<f64>::zeros(n, b);
        SymBlock6::from_csc(a.as_ref())
            .unwrap()
            .mul_into(x.as_ref(), y.as_mut());
        let mut y2 = Mat::<f64>::zeros(n, b);
        sym_mul_into(a.as_ref(), x.as_ref(), y2.as_mut());
        let mut col = vec![0.0; n];
        for c in 0..b {
            let xc: Vec<f64> = x.col(c).iter().copied().collect();
            csc_matvec_into(a.as_ref(), &xc, &mut col);
            for i in 0..n {
                assert!((y[(i, c)] - col[i]).abs() < 1e-13, "b {b}, ({i}, {c})");
                assert_eq!(y[(i, c)], y2[(i, c)]);
            }
        }
    }
    // A dimension that is not a multiple of 6 has no block form.
    let odd = SparseColMat::<usize, f64>::try_new_from_triplets(7, 7, &[Triplet::new(0, 0, 1.0)])
        .unwrap();
    assert!(SymBlock6::from_csc(odd.as_ref()).is_none());
}
