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
    /// The same parameter and bound, started at `x` (moved just inside an
    /// interval bound).
    #[must_use]
    pub fn starting_at(mut self, x: f64) -> Self {
        if let Bound::Interval(lower, upper) = self.bound {
            let w = upper - lower;
            self.initial = x.clamp(lower + 1e-6 * w, upper - 1e-6 * w);
        } else {
            self.initial = x;
        }
        self
    }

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
///
/// One iteration (`iterate`): update the scaling, test the gradient, take
/// the SVD of the scaled Jacobian, then damping trials on that SVD
/// (`damped_step`) until a step is accepted (new Jacobian, next iteration)
/// or a test ends the run. At the end, the uncertainty and identifiability
/// analysis in physical parameters (`uncertainty`).
pub fn solve_from(problem: &Problem<'_>, start: &[f64], options: &LmOptions) -> Result<FitReport> {
    check_start(&problem.params, start)?;
    let n = residual_count(problem, start)?;
    let ev = Evaluator {
        problem,
        n,
        evaluations: AtomicUsize::new(1),
    };
    let mut it = Iterate::start(&ev, start, options)?;
    let termination = iterate(&ev, &mut it, options)?;
    report(&ev, start, it, termination, options)
}

/// One starting value per parameter, inside its bound; names unique.
fn check_start(params: &[Parameter], start: &[f64]) -> Result<()> {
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
    Ok(())
}

/// The number of residuals, from a first model run at `start`; the
/// weights must match it.
fn residual_count(problem: &Problem<'_>, start: &[f64]) -> Result<usize> {
    let r_first = (problem.residual)(start).map_err(|reason| DiagnoseError::InitialEvaluation {
        params: fmt_params(&problem.params, start),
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
    Ok(n)
}

fn jacobian_error(e: String) -> DiagnoseError {
    DiagnoseError::Residual {
        reason: format!("Jacobian: {e}"),
    }
}

/// Nielsen's damping: μ of `(JᵀJ + μD²)`, its growth factor ν on a
/// rejected step, and the polishing steps taken in a row.
struct Damping {
    /// Negative until the first SVD sets `μ₀ = τ max sᵢ²`.
    mu: f64,
    nu: f64,
    polish_steps: usize,
}

impl Damping {
    /// Polishing steps in a row that end the run (the step no longer
    /// changes the cost beyond rounding).
    const MAX_POLISH_STEPS: usize = 20;

    fn new() -> Self {
        Self {
            mu: -1.0,
            nu: 2.0,
            polish_steps: 0,
        }
    }

    /// `μ₀ = τ max sᵢ²` (τ if J D⁻¹ is zero), once.
    fn start(&mut self, s: &DVector<f64>, tau: f64) {
        if self.mu < 0.0 {
            let smax = s.iter().fold(0.0f64, |a, &b| a.max(b));
            self.mu = tau * smax * smax;
            if self.mu == 0.0 {
                self.mu = tau;
            }
        }
    }

    /// After an accepted step: `μ ← μ·max(⅓, 1 − (2ρ − 1)³)` (a polishing
    /// step: μ/10), ν ← 2. True when the polishing steps in a row reach
    /// [`Self::MAX_POLISH_STEPS`].
    fn accept(&mut self, gain: &Gain) -> bool {
        if gain.rho > 1e-4 {
            self.mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * gain.rho - 1.0).powi(3));
        } else {
            self.mu /= 10.0;
        }
        if gain.pred.abs() <= gain.noise {
            self.polish_steps += 1;
            if self.polish_steps >= Self::MAX_POLISH_STEPS {
                return true;
            }
        } else {
            self.polish_steps = 0;
        }
        self.nu = 2.0;
        false
    }

    /// After a rejected step: `μ ← μ·ν, ν ← 2ν`. False when the damping
    /// has grown without bound.
    fn reject(&mut self) -> bool {
        self.mu *= self.nu;
        self.nu *= 2.0;
        self.mu.is_finite() && self.mu <= 1e300 && self.nu <= 1e300
    }
}

/// The state of the iterations.
struct Iterate {
    /// Internal (unbounded) parameters.
    u: Vec<f64>,
    /// Weighted residuals at `u`.
    r: DVector<f64>,
    /// `½ ‖r‖²`.
    cost: f64,
    /// `∂r/∂u` at `u`.
    jac: DMatrix<f64>,
    /// Moré's scaling `D`: the largest column norms of `J` so far.
    d: Vec<f64>,
    damping: Damping,
    residual_norm_initial: f64,
    /// Accepted steps.
    iterations: usize,
    jacobians: usize,
    /// The last model failure at a trial point (reported with
    /// [`Termination::NoProgress`]).
    last_failure: String,
}

impl Iterate {
    /// Residuals and Jacobian at `start`; `D` from the Jacobian's column
    /// norms (1 for a zero column).
    fn start(ev: &Evaluator, start: &[f64], options: &LmOptions) -> Result<Self> {
        let params = &ev.problem.params;
        let u: Vec<f64> = params
            .iter()
            .zip(start)
            .map(|(p, &x)| p.bound.to_internal(x))
            .collect();
        let r = ev
            .eval(&u)
            .map_err(|reason| DiagnoseError::InitialEvaluation {
                params: fmt_params(params, start),
                reason,
            })?;
        let residual_norm_initial = r.norm();
        let cost = 0.5 * r.norm_squared();
        let jac = ev
            .jacobian(&u, &r, options.difference)
            .map_err(jacobian_error)?;
        let d: Vec<f64> = (0..params.len())
            .map(|k| {
                let c = jac.column(k).norm();
                if c > 0.0 {
                    c
                } else {
                    1.0
                }
            })
            .collect();
        Ok(Self {
            u,
            r,
            cost,
            jac,
            d,
            damping: Damping::new(),
            residual_norm_initial,
            iterations: 0,
            jacobians: 1,
            last_failure: String::new(),
        })
    }

    /// `D ← max(D, column norms of J)`, and `J D⁻¹`.
    fn scaled_jacobian(&mut self) -> DMatrix<f64> {
        for (k, dk) in self.d.iter_mut().enumerate() {
            *dk = dk.max(self.jac.column(k).norm());
        }
        let mut js = self.jac.clone();
        for (k, &dk) in self.d.iter().enumerate() {
            js.column_mut(k).scale_mut(1.0 / dk);
        }
        js
    }

    /// Takes the trial step; the cost test uses the reduction from the old
    /// cost. Then a new Jacobian (`Ok(None)`), unless a test ends the run.
    fn accept(
        &mut self,
        ev: &Evaluator,
        u_new: Vec<f64>,
        r_new: DVector<f64>,
        gain: &Gain,
        options: &LmOptions,
    ) -> Result<Option<Termination>> {
        let small =
            gain.actual <= options.ftol * self.cost && gain.pred <= options.ftol * self.cost;
        self.u = u_new;
        self.r = r_new;
        self.cost = gain.cost_new;
        self.iterations += 1;
        if self.damping.accept(gain) {
            return Ok(Some(Termination::StepConverged));
        }
        if small {
            return Ok(Some(Termination::CostConverged));
        }
        self.jac = ev
            .jacobian(&self.u, &self.r, options.difference)
            .map_err(jacobian_error)?;
        self.jacobians += 1;
        Ok(None)
    }
}

/// The largest cosine between the residual and a column of the scaled
/// Jacobian (MINPACK's gradient test; a zero column counts 0).
fn gradient_cosine(js: &DMatrix<f64>, r: &DVector<f64>) -> f64 {
    let rn = r.norm();
    js.column_iter()
        .map(|c| {
            let cn = c.norm();
            if cn == 0.0 {
                0.0
            } else {
                (c.dot(r) / (cn * rn)).abs()
            }
        })
        .fold(0.0, f64::max)
}

/// The SVD `J D⁻¹ = U S Vᵀ` of one iteration and what every damping trial
/// on it reuses.
struct ScaledSvd {
    s: DVector<f64>,
    v: DMatrix<f64>,
    /// `Uᵀ r` (r padded with zeros when n < p).
    utr: DVector<f64>,
    /// `‖D u‖`, the scale of the step test.
    du_norm: f64,
}

/// A damped step `h = −D⁻¹ V diag(s/(s² + μ)) Uᵀ r`.
struct Step {
    /// `‖D h‖`.
    hs_norm: f64,
    h: Vec<f64>,
    /// `u + h`.
    u_new: Vec<f64>,
}

impl ScaledSvd {
    fn new(js: &DMatrix<f64>, it: &Iterate) -> Self {
        let n = it.r.len();
        let (uu, s, v) = thin_svd(js);
        let rr = if uu.nrows() > n {
            let mut x = DVector::zeros(uu.nrows());
            x.rows_mut(0, n).copy_from(&it.r);
            x
        } else {
            it.r.clone()
        };
        let utr = uu.transpose() * rr;
        let du_norm: f64 =
            it.d.iter()
                .zip(&it.u)
                .map(|(dk, uk)| (dk * uk).powi(2))
                .sum::<f64>()
                .sqrt();
        Self { s, v, utr, du_norm }
    }

    /// The step for damping `mu` from `u`.
    fn step(&self, mu: f64, d: &[f64], u: &[f64]) -> Step {
        let coef = DVector::from_iterator(
            self.s.len(),
            self.s.iter().zip(self.utr.iter()).map(|(&si, &gi)| {
                let den = si * si + mu;
                if den > 0.0 {
                    -si / den * gi
                } else {
                    0.0
                }
            }),
        );
        let hs = &self.v * coef;
        let hs_norm = hs.norm();
        let h: Vec<f64> = d.iter().enumerate().map(|(k, dk)| hs[k] / dk).collect();
        let u_new: Vec<f64> = u.iter().zip(&h).map(|(a, b)| a + b).collect();
        Step { hs_norm, h, u_new }
    }
}

/// A trial step's cost against the linear model's prediction.
struct Gain {
    cost_new: f64,
    /// `cost − cost_new`.
    actual: f64,
    /// `−rᵀJh − ½‖Jh‖²`.
    pred: f64,
    /// `actual / pred` (−1 if no reduction is predicted).
    rho: f64,
    /// The rounding level of the cost.
    noise: f64,
    /// Below the rounding level the gain ratio is noise: a step whose
    /// predicted gain is that small and that does not raise the cost
    /// beyond rounding is the polishing step.
    polish: bool,
}

/// The reduction of the cost that the linear model `r + J h` predicts.
fn predicted_reduction(it: &Iterate, h: &[f64]) -> f64 {
    let jh = &it.jac * DVector::from_vec(h.to_vec());
    -(it.r.dot(&jh)) - 0.5 * jh.norm_squared()
}

impl Gain {
    fn new(cost: f64, pred: f64, r_new: &DVector<f64>) -> Self {
        let cost_new = 0.5 * r_new.norm_squared();
        let actual = cost - cost_new;
        let rho = if pred > 0.0 { actual / pred } else { -1.0 };
        let noise = 1e3 * f64::EPSILON * cost;
        let polish = pred.abs() <= noise && cost_new <= cost + noise;
        Self {
            cost_new,
            actual,
            pred,
            rho,
            noise,
            polish,
        }
    }

    fn accepted(&self) -> bool {
        self.rho > 1e-4 || self.polish
    }
}

/// The iterations from `it` until a test ends them.
fn iterate(ev: &Evaluator, it: &mut Iterate, options: &LmOptions) -> Result<Termination> {
    loop {
        if it.cost == 0.0 {
            return Ok(Termination::ZeroResidual);
        }
        if it.iterations >= options.max_iterations {
            return Ok(Termination::MaxIterations);
        }
        let js = it.scaled_jacobian();
        if gradient_cosine(&js, &it.r) <= options.gtol {
            return Ok(Termination::GradientConverged);
        }
        let svd = ScaledSvd::new(&js, it);
        it.damping.start(&svd.s, options.tau);
        if let Some(t) = damped_step(ev, it, &svd, options)? {
            return Ok(t);
        }
    }
}

/// Damping trials on one SVD: `Ok(None)` once a step is accepted, or the
/// test that ends the run (evaluation limit, step, cost, no progress).
fn damped_step(
    ev: &Evaluator,
    it: &mut Iterate,
    svd: &ScaledSvd,
    options: &LmOptions,
) -> Result<Option<Termination>> {
    loop {
        if ev.evaluations.load(Ordering::Relaxed) >= options.max_evaluations {
            return Ok(Some(Termination::MaxEvaluations));
        }
        let step = svd.step(it.damping.mu, &it.d, &it.u);
        if step.u_new == it.u || step.hs_norm <= options.xtol * (svd.du_norm + options.xtol) {
            return Ok(Some(Termination::StepConverged));
        }
        let pred = predicted_reduction(it, &step.h);
        match ev.eval(&step.u_new) {
            Ok(r_new) => {
                let gain = Gain::new(it.cost, pred, &r_new);
                if gain.accepted() {
                    return it.accept(ev, step.u_new, r_new, &gain, options);
                }
                let ftol = options.ftol * it.cost;
                if gain.pred <= ftol && gain.actual.abs() <= ftol {
                    return Ok(Some(Termination::CostConverged));
                }
            }
            Err(e) => it.last_failure = e,
        }
        if !it.damping.reject() {
            return Ok(Some(Termination::NoProgress(std::mem::take(
                &mut it.last_failure,
            ))));
        }
    }
}

/// The report at the solution: values, the uncertainty analysis and the
/// run's statistics.
fn report(
    ev: &Evaluator,
    start: &[f64],
    mut it: Iterate,
    termination: Termination,
    options: &LmOptions,
) -> Result<FitReport> {
    let params = &ev.problem.params;
    let values = ev.physical(&it.u);
    let (jp, at_bound) = physical_jacobian(ev, &it.u, &it.r, &values)?;
    it.jacobians += 1;
    let n = ev.n;
    let m = params.len();
    let ssr = it.r.norm_squared();
    let dof = n.saturating_sub(m);
    let sigma2 = if !options.scale_covariance {
        1.0
    } else if dof > 0 {
        ssr / dof as f64
    } else {
        f64::NAN
    };
    let unc = uncertainty(params, &values, jp, &at_bound, sigma2, options.rank_rtol);
    Ok(FitReport {
        names: params.iter().map(|p| p.name.clone()).collect(),
        initial: start.to_vec(),
        values,
        std_errors: unc.std_errors,
        covariance: unc.covariance,
        correlation: unc.correlation,
        at_bound,
        residual_norm_initial: it.residual_norm_initial,
        residual_norm_final: ssr.sqrt(),
        sum_of_squares: ssr,
        residual_std: if dof > 0 {
            (ssr / dof as f64).sqrt()
        } else {
            f64::NAN
        },
        n_residuals: n,
        iterations: it.iterations,
        evaluations: ev.evaluations.load(Ordering::Relaxed),
        jacobians: it.jacobians,
        termination,
        singular_values: unc.singular_values,
        free_directions: unc.free_directions,
    })
}

/// `∂r/∂p` at the solution (central differences unless analytic), and the
/// parameters whose transform is saturated there (`dp/du ≈ 0`: at a
/// bound).
fn physical_jacobian(
    ev: &Evaluator,
    u: &[f64],
    r: &DVector<f64>,
    values: &[f64],
) -> Result<(DMatrix<f64>, Vec<bool>)> {
    let params = &ev.problem.params;
    let mut jp = ev
        .jacobian(u, r, Difference::Central)
        .map_err(jacobian_error)?;
    let mut at_bound = vec![false; params.len()];
    for (k, p) in params.iter().enumerate() {
        let dk = p.bound.derivative(u[k]);
        let scale = values[k].abs().max(1e-300);
        if p.bound != Bound::Free && dk.abs() < 1e-12 * scale {
            at_bound[k] = true;
        }
        if dk != 0.0 {
            jp.column_mut(k).scale_mut(1.0 / dk);
        }
    }
    Ok((jp, at_bound))
}

/// The statistics of the report at the solution.
struct Uncertainty {
    std_errors: Vec<f64>,
    covariance: Vec<Vec<f64>>,
    correlation: Vec<Vec<f64>>,
    /// Of the column-normalised Jacobian, descending.
    singular_values: Vec<f64>,
    free_directions: Vec<FreeDirection>,
}

/// `Cov = σ² (J_pᵀ J_p)⁻¹` from the SVD of the column-normalised `J_p`,
/// singular values below `rank_rtol · s_max` taken as free directions.
fn uncertainty(
    params: &[Parameter],
    values: &[f64],
    mut jp: DMatrix<f64>,
    at_bound: &[bool],
    sigma2: f64,
    rank_rtol: f64,
) -> Uncertainty {
    let m = params.len();
    // A parameter held at a bound is fixed there for the analysis: its
    // column is dropped (zeroed and excluded from the free directions).
    for (k, &b) in at_bound.iter().enumerate() {
        if b {
            jp.column_mut(k).fill(0.0);
        }
    }
    let colnorm: Vec<f64> = (0..m).map(|k| jp.column(k).norm()).collect();
    let mut jn = jp.clone();
    for (k, &c) in colnorm.iter().enumerate() {
        if c > 0.0 {
            jn.column_mut(k).scale_mut(1.0 / c);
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
        if s[i] > rank_rtol * smax && smax > 0.0 {
            cov += (v * v.transpose()) / (s[i] * s[i]);
        } else if (0..m).all(|k| at_bound[k] || v[k].abs() <= 0.05) {
            // The null direction of a dropped (at-bound) column.
        } else {
            let ratio = if smax > 0.0 { s[i] / smax } else { 0.0 };
            free_directions.push(free_direction(
                params,
                values,
                &colnorm,
                v.as_slice(),
                ratio,
            ));
            for (k, f) in in_free.iter_mut().enumerate() {
                if v[k].abs() > 0.05 {
                    *f = true;
                }
            }
        }
    }
    // Undo the column normalisation and scale by σ².
    let unit = |c: f64| if c > 0.0 { c } else { 1.0 };
    for (a, &ca) in colnorm.iter().enumerate() {
        for (b, &cb) in colnorm.iter().enumerate() {
            cov[(a, b)] *= sigma2 / (unit(ca) * unit(cb));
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
    let undefined = |k: usize| in_free[k] || at_bound[k];
    let covariance: Vec<Vec<f64>> = (0..m)
        .map(|a| {
            (0..m)
                .map(|b| {
                    if undefined(a) || undefined(b) {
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
    Uncertainty {
        std_errors,
        covariance,
        correlation,
        singular_values: order.iter().map(|&i| s[i]).collect(),
        free_directions,
    }
}

/// A null direction `v` of the column-normalised Jacobian in physical
/// terms: `δp_k = v_k / c_k` relative to `p_k` (absolute where `p_k = 0`),
/// scaled to a largest magnitude of 1 with its first large component
/// positive; components below 1e-3 left out.
fn free_direction(
    params: &[Parameter],
    values: &[f64],
    colnorm: &[f64],
    v: &[f64],
    singular_value_ratio: f64,
) -> FreeDirection {
    let mut comp: Vec<f64> = v
        .iter()
        .zip(colnorm.iter().zip(values))
        .map(|(&vk, (&ck, &pk))| {
            let dp = if ck > 0.0 { vk / ck } else { vk };
            if pk != 0.0 {
                dp / pk.abs()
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
    FreeDirection {
        singular_value_ratio,
        components: params
            .iter()
            .zip(&comp)
            .filter(|(_, c)| c.abs() > 1e-3)
            .map(|(p, &c)| (p.name.clone(), c))
            .collect(),
    }
}
