//! `clonk_diagnose`: model updating and diagnosis tools that know nothing of
//! the model or the integrator. The model side hands in closures
//! (`parameters → residuals`, `parameters → simulated response`,
//! `grid point → metrics`); this crate fits, sweeps and classifies.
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

// Dense numerical kernels index several arrays with one loop variable.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod impact;
pub mod lsq;
pub mod sweep;
pub mod target;

pub use error::{DiagnoseError, Result};
