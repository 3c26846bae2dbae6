//! Continuous wavelet transform with the Morlet wavelet, computed in the
//! frequency domain (Torrence & Compo 1998, eqs. 2–4).
//!
//! Wavelet: `ψ(η) = π^{−1/4} e^{iω₀η} e^{−η²/2}`, `ω₀ = 6` by default.
//! At scale `s` its Fourier transform is a Gaussian about `ω = ω₀/s`; we
//! normalise it for *amplitude* rather than energy:
//! `ψ̂_s(ω) = 2 exp(−(sω − ω₀)²/2)` for `ω > 0`, 0 otherwise, so that
//! `A cos(ω₁ t)` gives `|W(s, t)| = A` at `s = ω₀/ω₁`. Each scale is
//! labelled by that frequency, `f = ω₀ / (2π s)`. (The admissibility
//! correction `e^{−ω₀²/2}` is below 2·10⁻⁸ for ω₀ = 6 and is omitted.)
//!
//! The signal is zero-padded to a power of two at least twice its length
//! so that the circular convolution does not wrap; the first and last
//! `√2 s·3` seconds or so are still affected by the zero padding (the cone
//! of influence, T&C §3g).

use std::sync::Arc;

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::error::{invalid, Result};

/// Default Morlet centre frequency ω₀ (rad per unit of η).
pub const OMEGA0: f64 = 6.0;

/// A Morlet transform plan for signals of one length and a set of
/// analysis frequencies.
pub struct MorletCwt {
    n: usize,
    fs: f64,
    omega0: f64,
    freqs: Vec<f64>,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    spectrum: Vec<Complex64>,
    work: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl MorletCwt {
    /// Plan for `n` samples at `fs` Hz, analysed at `freqs` (Hz, each in
    /// `(0, fs/2)`), with centre frequency `omega0` (≥ 5 keeps the wavelet
    /// admissible to working precision).
    pub fn new(n: usize, fs: f64, freqs: &[f64], omega0: f64) -> Result<Self> {
        if n < 2 {
            return Err(invalid("MorletCwt::new", format!("{n} samples")));
        }
        if !(fs.is_finite() && fs > 0.0) {
            return Err(invalid("MorletCwt::new", format!("sample rate {fs} Hz")));
        }
        if !(omega0 >= 5.0 && omega0.is_finite()) {
            return Err(invalid("MorletCwt::new", format!("omega0 = {omega0} < 5")));
        }
        if let Some(f) = freqs.iter().find(|&&f| !(f > 0.0 && f < fs / 2.0)) {
            return Err(invalid(
                "MorletCwt::new",
                format!("analysis frequency {f} Hz outside (0, {}) Hz", fs / 2.0),
            ));
        }
        let padded = (2 * n).next_power_of_two();
        let mut planner = FftPlanner::new();
        let forward = planner.plan_fft_forward(padded);
        let inverse = planner.plan_fft_inverse(padded);
        let scratch_len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        Ok(Self {
            n,
            fs,
            omega0,
            freqs: freqs.to_vec(),
            forward,
            inverse,
            spectrum: vec![Complex64::default(); padded],
            work: vec![Complex64::default(); padded],
            scratch: vec![Complex64::default(); scratch_len],
        })
    }

    /// The analysis frequencies, Hz.
    pub fn freqs(&self) -> &[f64] {
        &self.freqs
    }

    /// Scale `s` (s) of analysis frequency `f` (Hz): `s = ω₀ / (2π f)`.
    pub fn scale_of(&self, f: f64) -> f64 {
        self.omega0 / (2.0 * std::f64::consts::PI * f)
    }

    /// `|W(f, t)|` for every analysis frequency (rows) and sample (columns)
    /// into `out` (`freqs.len() × n`, row-major). Same unit as `x`.
    pub fn magnitude_into(&mut self, x: &[f64], out: &mut [f64]) -> Result<()> {
        let rows = self.freqs.len();
        if x.len() != self.n || out.len() != rows * self.n {
            return Err(invalid(
                "MorletCwt::magnitude_into",
                format!(
                    "signal of {} and output of {} samples, plan expects {} and {}",
                    x.len(),
                    out.len(),
                    self.n,
                    rows * self.n
                ),
            ));
        }
        let padded = self.spectrum.len();
        let mean = x.iter().sum::<f64>() / self.n as f64;
        for (i, c) in self.spectrum.iter_mut().enumerate() {
            *c = Complex64::new(if i < self.n { x[i] - mean } else { 0.0 }, 0.0);
        }
        self.forward
            .process_with_scratch(&mut self.spectrum, &mut self.scratch);
        let dw = 2.0 * std::f64::consts::PI * self.fs / padded as f64;
        for (row, &f) in out.chunks_exact_mut(self.n).zip(&self.freqs) {
            let s = self.omega0 / (2.0 * std::f64::consts::PI * f);
            for (k, w) in self.work.iter_mut().enumerate() {
                // Positive frequencies only (analytic wavelet).
                *w = if k > 0 && k < padded / 2 {
                    let e = s * dw * k as f64 - self.omega0;
                    self.spectrum[k] * (2.0 * (-0.5 * e * e).exp() / padded as f64)
                } else {
                    Complex64::default()
                };
            }
            self.inverse
                .process_with_scratch(&mut self.work, &mut self.scratch);
            for (o, w) in row.iter_mut().zip(&self.work) {
                *o = w.norm();
            }
        }
        Ok(())
    }
}

/// `count` frequencies spaced logarithmically from `f_min` to `f_max`.
pub fn log_frequencies(f_min: f64, f_max: f64, count: usize) -> Vec<f64> {
    if count < 2 {
        return vec![f_min; count];
    }
    let r = (f_max / f_min).ln() / (count - 1) as f64;
    (0..count).map(|i| f_min * (r * i as f64).exp()).collect()
}
