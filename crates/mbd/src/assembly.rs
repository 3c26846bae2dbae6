//! Initial conditions: assembly of a consistent configuration, velocity
//! projection, static equilibrium, and the rank check of Φ_q.
//!
//! These run once per load case on dense matrices (faer): the SVD gives
//! least-norm corrections that stay well defined with redundant equations;
//! column-pivoted QR of Φ_qᵀ picks an independent set of equations and
//! names the rest.

use crate::dae::{Dae, DaePoint};
use crate::error::{MbdError, Result};
use crate::fdcheck::stamped_constraint_jacobian;
use crate::system::{ConstraintId, System};
use faer::Mat;

fn dense(rows: usize, cols: usize, data: &[f64]) -> Mat<f64> {
    Mat::from_fn(rows, cols, |i, j| data[i * cols + j])
}

/// `x = A⁺ b` by SVD, singular values below `rel_cut · σ_max` treated as 0.
pub fn pinv_solve(a: &Mat<f64>, b: &[f64], rel_cut: f64) -> Result<Vec<f64>> {
    let svd = a
        .thin_svd()
        .map_err(|_| MbdError::Decomposition { what: "SVD" })?;
    Ok(pinv_apply(svd.U(), svd.S().column_vector(), svd.V(), b, rel_cut).0)
}

/// `V Σ⁺ Uᵀ b` of an SVD, singular values below `rel_cut · σ_max` treated
/// as 0 (sorted descending, as faer returns them); also the rank.
fn pinv_apply(
    u: faer::MatRef<'_, f64>,
    s: faer::ColRef<'_, f64>,
    v: faer::MatRef<'_, f64>,
    b: &[f64],
    rel_cut: f64,
) -> (Vec<f64>, usize) {
    let smax = (0..s.nrows()).map(|k| s[k]).fold(0.0f64, f64::max);
    let mut x = vec![0.0; v.nrows()];
    let mut rank = 0;
    for k in 0..s.nrows() {
        if s[k] <= rel_cut * smax || s[k] == 0.0 {
            continue;
        }
        rank += 1;
        let c = (0..u.nrows()).map(|i| u[(i, k)] * b[i]).sum::<f64>() / s[k];
        for (j, xj) in x.iter_mut().enumerate() {
            *xj += v[(j, k)] * c;
        }
    }
    (x, rank)
}

/// The mass matrix at `(t, q)` from the residual, which is affine in v̇:
/// column j is `r(v̇ = e_j) − r(v̇ = 0)` at v = 0, λ = 0 (exact; n_v + 1
/// residual evaluations, for initial conditions and checks).
pub fn mass_matrix<D: Dae>(dae: &D, t: f64, q: &[f64]) -> Mat<f64> {
    let s = dae.sizes();
    let (zv, zc) = (vec![0.0; s.n_v], vec![0.0; s.n_c]);
    let eval = |vd: &[f64], out: &mut [f64]| {
        let x = DaePoint {
            t,
            q,
            v: &zv,
            vdot: vd,
            lambda: &zc,
        };
        dae.residual_into(&x, out);
    };
    let (mut r0, mut r) = (vec![0.0; s.n_v], vec![0.0; s.n_v]);
    eval(&zv, &mut r0);
    let mut e = zv.clone();
    let mut m = Mat::<f64>::zeros(s.n_v, s.n_v);
    for j in 0..s.n_v {
        e[j] = 1.0;
        eval(&e, &mut r);
        e[j] = 0.0;
        for i in 0..s.n_v {
            m[(i, j)] = r[i] - r0[i];
        }
    }
    m
}

/// Newton on Φ(q, t) = 0 with least-norm corrections
/// `δq = −Φ_q⁺ Φ`: moves an approximate configuration onto the constraint
/// manifold by the smallest change. Returns the iterations used.
pub fn assemble_positions<D: Dae>(
    dae: &D,
    t: f64,
    q: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Result<usize> {
    let s = dae.sizes();
    let mut phi = vec![0.0; s.n_c];
    let mut qn = q.to_vec();
    for it in 0..max_iter {
        dae.constraints_into(t, q, &mut phi);
        let res = phi.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if res <= tol {
            return Ok(it);
        }
        let b = dense(s.n_c, s.n_v, &stamped_constraint_jacobian(dae, t, q)?);
        let mut dq = pinv_solve(&b, &phi, 1e-10)?;
        dq.iter_mut().for_each(|x| *x = -*x);
        dae.retract_into(q, &dq, &mut qn);
        q.copy_from_slice(&qn);
    }
    dae.constraints_into(t, q, &mut phi);
    let res = phi.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if res <= tol {
        return Ok(max_iter);
    }
    Err(MbdError::AssemblyFailed {
        what: "position assembly",
        iteration: max_iter,
        residual: res,
    })
}

/// Projects `v` onto the velocity constraint `Φ_q v + Φ_t = 0` by the
/// least-norm change.
pub fn project_velocities<D: Dae>(dae: &D, t: f64, q: &[f64], v: &mut [f64]) -> Result<()> {
    let s = dae.sizes();
    let bd = stamped_constraint_jacobian(dae, t, q)?;
    let mut c = vec![0.0; s.n_c];
    dae.constraint_rate_into(t, q, &mut c);
    for (i, ci) in c.iter_mut().enumerate() {
        for j in 0..s.n_v {
            *ci += bd[i * s.n_v + j] * v[j];
        }
    }
    let b = dense(s.n_c, s.n_v, &bd);
    let dv = pinv_solve(&b, &c, 1e-10)?;
    for (vj, d) in v.iter_mut().zip(dv) {
        *vj -= d;
    }
    Ok(())
}

/// Velocities of steady motion at `(t, q)`: the `v` that satisfies the
/// velocity constraints `Φ_q v + Φ_t = 0` together with the extra linear
/// rows `A v = b` (prescribed joint speeds, gear mesh rates; least squares
/// where the rows conflict) and, among all such `v`, minimises
/// first `½ vᵀ K v`, then `½ vᵀ M v`. `K` is the symmetric part of the force elements'
/// tangent stiffness (central differences of the residual in q at v = 0),
/// `M` the mass matrix (differences in v̇, exact). So every elastic element
/// that the rows leave free to follow is given zero deformation rate — a
/// shaft behind a stiff bushing spins with the shaft in front of it — and
/// whatever neither the rows nor an elastic element fixes takes the least
/// kinetic energy (a second minimisation on what the first leaves free).
///
/// `a` is row-major, `b.len()` rows of `sizes().n_v`. Returns `v` and the
/// residual of each extra row (so the caller can name a row that could not
/// be met).
pub fn steady_velocities<D: Dae>(
    dae: &D,
    t: f64,
    q: &[f64],
    a: &[f64],
    b: &[f64],
) -> Result<(Vec<f64>, Vec<f64>)> {
    let s = dae.sizes();
    let (nv, nc, na) = (s.n_v, s.n_c, b.len());
    if a.len() != na * nv {
        return Err(MbdError::Dimension {
            what: "steady-velocity rows",
            expected: na * nv,
            got: a.len(),
        });
    }
    // K by central differences of the residual in q.
    let zv = vec![0.0; nv];
    let zc = vec![0.0; nc];
    let eval = |qq: &[f64], out: &mut [f64]| {
        let x = DaePoint {
            t,
            q: qq,
            v: &zv,
            vdot: &zv,
            lambda: &zc,
        };
        dae.residual_into(&x, out);
    };
    let (mut rp, mut rm) = (vec![0.0; nv], vec![0.0; nv]);
    let mut qp = q.to_vec();
    let mut dv = vec![0.0; nv];
    let mut k = Mat::<f64>::zeros(nv, nv);
    let dq = 1e-6;
    for j in 0..nv {
        dv[j] = dq;
        dae.retract_into(q, &dv, &mut qp);
        eval(&qp, &mut rp);
        dv[j] = -dq;
        dae.retract_into(q, &dv, &mut qp);
        eval(&qp, &mut rm);
        dv[j] = 0.0;
        for i in 0..nv {
            k[(i, j)] = (rp[i] - rm[i]) / (2.0 * dq);
        }
    }
    let m = mass_matrix(dae, t, q);
    let ksym = Mat::from_fn(nv, nv, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]));
    let msym = Mat::from_fn(nv, nv, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    // Hard rows C v = d: the velocity constraints, then the caller's rows.
    let bd = stamped_constraint_jacobian(dae, t, q)?;
    let mut phi_t = vec![0.0; nc];
    dae.constraint_rate_into(t, q, &mut phi_t);
    let rows = nc + na;
    let c = Mat::from_fn(rows, nv, |i, j| {
        if i < nc {
            bd[i * nv + j]
        } else {
            a[(i - nc) * nv + j]
        }
    });
    let d: Vec<f64> = phi_t.iter().map(|x| -x).chain(b.iter().copied()).collect();
    // v = v_p + N z: v_p the least-norm solution of the rows, N a basis of
    // their null space (full SVD), z minimising the energy on it.
    let svd = c
        .svd()
        .map_err(|_| MbdError::Decomposition { what: "SVD" })?;
    let vv = svd.V();
    let (vp, rank) = pinv_apply(svd.U(), svd.S().column_vector(), vv, &d, 1e-10);
    // On the null space N of the rows: first the least elastic energy
    // rate (z minimising (v_p + N z)ᵀ K (v_p + N z)), then, on the null
    // space Z of NᵀKN left free by it, the least kinetic energy. Two
    // levels rather than K + εM, so that no ε trades a soft bushing's
    // rate against a heavy part's inertia.
    let nz = nv - rank;
    let mut v = vp.clone();
    if nz > 0 {
        let n = Mat::from_fn(nv, nz, |i, j| vv[(i, rank + j)]);
        // v_p + N z
        let lift = |z: &[f64]| -> Vec<f64> {
            (0..nv)
                .map(|i| vp[i] + (0..nz).map(|j| n[(i, j)] * z[j]).sum::<f64>())
                .collect()
        };
        let vpm = Mat::from_fn(nv, 1, |i, _| vp[i]);
        let gk = n.transpose() * (&ksym * &n);
        let gk = Mat::from_fn(nz, nz, |i, j| 0.5 * (gk[(i, j)] + gk[(j, i)]));
        let fk = n.transpose() * (&ksym * &vpm);
        let eig =
            gk.self_adjoint_eigen(faer::Side::Lower)
                .map_err(|_| MbdError::Decomposition {
                    what: "eigen decomposition of the reduced stiffness",
                })?;
        let (lam, w) = (eig.S().column_vector(), eig.U());
        let lmax = (0..nz).map(|i| lam[i].abs()).fold(0.0f64, f64::max);
        let free: Vec<usize> = (0..nz).filter(|&i| lam[i].abs() <= 1e-10 * lmax).collect();
        let mut z = vec![0.0; nz];
        for i in 0..nz {
            if lam[i].abs() > 1e-10 * lmax {
                let c = -(0..nz).map(|r| w[(r, i)] * fk[(r, 0)]).sum::<f64>() / lam[i];
                for (r, zr) in z.iter_mut().enumerate() {
                    *zr += w[(r, i)] * c;
                }
            }
        }
        if !free.is_empty() {
            // y minimising (v₁ + N W_f y)ᵀ M (v₁ + N W_f y), v₁ = v_p + N z.
            let nf = Mat::from_fn(nz, free.len(), |r, c| w[(r, free[c])]);
            let b2 = &n * &nf;
            let v1 = lift(&z);
            let v1 = Mat::from_fn(nv, 1, |i, _| v1[i]);
            let gm = b2.transpose() * (&msym * &b2);
            let fm = b2.transpose() * (&msym * &v1);
            let rhs: Vec<f64> = (0..free.len()).map(|i| -fm[(i, 0)]).collect();
            let y = pinv_solve(&gm, &rhs, 1e-14)?;
            for (r, zr) in z.iter_mut().enumerate() {
                *zr += (0..free.len()).map(|c| nf[(r, c)] * y[c]).sum::<f64>();
            }
        }
        v = lift(&z);
    }
    let res = (0..na)
        .map(|i| (0..nv).map(|j| a[i * nv + j] * v[j]).sum::<f64>() - b[i])
        .collect();
    Ok((v, res))
}

/// Static equilibrium at time `t` with a fixed absolute tolerance `tol`
/// on every generalized-force residual and constraint equation (see
/// [`static_equilibrium_scaled`] for a tolerance scaled to the model, which
/// is what a model of unknown size needs). Updates `q` and `lambda`;
/// returns the iterations used.
pub fn static_equilibrium<D: Dae>(
    dae: &D,
    t: f64,
    q: &mut [f64],
    lambda: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Result<usize> {
    let opts = StaticOptions {
        rtol: 0.0,
        force_scale: 0.0,
        max_iter,
        absolute: Some(tol),
    };
    static_equilibrium_scaled(dae, t, q, lambda, &opts).map(|s| s.iterations)
}

/// Settings of [`static_equilibrium_scaled`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticOptions {
    /// Relative tolerance: a fraction of `force_scale` on the generalized
    /// forces, of `max(‖q‖∞, 1)` on the constraint equations.
    pub rtol: f64,
    /// The largest applied generalized force \[N, N m\] (loads and gravity:
    /// the residual at the unloaded reference configuration). 0: taken as
    /// `‖g(q, 0, t)‖∞` (λ = 0) at entry.
    pub force_scale: f64,
    /// Newton iterations.
    pub max_iter: usize,
    /// A fixed absolute tolerance on every row instead (the behaviour of
    /// [`static_equilibrium`]).
    pub absolute: Option<f64>,
}

impl Default for StaticOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            force_scale: 0.0,
            max_iter: 100,
            absolute: None,
        }
    }
}

/// What [`static_equilibrium_scaled`] reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticSolution {
    /// Newton iterations used.
    pub iterations: usize,
    /// `‖g + Φ_qᵀ λ‖∞` at the solution \[N, N m\].
    pub force_residual: f64,
    /// `‖Φ‖∞` at the solution \[m, rad\].
    pub constraint_residual: f64,
    /// The tolerances that were met.
    pub force_tol: f64,
    pub constraint_tol: f64,
    /// The force scale used \[N, N m\] and the largest tangent stiffness
    /// entry seen `‖K‖_max` \[N/m, N m/rad\].
    pub force_scale: f64,
    pub stiffness_scale: f64,
}

/// The rounding floor of a generalized-force residual: `16 ε (‖K‖ ‖q‖ + F)`.
/// Elastic forces are computed from coordinates of size `‖q‖` (positions
/// of metres, rotations of order 1) that are stored to `ε ‖q‖`; through a
/// stiffness `‖K‖` that alone is an uncertainty of `ε ‖K‖ ‖q‖` in a force,
/// and every force term of size `F` carries `ε F` of its own. No Newton
/// iteration can go below it; a fixed absolute tolerance (1e-9 N on the
/// seed-000 rig, whose gear mesh of 1.8e7 N/m at coordinates of 1.6 m gives
/// ε ‖K‖ ‖q‖ ≈ 7e-9 N) converges or not by the luck of the rounding.
pub fn force_rounding_floor(stiffness: f64, q_scale: f64, force: f64) -> f64 {
    16.0 * f64::EPSILON * (stiffness * q_scale.max(1.0) + force)
}

/// Static equilibrium at time `t`: Newton on `g(q, 0, t) + Φ_qᵀ λ = 0`,
/// `Φ = 0` with the tangent stiffness by central differences of the
/// residual and least-squares steps (redundant constraints and
/// unrestrained directions give least-norm answers). Updates `q` and
/// `lambda`.
///
/// Converged when every generalized-force row is within
/// `rtol · F + 16 ε (‖K‖ ‖q‖ + F)` (F the force scale, ‖K‖ the largest
/// tangent stiffness entry met, see [`force_rounding_floor`]) and every
/// constraint equation within `(rtol + 16 ε) max(‖q‖∞, 1)`. A failure
/// names the coordinates (body and direction) with the largest residuals
/// and the constraint equation (joint and direction) with the largest
/// violation.
pub fn static_equilibrium_scaled<D: Dae>(
    dae: &D,
    t: f64,
    q: &mut [f64],
    lambda: &mut [f64],
    opts: &StaticOptions,
) -> Result<StaticSolution> {
    let s = dae.sizes();
    let (nv, nc) = (s.n_v, s.n_c);
    let zero = vec![0.0; nv];
    let mut r = vec![0.0; nv];
    let mut rp = vec![0.0; nv];
    let mut rm = vec![0.0; nv];
    let mut phi = vec![0.0; nc];
    let mut qp = q.to_vec();
    let mut dv = vec![0.0; nv];
    let eval = |qq: &[f64], lam: &[f64], out: &mut [f64]| {
        let x = DaePoint {
            t,
            q: qq,
            v: &zero,
            vdot: &zero,
            lambda: lam,
        };
        dae.residual_into(&x, out);
    };
    let force_scale = if opts.force_scale > 0.0 {
        opts.force_scale
    } else {
        eval(q, &vec![0.0; nc], &mut r);
        norm_inf(&r)
    };
    let mut kmax = 0.0f64;
    let n = nv + nc;
    let mut a = Mat::<f64>::zeros(n, n);
    let tolerances = |kmax: f64, q: &[f64]| -> (f64, f64) {
        if let Some(tol) = opts.absolute {
            return (tol, tol);
        }
        let qs = norm_inf(q).max(1.0);
        (
            opts.rtol * force_scale + force_rounding_floor(kmax, qs, force_scale),
            (opts.rtol + 16.0 * f64::EPSILON) * qs,
        )
    };
    let (mut res_f, mut res_c) = (f64::INFINITY, f64::INFINITY);
    let (mut tol_f, mut tol_c) = (0.0, 0.0);
    for it in 0..=opts.max_iter {
        eval(q, lambda, &mut r);
        dae.constraints_into(t, q, &mut phi);
        // Tangent stiffness by central differences (also the scale ‖K‖ of
        // the rounding floor, so it is formed before the test).
        for j in 0..nv {
            let h = 1e-7;
            dv[j] = h;
            dae.retract_into(q, &dv, &mut qp);
            eval(&qp, lambda, &mut rp);
            dv[j] = -h;
            dae.retract_into(q, &dv, &mut qp);
            eval(&qp, lambda, &mut rm);
            dv[j] = 0.0;
            for i in 0..nv {
                a[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
                if a[(i, j)].is_finite() {
                    kmax = kmax.max(a[(i, j)].abs());
                }
            }
        }
        res_f = norm_inf(&r);
        res_c = norm_inf(&phi);
        (tol_f, tol_c) = tolerances(kmax, q);
        if res_f <= tol_f && res_c <= tol_c {
            return Ok(StaticSolution {
                iterations: it,
                force_residual: res_f,
                constraint_residual: res_c,
                force_tol: tol_f,
                constraint_tol: tol_c,
                force_scale,
                stiffness_scale: kmax,
            });
        }
        if it == opts.max_iter || !(res_f.is_finite() && res_c.is_finite()) {
            break;
        }
        let bd = stamped_constraint_jacobian(dae, t, q)?;
        for i in 0..n {
            for j in nv..n {
                a[(i, j)] = 0.0;
            }
        }
        for i in 0..nc {
            for j in 0..nv {
                a[(nv + i, j)] = bd[i * nv + j];
                a[(j, nv + i)] = bd[i * nv + j];
            }
        }
        let rhs: Vec<f64> = r.iter().chain(phi.iter()).map(|x| -x).collect();
        let dx = pinv_solve(&a, &rhs, 1e-12)?;
        dae.retract_into(q, &dx[..nv], &mut qp);
        q.copy_from_slice(&qp);
        for (l, d) in lambda.iter_mut().zip(&dx[nv..]) {
            *l += d;
        }
    }
    Err(MbdError::StaticFailed {
        t,
        iteration: opts.max_iter,
        force_residual: res_f,
        force_tol: tol_f,
        constraint_residual: res_c,
        constraint_tol: tol_c,
        location: locate_static(dae, &r, &phi),
    })
}

fn norm_inf(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| {
        if v.is_nan() {
            f64::INFINITY
        } else {
            m.max(v.abs())
        }
    })
}

/// The three largest generalized-force residuals by coordinate (body and
/// direction) and the largest constraint violation by equation (joint and
/// direction).
fn locate_static<D: Dae>(dae: &D, r: &[f64], phi: &[f64]) -> String {
    let key = |x: f64| if x.is_nan() { f64::INFINITY } else { x.abs() };
    let mut idx: Vec<usize> = (0..r.len()).collect();
    idx.sort_by(|&i, &j| key(r[j]).total_cmp(&key(r[i])));
    let mut parts: Vec<String> = idx
        .iter()
        .take(3)
        .filter(|&&i| r[i] != 0.0)
        .map(|&i| format!("{:.3e} in {}", r[i], dae.coordinate_name(i)))
        .collect();
    if parts.is_empty() {
        parts.push("no generalized-force residual".into());
    }
    let mut out = format!("largest residuals: {}", parts.join(", "));
    if let Some(i) = (0..phi.len()).max_by(|&i, &j| key(phi[i]).total_cmp(&key(phi[j]))) {
        if phi[i] != 0.0 {
            out.push_str(&format!(
                "; largest constraint violation {:.3e} in {}",
                phi[i],
                dae.equation_name_of_row(i)
            ));
        }
    }
    out
}

/// One redundant constraint equation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RedundantEquation {
    /// Constraint it belongs to.
    pub constraint: ConstraintId,
    /// Constraint name.
    pub name: String,
    /// Equation index within the constraint.
    pub equation: usize,
    /// What the equation locks (e.g. `"translation z"`).
    pub direction: &'static str,
}

/// Result of [`rank_check`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RankReport {
    /// Active constraint equations.
    pub n_equations: usize,
    /// Numerical rank of Φ_q.
    pub rank: usize,
    /// Equations dependent on the others (empty when Φ_q has full row rank).
    pub redundant: Vec<RedundantEquation>,
    /// Degrees of freedom `n_v − rank`.
    pub dof: usize,
}

/// Rank of Φ_q by column-pivoted QR of Φ_qᵀ (columns = equations): the
/// first `rank` pivots form an independent set, the remaining equations are
/// reported as redundant, by constraint name and direction. Rank decision:
/// `|R_kk| > rel_tol · |R_00|`.
pub fn rank_check(sys: &System, t: f64, q: &[f64], rel_tol: f64) -> Result<RankReport> {
    let s = sys.sizes();
    let bd = stamped_constraint_jacobian(sys, t, q)?;
    let owners = sys.row_owners();
    if s.n_c == 0 {
        return Ok(RankReport {
            n_equations: 0,
            rank: 0,
            redundant: Vec::new(),
            dof: s.n_v,
        });
    }
    let bt = Mat::from_fn(s.n_v, s.n_c, |i, j| bd[j * s.n_v + i]);
    let qr = bt.col_piv_qr();
    let r = qr.R();
    let kmax = s.n_v.min(s.n_c);
    let r00 = r[(0, 0)].abs();
    let mut rank = 0;
    for k in 0..kmax {
        if r[(k, k)].abs() > rel_tol * r00 && r00 > 0.0 {
            rank += 1;
        } else {
            break;
        }
    }
    let (fwd, _) = qr.P().arrays();
    let mut redundant = Vec::new();
    for &col in &fwd[rank..] {
        let (cid, eq) = owners[col];
        let (name, dir) = sys.equation_name(cid, eq);
        redundant.push(RedundantEquation {
            constraint: cid,
            name: name.to_string(),
            equation: eq,
            direction: dir,
        });
    }
    redundant.sort_by_key(|e| (e.constraint.0, e.equation));
    Ok(RankReport {
        n_equations: s.n_c,
        rank,
        redundant,
        dof: s.n_v - rank,
    })
}

/// Switches off the redundant equations of `report` so that the iteration
/// matrix becomes regular.
pub fn remove_redundant(sys: &mut System, report: &RankReport) -> Result<()> {
    for e in &report.redundant {
        sys.set_equation_active(e.constraint, e.equation, false)?;
    }
    Ok(())
}
