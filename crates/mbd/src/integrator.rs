//! Generalized-α (Chung & Hulbert 1993) for index-3 DAEs in the form of
//! Arnold & Brüls (2007), with the Lie-group update of Brüls, Cardona &
//! Arnold (2012) when the configuration space is a group.
//!
//! One step from `(q_n, v_n, v̇_n, a_n)` to `t_{n+1} = t_n + h`:
//!
//! ```text
//! (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) v̇_{n+1} + α_f v̇_n
//! v_{n+1} = v_n + h (1 − γ) a_n + h γ a_{n+1}
//! Δq_n    = v_n + h (½ − β) a_n + h β a_{n+1},   q_{n+1} = q_n ⊕ h Δq_n
//! r(q_{n+1}, v_{n+1}, v̇_{n+1}, λ_{n+1}, t_{n+1}) = 0,   Φ(q_{n+1}, t_{n+1}) = 0
//! ```
//!
//! Newton iterates on the position correction δq with δv = γ′ δq,
//! δv̇ = β′ δq, β′ = (1 − α_m)/(β h² (1 − α_f)), γ′ = γ/(β h). The dynamic
//! rows are divided by β′ and the multiplier increments multiplied by β′
//! (Arnold–Brüls scaling), so the iteration matrix
//!
//! ```text
//! [ M + (γ′/β′) C_t + (1/β′) K_t   Φ_qᵀ ]
//! [ Φ_q                             0   ]
//! ```
//!
//! tends to the regular KKT matrix of `M` and `Φ_q` as h → 0 instead of
//! degenerating like h⁻². Newton's unknown is the increment `h Δq_n`, so
//! the configuration columns (K_t and Φ_q) carry the tangent operator
//! `T(h Δq_n)` of the group (`Dae::tangent_matrix_on_increment`,
//! `Dae::constraint_jacobian_on_increment`): with it the matrix is the exact
//! Jacobian of the step equations and Newton converges quadratically
//! (taken as the identity, the contraction rate is O(h‖ω‖)). A DAE that
//! does not implement these methods gets `T = I`, which affects only the
//! contraction rate, never the converged solution.
//!
//! Parameters from the spectral radius at infinity ρ∞ ∈ [0, 1]:
//! α_m = (2ρ∞ − 1)/(ρ∞ + 1), α_f = ρ∞/(ρ∞ + 1), γ = ½ + α_f − α_m,
//! β = ¼ (γ + ½)²  (second order, maximal high-frequency dissipation).
//!
//! Local error estimate (adaptive mode): the O(h³) displacement term of
//! the Newmark formula, `e = h² |β − ⅙| (a_{n+1} − a_n)`, in each velocity
//! coordinate, weighted by `atol + rtol · |s|` where `s` is the accumulated
//! tangent displacement from the start of the run (the unwrapped
//! coordinate); RMS norm, accepted when ≤ 1, new step
//! `h · clamp(0.9 e^(−1/3), 0.2, 2)`. A Newton failure divides the step by 4.

use crate::dae::{Dae, DaePoint, DaeSizes, MatrixFactors};
use crate::error::{MbdError, Result};
use crate::sparse::{SparseLu, Stamp};
use serde::{Deserialize, Serialize};

/// Generalized-α coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GenAlphaCoefficients {
    /// α_m.
    pub alpha_m: f64,
    /// α_f.
    pub alpha_f: f64,
    /// β (Newmark).
    pub beta: f64,
    /// γ (Newmark).
    pub gamma: f64,
}

impl GenAlphaCoefficients {
    /// Chung–Hulbert coefficients for spectral radius `rho_inf` ∈ \[0, 1\].
    pub fn from_rho_inf(rho_inf: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&rho_inf) {
            return Err(MbdError::InvalidParameter {
                name: "rho_inf".into(),
                value: rho_inf,
                reason: "must lie in [0, 1]",
            });
        }
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        let beta = 0.25 * (gamma + 0.5) * (gamma + 0.5);
        Ok(Self {
            alpha_m,
            alpha_f,
            beta,
            gamma,
        })
    }
}

/// How the step size is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StepControl {
    /// Uniform steps: the interval to `t_end` is divided into
    /// ⌈(t_end − t)/h⌉ equal steps.
    Fixed,
    /// Error-controlled steps (see the module documentation).
    Adaptive {
        /// Relative tolerance on the accumulated displacement.
        rtol: f64,
        /// Absolute tolerance \[m, rad\].
        atol: f64,
        /// Smallest step before giving up \[s\].
        h_min: f64,
        /// Largest step \[s\].
        h_max: f64,
    },
}

/// Integrator settings. `rho_inf` is the one physical knob.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IntegratorOptions {
    /// Spectral radius at infinite frequency (1: no numerical dissipation).
    pub rho_inf: f64,
    /// Fixed step, or initial step in adaptive mode \[s\].
    pub h: f64,
    /// Step-size control.
    pub control: StepControl,
    /// Newton converges when the max-norm of the position correction δq (or
    /// its contraction-based estimate of the remaining error
    /// θ/(1 − θ)·‖δq‖) is below `newton_tol · max(‖h Δq_n‖, newton_atol)`:
    /// relative to the step's displacement, so that the velocity error
    /// γ′δq ∝ δq/h stays small however small h is.
    pub newton_tol: f64,
    /// Floor of the displacement scale in the Newton test \[m, rad\].
    pub newton_atol: f64,
    /// Newton iterations per attempt.
    pub max_newton_iterations: usize,
    /// Contraction factor ‖δ_k‖/‖δ_{k−1}‖ above which the iteration matrix
    /// is re-assembled and re-factorised.
    pub refresh_contraction: f64,
}

impl Default for IntegratorOptions {
    fn default() -> Self {
        Self {
            rho_inf: 0.9,
            h: 1e-4,
            control: StepControl::Fixed,
            newton_tol: 1e-10,
            newton_atol: 1e-6,
            max_newton_iterations: 10,
            refresh_contraction: 0.25,
        }
    }
}

/// Work counters of a run; pin them in tests so cost regressions show.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: usize,
    /// Steps rejected by the error estimate.
    pub rejected_error: usize,
    /// Step attempts abandoned because Newton failed.
    pub rejected_newton: usize,
    /// Newton iterations (linear solves), all attempts.
    pub newton_iterations: usize,
    /// Residual evaluations.
    pub residual_evaluations: usize,
    /// Iteration-matrix assemblies.
    pub jacobian_evaluations: usize,
    /// Numeric sparse LU factorisations.
    pub factorizations: usize,
}

/// The integrator's state after an accepted step.
#[derive(Debug, Clone, Copy)]
pub struct StateView<'a> {
    /// Time \[s\].
    pub t: f64,
    /// Last step size \[s\].
    pub h: f64,
    /// Configuration (length `n_q`).
    pub q: &'a [f64],
    /// Velocity (length `n_v`).
    pub v: &'a [f64],
    /// Acceleration v̇ (length `n_v`).
    pub vdot: &'a [f64],
    /// Lagrange multipliers (length `n_c`).
    pub lambda: &'a [f64],
}

enum Attempt {
    Converged,
    Failed {
        iteration: usize,
        residual: f64,
        location: String,
    },
}

/// Generalized-α integrator owning its state, work vectors and the sparse
/// LU of the iteration matrix.
pub struct GenAlpha {
    opts: IntegratorOptions,
    c: GenAlphaCoefficients,
    sizes: DaeSizes,
    t: f64,
    h: f64,
    /// The step the error control proposes next (adaptive mode); kept
    /// across `run` calls, so that a step shortened to land on `t_end`
    /// does not restart the next call from the short step.
    h_next: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    vdot: Vec<f64>,
    /// v̇ of the step before the last accepted one (the error estimate at
    /// ρ∞ = 1).
    vdot_prev: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
    disp: Vec<f64>,
    q1: Vec<f64>,
    v1: Vec<f64>,
    vdot1: Vec<f64>,
    a1: Vec<f64>,
    lam1: Vec<f64>,
    dq: Vec<f64>,
    hdq: Vec<f64>,
    rhs: Vec<f64>,
    r: Vec<f64>,
    phi: Vec<f64>,
    stamp: Stamp,
    lu: SparseLu,
    matrix_valid: bool,
    group_tangent: bool,
    stats: SolverStats,
}

impl core::fmt::Debug for GenAlpha {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("GenAlpha")
            .field("t", &self.t)
            .field("h", &self.h)
            .field("stats", &self.stats)
            .finish()
    }
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected != got {
        return Err(MbdError::Dimension {
            what,
            expected,
            got,
        });
    }
    Ok(())
}

impl GenAlpha {
    /// Sets up the integrator at `(t0, q0, v0)`: records the sparsity
    /// pattern, does the symbolic LU analysis, and computes consistent
    /// accelerations and multipliers from the KKT system
    /// `[M Φ_qᵀ; Φ_q 0] [v̇; λ] = [−g; −Φ̈|_{v̇=0}]`, where the last term is the
    /// second central difference of Φ along `(q0 ⊕ s v0, t0 + s)`.
    pub fn new<D: Dae>(
        dae: &D,
        t0: f64,
        q0: &[f64],
        v0: &[f64],
        opts: IntegratorOptions,
    ) -> Result<Self> {
        let sizes = dae.sizes();
        check_len("q0", sizes.n_q, q0.len())?;
        check_len("v0", sizes.n_v, v0.len())?;
        if !(opts.h > 0.0 && opts.h.is_finite()) {
            return Err(MbdError::InvalidParameter {
                name: "h".into(),
                value: opts.h,
                reason: "step must be positive and finite",
            });
        }
        if opts.newton_tol <= 0.0 || opts.max_newton_iterations == 0 {
            return Err(MbdError::InvalidParameter {
                name: "newton_tol".into(),
                value: opts.newton_tol,
                reason: "Newton tolerance and iteration limit must be positive",
            });
        }
        let c = GenAlphaCoefficients::from_rho_inf(opts.rho_inf)?;
        let (nv, nc) = (sizes.n_v, sizes.n_c);
        let n = nv + nc;
        let mut stamp = Stamp::new(n);
        let zero_v = vec![0.0; nv];
        let zero_c = vec![0.0; nc];
        let f = MatrixFactors {
            mass: 1.0,
            damping: 0.0,
            stiffness: 0.0,
        };
        let x0 = DaePoint {
            t: t0,
            q: q0,
            v: v0,
            vdot: &zero_v,
            lambda: &zero_c,
        };
        dae.tangent_matrix(&x0, f, &mut stamp);
        stamp.set_block(nv, 0, true);
        dae.constraint_jacobian(t0, q0, &mut stamp);
        stamp.finish_recording()?;
        let lu = SparseLu::new(&stamp)?;
        let mut me = Self {
            opts,
            c,
            sizes,
            t: t0,
            h: opts.h,
            h_next: opts.h,
            q: q0.to_vec(),
            v: v0.to_vec(),
            vdot: vec![0.0; nv],
            vdot_prev: vec![0.0; nv],
            a: vec![0.0; nv],
            lambda: vec![0.0; nc],
            disp: vec![0.0; nv],
            q1: q0.to_vec(),
            v1: vec![0.0; nv],
            vdot1: vec![0.0; nv],
            a1: vec![0.0; nv],
            lam1: vec![0.0; nc],
            dq: vec![0.0; nv],
            hdq: vec![0.0; nv],
            rhs: vec![0.0; n],
            r: vec![0.0; nv],
            phi: vec![0.0; nc],
            stamp,
            lu,
            matrix_valid: false,
            group_tangent: true,
            stats: SolverStats::default(),
        };
        me.consistent_accelerations(dae)?;
        Ok(me)
    }

    fn consistent_accelerations<D: Dae>(&mut self, dae: &D) -> Result<()> {
        let (nv, nc) = (self.sizes.n_v, self.sizes.n_c);
        let t = self.t;
        let zero_v = vec![0.0; nv];
        let zero_c = vec![0.0; nc];
        let x0 = DaePoint {
            t,
            q: &self.q,
            v: &self.v,
            vdot: &zero_v,
            lambda: &zero_c,
        };
        dae.residual_into(&x0, &mut self.r);
        self.stats.residual_evaluations += 1;
        let vmax = self.v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let eps = 1e-4 / vmax.max(1.0);
        let mut qp = self.q.clone();
        let mut phip = vec![0.0; nc];
        let mut phim = vec![0.0; nc];
        let mut phi0 = vec![0.0; nc];
        let step: Vec<f64> = self.v.iter().map(|x| x * eps).collect();
        dae.retract_into(&self.q, &step, &mut qp);
        dae.constraints_into(t + eps, &qp, &mut phip);
        let step: Vec<f64> = self.v.iter().map(|x| -x * eps).collect();
        dae.retract_into(&self.q, &step, &mut qp);
        dae.constraints_into(t - eps, &qp, &mut phim);
        dae.constraints_into(t, &self.q, &mut phi0);
        for i in 0..nv {
            self.rhs[i] = -self.r[i];
        }
        for i in 0..nc {
            self.rhs[nv + i] = -(phip[i] - 2.0 * phi0[i] + phim[i]) / (eps * eps);
        }
        let f = MatrixFactors {
            mass: 1.0,
            damping: 0.0,
            stiffness: 0.0,
        };
        self.q1.copy_from_slice(&self.q);
        self.v1.copy_from_slice(&self.v);
        self.vdot1.iter_mut().for_each(|x| *x = 0.0);
        self.lam1.iter_mut().for_each(|x| *x = 0.0);
        self.assemble(dae, t, f, false)?;
        if !self.lu.factor(&self.stamp) || !self.lu.solve_in_place(&mut self.rhs) {
            return Err(MbdError::SingularMatrix {
                t,
                h: 0.0,
                iteration: 0,
                residual: norm_inf(&self.r),
                location: self.locate(dae, false),
            });
        }
        self.stats.factorizations += 1;
        self.vdot.copy_from_slice(&self.rhs[..nv]);
        self.a.copy_from_slice(&self.rhs[..nv]);
        self.lambda.copy_from_slice(&self.rhs[nv..]);
        self.matrix_valid = false;
        Ok(())
    }

    /// Replaces the initial accelerations and multipliers (when they are
    /// known more accurately than the built-in KKT solve gives them).
    pub fn set_accelerations(&mut self, vdot: &[f64], lambda: &[f64]) -> Result<()> {
        check_len("vdot", self.sizes.n_v, vdot.len())?;
        check_len("lambda", self.sizes.n_c, lambda.len())?;
        self.vdot.copy_from_slice(vdot);
        self.a.copy_from_slice(vdot);
        self.lambda.copy_from_slice(lambda);
        Ok(())
    }

    /// With `false`, the Newton matrix takes the tangent operator of the
    /// configuration group as the identity (the O(h‖ω‖) approximation of
    /// earlier versions: linear instead of quadratic convergence, same
    /// converged solution). Default `true`; for benchmarks and tests.
    pub fn set_group_tangent(&mut self, on: bool) {
        self.group_tangent = on;
        self.matrix_valid = false;
    }

    /// Current state.
    pub fn state(&self) -> StateView<'_> {
        StateView {
            t: self.t,
            h: self.h,
            q: &self.q,
            v: &self.v,
            vdot: &self.vdot,
            lambda: &self.lambda,
        }
    }

    /// Work counters so far.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// Coefficients in use.
    pub fn coefficients(&self) -> GenAlphaCoefficients {
        self.c
    }

    /// Assembles the iteration matrix at the trial point `(q1, v1, v̇1, λ1)`;
    /// with `on_increment`, differentiated with respect to the step
    /// increment `hdq` (configuration columns × the tangent operator).
    fn assemble<D: Dae>(
        &mut self,
        dae: &D,
        t: f64,
        f: MatrixFactors,
        on_increment: bool,
    ) -> Result<()> {
        let nv = self.sizes.n_v;
        self.stamp.begin_values();
        let x = DaePoint {
            t,
            q: &self.q1,
            v: &self.v1,
            vdot: &self.vdot1,
            lambda: &self.lam1,
        };
        if on_increment {
            dae.tangent_matrix_on_increment(&x, &self.hdq, f, &mut self.stamp);
            self.stamp.set_block(nv, 0, true);
            dae.constraint_jacobian_on_increment(t, &self.q1, &self.hdq, &mut self.stamp);
        } else {
            dae.tangent_matrix(&x, f, &mut self.stamp);
            self.stamp.set_block(nv, 0, true);
            dae.constraint_jacobian(t, &self.q1, &mut self.stamp);
        }
        self.stamp.end_values()?;
        self.stats.jacobian_evaluations += 1;
        if let Some(k) = self.stamp.values().iter().position(|x| !x.is_finite()) {
            let cp = self.stamp.col_ptr();
            let col = (0..self.stamp.dim())
                .find(|&j| (cp[j + 1] as usize) > k)
                .unwrap_or(0);
            let row = self.stamp.row_idx()[k] as usize;
            let name = |i: usize| {
                if i < nv {
                    dae.coordinate_name(i)
                } else {
                    dae.equation_name_of_row(i - nv)
                }
            };
            return Err(MbdError::NonFinite {
                what: "iteration matrix",
                t,
                h: self.h,
                iteration: 0,
                location: format!("entry (row {}, column {})", name(row), name(col)),
            });
        }
        Ok(())
    }

    fn predict<D: Dae>(&mut self, dae: &D, h: f64) {
        let c = self.c;
        for i in 0..self.sizes.n_v {
            self.vdot1[i] = self.vdot[i];
            self.a1[i] = (self.vdot[i] - c.alpha_m * self.a[i]) / (1.0 - c.alpha_m);
            self.v1[i] = self.v[i] + h * (1.0 - c.gamma) * self.a[i] + h * c.gamma * self.a1[i];
            self.dq[i] = self.v[i] + h * (0.5 - c.beta) * self.a[i] + h * c.beta * self.a1[i];
            self.hdq[i] = h * self.dq[i];
        }
        self.lam1.copy_from_slice(&self.lambda);
        dae.retract_into(&self.q, &self.hdq, &mut self.q1);
    }

    fn attempt<D: Dae>(&mut self, dae: &D, h: f64) -> Result<Attempt> {
        let (nv, nc) = (self.sizes.n_v, self.sizes.n_c);
        let c = self.c;
        let t1 = self.t + h;
        let beta_p = (1.0 - c.alpha_m) / (c.beta * h * h * (1.0 - c.alpha_f));
        let gamma_p = c.gamma / (c.beta * h);
        let factors = MatrixFactors {
            mass: 1.0,
            damping: gamma_p / beta_p,
            stiffness: 1.0 / beta_p,
        };
        let mut restarted = false;
        'restart: loop {
            self.predict(dae, h);
            let mut fresh = false;
            let mut refresh = !self.matrix_valid;
            let mut prev = f64::INFINITY;
            let mut last = f64::INFINITY;
            for k in 0..self.opts.max_newton_iterations {
                let x = DaePoint {
                    t: t1,
                    q: &self.q1,
                    v: &self.v1,
                    vdot: &self.vdot1,
                    lambda: &self.lam1,
                };
                dae.residual_into(&x, &mut self.r);
                dae.constraints_into(t1, &self.q1, &mut self.phi);
                self.stats.residual_evaluations += 1;
                if self.r.iter().chain(self.phi.iter()).any(|x| !x.is_finite()) {
                    return Err(MbdError::NonFinite {
                        what: "residual",
                        t: t1,
                        h,
                        iteration: k,
                        location: self.locate(dae, false),
                    });
                }
                for i in 0..nv {
                    self.rhs[i] = -self.r[i] / beta_p;
                }
                for i in 0..nc {
                    self.rhs[nv + i] = -self.phi[i];
                }
                if refresh {
                    self.assemble(dae, t1, factors, self.group_tangent)?;
                    self.stats.factorizations += 1;
                    if !self.lu.factor(&self.stamp) {
                        self.matrix_valid = false;
                        return Err(MbdError::SingularMatrix {
                            t: t1,
                            h,
                            iteration: k,
                            residual: norm_inf(&self.rhs),
                            location: self.locate(dae, false),
                        });
                    }
                    self.matrix_valid = true;
                    fresh = true;
                    refresh = false;
                }
                self.stats.newton_iterations += 1;
                if !self.lu.solve_in_place(&mut self.rhs) {
                    self.matrix_valid = false;
                    return Err(MbdError::SingularMatrix {
                        t: t1,
                        h,
                        iteration: k,
                        residual: norm_inf(&self.r),
                        location: self.locate(dae, false),
                    });
                }
                let norm = norm_inf(&self.rhs[..nv]);
                for i in 0..nv {
                    let d = self.rhs[i];
                    self.dq[i] += d / h;
                    self.hdq[i] = h * self.dq[i];
                    self.v1[i] += gamma_p * d;
                    self.vdot1[i] += beta_p * d;
                }
                for i in 0..nc {
                    self.lam1[i] += beta_p * self.rhs[nv + i];
                }
                dae.retract_into(&self.q, &self.hdq, &mut self.q1);
                // Relative test on the step displacement; below the round-off
                // band of the stored configuration, iterate until the
                // corrections stop shrinking (pure noise), so that no
                // systematic Newton remainder (which the velocity update
                // amplifies by γ′ ∝ 1/h) is left behind.
                let tol = self.opts.newton_tol * norm_inf(&self.hdq).max(self.opts.newton_atol);
                let floor = 64.0 * f64::EPSILON * norm_inf(&self.q1).max(1.0);
                last = norm;
                let theta = if k > 0 { norm / prev } else { 0.0 };
                let converged = norm <= tol
                    || (k > 0 && theta < 1.0 && theta / (1.0 - theta) * norm <= tol)
                    || (k > 0 && norm <= floor && theta > 0.5);
                if converged {
                    // a_{n+1} from its defining relation with the converged v̇_{n+1}.
                    for i in 0..nv {
                        self.a1[i] = (c.alpha_f * self.vdot[i] - c.alpha_m * self.a[i]
                            + (1.0 - c.alpha_f) * self.vdot1[i])
                            / (1.0 - c.alpha_m);
                    }
                    return Ok(Attempt::Converged);
                }
                if k > 0 && theta >= 1.0 {
                    if !restarted {
                        self.matrix_valid = false;
                        restarted = true;
                        continue 'restart;
                    }
                    return Ok(Attempt::Failed {
                        iteration: k + 1,
                        residual: norm,
                        location: self.locate(dae, true),
                    });
                }
                // Refresh a reused matrix when it contracts too slowly, or
                // when at its rate the remaining iterations cannot reach
                // the tolerance.
                let remaining = self.opts.max_newton_iterations.saturating_sub(k + 1) as i32;
                let hopeless =
                    k > 0 && norm * theta.powi(remaining) / (1.0 - theta).max(1e-3) > tol;
                if k > 0 && (theta > self.opts.refresh_contraction || hopeless) && !fresh {
                    refresh = true;
                }
                prev = norm;
            }
            if !restarted {
                // One more attempt from the predictor with a fresh matrix.
                self.matrix_valid = false;
                restarted = true;
                continue 'restart;
            }
            return Ok(Attempt::Failed {
                iteration: self.opts.max_newton_iterations,
                residual: last,
                location: self.locate(dae, true),
            });
        }
    }

    fn accept<D: Dae>(&mut self, dae: &mut D, h: f64) -> Result<()> {
        self.t += h;
        self.h = h;
        self.q.copy_from_slice(&self.q1);
        self.v.copy_from_slice(&self.v1);
        self.vdot_prev.copy_from_slice(&self.vdot);
        self.vdot.copy_from_slice(&self.vdot1);
        self.a.copy_from_slice(&self.a1);
        self.lambda.copy_from_slice(&self.lam1);
        for i in 0..self.sizes.n_v {
            self.disp[i] += self.hdq[i];
        }
        self.stats.steps += 1;
        dae.step_accepted(self.t, &self.q, &self.v)
    }

    /// One step of size `h` without error control (Newton failure is an
    /// error).
    pub fn step<D: Dae>(&mut self, dae: &mut D, h: f64) -> Result<()> {
        match self.attempt(dae, h)? {
            Attempt::Converged => self.accept(dae, h),
            Attempt::Failed {
                iteration,
                residual,
                location,
            } => {
                self.stats.rejected_newton += 1;
                Err(MbdError::NewtonFailed {
                    t: self.t + h,
                    h,
                    iteration,
                    residual,
                    location,
                })
            }
        }
    }

    /// Names the coordinates and equations behind a failure: with
    /// `corrected`, the coordinate of the largest last Newton correction;
    /// always the constraint equation of the largest violation and the
    /// coordinate of the largest dynamic residual (NaN counts as largest).
    fn locate<D: Dae>(&self, dae: &D, corrected: bool) -> String {
        let nv = self.sizes.n_v;
        let argmax = |x: &[f64]| {
            x.iter()
                .enumerate()
                .fold(None, |m: Option<(usize, f64)>, (i, &v)| match m {
                    Some((_, b)) if !(v.is_nan() || v.abs() > b) => m,
                    Some((_, b)) if b.is_nan() => m,
                    _ => Some((i, v.abs())),
                })
        };
        let mut parts = Vec::new();
        if corrected {
            if let Some((i, v)) = argmax(&self.rhs[..nv]) {
                parts.push(format!(
                    "largest correction {v:.3e} in {}",
                    dae.coordinate_name(i)
                ));
            }
        }
        if let Some((i, v)) = argmax(&self.phi) {
            parts.push(format!(
                "largest constraint violation {v:.3e} in {}",
                dae.equation_name_of_row(i)
            ));
        }
        if let Some((i, v)) = argmax(&self.r) {
            parts.push(format!(
                "largest dynamic residual {v:.3e} in {}",
                dae.coordinate_name(i)
            ));
        }
        parts.join("; ")
    }

    /// `h ȧ` of coordinate `i` over the step just attempted, for the local
    /// error estimate: `a_{n+1} − a_n` for ρ∞ < 1; at ρ∞ = 1
    /// (`α_m = α_f = ½`) the centred `½ (v̇_{n+1} − v̇_{n−1})` instead.
    /// For constrained systems the error propagation of the multipliers
    /// and accelerations has the double eigenvalue −α_m/(1 − α_m) =
    /// −α_f/(1 − α_f) = −1 there (Arnold & Brüls 2007, Multibody Syst.
    /// Dyn. 18:185-202, §4: the algebraic components are stable only when
    /// both are below 1 in modulus), so rounding and Newton remainders
    /// give `v̇ = a` an alternating part `(−1)ⁿ n c` that grows linearly
    /// with the number of steps without being an error of `q`. The
    /// one-step difference carries it in full: the estimate then shrinks
    /// the step, shorter steps add steps and growth, and the step size
    /// collapses (to 1e-154 s at 0.87 s on the seed-000 rig). The centred
    /// difference of the alternating part is `2c`, bounded; of the smooth
    /// part it is `h ȧ` as before (the same O(h³) Newmark term).
    fn jerk_increment(&self, i: usize) -> f64 {
        if self.undamped() && self.stats.steps > 0 {
            0.5 * (self.vdot1[i] - self.vdot_prev[i])
        } else {
            self.a1[i] - self.a[i]
        }
    }

    /// Whether the spurious root −α_m/(1 − α_m) is on the unit circle
    /// (ρ∞ = 1).
    fn undamped(&self) -> bool {
        self.c.alpha_m >= 0.5 - 1e-12
    }

    fn worst_error_coordinate(&self, h: f64, rtol: f64, atol: f64) -> usize {
        let k = h * h * (self.c.beta - 1.0 / 6.0).abs();
        let mut best = (0, 0.0f64);
        for i in 0..self.sizes.n_v {
            let e = k * self.jerk_increment(i);
            let sc = atol + rtol * (self.disp[i] + self.hdq[i]).abs().max(self.disp[i].abs());
            if (e / sc).abs() > best.1 {
                best = (i, (e / sc).abs());
            }
        }
        best.0
    }

    fn error_estimate(&self, h: f64, rtol: f64, atol: f64) -> f64 {
        let nv = self.sizes.n_v;
        if nv == 0 {
            return 0.0;
        }
        let k = h * h * (self.c.beta - 1.0 / 6.0).abs();
        let mut s = 0.0;
        for i in 0..nv {
            let e = k * self.jerk_increment(i);
            let sc = atol + rtol * (self.disp[i] + self.hdq[i]).abs().max(self.disp[i].abs());
            s += (e / sc) * (e / sc);
        }
        (s / nv as f64).sqrt()
    }

    /// Integrates to `t_end`, calling `observer` after every accepted step.
    /// On error the state stays at the last accepted step (and the observer
    /// has seen every step up to it).
    pub fn run<D: Dae, F: FnMut(&StateView<'_>)>(
        &mut self,
        dae: &mut D,
        t_end: f64,
        mut observer: F,
    ) -> Result<()> {
        self.run_while(dae, t_end, |s| {
            observer(s);
            true
        })
        .map(|_| ())
    }

    /// As [`GenAlpha::run`], but stops after the first accepted step at
    /// which `observer` returns `false` (an interrupt); `Ok(true)` when
    /// `t_end` was reached.
    pub fn run_while<D: Dae, F: FnMut(&StateView<'_>) -> bool>(
        &mut self,
        dae: &mut D,
        t_end: f64,
        mut observer: F,
    ) -> Result<bool> {
        match self.opts.control {
            StepControl::Fixed => {
                let span = t_end - self.t;
                if span <= 0.0 {
                    return Ok(true);
                }
                let n = ((span / self.opts.h) - 1e-9).ceil().max(1.0) as usize;
                let h = span / n as f64;
                let t0 = self.t;
                for k in 0..n {
                    self.step(dae, h)?;
                    self.t = if k + 1 == n {
                        t_end
                    } else {
                        t0 + (k + 1) as f64 * h
                    };
                    if !observer(&self.state()) {
                        return Ok(k + 1 == n);
                    }
                }
                Ok(true)
            }
            StepControl::Adaptive {
                rtol,
                atol,
                h_min,
                h_max,
            } => {
                let mut h = self.h_next.min(h_max);
                while self.t < t_end {
                    // The last step lands on t_end; a remainder of less than
                    // 2h is split into two equal steps instead of leaving a
                    // sliver (rounding of t_end − t would otherwise give a
                    // step of 1e-16 s after a full one).
                    let rest = t_end - self.t;
                    let last = rest <= h * (1.0 + 1e-9);
                    let h_try = if last {
                        rest
                    } else if rest < 2.0 * h {
                        0.5 * rest
                    } else {
                        h
                    };
                    match self.attempt(dae, h_try)? {
                        Attempt::Converged => {
                            let err = self.error_estimate(h_try, rtol, atol);
                            let fac = (0.9 * err.max(1e-10).powf(-1.0 / 3.0)).clamp(0.2, 2.0);
                            if err <= 1.0 {
                                self.accept(dae, h_try)?;
                                if last {
                                    self.t = t_end;
                                }
                                if !observer(&self.state()) {
                                    return Ok(self.t >= t_end);
                                }
                                // A step shortened to fit the interval keeps
                                // the proposal it was cut from unless its
                                // error asks for less.
                                let h_new = h_try * fac;
                                h = if h_try < h && fac >= 1.0 {
                                    h_new.max(h)
                                } else {
                                    h_new
                                }
                                .min(h_max);
                                self.h_next = h;
                            } else {
                                self.stats.rejected_error += 1;
                                h = h_try * fac;
                                self.h_next = h;
                                if h < h_min {
                                    return Err(MbdError::StepTooSmall {
                                        t: self.t,
                                        h,
                                        h_min,
                                        error: err,
                                        iteration: 0,
                                        residual: 0.0,
                                        location: format!(
                                            "largest error estimate in {}",
                                            dae.coordinate_name(
                                                self.worst_error_coordinate(h_try, rtol, atol)
                                            )
                                        ),
                                    });
                                }
                            }
                        }
                        Attempt::Failed {
                            iteration,
                            residual,
                            location,
                        } => {
                            self.stats.rejected_newton += 1;
                            h = h_try * 0.25;
                            self.h_next = h;
                            if h < h_min {
                                return Err(MbdError::StepTooSmall {
                                    t: self.t,
                                    h,
                                    h_min,
                                    error: f64::NAN,
                                    iteration,
                                    residual,
                                    location,
                                });
                            }
                        }
                    }
                }
                Ok(true)
            }
        }
    }
}

fn norm_inf(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}
