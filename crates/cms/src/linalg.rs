//! Dense linear-algebra helpers shared by the general (sparse) and the
//! harmonic reduction paths: symmetrisation of computed Grams, the largest
//! entry, Gram whitening and the dense generalised symmetric eigenproblem.

use faer::{Mat, MatRef, Par, Side};

/// `(A + Aᵀ) / 2`: a computed `XᵀAX` is symmetric only to round-off.
pub(crate) fn symmetrise(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

/// The largest `|a_ij|` (0 for an empty matrix).
pub(crate) fn max_abs(a: MatRef<'_, f64>) -> f64 {
    let mut m: f64 = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max(a[(i, j)].abs());
        }
    }
    m
}

/// `T = U Λ^{-1/2}` over the eigenpairs of a Gram matrix with `λ` above
/// `1e-10` of the largest (the other directions are dependent): `X T` is
/// orthonormal in the Gram's inner product.
pub(crate) fn whitening(gram: &Mat<f64>) -> Result<Mat<f64>, String> {
    let n = gram.nrows();
    let eig = gram
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| format!("eigen decomposition of the Gram matrix failed ({e:?})"))?;
    let vals: Vec<f64> = (0..n).map(|i| eig.S()[i]).collect();
    let vmax = vals.iter().copied().fold(0.0f64, f64::max);
    let keep: Vec<usize> = (0..n)
        .filter(|&i| vmax > 0.0 && vals[i] > 1e-10 * vmax)
        .collect();
    let u = eig.U();
    Ok(Mat::from_fn(n, keep.len(), |i, j| {
        u[(i, keep[j])] / vals[keep[j]].sqrt()
    }))
}

/// Dense `K x = λ M x` for symmetric K and SPD M: eigenvalues ascending,
/// `Xᵀ M X = I` (Cholesky `M = L Lᵀ`, symmetric eigen of `L⁻¹ K L⁻ᵀ`).
pub(crate) fn generalized_eigen(
    k: &Mat<f64>,
    m: &Mat<f64>,
) -> Result<(Vec<f64>, Mat<f64>), String> {
    let n = k.nrows();
    if n == 0 {
        return Ok((Vec::new(), Mat::zeros(0, 0)));
    }
    let llt = m
        .llt(Side::Lower)
        .map_err(|e| format!("mass matrix not positive definite: {e:?}"))?;
    let l = llt.L().to_owned();
    // A = L⁻¹ K L⁻ᵀ
    let mut x = k.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.as_ref(),
        x.as_mut(),
        Par::Seq,
    );
    let mut a = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.as_ref(),
        a.as_mut(),
        Par::Seq,
    );
    let a = symmetrise(&a);
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| format!("symmetric eigen solve failed: {e:?}"))?;
    let lam: Vec<f64> = (0..n).map(|i| evd.S().column_vector()[i]).collect();
    let mut v = evd.U().to_owned();
    // X = L⁻ᵀ U
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        l.transpose(),
        v.as_mut(),
        Par::Seq,
    );
    Ok((lam, v))
}
