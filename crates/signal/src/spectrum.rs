//! Amplitude spectrum, Welch power spectral density and STFT spectrogram.
//!
//! Windows are *periodic* (DFT-even): `w[n] = 0.5 (1 − cos(2πn/N))` for the
//! Hann window, so that 50 % overlapped Hann frames sum to a constant.
//!
//! Scalings (Heinzel, Rüdiger & Schilling 2002, §9–10), with
//! `X_k = Σ_n w_n x_n e^{−2πikn/N}`, `S1 = Σ w_n`, `S2 = Σ w_n²`:
//! - amplitude (peak): `A_k = c_k |X_k| / S1`, `c_k = 2` for `0 < k < N/2`,
//!   1 at DC and Nyquist; a sinusoid of amplitude `A` on bin `k` reads `A`.
//! - PSD (one-sided): `P_k = c_k |X_k|² / (fs S2)`; then
//!   `Σ_k P_k Δf = Σ_n (w_n x_n)² / S2`, the windowed mean square
//!   (Parseval), which for a stationary signal estimates its variance.

use std::sync::Arc;

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::error::{invalid, Result};

/// Analysis window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// No taper (`w = 1`): exact for bin-centred, periodic signals.
    Rectangular,
    /// Periodic Hann window.
    Hann,
}

impl Window {
    /// Fill `w` with the window of length `w.len()`.
    pub fn fill(self, w: &mut [f64]) {
        let n = w.len() as f64;
        for (i, v) in w.iter_mut().enumerate() {
            *v = match self {
                Window::Rectangular => 1.0,
                Window::Hann => 0.5 * (1.0 - (2.0 * std::f64::consts::PI * i as f64 / n).cos()),
            };
        }
    }
}

/// Frequencies of the one-sided bins `k = 0..=n/2` of an `n`-point DFT.
pub fn bin_frequencies(n: usize, fs: f64) -> Vec<f64> {
    (0..=n / 2).map(|k| k as f64 * fs / n as f64).collect()
}

/// One-sided factor `c_k`.
fn one_sided_factor(k: usize, n: usize) -> f64 {
    if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
        1.0
    } else {
        2.0
    }
}

/// A reusable FFT plan with its window and buffers, for frames of one
/// length. All `*_into` methods allocate nothing.
pub struct FramePlan {
    n: usize,
    window: Vec<f64>,
    s1: f64,
    s2: f64,
    fft: Arc<dyn Fft<f64>>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl FramePlan {
    /// A plan for frames of `n ≥ 2` samples with the given window.
    pub fn new(n: usize, window: Window) -> Result<Self> {
        if n < 2 {
            return Err(invalid("FramePlan::new", format!("frame length {n} < 2")));
        }
        let mut w = vec![0.0; n];
        window.fill(&mut w);
        let s1 = w.iter().sum();
        let s2 = w.iter().map(|v| v * v).sum();
        let fft = FftPlanner::new().plan_fft_forward(n);
        let scratch = vec![Complex64::default(); fft.get_inplace_scratch_len()];
        Ok(Self {
            n,
            window: w,
            s1,
            s2,
            fft,
            buf: vec![Complex64::default(); n],
            scratch,
        })
    }

    /// Frame length.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a plan has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Number of one-sided bins, `n/2 + 1`.
    pub fn bins(&self) -> usize {
        self.n / 2 + 1
    }

    /// Equivalent noise bandwidth in bins, `N S2 / S1²` (1.5 for Hann).
    pub fn enbw_bins(&self) -> f64 {
        self.n as f64 * self.s2 / (self.s1 * self.s1)
    }

    /// Window, subtract `mean` and transform `frame` into the internal buffer.
    fn transform(&mut self, frame: &[f64], mean: f64) {
        for ((b, &x), &w) in self.buf.iter_mut().zip(frame).zip(&self.window) {
            *b = Complex64::new((x - mean) * w, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buf, &mut self.scratch);
    }

    fn check(&self, function: &'static str, frame: &[f64], out: &[f64]) -> Result<()> {
        if frame.len() != self.n || out.len() != self.bins() {
            return Err(invalid(
                function,
                format!(
                    "frame of {} and output of {} samples, plan expects {} and {}",
                    frame.len(),
                    out.len(),
                    self.n,
                    self.bins()
                ),
            ));
        }
        Ok(())
    }

    /// Peak-amplitude spectrum of one frame into `out` (`bins()` long).
    pub fn amplitude_into(&mut self, frame: &[f64], out: &mut [f64]) -> Result<()> {
        self.check("FramePlan::amplitude_into", frame, out)?;
        self.transform(frame, 0.0);
        for (k, o) in out.iter_mut().enumerate() {
            *o = one_sided_factor(k, self.n) * self.buf[k].norm() / self.s1;
        }
        Ok(())
    }

    /// One-sided periodogram of one frame (after subtracting `mean`),
    /// in unit²/Hz, *added* to `acc` (`bins()` long).
    pub fn add_psd_into(
        &mut self,
        frame: &[f64],
        mean: f64,
        fs: f64,
        acc: &mut [f64],
    ) -> Result<()> {
        self.check("FramePlan::add_psd_into", frame, acc)?;
        self.transform(frame, mean);
        let scale = 1.0 / (fs * self.s2);
        for (k, a) in acc.iter_mut().enumerate() {
            *a += one_sided_factor(k, self.n) * self.buf[k].norm_sqr() * scale;
        }
        Ok(())
    }
}

/// A one-sided spectrum: bin frequencies (Hz) and values.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    pub freq: Vec<f64>,
    pub values: Vec<f64>,
}

/// Peak-amplitude spectrum of the whole of `x` (same unit as `x`).
pub fn amplitude_spectrum(x: &[f64], fs: f64, window: Window) -> Result<Spectrum> {
    check_fs("amplitude_spectrum", fs)?;
    let mut plan = FramePlan::new(x.len(), window)?;
    let mut values = vec![0.0; plan.bins()];
    plan.amplitude_into(x, &mut values)?;
    Ok(Spectrum {
        freq: bin_frequencies(x.len(), fs),
        values,
    })
}

fn check_fs(function: &'static str, fs: f64) -> Result<()> {
    if !(fs.is_finite() && fs > 0.0) {
        return Err(invalid(
            function,
            format!("sample rate {fs} Hz is not positive"),
        ));
    }
    Ok(())
}

/// Detrending of each segment before the transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detrend {
    None,
    /// Subtract the segment mean.
    Mean,
}

/// Welch estimate settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchConfig {
    /// Samples per segment.
    pub segment_len: usize,
    /// Samples shared by consecutive segments (`< segment_len`);
    /// `segment_len / 2` is the usual choice with Hann.
    pub overlap: usize,
    pub window: Window,
    pub detrend: Detrend,
}

impl WelchConfig {
    /// Hann, 50 % overlap, mean removed.
    pub fn hann(segment_len: usize) -> Self {
        Self {
            segment_len,
            overlap: segment_len / 2,
            window: Window::Hann,
            detrend: Detrend::Mean,
        }
    }
}

/// A Welch PSD estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies, Hz.
    pub freq: Vec<f64>,
    /// One-sided PSD, unit²/Hz.
    pub psd: Vec<f64>,
    /// Number of averaged segments.
    pub segments: usize,
    /// Bin width `fs / segment_len`, Hz.
    pub df: f64,
    /// Equivalent noise bandwidth of the window, Hz.
    pub enbw: f64,
}

impl Psd {
    /// `Σ P_k Δf`: the mean square the estimate accounts for (unit²).
    pub fn integral(&self) -> f64 {
        self.psd.iter().sum::<f64>() * self.df
    }
}

/// Welch's averaged-periodogram PSD of `x` sampled at `fs`.
/// Segments start at multiples of `segment_len − overlap`; trailing
/// samples that do not fill a segment are not used.
pub fn welch_psd(x: &[f64], fs: f64, cfg: &WelchConfig) -> Result<Psd> {
    check_fs("welch_psd", fs)?;
    let n = cfg.segment_len;
    if cfg.overlap >= n {
        return Err(invalid(
            "welch_psd",
            format!(
                "overlap {} must be below the segment length {n}",
                cfg.overlap
            ),
        ));
    }
    if x.len() < n {
        return Err(invalid(
            "welch_psd",
            format!("{} samples do not fill one segment of {n}", x.len()),
        ));
    }
    let mut plan = FramePlan::new(n, cfg.window)?;
    let hop = n - cfg.overlap;
    let mut psd = vec![0.0; plan.bins()];
    let mut segments = 0;
    let mut start = 0;
    while start + n <= x.len() {
        let frame = &x[start..start + n];
        let mean = match cfg.detrend {
            Detrend::None => 0.0,
            Detrend::Mean => frame.iter().sum::<f64>() / n as f64,
        };
        plan.add_psd_into(frame, mean, fs, &mut psd)?;
        segments += 1;
        start += hop;
    }
    for p in &mut psd {
        *p /= segments as f64;
    }
    let df = fs / n as f64;
    Ok(Psd {
        freq: bin_frequencies(n, fs),
        psd,
        segments,
        df,
        enbw: plan.enbw_bins() * df,
    })
}

/// What a spectrogram cell holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpectrogramScaling {
    /// Peak amplitude (unit of the signal).
    Amplitude,
    /// One-sided PSD (unit²/Hz).
    Psd,
}

/// Short-time Fourier transform settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StftConfig {
    pub segment_len: usize,
    /// Samples between frame starts (≥ 1).
    pub hop: usize,
    pub window: Window,
    pub scaling: SpectrogramScaling,
}

/// A spectrogram: `values[frame * freq.len() + bin]`, row-major
/// (frames × bins).
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrogram {
    /// Centre time of each frame, s (from the first sample).
    pub times: Vec<f64>,
    pub freq: Vec<f64>,
    pub values: Vec<f64>,
    pub scaling: SpectrogramScaling,
}

impl Spectrogram {
    /// The spectrum of frame `i`.
    pub fn frame(&self, i: usize) -> &[f64] {
        let b = self.freq.len();
        &self.values[i * b..(i + 1) * b]
    }
}

/// STFT spectrogram of `x` sampled at `fs`.
pub fn stft(x: &[f64], fs: f64, cfg: &StftConfig) -> Result<Spectrogram> {
    check_fs("stft", fs)?;
    let n = cfg.segment_len;
    if cfg.hop == 0 {
        return Err(invalid("stft", "hop of 0 samples"));
    }
    if x.len() < n {
        return Err(invalid(
            "stft",
            format!("{} samples do not fill one frame of {n}", x.len()),
        ));
    }
    let mut plan = FramePlan::new(n, cfg.window)?;
    let bins = plan.bins();
    let frames = (x.len() - n) / cfg.hop + 1;
    let mut values = vec![0.0; frames * bins];
    let mut times = Vec::with_capacity(frames);
    for (i, row) in values.chunks_exact_mut(bins).enumerate() {
        let start = i * cfg.hop;
        let frame = &x[start..start + n];
        match cfg.scaling {
            SpectrogramScaling::Amplitude => plan.amplitude_into(frame, row)?,
            SpectrogramScaling::Psd => plan.add_psd_into(frame, 0.0, fs, row)?,
        }
        times.push((start as f64 + n as f64 / 2.0) / fs);
    }
    Ok(Spectrogram {
        times,
        freq: bin_frequencies(n, fs),
        values,
        scaling: cfg.scaling,
    })
}
