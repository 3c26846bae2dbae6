//! Linearisation about an operating point: damped natural frequencies,
//! damping ratios and mode shapes (in the manner of ADAMS/Linear).
//!
//! `M`, `C_t = ∂r/∂v` and `K_t = ∂r/∂q` (tangent perturbation, multipliers
//! held at the operating point, so the geometric stiffness of loaded
//! joints is included) are formed densely — `M` as stamped, `C_t`, `K_t`
//! by central differences of the residual. Constraints are eliminated with
//! an orthonormal null-space basis `N` of Φ_q (SVD), and the reduced
//! quadratic eigenproblem `(s² M_r + s C_r + K_r) z = 0` is solved in
//! first-order form `A = [0 I; −M_r⁻¹K_r −M_r⁻¹C_r]` with faer's dense
//! eigen solver. Mode shapes are returned in velocity coordinates, `N z`.

use crate::dae::{Dae, DaePoint, MatrixFactors};
use crate::error::{MbdError, Result};
use crate::fdcheck::stamped_constraint_jacobian;
use crate::sparse::Stamp;
use faer::Mat;

/// One mode (an eigenvalue with Im s ≥ 0 and its shape).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Eigenvalue real part \[1/s\].
    pub re: f64,
    /// Eigenvalue imaginary part \[rad/s\] (damped circular frequency).
    pub im: f64,
    /// Undamped natural frequency |s| \[rad/s\].
    pub omega_n: f64,
    /// Damping ratio −Re s / |s|.
    pub zeta: f64,
    /// Shape in velocity coordinates (real, imaginary parts), normalised to
    /// unit largest modulus.
    pub shape: Vec<(f64, f64)>,
}

/// Result of [`linearize`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Linearization {
    /// Independent coordinates after constraint elimination.
    pub n_dof: usize,
    /// Modes sorted by natural frequency.
    pub modes: Vec<Mode>,
}

/// Linearises `dae` about `x` (normally a static equilibrium or a steady
/// state) and returns its modes.
pub fn linearize<D: Dae>(dae: &D, x: &DaePoint<'_>) -> Result<Linearization> {
    let s = dae.sizes();
    let nv = s.n_v;
    // Mass matrix as stamped.
    let mut st = Stamp::new(nv);
    let fm = MatrixFactors {
        mass: 1.0,
        damping: 0.0,
        stiffness: 0.0,
    };
    dae.tangent_matrix(x, fm, &mut st);
    st.finish_recording()?;
    st.begin_values();
    dae.tangent_matrix(x, fm, &mut st);
    st.end_values()?;
    let m = st.to_dense();
    // K_t, C_t by central differences.
    let mut k = Mat::<f64>::zeros(nv, nv);
    let mut c = Mat::<f64>::zeros(nv, nv);
    let (mut rp, mut rm) = (vec![0.0; nv], vec![0.0; nv]);
    let mut qp = x.q.to_vec();
    let mut vp = x.v.to_vec();
    let mut dv = vec![0.0; nv];
    for j in 0..nv {
        let h = 1e-6;
        for (sign, out) in [(1.0, &mut rp), (-1.0, &mut rm)] {
            dv[j] = sign * h;
            dae.retract_into(x.q, &dv, &mut qp);
            dae.residual_into(&DaePoint { q: &qp, ..*x }, out);
        }
        dv[j] = 0.0;
        for i in 0..nv {
            k[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
        }
        let hv = 1e-6 * (1.0 + x.v[j].abs());
        for (sign, out) in [(1.0, &mut rp), (-1.0, &mut rm)] {
            vp[j] = x.v[j] + sign * hv;
            dae.residual_into(&DaePoint { v: &vp, ..*x }, out);
        }
        vp[j] = x.v[j];
        for i in 0..nv {
            c[(i, j)] = (rp[i] - rm[i]) / (2.0 * hv);
        }
    }
    // Null space of Φ_q.
    let nmat = if s.n_c == 0 {
        Mat::<f64>::identity(nv, nv)
    } else {
        let bd = stamped_constraint_jacobian(dae, x.t, x.q)?;
        let b = Mat::from_fn(s.n_c, nv, |i, j| bd[i * nv + j]);
        let svd = b.svd().map_err(|_| MbdError::Decomposition {
            what: "SVD of Φ_q"
        })?;
        let sv = svd.S().column_vector();
        let smax = (0..sv.nrows()).map(|i| sv[i]).fold(0.0f64, f64::max);
        let rank = (0..sv.nrows()).filter(|&i| sv[i] > 1e-9 * smax).count();
        let v = svd.V();
        Mat::from_fn(nv, nv - rank, |i, j| v[(i, rank + j)])
    };
    let nd = nmat.ncols();
    let mr = nmat.transpose() * &m * &nmat;
    let kr = nmat.transpose() * &k * &nmat;
    let cr = nmat.transpose() * &c * &nmat;
    let lu = mr.partial_piv_lu();
    use faer::linalg::solvers::Solve;
    let mk = lu.solve(&kr);
    let mc = lu.solve(&cr);
    let mut a = Mat::<f64>::zeros(2 * nd, 2 * nd);
    for i in 0..nd {
        a[(i, nd + i)] = 1.0;
        for j in 0..nd {
            a[(nd + i, j)] = -mk[(i, j)];
            a[(nd + i, nd + j)] = -mc[(i, j)];
        }
    }
    let eig = a
        .eigen()
        .map_err(|_| MbdError::Decomposition { what: "eigen" })?;
    let ev = eig.S().column_vector();
    let u = eig.U();
    let mut modes = Vec::new();
    for p in 0..2 * nd {
        let sp = ev[p];
        if sp.im < 0.0 {
            continue;
        }
        let omega_n = (sp.re * sp.re + sp.im * sp.im).sqrt();
        let mut shape: Vec<(f64, f64)> = (0..nv)
            .map(|i| {
                let (mut re, mut im) = (0.0, 0.0);
                for j in 0..nd {
                    re += nmat[(i, j)] * u[(j, p)].re;
                    im += nmat[(i, j)] * u[(j, p)].im;
                }
                (re, im)
            })
            .collect();
        let amax = shape
            .iter()
            .map(|(a, b)| (a * a + b * b).sqrt())
            .fold(0.0f64, f64::max);
        if amax > 0.0 {
            shape.iter_mut().for_each(|(a, b)| {
                *a /= amax;
                *b /= amax;
            });
        }
        modes.push(Mode {
            re: sp.re,
            im: sp.im,
            omega_n,
            zeta: if omega_n > 0.0 { -sp.re / omega_n } else { 0.0 },
            shape,
        });
    }
    modes.sort_by(|a, b| a.omega_n.total_cmp(&b.omega_n));
    Ok(Linearization { n_dof: nd, modes })
}
