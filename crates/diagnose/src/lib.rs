//! `clonk_diagnose`: model updating, sweeps and diagnosis.
//!
//! The engine knows nothing of models or integrators: it fits, sweeps and
//! classifies through closures (`parameters → residuals`, `parameters →
//! simulated response`, `grid point → metrics`):
//!
//! - [`lsq`]: bounded Levenberg–Marquardt least squares with uncertainty
//!   and identifiability report.
//! - [`target`]: modal and time-history targets, the [`target::Objective`]
//!   that turns a simulated [`target::Response`] into weighted residuals.
//! - [`sweep`]: parameter grids, deterministic shards, parallel runs, the
//!   sweep HDF5 file and its merge.
//! - [`impact`]: contact-loss and impact events of a gear mesh, S(n)/D(n)
//!   classification, peak-to-peak acceleration and RSS severity.
//!
//! The model side connects it to clonk models through `clonk_sim`:
//!
//! - [`metric`]: what a sweep measures of a run (the `--metric` grammar).
//! - [`study`]: a sweep of load cases and model parameters.
//! - [`diagnosis`]: `clonk diagnose`: recalibrate, locate, name, fit and
//!   score left-out physics against a recording.
//! - [`fit`]: targets files, the simulated response of a model with its
//!   parameters set, the fit, and the updated model file.
//!
//! ```
//! use clonk_diagnose::lsq::{solve, LmOptions, Parameter, Problem};
//! // y = a e^{-k t} sampled without noise at a = 2, k = 0.5.
//! let t: Vec<f64> = (0..20).map(|i| 0.25 * i as f64).collect();
//! let y: Vec<f64> = t.iter().map(|t| 2.0 * (-0.5 * t).exp()).collect();
//! let problem = Problem::new(
//!     vec![Parameter::positive("a", 1.0), Parameter::positive("k", 1.0)],
//!     |p: &[f64]| Ok(t.iter().zip(&y).map(|(t, y)| p[0] * (-p[1] * t).exp() - y).collect()),
//! );
//! let report = solve(&problem, &LmOptions::default()).unwrap();
//! assert!((report.values[0] - 2.0).abs() < 1e-8 && (report.values[1] - 0.5).abs() < 1e-8);
//! assert!(report.identifiable());
//! ```
//!
//! # Conventions
//! SI units inside (s, Hz, rad, N m); damping ratios as fractions (0.0372,
//! not 3.72 %); frequencies in Hz. Errors: one enum,
//! [`DiagnoseError`], naming the parameter, target, file or argument.

pub mod diagnosis;
pub mod error;
pub mod fit;
pub mod impact;
pub mod lsq;
pub mod metric;
pub mod study;
pub mod sweep;
pub mod target;

pub use error::{DiagnoseError, Result};
