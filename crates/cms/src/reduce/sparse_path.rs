//! The Craig–Bampton basis on the general path: sparse Cholesky of
//! `K_II`, the fixed-interface eigen solve of clonk_fem, residual inertia
//! vectors, and Ψ as a dense matrix of reduced-DOF rows.

use std::time::Instant;

use clonk_fem::eigen::{self, sym_mul_into, EigenOptions, SymProduct, Want};
use clonk_fem::ordering::DofPoints;
use clonk_fem::{Mesh, Reduction};
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::{Mat, Side};

use super::plan::ModePlan;
use super::system::{Blocks, DofPartition, TiedSystem};
use super::{Basis, BasisTimes, ErrorContext, ProjectedBasis};
use crate::error::CmsError;
use crate::linalg::{symmetrise, whitening};

/// `X = K_II⁻¹ F` by the sparse Cholesky.
type InteriorSolve<'a> = dyn Fn(&Mat<f64>) -> Result<Mat<f64>, CmsError> + 'a;

/// Ψ (eq. 5) with `M̂`, `K̂` (eq. 6) on the general path.
pub(super) fn basis<'a>(
    tied: &TiedSystem,
    dofs: &DofPartition,
    k: &Blocks,
    m: &Blocks,
    mesh: &Mesh,
    plan: &ModePlan,
    err: &ErrorContext<'_>,
) -> Result<ProjectedBasis<'a>, CmsError> {
    let nb = dofs.nb();
    let ni = dofs.ni();
    // Constraint modes: one sparse Cholesky of K_II, nb solves.
    let t0 = Instant::now();
    let interior =
        k.ii.sp_cholesky(Side::Lower)
            .map_err(|e| err.restraint(format!("{e:?}")))?;
    let solve_ii = |f: &Mat<f64>| -> Result<Mat<f64>, CmsError> { Ok(interior.solve(f)) };
    let mut phi_ic = solve_ii(&k.ib)?;
    for v in phi_ic.col_iter_mut() {
        for x in v.iter_mut() {
            *x = -*x;
        }
    }
    let t_cm = t0.elapsed();

    let t0 = Instant::now();
    let modes = if plan.no_fixed_interface_modes() {
        eigen::Modes {
            eigenvalues: Vec::new(),
            vectors: Mat::zeros(ni, 0),
            residuals: Vec::new(),
            stats: Default::default(),
        }
    } else {
        fixed_interface_modes(&k.ii, &m.ii, plan, &tied.red, &dofs.interior, mesh, err)?
    };
    let t_eig = t0.elapsed();

    // Residual inertia vectors (interior columns after the normal modes).
    let t0 = Instant::now();
    let resid = if plan.residual_vectors {
        let x = residual_inertia_vectors(&solve_ii, &m.ii, &m.ib, &phi_ic, &modes.vectors)?;
        plan.check_residual_count(x.ncols(), nb, err)?;
        x
    } else {
        Mat::zeros(ni, 0)
    };
    let t_cm = t_cm + t0.elapsed();

    let t0 = Instant::now();
    let psi = dense_basis(dofs, tied.red.nreduced(), &phi_ic, &modes.vectors, &resid);
    let mut y = Mat::<f64>::zeros(psi.nrows(), psi.ncols());
    sym_mul_into(tied.mr.as_ref(), psi.as_ref(), y.as_mut());
    let m_hat = symmetrise(&(psi.transpose() * &y));
    sym_mul_into(tied.kr.as_ref(), psi.as_ref(), y.as_mut());
    let k_hat = symmetrise(&(psi.transpose() * &y));
    drop(y);
    let t_proj = t0.elapsed();
    Ok(ProjectedBasis {
        basis: Basis::Dense(psi),
        m_hat,
        k_hat,
        fixed_interface_eigenvalues: modes.eigenvalues,
        eigen_stats: modes.stats,
        residual_vectors: resid.ncols(),
        times: BasisTimes {
            constraint_modes: t_cm,
            eigen: t_eig,
            projection: t_proj,
        },
    })
}

/// The fixed-interface normal modes `K_II φ = λ M_II φ`, truncated to the
/// plan's count.
///
/// The fem solver refuses a shift that lands on an eigenvalue (which the
/// exactly degenerate pairs of an axisymmetric tube make likely): a
/// different basis size and block size move the shifts. "The first n" is
/// ill-posed when modes n and n + 1 are a degenerate pair (no shift
/// separates them): then one more is asked for and the first n kept (one
/// member of the pair).
fn fixed_interface_modes(
    k_ii: &SparseColMat<usize, f64>,
    m_ii: &SparseColMat<usize, f64>,
    plan: &ModePlan,
    red: &Reduction,
    interior: &[usize],
    mesh: &Mesh,
    err: &ErrorContext<'_>,
) -> Result<eigen::Modes, CmsError> {
    let mut eo = EigenOptions::new(plan.want);
    // Nested dissection on the interior DOFs' nodes: less fill than AMD on
    // the wrapped 2-D shell meshes.
    eo.ordering = eigen::Ordering::NestedDissection(std::sync::Arc::new(
        DofPoints::of_reduction(red, &mesh.nodes).subset(interior),
    ));
    let mut attempt = 0;
    let mut modes = loop {
        match eigen::solve(k_ii.as_ref(), m_ii.as_ref(), &eo) {
            Ok(m) => break m,
            Err(eigen::EigenError::Factorization { .. }) if attempt < 4 => {
                attempt += 1;
                eo.max_basis = eo.max_basis * 7 / 8 + attempt;
                eo.block_size = [3, 2, 4, 5, 2][attempt];
                eo.initial_shift = None;
            }
            Err(eigen::EigenError::MissedModes { .. }) if attempt < 3 => {
                attempt += 1;
                if let Want::First(n) = eo.want {
                    eo.want = Want::First(n + 1);
                }
            }
            Err(source) => return Err(err.eigen(source)),
        }
    };
    if let Some(n) = plan.fixed_count {
        if modes.eigenvalues.len() > n {
            modes.eigenvalues.truncate(n);
            modes.residuals.truncate(n);
            modes.vectors = modes.vectors.subcols(0, n).to_owned();
        }
    }
    plan.check_fixed_count(modes.eigenvalues.len(), err)?;
    Ok(modes)
}

/// Ψ (eq. 5) in reduced-DOF rows: the identity on the boundary rows, the
/// constraint modes, fixed-interface modes and residual vectors on the
/// interior rows.
fn dense_basis(
    dofs: &DofPartition,
    nr: usize,
    phi_ic: &Mat<f64>,
    phi_in: &Mat<f64>,
    resid: &Mat<f64>,
) -> Mat<f64> {
    let nb = dofs.nb();
    let nfix = phi_in.ncols();
    let naug = resid.ncols();
    let mut psi = Mat::<f64>::zeros(nr, nb + nfix + naug);
    for (bi, &row) in dofs.boundary.iter().enumerate() {
        psi[(row, bi)] = 1.0;
    }
    for (li, &row) in dofs.interior.iter().enumerate() {
        for c in 0..nb {
            psi[(row, c)] = phi_ic[(li, c)];
        }
        for j in 0..nfix {
            psi[(row, nb + j)] = phi_in[(li, j)];
        }
        for j in 0..naug {
            psi[(row, nb + nfix + j)] = resid[(li, j)];
        }
    }
    psi
}

/// The residual inertia vectors of a Craig–Bampton basis.
///
/// A boundary acceleration `ü_B` loads the interior through the inertia of
/// the constraint modes, `f_I = −(M_II Φ_IC + M_IB) ü_B`; the kept normal
/// modes carry only its projection on them, so the quasi-static remainder
/// is missing from the basis. That remainder is what the modes moving the
/// interfaces (torsion, axial, n = 1 bending of a tube on two rings) lack:
/// their frequencies converge slowly with the number of fixed-interface
/// modes, because each such family has few modes below the cut-off. The
/// vectors `X = K_II⁻¹ (M_II Φ_IC + M_IB)`, made `M_II`-orthogonal to the
/// kept normal modes `Φ_IN` (twice, for round-off) and orthonormalised
/// among themselves (directions with a Gram eigenvalue below `1e-10` of
/// the largest are dropped), span the first-order static correction of
/// that load: the reduced eigenvalues of those modes then converge with
/// the square of the cut-off ratio instead of its first power (the
/// mode-acceleration argument). The factorisation of `K_II` is the one
/// of the constraint modes, so the vectors cost `nb` solves.
fn residual_inertia_vectors(
    solve_ii: &InteriorSolve<'_>,
    m_ii: &SparseColMat<usize, f64>,
    m_ib: &Mat<f64>,
    phi_ic: &Mat<f64>,
    phi_in: &Mat<f64>,
) -> Result<Mat<f64>, CmsError> {
    let (ni, nb) = (phi_ic.nrows(), phi_ic.ncols());
    let m_ii_mul = SymProduct::new(m_ii.as_ref());
    // M_II Φ_IC + M_IB (M_II symmetric, both triangles stored).
    let mut load = Mat::<f64>::zeros(ni, nb);
    m_ii_mul.mul_into(phi_ic.as_ref(), load.as_mut());
    load += m_ib;
    let mut x = solve_ii(&load)?;
    let mut mx = Mat::<f64>::zeros(ni, nb);
    // M_II Φ_IN and the factor of the normal modes' Gram (≈ I; solved
    // exactly for safety), formed once for the three projections below.
    let mut mphi = Mat::<f64>::zeros(ni, phi_in.ncols());
    m_ii_mul.mul_into(phi_in.as_ref(), mphi.as_mut());
    let gram_llt = symmetrise(&(phi_in.transpose() * &mphi))
        .llt(Side::Lower)
        .ok();
    let project_out = |x: &mut Mat<f64>| {
        if phi_in.ncols() == 0 {
            return;
        }
        let c = mphi.transpose() * &*x;
        let coef = match &gram_llt {
            Some(l) => l.solve(&c),
            None => c,
        };
        *x = &*x - phi_in * &coef;
    };
    project_out(&mut x);
    project_out(&mut x);
    m_ii_mul.mul_into(x.as_ref(), mx.as_mut());
    let gram = symmetrise(&(x.transpose() * &mx));
    let Ok(t) = whitening(&gram) else {
        return Ok(Mat::zeros(ni, 0));
    };
    let mut out = &x * &t;
    project_out(&mut out);
    Ok(out)
}
