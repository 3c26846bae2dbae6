//! Spectra, Welch PSD, STFT, Morlet CWT, order analysis.

mod common;

use std::f64::consts::PI;

use clonk_signal::cwt::{log_frequencies, MorletCwt, OMEGA0};
use clonk_signal::order::{order_spectrum, resample_to_angle, Shaft};
use clonk_signal::spectrum::{
    amplitude_spectrum, stft, welch_psd, Detrend, SpectrogramScaling, StftConfig, WelchConfig,
    Window,
};

fn argmax(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .fold(0, |b, (i, &x)| if x > v[b] { i } else { b })
}

// Reference: Parseval's theorem for the DFT, Σ_n |y_n|² = (1/N) Σ_k |Y_k|²
// with y = w·(x − mean). With the one-sided scaling of Heinzel et al.
// (2002) eq. 24 each segment's Σ P_k Δf equals Σ_n y_n² / Σ w_n², so the
// Welch integral must equal the mean over segments of that time-domain sum,
// computed independently here. Unit: signal unit² (here N² m²). Tolerance
// 1e-12 relative: both sides are sums of ~10⁴ positive terms in f64
// (rounding ~ N ε ≈ 1e-12 at worst, observed far below).
#[test]
fn welch_psd_satisfies_parseval() {
    let mut g = common::Noise::new(7);
    let fs = 2000.0;
    let x: Vec<f64> = (0..10_000)
        .map(|i| 3.0 + 2.0 * (2.0 * PI * 37.3 * i as f64 / fs).sin() + g.normal())
        .collect();
    for (window, n, overlap) in [
        (Window::Hann, 1024, 512),
        (Window::Rectangular, 1000, 0),
        (Window::Hann, 999, 333),
    ] {
        let cfg = WelchConfig {
            segment_len: n,
            overlap,
            window,
            detrend: Detrend::Mean,
        };
        let psd = welch_psd(&x, fs, &cfg).unwrap();
        let mut w = vec![0.0; n];
        window.fill(&mut w);
        let s2: f64 = w.iter().map(|v| v * v).sum();
        let hop = n - overlap;
        let mut time_side = 0.0;
        let mut segs = 0;
        let mut start = 0;
        while start + n <= x.len() {
            let seg = &x[start..start + n];
            let mean = seg.iter().sum::<f64>() / n as f64;
            time_side += seg
                .iter()
                .zip(&w)
                .map(|(v, w)| ((v - mean) * w).powi(2))
                .sum::<f64>()
                / s2;
            segs += 1;
            start += hop;
        }
        time_side /= segs as f64;
        assert_eq!(psd.segments, segs);
        let rel = (psd.integral() - time_side).abs() / time_side;
        println!("Parseval {window:?} n={n}: rel. error {rel:.2e}");
        assert!(rel < 1e-12, "Parseval off by {rel:e}");
    }
}

// Reference: analytic. A sin(2π k₀ fs/N t) over N samples lies on bin k₀;
// with a rectangular window its DFT is A N/2 at k₀ and 0 elsewhere, and
// with the Hann window the coherent gain S1 = N/2 normalises the peak to A
// as well (neighbours A/2). So the amplitude spectrum reads 1.0 (unit of
// the signal) at 50 Hz. Tolerance 1e-12: FFT rounding of O(log N ε).
#[test]
fn unit_sinusoid_on_a_bin_reads_one() {
    let fs = 1024.0;
    let n = 2048;
    let f0 = 50.0; // bin 100
    let x: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * f0 * i as f64 / fs + 0.3).sin())
        .collect();
    for window in [Window::Rectangular, Window::Hann] {
        let s = amplitude_spectrum(&x, fs, window).unwrap();
        let k = argmax(&s.values);
        println!("{window:?}: peak {} at {} Hz", s.values[k], s.freq[k]);
        assert_eq!(s.freq[k], f0);
        assert!((s.values[k] - 1.0).abs() < 1e-12, "{}", s.values[k]);
    }
    let s = amplitude_spectrum(&x, fs, Window::Rectangular).unwrap();
    let leak = s
        .values
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != 100)
        .map(|(_, v)| *v)
        .fold(0.0, f64::max);
    assert!(leak < 1e-12, "leakage {leak}");
}

// Reference: for white noise of variance σ², the one-sided PSD is flat at
// 2σ²/fs and integrates to σ². The Welch integral is an average of
// windowed mean squares; for N = 2¹⁸ Gaussian samples its relative
// standard deviation is about √(2/N_eff) with N_eff ≈ N / 1.5 (Hann
// weighting with 50 % overlap) ≈ 0.34 %, so 1.5 % is over 4 standard
// deviations. σ = 0.7 N m (σ² = 0.49 N² m²), fs = 4 kHz. Also checked:
// the mean PSD level over the band is 2σ²/fs to the same tolerance.
#[test]
fn welch_psd_of_white_noise_integrates_to_variance() {
    let mut g = common::Noise::new(2026);
    let sigma = 0.7;
    let fs = 4000.0;
    let x: Vec<f64> = (0..1 << 18).map(|_| sigma * g.normal()).collect();
    let psd = welch_psd(&x, fs, &WelchConfig::hann(1024)).unwrap();
    let var = sigma * sigma;
    let rel = (psd.integral() - var) / var;
    let inner = &psd.psd[1..psd.psd.len() - 1];
    let level = inner.iter().sum::<f64>() / inner.len() as f64;
    let rel_level = (level - 2.0 * var / fs) / (2.0 * var / fs);
    println!(
        "∫PSD = {:.6} (σ² = {var}), rel {rel:+.2e}; level rel {rel_level:+.2e}; enbw {} Hz",
        psd.integral(),
        psd.enbw
    );
    assert!(rel.abs() < 0.015);
    assert!(rel_level.abs() < 0.015);
    assert!(
        (psd.enbw / psd.df - 1.5).abs() < 1e-12,
        "Hann ENBW is 1.5 bins"
    );
}

// Reference: the STFT of a tone that switches from 100 Hz to 300 Hz at
// t = 1 s. Frames wholly before the switch peak at 100 Hz, after it at
// 300 Hz (both on bins of a 256-point frame at fs = 1280 Hz, Δf = 5 Hz),
// with amplitude 1.0 (unit of the signal; Hann coherent gain, on bin,
// tolerance 1e-12). PSD scaling: for a unit sinusoid on bin k the one-sided
// periodogram is P_k = 2 |X_k|²/(fs S2) with |X_k| = S1/2, that is
// S1²/(2 fs S2) (1/Hz times the signal unit²), tolerance 1e-12.
#[test]
fn stft_follows_a_frequency_step() {
    let fs = 1280.0;
    let x: Vec<f64> = (0..2560)
        .map(|i| {
            let t = i as f64 / fs;
            if t < 1.0 {
                (2.0 * PI * 100.0 * t).sin()
            } else {
                (2.0 * PI * 300.0 * t).sin()
            }
        })
        .collect();
    let cfg = StftConfig {
        segment_len: 256,
        hop: 128,
        window: Window::Hann,
        scaling: SpectrogramScaling::Amplitude,
    };
    let sg = stft(&x, fs, &cfg).unwrap();
    assert_eq!(sg.times.len(), (2560 - 256) / 128 + 1);
    for (i, &t) in sg.times.iter().enumerate() {
        let row = sg.frame(i);
        let k = argmax(row);
        if t + 0.1 < 1.0 {
            assert_eq!(sg.freq[k], 100.0, "frame at {t}");
            assert!((row[k] - 1.0).abs() < 1e-12);
        } else if t - 0.1 > 1.0 {
            assert_eq!(sg.freq[k], 300.0, "frame at {t}");
            assert!((row[k] - 1.0).abs() < 1e-12);
        }
    }
    let p = stft(
        &x,
        fs,
        &StftConfig {
            scaling: SpectrogramScaling::Psd,
            ..cfg
        },
    )
    .unwrap();
    let (s1, s2) = (128.0, 96.0); // Hann, N = 256: S1 = N/2, S2 = 3N/8
    let expected = s1 * s1 / (2.0 * fs * s2);
    let got = p.frame(0)[20];
    assert!(
        (got - expected).abs() < 1e-12 * expected,
        "{got} vs {expected}"
    );
}

// Reference: a linear chirp x = cos(2π(f₀ t + ½ k t²)) has instantaneous
// frequency f₀ + k t. The Morlet ridge (max over scale of |W|) follows it;
// the ridge bias of a Gaussian-windowed analysis grows with the chirp rate
// over the window, k s² ~ 20 Hz/s · (0.03 s)² ≈ 2e-2 Hz, i.e. below 1e-3
// relative at f ≥ 30 Hz, and the log-frequency grid adds up to 0.1 % (half
// its 0.2 % spacing): tolerance 0.5 % (measured about 0.1 %).
// Edges (3 √2 s of the lowest frequency) are excluded. The magnitude at the
// ridge is the chirp amplitude 1.0 to 2 % (the chirp's frequency spread
// inside the window lowers it slightly).
#[test]
fn morlet_ridge_follows_chirp() {
    let fs = 500.0;
    let n = 2500; // 5 s
    let (f0, k) = (30.0, 20.0); // 30 → 130 Hz
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * PI * (f0 * t + 0.5 * k * t * t)).cos()
        })
        .collect();
    let freqs = log_frequencies(20.0, 200.0, 1153); // ratio 1.002
    let mut cwt = MorletCwt::new(n, fs, &freqs, OMEGA0).unwrap();
    let mut out = vec![0.0; freqs.len() * n];
    cwt.magnitude_into(&x, &mut out).unwrap();
    let edge = 3.0 * 2f64.sqrt() * cwt.scale_of(f0);
    let mut worst = 0.0f64;
    let mut worst_amp = 0.0f64;
    for i in (0..n).step_by(25) {
        let t = i as f64 / fs;
        if t < edge || t > 5.0 - edge {
            continue;
        }
        let col: Vec<f64> = (0..freqs.len()).map(|r| out[r * n + i]).collect();
        let r = argmax(&col);
        let inst = f0 + k * t;
        worst = worst.max((freqs[r] - inst).abs() / inst);
        worst_amp = worst_amp.max((col[r] - 1.0).abs());
    }
    println!("Morlet ridge: worst rel. frequency error {worst:.2e}, worst amplitude error {worst_amp:.2e}");
    assert!(worst < 5e-3);
    assert!(worst_amp < 0.02);
}

// Reference: computed order tracking (Fyfe & Munck 1997). x = A sin(2θ)
// with θ(t) = ω₀t + ½αt² (shaft speed ramp 10 → 30 rev/s over 2 s,
// 40 revolutions) is, in the angle domain, a pure order-2 sinusoid; over
// 40 whole revolutions its order spectrum (rectangular window) has one line
// at order 2.000 of amplitude A = 1.5 (unit of x, N m) and nothing else.
// The time-domain spectrum of the same record smears over 20–60 Hz. The
// speed channel ω = ω₀ + αt is integrated exactly by the trapezoidal rule
// (linear in t); the cubic interpolation error is ~h⁴|x''''|/24 with
// h = 0.019 rad, ≈ 1e-7 · 16 A: tolerance 1e-4 on the amplitude and on
// the residual lines.
#[test]
fn order_two_of_a_ramping_shaft() {
    let fs = 10_000.0;
    let n = 20_000;
    let (w0, alpha) = (2.0 * PI * 10.0, 2.0 * PI * 10.0); // rad/s, rad/s²
    let a = 1.5;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let speed: Vec<f64> = t.iter().map(|&t| w0 + alpha * t).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|&t| a * (2.0 * (w0 * t + 0.5 * alpha * t * t)).sin())
        .collect();
    let os = order_spectrum(&x, fs, Shaft::Speed(&speed), 64, Window::Rectangular).unwrap();
    let k = argmax(&os.values);
    println!(
        "order peak {} at order {}, {} revs",
        os.values[k], os.orders[k], os.revolutions
    );
    assert_eq!(os.revolutions, 39); // the last sample sits just before 40 revolutions
    assert!((os.orders[k] - 2.0).abs() < 1e-12);
    assert!((os.values[k] - a).abs() < 1e-4, "{}", os.values[k]);
    let rest = os
        .values
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != k)
        .map(|(_, v)| *v)
        .fold(0.0, f64::max);
    assert!(rest < 1e-4, "other orders up to {rest}");
    // The same record analysed in time does not show a single line.
    let s = amplitude_spectrum(&x, fs, Window::Rectangular).unwrap();
    assert!(s.values.iter().cloned().fold(0.0, f64::max) < 0.5 * a);
}

// Reference: as above, with an angle channel (wrapped to [0, 2π)) and a
// speed oscillating ±30 % at 3 Hz: θ(t) = ω₀t + (0.3ω₀/Ω)(1 − cos Ωt).
// x = sin(2θ) + 0.5 sin(5θ + 1) gives lines at orders 2 (amplitude 1) and
// 5 (amplitude 0.5). Tolerance 1e-4 as above (h = 0.016 rad).
#[test]
fn orders_from_a_wrapped_angle_channel() {
    let fs = 8000.0;
    let n = 24_000;
    let w0 = 2.0 * PI * 15.0;
    let big_omega = 2.0 * PI * 3.0;
    let theta: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            w0 * t + 0.3 * w0 / big_omega * (1.0 - (big_omega * t).cos())
        })
        .collect();
    let x: Vec<f64> = theta
        .iter()
        .map(|&th| (2.0 * th).sin() + 0.5 * (5.0 * th + 1.0).sin())
        .collect();
    let wrapped: Vec<f64> = theta.iter().map(|&th| th.rem_euclid(2.0 * PI)).collect();
    let os = order_spectrum(&x, fs, Shaft::Angle(&wrapped), 64, Window::Rectangular).unwrap();
    let at = |q: f64| os.values[(q * os.revolutions as f64).round() as usize];
    println!(
        "orders: 2 → {}, 5 → {} ({} revs)",
        at(2.0),
        at(5.0),
        os.revolutions
    );
    assert!((at(2.0) - 1.0).abs() < 1e-4);
    assert!((at(5.0) - 0.5).abs() < 1e-4);
    // A shaft that stops is refused with the time named.
    let mut stop = theta.clone();
    for v in stop.iter_mut().skip(100) {
        *v = theta[100];
    }
    let e = resample_to_angle(&x, fs, Shaft::Angle(&stop), 64)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("sample 101") && e.contains("t = 0.012625"),
        "{e}"
    );
}
