//! `clonk_signal`: recordings, spectra, wavelets, order analysis and PNG
//! plots (HDF5 through `clonk_h5`).
//!
//! # Conventions
//! - SI units inside: time in s, frequency in Hz, angle in rad, angular
//!   speed in rad/s. Channel units are carried as strings (`"N m"`,
//!   `"rad"`) and never converted silently.
//! - Signals are `&[f64]` sampled uniformly at `fs` (Hz); spectra are
//!   one-sided, bins `k = 0..=n/2` at `f_k = k fs / n`.
//! - Amplitude spectrum: peak amplitude, so `A sin(2π f t)` on a bin reads
//!   `A`. PSD: one-sided, in unit²/Hz, scaled so that its sum times the
//!   bin width equals the mean square of the (windowed) signal (Parseval).
//! - Kernels that run per frame or per scale write into caller buffers
//!   (`*_into`) and take a reusable plan/workspace; convenience wrappers
//!   allocate.
//! - Errors: one enum, [`SignalError`], naming the file, line, column,
//!   object or argument at fault.
//!
//! References: Welch (1967) IEEE Trans. Audio Electroacoust. 15(2) for the
//! averaged periodogram; Heinzel, Rüdiger & Schilling (2002) "Spectrum and
//! spectral density estimation by the DFT" for the window normalisations;
//! Torrence & Compo (1998) BAMS 79(1) for the Morlet transform; Fyfe &
//! Munck (1997) MSSP 11(2) for computed order tracking.

pub mod acquisition;
pub mod cwt;
pub mod error;
pub mod order;
pub mod plot;
pub mod recording;
pub mod report;
pub mod spectrum;

pub use error::{Result, SignalError};
