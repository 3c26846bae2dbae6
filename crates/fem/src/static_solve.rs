//! Sparse static solve `K_r u_r = f_r` by sparse Cholesky (faer).

use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::{Mat, Side};

use crate::error::FemError;

/// Solves `K u = f` for a symmetric positive definite K stored with both
/// triangles (only the lower one is read).
pub fn solve_spd(k: &SparseColMat<usize, f64>, f: &[f64]) -> Result<Vec<f64>, FemError> {
    let n = k.nrows();
    if k.ncols() != n || f.len() != n {
        return Err(FemError::Dimension {
            what: "static solve right-hand side",
            expected: n,
            found: f.len(),
        });
    }
    let llt = k
        .sp_cholesky(Side::Lower)
        .map_err(|e| FemError::NotPositiveDefinite {
            dofs: n,
            reason: format!("{e:?}"),
        })?;
    let rhs = Mat::from_fn(n, 1, |i, _| f[i]);
    let x = llt.solve(&rhs);
    let u: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
    if u.iter().any(|v| !v.is_finite()) {
        return Err(FemError::NotPositiveDefinite {
            dofs: n,
            reason: "non-finite solution".into(),
        });
    }
    Ok(u)
}
