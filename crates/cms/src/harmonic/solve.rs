//! Interior static solves in harmonics, and the residual inertia vectors
//! built on them.

use clonk_fem::cyclic::{Cyclic, CyclicStatic};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};

use super::{Fields, Metric};
use crate::linalg::{max_abs, symmetrise, whitening};

/// Interior static solves `K_II X = F` for loads given by their dual
/// transforms per harmonic (`harmonic_dim(h) × n`); harmonics whose load
/// is below `1e-14` of the largest are not solved (not excited).
pub(crate) fn solve_loads(
    cyc: &Cyclic,
    st: &CyclicStatic<'_>,
    nb: usize,
    loads: &[Mat<f64>],
) -> Result<Fields, clonk_fem::cyclic::CyclicStaticError> {
    let n = loads.first().map(|m| m.ncols()).unwrap_or(0);
    let peak = loads
        .iter()
        .map(|m| max_abs(m.as_ref()))
        .fold(0.0f64, f64::max);
    let mut parts: Vec<Vec<(usize, Vec<f64>)>> = vec![Vec::new(); n];
    for (h, f) in loads.iter().enumerate() {
        if max_abs(f.as_ref()) <= 1e-14 * peak || peak == 0.0 {
            continue;
        }
        let z = st.solve_coefficients(h, f.as_ref())?;
        for (j, part) in parts.iter_mut().enumerate() {
            part.push((h, z.col(j).iter().copied().collect()));
        }
    }
    Ok(Fields::from_parts(cyc, Mat::zeros(nb, n), parts))
}

/// The residual inertia vectors of [`crate::reduce`] in harmonic form:
/// `X = K_II⁻¹(M_II Φ_IC + M_IB)`, made `M_II`-orthogonal to the kept
/// normal modes (twice) and orthonormalised among themselves, directions
/// with a Gram eigenvalue below `1e-10` of the largest dropped — the same
/// steps as the sparse path.
pub(crate) fn residual_inertia_vectors(
    cyc: &Cyclic,
    st: &CyclicStatic<'_>,
    m_red: &Metric<'_>,
    constraint: &Fields,
    normal: &Fields,
) -> Result<Fields, String> {
    let nb = constraint.q.nrows();
    // M_r Ψ_C restricted to the interior = M_II Φ_IC + M_IB.
    let loads = m_red.apply(constraint, 0);
    let mut x = solve_loads(cyc, st, nb, &loads).map_err(|e| e.to_string())?;
    let gram_llt = if normal.ncols() > 0 {
        Some(
            symmetrise(&m_red.form(normal, 0, normal, 0))
                .llt(Side::Lower)
                .map_err(|e| {
                    format!("the Gram matrix of the fixed-interface modes is not positive definite ({e:?})")
                })?,
        )
    } else {
        None
    };
    let project_out = |x: &Fields| -> Fields {
        if normal.ncols() == 0 {
            return x.clone();
        }
        let c = m_red.form(normal, 0, x, 0);
        let coef = match &gram_llt {
            Some(l) => l.solve(&c),
            None => c,
        };
        // [Φ_IN X] · [−coef; I]
        let (nn, nx) = (normal.ncols(), x.ncols());
        let comb = Mat::from_fn(nn + nx, nx, |i, j| {
            if i < nn {
                -coef[(i, j)]
            } else if i - nn == j {
                1.0
            } else {
                0.0
            }
        });
        normal.hcat(x).combine_exact(cyc, comb.as_ref())
    };
    x = project_out(&x);
    x = project_out(&x);
    let gram = symmetrise(&m_red.form(&x, 0, &x, 0));
    let t = whitening(&gram).map_err(|e| format!("residual vectors: {e}"))?;
    let out = x.combine_exact(cyc, t.as_ref());
    Ok(project_out(&out))
}
