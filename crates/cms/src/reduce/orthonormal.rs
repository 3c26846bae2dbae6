//! Orthonormalisation (seed 001 eq. 7–8): the six rigid-body motions are
//! exact in Craig–Bampton coordinates (`q_C` = rigid motion of the
//! masters, `q_N = 0`, because `K_II Φ_IC = −K_IB` and K annihilates rigid
//! motion), so they are split off exactly and the reduced eigenproblem is
//! solved on their `M̂`-orthogonal complement.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use nalgebra::Vector3;

use super::ErrorContext;
use crate::error::CmsError;
use crate::linalg::{generalized_eigen, max_abs, symmetrise};
use crate::nodal::write_rigid_motions;

/// The elastic modes in Craig–Bampton coordinates and their checks.
pub(super) struct ElasticModes {
    /// ω² of each mode (rad²/s²), ascending.
    pub omega2: Vec<f64>,
    /// `N` (eq. 8), `r × ne`: `Nᵀ M̂ N = I`, `Nᵀ K̂ N = diag ω²`.
    pub modes: Mat<f64>,
    /// The six rigid-body motions about the frame origin, `r × 6`.
    pub rigid: Mat<f64>,
    /// max |K̂ R| over max |K̂| in the split coordinates (round-off only).
    pub rigid_residual: f64,
    /// max |Nᵀ M̂ N − I|.
    pub orthonormality_mass: f64,
    /// max |Nᵀ K̂ N − diag ω²| / max ω².
    pub orthonormality_stiffness: f64,
}

/// The elastic modes of `M̂`, `K̂` with the rigid-body motions of the
/// interface masters at `positions` deflated exactly.
pub(super) fn orthonormalise(
    m_hat: &Mat<f64>,
    k_hat: &Mat<f64>,
    positions: &[Vector3<f64>],
    err: &ErrorContext<'_>,
) -> Result<ElasticModes, CmsError> {
    let r = m_hat.nrows();
    let rigid = rigid_body_vectors(positions, r);
    let g = rigid_split(&rigid);
    let mt = symmetrise(&(g.transpose() * m_hat * &g));
    let kt = symmetrise(&(g.transpose() * k_hat * &g));
    let rigid_residual = rigid_residual(&kt);
    let (omega2, x_split) = deflated_eigen(&mt, &kt, err)?;
    let mut modes = &g * &x_split;
    normalise_signs(&mut modes);
    let (orthonormality_mass, orthonormality_stiffness) =
        orthonormality(&modes, m_hat, k_hat, &omega2);
    if let Some(&l0) = omega2.first() {
        if l0 <= 0.0 {
            return Err(err.numerical(
                "orthonormalisation",
                format!(
                    "the lowest elastic eigenvalue is {l0:e} rad²/s²: the component has a mechanism beyond the six rigid-body modes"
                ),
            ));
        }
    }
    Ok(ElasticModes {
        omega2,
        modes,
        rigid,
        rigid_residual,
        orthonormality_mass,
        orthonormality_stiffness,
    })
}

/// The six rigid-body motions in Craig–Bampton coordinates (`r` of
/// them): each master's six DOFs move rigidly, the modal coordinates stay
/// zero.
fn rigid_body_vectors(positions: &[Vector3<f64>], r: usize) -> Mat<f64> {
    let mut rigid = Mat::<f64>::zeros(r, 6);
    for (ii, p) in positions.iter().enumerate() {
        write_rigid_motions(&mut rigid, 6 * ii, p);
    }
    rigid
}

/// `G = [R | E]`, E the unit vectors of all boundary DOFs but the first
/// interface's, and of all modal coordinates: `q = G p` with
/// `p = (α rigid, β relative boundary, q_N)`.
fn rigid_split(rigid: &Mat<f64>) -> Mat<f64> {
    let r = rigid.nrows();
    let mut g = Mat::<f64>::zeros(r, r);
    for i in 0..r {
        for j in 0..6 {
            g[(i, j)] = rigid[(i, j)];
        }
    }
    for j in 6..r {
        g[(j, j)] = 1.0;
    }
    g
}

/// max |K̃_i,rigid| / max |K̃| of `K̃ = Gᵀ K̂ G` (0 for a zero K̃).
fn rigid_residual(kt: &Mat<f64>) -> f64 {
    let kmax = max_abs(kt.as_ref());
    let mut rres: f64 = 0.0;
    for i in 0..kt.nrows() {
        for j in 0..6 {
            rres = rres.max(kt[(i, j)].abs());
        }
    }
    if kmax > 0.0 {
        rres / kmax
    } else {
        0.0
    }
}

/// Eq. 7 on the rigid-deflated coordinates: `K_ee x = λ (M_ee − M_er
/// M_rr⁻¹ M_re) x`; returns λ and `[−M_rr⁻¹ M_re X; X]` (eq. 8 before G).
fn deflated_eigen(
    mt: &Mat<f64>,
    kt: &Mat<f64>,
    err: &ErrorContext<'_>,
) -> Result<(Vec<f64>, Mat<f64>), CmsError> {
    let r = mt.nrows();
    let ne = r - 6;
    let m_rr = Mat::from_fn(6, 6, |i, j| mt[(i, j)]);
    let m_re = Mat::from_fn(6, ne, |i, j| mt[(i, 6 + j)]);
    let m_ee = Mat::from_fn(ne, ne, |i, j| mt[(6 + i, 6 + j)]);
    let k_ee = Mat::from_fn(ne, ne, |i, j| kt[(6 + i, 6 + j)]);
    let rr_llt = m_rr.llt(Side::Lower).map_err(|e| {
        err.numerical(
            "rigid-body mass matrix",
            format!("not positive definite: {e:?}"),
        )
    })?;
    let w = rr_llt.solve(&m_re); // M_rr⁻¹ M_re
    let schur = symmetrise(&(&m_ee - m_re.transpose() * &w));
    let (lam, x) = generalized_eigen(&k_ee, &schur)
        .map_err(|reason| err.numerical("reduced eigenproblem (eq. 7)", reason))?;
    let mut p = Mat::<f64>::zeros(r, ne);
    let wx = &w * &x;
    for j in 0..ne {
        for i in 0..6 {
            p[(i, j)] = -wx[(i, j)];
        }
        for i in 0..ne {
            p[(6 + i, j)] = x[(i, j)];
        }
    }
    Ok((lam, p))
}

/// Sign convention: the largest entry of each column is positive.
fn normalise_signs(n: &mut Mat<f64>) {
    for j in 0..n.ncols() {
        let mut best = 0.0f64;
        for i in 0..n.nrows() {
            if n[(i, j)].abs() > best.abs() {
                best = n[(i, j)];
            }
        }
        if best < 0.0 {
            for i in 0..n.nrows() {
                n[(i, j)] = -n[(i, j)];
            }
        }
    }
}

/// (max |Nᵀ M̂ N − I|, max |Nᵀ K̂ N − diag λ| / max |λ|).
fn orthonormality(n: &Mat<f64>, m_hat: &Mat<f64>, k_hat: &Mat<f64>, lam: &[f64]) -> (f64, f64) {
    let ne = n.ncols();
    let check_m = n.transpose() * m_hat * n;
    let check_k = n.transpose() * k_hat * n;
    let lmax = lam.iter().copied().fold(0.0f64, |a, b| a.max(b.abs()));
    let mut om: f64 = 0.0;
    let mut ok: f64 = 0.0;
    for i in 0..ne {
        for j in 0..ne {
            let tm = if i == j { 1.0 } else { 0.0 };
            let tk = if i == j { lam[i] } else { 0.0 };
            om = om.max((check_m[(i, j)] - tm).abs());
            ok = ok.max((check_k[(i, j)] - tk).abs() / lmax.max(f64::MIN_POSITIVE));
        }
    }
    (om, ok)
}
