//! Static solves `K x = f` through the harmonics (the Craig–Bampton
//! constraint modes and residual vectors).

use std::collections::HashMap;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::Llt;
use faer::{Mat, MatRef, Side};
use rayon::prelude::*;

use super::{Cyclic, Operator};

impl Cyclic {
    /// Factors of the harmonic blocks of K for static solves, `K x = f`.
    pub fn static_solver(&self) -> CyclicStatic<'_> {
        CyclicStatic {
            cyc: self,
            factors: std::sync::Mutex::new(HashMap::new()),
        }
    }
}

/// Errors of a cyclic static solve.
#[derive(Debug, thiserror::Error)]
#[error("harmonic {harmonic} of the stiffness is not positive definite ({reason}): the structure is not restrained")]
pub struct CyclicStaticError {
    pub harmonic: usize,
    pub reason: String,
}

/// Static solves `K x = f` through the harmonics; each harmonic that a
/// right-hand side excites is factorised once (Cholesky) when first needed.
pub struct CyclicStatic<'a> {
    cyc: &'a Cyclic,
    factors: std::sync::Mutex<HashMap<usize, std::sync::Arc<Llt<usize, f64>>>>,
}

impl CyclicStatic<'_> {
    /// The Cholesky factor of harmonic h of K (made once).
    fn factor(&self, h: usize) -> Result<std::sync::Arc<Llt<usize, f64>>, CyclicStaticError> {
        if let Some(f) = self.factors.lock().expect("factor cache").get(&h) {
            return Ok(f.clone());
        }
        let k = self.cyc.block(Operator::Stiffness, h);
        let f = std::sync::Arc::new(k.sp_cholesky(Side::Lower).map_err(|e| CyclicStaticError {
            harmonic: h,
            reason: format!("{e:?}"),
        })?);
        self.factors
            .lock()
            .expect("factor cache")
            .insert(h, f.clone());
        Ok(f)
    }

    /// Harmonic h of `K X = F` in coefficients: `ẑ = K_h⁻¹ f̌ / c_h` for
    /// the dual transforms `f̌` (columns of `rhs`) of the loads.
    pub fn solve_coefficients(
        &self,
        h: usize,
        rhs: MatRef<'_, f64>,
    ) -> Result<Mat<f64>, CyclicStaticError> {
        let f = self.factor(h)?;
        let mut x = f.solve(rhs);
        let w = 1.0 / self.cyc.harmonic_weight(h);
        for c in x.col_iter_mut() {
            for v in c.iter_mut() {
                *v *= w;
            }
        }
        Ok(x)
    }

    /// Solve `K X = F` for the columns of F (system DOF order): the dual
    /// transform of each column, [`Self::solve_coefficients`] in the
    /// harmonics it excites (above 1e-14 of its largest part), expansion.
    pub fn solve(&self, f: MatRef<'_, f64>) -> Result<Mat<f64>, CyclicStaticError> {
        let cyc = self.cyc;
        let nd = cyc.ndof();
        let cols: Vec<Result<Vec<f64>, CyclicStaticError>> = (0..f.ncols())
            .into_par_iter()
            .map(|j| {
                let col: Vec<f64> = f.col(j).iter().copied().collect();
                let spec = cyc.dual(&col);
                let peak = spec.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
                let mut out = vec![0.0; nd];
                for (h, v) in spec.iter().enumerate() {
                    let nrm = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    if nrm <= 1e-14 * peak || peak == 0.0 {
                        continue;
                    }
                    let rhs = Mat::from_fn(v.len(), 1, |i, _| v[i]);
                    let z = self.solve_coefficients(h, rhs.as_ref())?;
                    let z: Vec<f64> = z.col(0).iter().copied().collect();
                    cyc.expand_add(h, &z, &mut out);
                }
                Ok(out)
            })
            .collect();
        let cols: Vec<Vec<f64>> = cols.into_iter().collect::<Result<_, _>>()?;
        Ok(Mat::from_fn(nd, f.ncols(), |i, j| cols[j][i]))
    }
}
