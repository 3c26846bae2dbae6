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
