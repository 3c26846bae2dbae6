//! Nonlinear least squares: a Levenberg–Marquardt method with parameter
//! bounds by transformation, Moré scaling, a parallel finite-difference
//! Jacobian, and a statistical report (standard uncertainties,
//! correlations, identifiability).
//!
//! The problem: find `p` minimising `½ Σ (wᵢ rᵢ(p))²`, where `r` is a user
//! closure (`p → residuals`), `w` optional weights (`1/σᵢ` for a residual
//! with standard deviation `σᵢ`).
//!
//! # Method
//! - **Bounds** by a smooth change of variables `p = g(u)` (MINUIT's and
//!   lmfit's approach): `Positive` and one-sided bounds by `exp`, intervals
//!   by the logistic function. The solver works on the unconstrained `u`.
//! - **Step**: `(JᵀJ + μ D²) h = −Jᵀr`, solved through the SVD of the scaled
//!   Jacobian `J D⁻¹ = U S Vᵀ`, so `h = −D⁻¹ V diag(s/(s²+μ)) Uᵀ r`. The
//!   normal equations are never formed (their condition number is the
//!   square of J's), and one SVD serves every damping trial.
//! - **Scaling** `D = diag(max over iterations of ‖J_j‖)` (Moré 1978,
//!   "The Levenberg–Marquardt algorithm: implementation and theory",
//!   LNM 630), which makes the iterates invariant to the units of `p`.
//! - **Damping** by the gain ratio ρ = actual/predicted reduction
//!   (Nielsen 1999, IMM-REP-1999-05; Madsen, Nielsen & Tingleff 2004,
//!   "Methods for non-linear least squares problems", eq. 3.16): accept if
//!   ρ > 10⁻⁴ and set `μ ← μ·max(⅓, 1 − (2ρ − 1)³)`, else `μ ← μ·ν, ν ← 2ν`;
//!   `μ₀ = τ max sᵢ²`. Where the predicted gain is below the rounding level
//!   of the cost, a step that does not raise the cost is taken (at most 20 in a row, each with μ/10).
//! - **Convergence** (MINPACK's tests): relative reduction of the cost, both
//!   actual and predicted, below `ftol`; scaled step below
//!   `xtol (‖D u‖ + xtol)`; largest cosine between `r` and a column of `J`
//!   below `gtol`; an exactly zero residual.
//! - **Uncertainty**: at the solution the Jacobian in physical parameters
//!   (`J_p`, central differences unless an analytic one is given), with
//!   columns normalised; `Cov = σ² (J_pᵀ J_p)⁻¹` through the SVD, with
//!   `σ² = Σ(w r)² / (n − p)` (the NIST StRD convention). Singular values
//!   below `rank_rtol · s_max` are the free directions: the combination of
//!   parameters along which the residual does not change. They are named
//!   in the report, and the parameters that take part in them get an
//!   infinite uncertainty instead of a meaningless number.

use std::fmt;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{DiagnoseError, Result};

/// The admissible range of a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Bound {
    /// Any real value.
    Free,
    /// `p > 0` (`p = exp u`): stiffnesses, inertias, damping coefficients.
    Positive,
    /// `p > a` (`p = a + exp u`).
    Lower(f64),
    /// `p < b` (`p = b − exp u`).
    Upper(f64),
    /// `a < p < b` (`p = a + (b − a)/(1 + exp(−u))`).
    Interval(f64, f64),
}

impl Bound {
    fn check(&self, name: &str, p: f64) -> Result<()> {
        let err = |reason: String| {
            Err(DiagnoseError::Parameter {
                name: name.to_string(),
                reason,
            })
        };
        if !p.is_finite() {
            return err(format!("initial value {p} is not finite"));
        }
        match *self {
            Bound::Free => Ok(()),
            Bound::Positive if p > 0.0 => Ok(()),
            Bound::Positive => err(format!("initial value {p} must be > 0 (bound Positive)")),
            Bound::Lower(a) if a.is_finite() && p > a => Ok(()),
            Bound::Lower(a) => err(format!("initial value {p} must be > lower bound {a}")),
            Bound::Upper(b) if b.is_finite() && p < b => Ok(()),
            Bound::Upper(b) => err(format!("initial value {p} must be < upper bound {b}")),
            Bound::Interval(a, b) if !(a.is_finite() && b.is_finite() && a < b) => {
                err(format!("interval [{a}, {b}] is empty or not finite"))
            }
            Bound::Interval(a, b) if p > a && p < b => Ok(()),
            Bound::Interval(a, b) => err(format!(
                "initial value {p} must lie strictly inside ({a}, {b})"
            )),
        }
    }

    fn to_internal(self, p: f64) -> f64 {
        match self {
            Bound::Free => p,
            Bound::Positive => p.ln(),
            Bound::Lower(a) => (p - a).ln(),
            Bound::Upper(b) => (b - p).ln(),
            Bound::Interval(a, b) => ((p - a) / (b - p)).ln(),
        }
    }

    fn to_physical(self, u: f64) -> f64 {
        match self {
            Bound::Free => u,
            Bound::Positive => u.exp(),
            Bound::Lower(a) => a + u.exp(),
            Bound::Upper(b) => b - u.exp(),
            Bound::Interval(a, b) => a + (b - a) * logistic(u),
        }
    }

    /// dp/du.
    fn derivative(self, u: f64) -> f64 {
        match self {
            Bound::Free => 1.0,
            Bound::Positive | Bound::Lower(_) => u.exp(),
            Bound::Upper(_) => -u.exp(),
            Bound::Interval(a, b) => {
                let s = logistic(u);
                (b - a) * s * (1.0 - s)
            }
        }
    }
}

fn logistic(u: f64) -> f64 {
    if u >= 0.0 {
        1.0 / (1.0 + (-u).exp())
    } else {
        let e = u.exp();
        e / (1.0 + e)
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Name used in reports (`element.field` for model parameters).
    pub name: String,
    /// Starting value (physical units).
    pub initial: f64,
    /// Admissible range.
    pub bound: Bound,
    /// Typical magnitude, used for the finite-difference step of a `Free`
    /// parameter near zero; default `10⁻³ |initial|` (or 1 if that is 0).
    pub typical: Option<f64>,
}

impl Parameter {
    /// An unbounded parameter.
    pub fn free(name: &str, initial: f64) -> Self {
        Self {
            name: name.to_string(),
            initial,
            bound: Bound::Free,
            typical: None,
        }
    }
    /// A strictly positive parameter (log transform).
    pub fn positive(name: &str, initial: f64) -> Self {
        Self {
            bound: Bound::Positive,
            ..Self::free(name, initial)
        }
    }
    /// A parameter in the open interval `(lower, upper)`.
    pub fn interval(name: &str, initial: f64, lower: f64, upper: f64) -> Self {
        Self {
            bound: Bound::Interval(lower, upper),
            ..Self::free(name, initial)
        }
    }
    /// Parse a command-line parameter: `NAME=VALUE` (free), or with a bound
    /// after a colon: `NAME=VALUE:positive`, `NAME=VALUE:LO..HI`,
    /// `NAME=VALUE:>LO`, `NAME=VALUE:<HI`. The initial value is checked
    /// against the bound.
    pub fn parse(spec: &str) -> Result<Self> {
        let err = |reason: String| DiagnoseError::Spec {
            item: spec.to_string(),
            reason,
        };
        let (name, rhs) = spec
            .split_once('=')
            .ok_or_else(|| err("expected NAME=VALUE[:positive|:LO..HI|:>LO|:<HI]".into()))?;
        let name = name.trim();
        if name.is_empty() {
            return Err(err("empty parameter name".into()));
        }
        let (value, bound) = match rhs.split_once(':') {
            Some((v, b)) => (v, Some(b.trim())),
            None => (rhs, None),
        };
        let num = |what: &str, s: &str| -> Result<f64> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(format!("{what} {:?} is not a finite number", s.trim())))
        };
        let initial = num("value", value)?;
        let bound = match bound {
            None | Some("free") => Bound::Free,
            Some("positive") => Bound::Positive,
            Some(b) if b.starts_with('>') => Bound::Lower(num("lower bound", &b[1..])?),
            Some(b) if b.starts_with('<') => Bound::Upper(num("upper bound", &b[1..])?),
            Some(b) => match b.split_once("..") {
                Some((lo, hi)) => Bound::Interval(num("lower bound", lo)?, num("upper bound", hi)?),
                None => {
                    return Err(err(format!(
                        "bound {b:?}: use positive, free, LO..HI, >LO or <HI"
                    )))
                }
            },
        };
        bound.check(name, initial)?;
        Ok(Self {
            name: name.to_string(),
            initial,
            bound,
            typical: None,
        })
    }

    /// Set the typical magnitude (finite-difference scale).
    #[must_use]
    pub fn with_typical(mut self, typical: f64) -> Self {
        self.typical = Some(typical);
        self
    }

    /// Scale of the internal variable for finite-difference steps.
    fn step_scale(&self, u: f64) -> f64 {
        match self.bound {
            Bound::Free => {
                let typ = self.typical.map(f64::abs).unwrap_or_else(|| {
                    if self.initial != 0.0 {
                        1e-3 * self.initial.abs()
                    } else {
                        1.0
                    }
                });
                u.abs().max(typ)
            }
            _ => u.abs().max(1.0),
        }
    }
}

/// Finite-difference scheme for the Jacobian during the iterations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Difference {
    /// `(r(u + h) − r(u))/h`, `h = √ε·scale`: p model runs per Jacobian.
    Forward,
    /// `(r(u + h) − r(u − h))/2h`, `h = ε^⅓·scale`: 2p runs, error O(h²).
    Central,
}

/// Solver settings. `Default` suits simulation models (cost test at
/// 10⁻¹², step test at 10⁻¹⁰); [`LmOptions::precise`] runs to rounding level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LmOptions {
    /// Largest number of accepted steps.
    pub max_iterations: usize,
    /// Largest number of model evaluations (all kinds).
    pub max_evaluations: usize,
    /// Relative cost reduction (actual and predicted) that ends the run.
    pub ftol: f64,
    /// Relative scaled step that ends the run.
    pub xtol: f64,
    /// Largest cosine between the residual and a Jacobian column that ends
    /// the run.
    pub gtol: f64,
    /// Finite differences during the iterations (the final uncertainty
    /// analysis always uses central differences).
    pub difference: Difference,
    /// Singular values of the column-normalised Jacobian below
    /// `rank_rtol · s_max` count as zero (free directions).
    pub rank_rtol: f64,
    /// Scale the covariance by `σ² = SSR/(n − p)` (true: the weights are
    /// relative); false when the weights are exact `1/σᵢ`.
    pub scale_covariance: bool,
    /// Initial damping `μ₀ = τ · max sᵢ²` of the scaled Jacobian.
    pub tau: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            max_evaluations: 50_000,
            ftol: 1e-12,
            xtol: 1e-10,
            gtol: 1e-10,
            difference: Difference::Central,
            rank_rtol: 1e-7,
            scale_covariance: true,
            tau: 1e-3,
        }
    }
}

impl LmOptions {
    /// Tolerances at the rounding level (cost test off): the iterations go
    /// on until the step itself vanishes. For reference problems (NIST
    /// StRD); for simulation models the defaults are enough.
    pub fn precise() -> Self {
        Self {
            ftol: 0.0,
            xtol: 1e-15,
            gtol: 1e-15,
            ..Self::default()
        }
    }
}

/// Why the iterations stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Termination {
    /// Actual and predicted relative reduction of the cost below `ftol`.
    CostConverged,
    /// Scaled step below `xtol`.
    StepConverged,
    /// Residual orthogonal to the Jacobian columns within `gtol`.
    GradientConverged,
    /// The residual is exactly zero.
    ZeroResidual,
    /// `max_iterations` reached.
    MaxIterations,
    /// `max_evaluations` reached.
    MaxEvaluations,
    /// The damping grew without bound: no step reduces the cost (last model
    /// failure, if any, in the string).
    NoProgress(String),
}

impl Termination {
    /// True for the convergence criteria (not a limit or a stall).
    pub fn converged(&self) -> bool {
        matches!(
            self,
            Termination::CostConverged
                | Termination::StepConverged
                | Termination::GradientConverged
                | Termination::ZeroResidual
        )
    }
}

/// A direction in parameter space along which the residual does not change
/// (to the rank tolerance): these parameters cannot be told apart by the
/// data, only their combination can.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FreeDirection {
    /// `s_i / s_max` of the column-normalised Jacobian.
    pub singular_value_ratio: f64,
    /// `(name, δp/|p|)` (relative change; absolute where `p = 0`),
    /// normalised to a largest magnitude of 1, small components dropped.
    pub components: Vec<(String, f64)>,
}

impl fmt::Display for FreeDirection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let terms: Vec<String> = self
            .components
            .iter()
            .map(|(n, c)| format!("{c:+.3} δ{n}/{n}"))
            .collect();
        write!(
            f,
            "not identifiable: the residual does not change along ({}) (s/s_max = {:.1e}); \
             fix one of these parameters or add a target that separates them",
            terms.join(", "),
            self.singular_value_ratio
        )
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    pub names: Vec<String>,
    pub initial: Vec<f64>,
    /// Fitted values (physical units).
    pub values: Vec<f64>,
    /// Standard uncertainties `√Cov_jj`; infinite for a parameter in a free
    /// direction; NaN for a parameter at a bound (held fixed there for the
    /// analysis) and when `n ≤ p` with the covariance scaled.
    pub std_errors: Vec<f64>,
    /// Covariance matrix, row-major `p × p`.
    pub covariance: Vec<Vec<f64>>,
    /// Correlation matrix, row-major `p × p` (NaN where undefined).
    pub correlation: Vec<Vec<f64>>,
    /// Parameters whose transform is saturated (value at a bound).
    pub at_bound: Vec<bool>,
    /// `‖w r‖` at the initial values.
    pub residual_norm_initial: f64,
    /// `‖w r‖` at the fitted values.
    pub residual_norm_final: f64,
    /// `Σ (w r)²` at the fitted values.
    pub sum_of_squares: f64,
    /// Residual standard deviation `√(SSR/(n − p))`.
    pub residual_std: f64,
    /// Number of residuals.
    pub n_residuals: usize,
    /// Accepted steps.
    pub iterations: usize,
    /// Model evaluations (including those of finite differences).
    pub evaluations: usize,
    /// Jacobian evaluations.
    pub jacobians: usize,
    pub termination: Termination,
    /// Singular values of the column-normalised final Jacobian, descending.
    pub singular_values: Vec<f64>,
    /// Free directions (empty when all parameters are identifiable).
    pub free_directions: Vec<FreeDirection>,
}

impl FitReport {
    /// True when every parameter is identifiable.
    pub fn identifiable(&self) -> bool {
        self.free_directions.is_empty()
    }
    /// The fitted value of a parameter by name.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i])
    }
}

impl fmt::Display for FitReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<24} {:>16} {:>16} {:>14} {:>8}",
            "parameter", "initial", "fitted", "std. unc.", "rel."
        )?;
        for i in 0..self.names.len() {
            let rel = self.std_errors[i] / self.values[i].abs();
            writeln!(
                f,
                "{:<24} {:>16.9e} {:>16.9e} {:>14.6e} {:>7.2}%{}",
                self.names[i],
                self.initial[i],
                self.values[i],
                self.std_errors[i],
                100.0 * rel,
                if self.at_bound[i] { "  (at bound)" } else { "" }
            )?;
        }
        writeln!(
            f,
            "residual norm {:.6e} -> {:.6e} ({} residuals, {} iterations, {} evaluations, {:?})",
            self.residual_norm_initial,
            self.residual_norm_final,
            self.n_residuals,
            self.iterations,
            self.evaluations,
            self.termination
        )?;
        for a in 0..self.names.len() {
            for b in a + 1..self.names.len() {
                let r = self.correlation[a][b];
                if r.abs() > 0.95 {
                    writeln!(
                        f,
                        "strongly correlated: {} and {} (ρ = {r:+.4})",
                        self.names[a], self.names[b]
                    )?;
                }
            }
        }
        for d in &self.free_directions {
            writeln!(f, "{d}")?;
        }
        Ok(())
    }
}

/// A residual closure: physical parameters → residual vector, or the reason
/// the model failed (a failed trial step is rejected, not fatal).
pub type ResidualFn<'a> = dyn Fn(&[f64]) -> std::result::Result<Vec<f64>, String> + Sync + 'a;
/// An analytic Jacobian `∂r/∂p` (n × p, physical parameters, unweighted).
pub type JacobianFn<'a> = dyn Fn(&[f64]) -> std::result::Result<DMatrix<f64>, String> + Sync + 'a;

/// A least-squares problem: parameters, residual closure, optional analytic
/// Jacobian and weights.
pub struct Problem<'a> {
    pub params: Vec<Parameter>,
    residual: Box<ResidualFn<'a>>,
    jacobian: Option<Box<JacobianFn<'a>>>,
    weights: Option<Vec<f64>>,
}

impl<'a> Problem<'a> {
    /// A problem with residuals from `residual`.
    pub fn new<F>(params: Vec<Parameter>, residual: F) -> Self
    where
        F: Fn(&[f64]) -> std::result::Result<Vec<f64>, String> + Sync + 'a,
    {
        Self {
            params,
            residual: Box::new(residual),
            jacobian: None,
            weights: None,
        }
    }
    /// Use an analytic Jacobian `∂r/∂p` instead of finite differences.
    #[must_use]
    pub fn with_jacobian<J>(mut self, jacobian: J) -> Self
    where
        J: Fn(&[f64]) -> std::result::Result<DMatrix<f64>, String> + Sync + 'a,
    {
        self.jacobian = Some(Box::new(jacobian));
        self
    }
    /// Multiply residual `i` by `weights[i]` (`1/σᵢ`).
    #[must_use]
    pub fn with_weights(mut self, weights: Vec<f64>) -> Self {
        self.weights = Some(weights);
        self
    }
}

fn fmt_params(names: &[Parameter], p: &[f64]) -> String {
    names
        .iter()
        .zip(p)
        .map(|(n, v)| format!("{} = {v:e}", n.name))
        .collect::<Vec<_>>()
        .join(", ")
}

struct Evaluator<'p, 'a> {
    problem: &'p Problem<'a>,
    n: usize,
    evaluations: AtomicUsize,
}

impl Evaluator<'_, '_> {
    fn physical(&self, u: &[f64]) -> Vec<f64> {
        self.problem
            .params
            .iter()
            .zip(u)
            .map(|(p, &x)| p.bound.to_physical(x))
            .collect()
    }

    /// Weighted residuals at internal `u`.
    fn eval(&self, u: &[f64]) -> std::result::Result<DVector<f64>, String> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let p = self.physical(u);
        let r = (self.problem.residual)(&p)?;
        if r.len() != self.n {
            return Err(format!(
                "the model returned {} residuals, {} at the first evaluation",
                r.len(),
                self.n
            ));
        }
        let mut r = DVector::from_vec(r);
        if let Some(w) = &self.problem.weights {
            for (ri, wi) in r.iter_mut().zip(w) {
                *ri *= wi;
            }
        }
        if let Some(i) = r.iter().position(|x| !x.is_finite()) {
            return Err(format!("residual {i} is {}", r[i]));
        }
        Ok(r)
    }

    /// Jacobian of the weighted residuals with respect to `u`.
    fn jacobian(
        &self,
        u: &[f64],
        r0: &DVector<f64>,
        scheme: Difference,
    ) -> std::result::Result<DMatrix<f64>, String> {
        let m = u.len();
        if let Some(jf) = &self.problem.jacobian {
            let p = self.physical(u);
            let mut j = jf(&p)?;
            if j.nrows() != self.n || j.ncols() != m {
                return Err(format!(
                    "analytic Jacobian is {}x{}, expected {}x{}",
                    j.nrows(),
                    j.ncols(),
                    self.n,
                    m
                ));
            }
            if let Some(w) = &self.problem.weights {
                for (i, wi) in w.iter().enumerate() {
                    for c in 0..m {
                        j[(i, c)] *= wi;
                    }
                }
            }
            for c in 0..m {
                let d = self.problem.params[c].bound.derivative(u[c]);
                for i in 0..self.n {
                    j[(i, c)] *= d;
                }
            }
            return Ok(j);
        }
        let c = match scheme {
            Difference::Forward => f64::EPSILON.sqrt(),
            Difference::Central => f64::EPSILON.cbrt(),
        };
        let cols: Vec<std::result::Result<DVector<f64>, String>> = (0..m)
            .into_par_iter()
            .map(|k| {
                let h0 = c * self.problem.params[k].step_scale(u[k]);
                let mut up = u.to_vec();
                up[k] = u[k] + h0;
                let hp = up[k] - u[k];
                match scheme {
                    Difference::Forward => match self.eval(&up) {
                        Ok(rp) => Ok((rp - r0) / hp),
                        Err(_) => {
                            // One-sided the other way (e.g. a model that
                            // fails just past a physical limit).
                            let mut um = u.to_vec();
                            um[k] = u[k] - h0;
                            let hm = u[k] - um[k];
                            let rm = self.eval(&um)?;
                            Ok((r0 - rm) / hm)
                        }
                    },
                    Difference::Central => {
                        let mut um = u.to_vec();
                        um[k] = u[k] - h0;
                        let hm = u[k] - um[k];
                        match (self.eval(&up), self.eval(&um)) {
                            (Ok(rp), Ok(rm)) => Ok((rp - rm) / (hp + hm)),
                            (Ok(rp), Err(_)) => Ok((rp - r0) / hp),
                            (Err(_), Ok(rm)) => Ok((r0 - rm) / hm),
                            (Err(e), Err(_)) => Err(e),
                        }
                    }
                }
            })
            .collect();
        let mut j = DMatrix::zeros(self.n, m);
        for (k, col) in cols.into_iter().enumerate() {
            let col = col.map_err(|e| {
                format!(
                    "finite difference of {} failed: {e}",
                    self.problem.params[k].name
                )
            })?;
            j.set_column(k, &col);
        }
        Ok(j)
    }
}

/// Thin SVD of an `n × p` matrix (rows padded with zeros when `n < p`),
/// returning `(U (n'×p), s (p), V (p×p))`.
fn thin_svd(a: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>) {
    let (n, p) = a.shape();
    let a = if n < p {
        let mut b = DMatrix::zeros(p, p);
        b.view_mut((0, 0), (n, p)).copy_from(a);
        b
    } else {
        a.clone()
    };
    let svd = a.svd(true, true);
    let u = svd.u.expect("svd computed with u");
    let v = svd.v_t.expect("svd computed with v").transpose();
    (u, svd.singular_values, v)
}

/// Solve the least-squares problem.
///
/// Errors: a parameter outside its bounds; a model failure or non-finite
/// residuals at the initial point; a Jacobian that cannot be evaluated at
/// an accepted point. A model failure at a trial point only rejects that
/// step.
pub fn solve(problem: &Problem<'_>, options: &LmOptions) -> Result<FitReport> {
    let start: Vec<f64> = problem.params.iter().map(|p| p.initial).collect();
    solve_from(problem, &start, options)
}

/// The fits of a multi-start run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MultiStart {
    /// The fit with the smallest sum of squares among the converged ones
    /// (among all, if none converged).
    pub best: FitReport,
    /// Index of `best` in the starts.
    pub best_start: usize,
    /// Sum of squares reached from each start (NaN where the fit failed).
    pub sums_of_squares: Vec<f64>,
}

/// Solve from several starting points in parallel and keep the best: the
/// remedy for starts that end on a plateau or in a local minimum (NIST
/// BoxBOD start 1, swapped mode pairs). Each start is a full parameter
/// vector (physical units) inside the bounds.
pub fn solve_multistart(
    problem: &Problem<'_>,
    starts: &[Vec<f64>],
    options: &LmOptions,
) -> Result<MultiStart> {
    if starts.is_empty() {
        return Err(DiagnoseError::Residual {
            reason: "no starting points".into(),
        });
    }
    let fits: Vec<Result<FitReport>> = starts
        .par_iter()
        .map(|s| solve_from(problem, s, options))
        .collect();
    let sums_of_squares: Vec<f64> = fits
        .iter()
        .map(|f| f.as_ref().map_or(f64::NAN, |r| r.sum_of_squares))
        .collect();
    let pick = |converged_only: bool| {
        fits.iter()
            .enumerate()
            .filter_map(|(i, f)| f.as_ref().ok().map(|r| (i, r)))
            .filter(|(_, r)| !converged_only || r.termination.converged())
            .min_by(|a, b| a.1.sum_of_squares.total_cmp(&b.1.sum_of_squares))
            .map(|(i, _)| i)
    };
    let Some(best_start) = pick(true).or_else(|| pick(false)) else {
        // Every start failed: return the first error.
        return Err(fits.into_iter().find_map(|f| f.err()).expect("a failure"));
    };
    let best = fits
        .into_iter()
        .nth(best_start)
        .expect("index in range")
        .expect("picked a success");
    Ok(MultiStart {
        best,
        best_start,
        sums_of_squares,
    })
}

/// Solve starting from `start` (physical units) instead of the parameters'
/// `initial` values.
pub fn solve_from(problem: &Problem<'_>, start: &[f64], options: &LmOptions) -> Result<FitReport> {
    let params = &problem.params;
    let m = params.len();
    if start.len() != m {
        return Err(DiagnoseError::Parameter {
            name: String::new(),
            reason: format!("{} starting values for {m} parameters", start.len()),
        });
    }
    if m == 0 {
        return Err(DiagnoseError::Parameter {
            name: String::new(),
            reason: "no parameters to fit".into(),
        });
    }
    for (i, p) in params.iter().enumerate() {
        p.bound.check(&p.name, start[i])?;
        if params[..i].iter().any(|q| q.name == p.name) {
            return Err(DiagnoseError::Parameter {
                name: p.name.clone(),
                reason: "named twice".into(),
            });
        }
    }
    let initial: Vec<f64> = start.to_vec();
    let r_first =
        (problem.residual)(&initial).map_err(|reason| DiagnoseError::InitialEvaluation {
            params: fmt_params(params, &initial),
            reason,
        })?;
    let n = r_first.len();
    if n == 0 {
        return Err(DiagnoseError::Residual {
            reason: "the model returned no residuals".into(),
        });
    }
    if let Some(w) = &problem.weights {
        if w.len() != n {
            return Err(DiagnoseError::Residual {
                reason: format!("{} weights for {n} residuals", w.len()),
            });
        }
    }
    let ev = Evaluator {
        problem,
        n,
        evaluations: AtomicUsize::new(1),
    };
    let mut u: Vec<f64> = params
        .iter()
        .zip(start)
        .map(|(p, &x)| p.bound.to_internal(x))
        .collect();
    let mut r = ev
        .eval(&u)
        .map_err(|reason| DiagnoseError::InitialEvaluation {
            params: fmt_params(params, &initial),
            reason,
        })?;
    let residual_norm_initial = r.norm();
    let mut cost = 0.5 * r.norm_squared();
    let jac_err = |e: String| DiagnoseError::Residual {
        reason: format!("Jacobian: {e}"),
    };
    let mut jac = ev.jacobian(&u, &r, options.difference).map_err(jac_err)?;
    let mut jacobians = 1usize;
    let mut d: Vec<f64> = (0..m)
        .map(|k| {
            let c = jac.column(k).norm();
            if c > 0.0 {
                c
            } else {
                1.0
            }
        })
        .collect();
    let mut mu = -1.0f64;
    let mut nu = 2.0f64;
    let mut polish_steps = 0usize;
    let mut iterations = 0usize;
    let mut last_failure = String::new();

    let termination = 'outer: loop {
        if cost == 0.0 {
            break Termination::ZeroResidual;
        }
        if iterations >= options.max_iterations {
            break Termination::MaxIterations;
        }
        for k in 0..m {
            d[k] = d[k].max(jac.column(k).norm());
        }
        let mut js = jac.clone();
        for k in 0..m {
            js.column_mut(k).scale_mut(1.0 / d[k]);
        }
        // Gradient test: cosines between r and the columns of J.
        let rn = r.norm();
        let gcos = (0..m)
            .map(|k| {
                let c = js.column(k);
                let cn = c.norm();
                if cn == 0.0 {
                    0.0
                } else {
                    (c.dot(&r) / (cn * rn)).abs()
                }
            })
            .fold(0.0, f64::max);
        if gcos <= options.gtol {
            break Termination::GradientConverged;
        }
        let (uu, s, vv) = thin_svd(&js);
        let rr = if uu.nrows() > n {
            let mut x = DVector::zeros(uu.nrows());
            x.rows_mut(0, n).copy_from(&r);
            x
        } else {
            r.clone()
        };
        let utr = uu.transpose() * rr;
        let du_norm: f64 = (0..m).map(|k| (d[k] * u[k]).powi(2)).sum::<f64>().sqrt();
        if mu < 0.0 {
            let smax = s.iter().fold(0.0f64, |a, &b| a.max(b));
            mu = options.tau * smax * smax;
            if mu == 0.0 {
                mu = options.tau;
            }
        }
        loop {
            if ev.evaluations.load(Ordering::Relaxed) >= options.max_evaluations {
                break 'outer Termination::MaxEvaluations;
            }
            let coef = DVector::from_iterator(
                s.len(),
                s.iter().zip(utr.iter()).map(|(&si, &gi)| {
                    let den = si * si + mu;
                    if den > 0.0 {
                        -si / den * gi
                    } else {
                        0.0
                    }
                }),
            );
            let hs = &vv * coef;
            let hs_norm = hs.norm();
            let h: Vec<f64> = (0..m).map(|k| hs[k] / d[k]).collect();
            let u_new: Vec<f64> = u.iter().zip(&h).map(|(a, b)| a + b).collect();
            if u_new == u || hs_norm <= options.xtol * (du_norm + options.xtol) {
                break 'outer Termination::StepConverged;
            }
            let jh = &jac * DVector::from_vec(h.clone());
            let pred = -(r.dot(&jh)) - 0.5 * jh.norm_squared();
            match ev.eval(&u_new) {
                Ok(r_new) => {
                    let cost_new = 0.5 * r_new.norm_squared();
                    let actual = cost - cost_new;
                    let rho = if pred > 0.0 { actual / pred } else { -1.0 };
                    // Below the rounding level of the cost the gain ratio is
                    // noise: a step whose predicted gain is that small and
                    // that does not raise the cost beyond rounding is the
                    // polishing step.
                    let noise = 1e3 * f64::EPSILON * cost;
                    let polish = pred.abs() <= noise && cost_new <= cost + noise;
                    if rho > 1e-4 || polish {
                        let small = actual <= options.ftol * cost && pred <= options.ftol * cost;
                        u = u_new;
                        r = r_new;
                        cost = cost_new;
                        iterations += 1;
                        if rho > 1e-4 {
                            mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                        } else {
                            mu /= 10.0;
                        }
                        if pred.abs() <= noise {
                            polish_steps += 1;
                            if polish_steps >= 20 {
                                break 'outer Termination::StepConverged;
                            }
                        } else {
                            polish_steps = 0;
                        }
                        nu = 2.0;
                        if small {
                            break 'outer Termination::CostConverged;
                        }
                        jac = ev.jacobian(&u, &r, options.difference).map_err(jac_err)?;
                        jacobians += 1;
                        break;
                    }
                    if pred <= options.ftol * cost && actual.abs() <= options.ftol * cost {
                        break 'outer Termination::CostConverged;
                    }
                }
                Err(e) => last_failure = e,
            }
            mu *= nu;
            nu *= 2.0;
            if !mu.is_finite() || mu > 1e300 || nu > 1e300 {
                break 'outer Termination::NoProgress(last_failure);
            }
        }
    };

    // Statistical analysis at the solution, in physical parameters.
    let values = ev.physical(&u);
    let mut jp = ev.jacobian(&u, &r, Difference::Central).map_err(jac_err)?;
    jacobians += 1;
    let mut at_bound = vec![false; m];
    for k in 0..m {
        let dk = params[k].bound.derivative(u[k]);
        let scale = values[k].abs().max(1e-300);
        if params[k].bound != Bound::Free && dk.abs() < 1e-12 * scale {
            at_bound[k] = true;
        }
        if dk != 0.0 {
            jp.column_mut(k).scale_mut(1.0 / dk);
        }
    }
    let ssr = r.norm_squared();
    let dof = n.saturating_sub(m);
    let sigma2 = if !options.scale_covariance {
        1.0
    } else if dof > 0 {
        ssr / dof as f64
    } else {
        f64::NAN
    };
    // A parameter held at a bound is fixed there for the analysis: its
    // column is dropped (zeroed and excluded from the free directions).
    for k in 0..m {
        if at_bound[k] {
            jp.column_mut(k).fill(0.0);
        }
    }
    let colnorm: Vec<f64> = (0..m).map(|k| jp.column(k).norm()).collect();
    let mut jn = jp.clone();
    for k in 0..m {
        if colnorm[k] > 0.0 {
            jn.column_mut(k).scale_mut(1.0 / colnorm[k]);
        }
    }
    let (_, s, vv) = thin_svd(&jn);
    let mut order: Vec<usize> = (0..s.len()).collect();
    order.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
    let smax = s[order[0]];
    let mut cov = DMatrix::<f64>::zeros(m, m);
    let mut free_directions = Vec::new();
    let mut in_free = vec![false; m];
    for &i in &order {
        let v = vv.column(i);
        if s[i] > options.rank_rtol * smax && smax > 0.0 {
            cov += (v * v.transpose()) / (s[i] * s[i]);
        } else if (0..m).all(|k| at_bound[k] || v[k].abs() <= 0.05) {
            // The null direction of a dropped (at-bound) column.
        } else {
            // Physical direction δp_k = v_k / c_k, expressed relative to p.
            let mut comp: Vec<f64> = (0..m)
                .map(|k| {
                    let dp = if colnorm[k] > 0.0 {
                        v[k] / colnorm[k]
                    } else {
                        v[k]
                    };
                    if values[k] != 0.0 {
                        dp / values[k].abs()
                    } else {
                        dp
                    }
                })
                .collect();
            let big = comp.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
            let lead = comp
                .iter()
                .copied()
                .find(|c| c.abs() > 0.5 * big)
                .unwrap_or(1.0);
            for c in &mut comp {
                *c /= big * lead.signum();
            }
            for k in 0..m {
                if v[k].abs() > 0.05 {
                    in_free[k] = true;
                }
            }
            free_directions.push(FreeDirection {
                singular_value_ratio: if smax > 0.0 { s[i] / smax } else { 0.0 },
                components: (0..m)
                    .filter(|&k| comp[k].abs() > 1e-3)
                    .map(|k| (params[k].name.clone(), comp[k]))
                    .collect(),
            });
        }
    }
    // Undo the column normalisation and scale by σ².
    for a in 0..m {
        for b in 0..m {
            let ca = if colnorm[a] > 0.0 { colnorm[a] } else { 1.0 };
            let cb = if colnorm[b] > 0.0 { colnorm[b] } else { 1.0 };
            cov[(a, b)] *= sigma2 / (ca * cb);
        }
    }
    let std_errors: Vec<f64> = (0..m)
        .map(|k| {
            if at_bound[k] {
                f64::NAN
            } else if in_free[k] || colnorm[k] == 0.0 {
                f64::INFINITY
            } else {
                cov[(k, k)].sqrt()
            }
        })
        .collect();
    let covariance: Vec<Vec<f64>> = (0..m)
        .map(|a| {
            (0..m)
                .map(|b| {
                    if in_free[a] || in_free[b] || at_bound[a] || at_bound[b] {
                        f64::NAN
                    } else {
                        cov[(a, b)]
                    }
                })
                .collect()
        })
        .collect();
    let correlation: Vec<Vec<f64>> = (0..m)
        .map(|a| {
            (0..m)
                .map(|b| covariance[a][b] / (std_errors[a] * std_errors[b]))
                .collect()
        })
        .collect();
    Ok(FitReport {
        names: params.iter().map(|p| p.name.clone()).collect(),
        initial,
        values,
        std_errors,
        covariance,
        correlation,
        at_bound,
        residual_norm_initial,
        residual_norm_final: ssr.sqrt(),
        sum_of_squares: ssr,
        residual_std: if dof > 0 {
            (ssr / dof as f64).sqrt()
        } else {
            f64::NAN
        },
        n_residuals: n,
        iterations,
        evaluations: ev.evaluations.load(Ordering::Relaxed),
        jacobians,
        termination,
        singular_values: order.iter().map(|&i| s[i]).collect(),
        free_directions,
    })
}
