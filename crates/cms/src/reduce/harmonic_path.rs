//! The Craig–Bampton basis on a rotationally periodic interior, through
//! its harmonics: every vector is a field (boundary values, interior
//! harmonic coefficients; see [`crate::harmonic`]).

use std::time::Instant;

use clonk_fem::cyclic::{Cyclic, CyclicStatic, Operator};
use clonk_fem::eigen::{self, EigenOptions};
use faer::Mat;

use super::plan::ModePlan;
use super::system::Blocks;
use super::{Basis, BasisTimes, ErrorContext, ProjectedBasis};
use crate::error::CmsError;
use crate::harmonic::{self, Fields, Metric};
use crate::linalg::symmetrise;

/// Ψ (eq. 5) as fields, with `M̂`, `K̂` (eq. 6) harmonic by harmonic.
pub(super) fn basis<'a>(
    cyc: &'a Cyclic,
    k: &Blocks,
    m: &Blocks,
    plan: &ModePlan,
    err: &ErrorContext<'_>,
) -> Result<ProjectedBasis<'a>, CmsError> {
    let nb = k.bb.nrows();
    let t0 = Instant::now();
    let st = cyc.static_solver();
    let k_blocks = harmonic::harmonic_blocks(cyc, Operator::Stiffness);
    let m_blocks = harmonic::harmonic_blocks(cyc, Operator::Mass);
    let k_dual = harmonic::dual_blocks(cyc, k.ib.as_ref());
    let m_dual = harmonic::dual_blocks(cyc, m.ib.as_ref());
    let k_red = Metric::new(
        cyc,
        &k_blocks,
        vec![k_dual.clone()],
        vec![vec![k.bb.clone()]],
    );
    let m_red = Metric::new(cyc, &m_blocks, vec![m_dual], vec![vec![m.bb.clone()]]);
    let constraint = constraint_modes(cyc, &st, nb, &k_dual, err)?;
    let t_cm = t0.elapsed();

    let t0 = Instant::now();
    let FixedInterfaceModes {
        eigenvalues: fixed_interface_eigenvalues,
        fields: normal,
        stats: eigen_stats,
    } = fixed_interface_modes(cyc, nb, plan, err)?;
    let t_eig = t0.elapsed();

    let t0 = Instant::now();
    let resid = if plan.residual_vectors {
        let x = harmonic::residual_inertia_vectors(cyc, &st, &m_red, &constraint, &normal)
            .map_err(|e| err.restraint(e.to_string()))?;
        plan.check_residual_count(x.ncols(), nb, err)?;
        x
    } else {
        Fields::from_parts(cyc, Mat::zeros(nb, 0), Vec::new())
    };
    let residual_vectors = resid.ncols();
    let t_cm = t_cm + t0.elapsed();

    let t0 = Instant::now();
    let psi = constraint.hcat(&normal).hcat(&resid);
    let m_hat = symmetrise(&m_red.form(&psi, 0, &psi, 0));
    let k_hat = symmetrise(&k_red.form(&psi, 0, &psi, 0));
    let t_proj = t0.elapsed();
    drop((m_red, k_red));
    Ok(ProjectedBasis {
        basis: Basis::Harmonic {
            cyclic: cyc,
            psi,
            m_blocks,
        },
        m_hat,
        k_hat,
        fixed_interface_eigenvalues,
        eigen_stats,
        residual_vectors,
        times: BasisTimes {
            constraint_modes: t_cm,
            eigen: t_eig,
            projection: t_proj,
        },
    })
}

/// Constraint modes `Φ_IC = −K_II⁻¹ K_IB` with boundary values I, from the
/// dual transforms of `K_IB`.
fn constraint_modes(
    cyc: &Cyclic,
    st: &CyclicStatic<'_>,
    nb: usize,
    k_dual: &[Mat<f64>],
    err: &ErrorContext<'_>,
) -> Result<Fields, CmsError> {
    let neg: Vec<Mat<f64>> = k_dual.iter().map(|d| -d).collect();
    let mut constraint =
        harmonic::solve_loads(cyc, st, nb, &neg).map_err(|e| err.restraint(e.to_string()))?;
    constraint.q = Mat::identity(nb, nb);
    Ok(constraint)
}

/// The kept fixed-interface modes.
struct FixedInterfaceModes {
    /// λ = ω², ascending.
    eigenvalues: Vec<f64>,
    /// The modes as fields (zero boundary values), one harmonic each.
    fields: Fields,
    /// Eigen solver work.
    stats: eigen::EigenStats,
}

/// The fixed-interface modes harmonic by harmonic (each lives in one),
/// truncated to the plan's count.
fn fixed_interface_modes(
    cyc: &Cyclic,
    nb: usize,
    plan: &ModePlan,
    err: &ErrorContext<'_>,
) -> Result<FixedInterfaceModes, CmsError> {
    let (mut lam, coeffs, harm, stats) = if plan.no_fixed_interface_modes() {
        (
            Vec::new(),
            Vec::new(),
            Vec::new(),
            eigen::EigenStats::default(),
        )
    } else {
        let cm = cyc
            .solve_harmonics(&EigenOptions::new(plan.want))
            .map_err(|source| err.eigen(source))?;
        (
            cm.modes.eigenvalues,
            cm.coefficients,
            cm.harmonic,
            cm.modes.stats,
        )
    };
    let mut parts: Vec<Vec<(usize, Vec<f64>)>> = coeffs
        .into_iter()
        .zip(harm)
        .map(|(z, h)| vec![(h, z)])
        .collect();
    if let Some(n) = plan.fixed_count {
        lam.truncate(n);
        parts.truncate(n);
    }
    plan.check_fixed_count(lam.len(), err)?;
    let fields = Fields::from_parts(cyc, Mat::zeros(nb, lam.len()), parts);
    Ok(FixedInterfaceModes {
        eigenvalues: lam,
        fields,
        stats,
    })
}
