//! The one finite-difference checker for analytic derivatives, used by the
//! tests of every joint kind: constraint Jacobian Φ_q against central
//! differences of Φ along each tangent direction, and Φ_t against central
//! differences in time.

use crate::dae::Dae;
use crate::error::Result;
use crate::sparse::Stamp;

/// Result of a derivative check.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FdReport {
    /// Largest |analytic − finite difference| over all entries.
    pub max_abs_error: f64,
    /// Largest |analytic| entry (scale of the check).
    pub max_entry: f64,
}

impl FdReport {
    /// `max_abs_error / max(max_entry, 1e-300)`.
    pub fn relative(&self) -> f64 {
        self.max_abs_error / self.max_entry.max(1e-300)
    }
}

/// Dense `Φ_q` (n_c × n_v, row-major) as the DAE stamps it.
pub fn stamped_constraint_jacobian<D: Dae>(dae: &D, t: f64, q: &[f64]) -> Result<Vec<f64>> {
    let s = dae.sizes();
    let n = s.n_v + s.n_c;
    let mut st = Stamp::new(n);
    st.set_block(s.n_v, 0, false);
    dae.constraint_jacobian(t, q, &mut st);
    st.finish_recording()?;
    st.begin_values();
    st.set_block(s.n_v, 0, false);
    dae.constraint_jacobian(t, q, &mut st);
    st.end_values()?;
    let d = st.to_dense();
    let mut out = vec![0.0; s.n_c * s.n_v];
    for i in 0..s.n_c {
        for j in 0..s.n_v {
            out[i * s.n_v + j] = d[(s.n_v + i, j)];
        }
    }
    Ok(out)
}

/// Checks `Φ_q` against `(Φ(q ⊕ h e_j) − Φ(q ⊕ −h e_j)) / 2h`.
pub fn check_constraint_jacobian<D: Dae>(dae: &D, t: f64, q: &[f64], h: f64) -> Result<FdReport> {
    let s = dae.sizes();
    let b = stamped_constraint_jacobian(dae, t, q)?;
    let mut dv = vec![0.0; s.n_v];
    let mut qp = q.to_vec();
    let (mut pp, mut pm) = (vec![0.0; s.n_c], vec![0.0; s.n_c]);
    let mut rep = FdReport {
        max_abs_error: 0.0,
        max_entry: 0.0,
    };
    for j in 0..s.n_v {
        dv[j] = h;
        dae.retract_into(q, &dv, &mut qp);
        dae.constraints_into(t, &qp, &mut pp);
        dv[j] = -h;
        dae.retract_into(q, &dv, &mut qp);
        dae.constraints_into(t, &qp, &mut pm);
        dv[j] = 0.0;
        for i in 0..s.n_c {
            let fd = (pp[i] - pm[i]) / (2.0 * h);
            let an = b[i * s.n_v + j];
            rep.max_abs_error = rep.max_abs_error.max((fd - an).abs());
            rep.max_entry = rep.max_entry.max(an.abs());
        }
    }
    Ok(rep)
}

/// Checks `Φ_t` against `(Φ(q, t + h) − Φ(q, t − h)) / 2h`.
pub fn check_constraint_rate<D: Dae>(dae: &D, t: f64, q: &[f64], h: f64) -> FdReport {
    let nc = dae.sizes().n_c;
    let (mut pp, mut pm, mut pt) = (vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]);
    dae.constraints_into(t + h, q, &mut pp);
    dae.constraints_into(t - h, q, &mut pm);
    dae.constraint_rate_into(t, q, &mut pt);
    let mut rep = FdReport {
        max_abs_error: 0.0,
        max_entry: 0.0,
    };
    for i in 0..nc {
        let fd = (pp[i] - pm[i]) / (2.0 * h);
        rep.max_abs_error = rep.max_abs_error.max((fd - pt[i]).abs());
        rep.max_entry = rep.max_entry.max(pt[i].abs());
    }
    rep
}
