//! A sensor's acquisition chain: anti-alias low-pass, gain and offset, and
//! the converter's pure delay.
//!
//! The low-pass is the analog Butterworth filter of order n and −3 dB
//! frequency f_c, `|H(jω)|² = 1 / (1 + (ω/ω_c)^{2n})`, discretised by the
//! bilinear transform `s = K (1 − z⁻¹)/(1 + z⁻¹)` with prewarping at the
//! cutoff, `K = ω_c / tan(π f_c / f_s)`, so that the digital filter's gain
//! at f_c is exactly that of the analog one, 1/√2 (Oppenheim & Schafer,
//! *Discrete-Time Signal Processing*, 3rd ed., §7.1.2). It is causal and
//! runs as a cascade of second-order sections (one first-order section for
//! odd n), each the factor `s² − 2 cos θ_k s + 1`, `θ_k = π (2k + n − 1)/(2n)`,
//! `k = 1..⌊n/2⌋`, of the normalised Butterworth polynomial, in direct form
//! II transposed. The sections start in the steady state of the first
//! sample (the signal is taken to have held that value before t0), so a
//! channel that starts away from zero shows no start-up transient.
//!
//! Then `y = gain · x_f + offset`, then a pure delay: `y_d(t) = y(t − delay)`
//! by linear interpolation between samples, held at the first value for
//! `t < t0 + delay`.
//!
//! ```
//! use clonk_signal::acquisition::{apply, Chain};
//! let t: Vec<f64> = (0..10).map(|k| k as f64 * 1e-3).collect();
//! let chain = Chain { gain: 2.0, offset: 1.0, ..Chain::default() };
//! let y = apply(&t, &t, &chain).unwrap();
//! assert_eq!(y[3], 2.0 * t[3] + 1.0);
//! ```

use crate::error::{invalid, Result};
use std::f64::consts::PI;

/// An acquisition chain in plain numbers (SI): filter, gain, offset, delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain {
    /// Butterworth low-pass: (order 1..=8, −3 dB cutoff in Hz).
    pub filter: Option<(u32, f64)>,
    /// Gain applied after the filter.
    pub gain: f64,
    /// Offset added after the gain, in the channel's unit.
    pub offset: f64,
    /// Pure delay \[s\], ≥ 0.
    pub delay: f64,
}

impl Default for Chain {
    /// The identity chain.
    fn default() -> Self {
        Chain {
            filter: None,
            gain: 1.0,
            offset: 0.0,
            delay: 0.0,
        }
    }
}

/// One section `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    pub b: [f64; 3],
    pub a: [f64; 2],
}

impl Section {
    /// The section's response at digital frequency `f` (Hz), sampling `fs`.
    pub fn response(&self, f: f64, fs: f64) -> (f64, f64) {
        let w = 2.0 * PI * f / fs;
        // z⁻¹ = e^{−jw}, z⁻² = e^{−2jw}.
        let (c1, s1, c2, s2) = (w.cos(), -w.sin(), (2.0 * w).cos(), -(2.0 * w).sin());
        let num = (
            self.b[0] + self.b[1] * c1 + self.b[2] * c2,
            self.b[1] * s1 + self.b[2] * s2,
        );
        let den = (
            1.0 + self.a[0] * c1 + self.a[1] * c2,
            self.a[0] * s1 + self.a[1] * s2,
        );
        let d2 = den.0 * den.0 + den.1 * den.1;
        (
            (num.0 * den.0 + num.1 * den.1) / d2,
            (num.1 * den.0 - num.0 * den.1) / d2,
        )
    }
}

/// The second-order sections of the digital Butterworth low-pass of
/// `order` at `cutoff` (Hz), sampling `fs` (Hz); `cutoff < fs/2`.
pub fn butterworth_sections(order: u32, cutoff: f64, fs: f64) -> Result<Vec<Section>> {
    const F: &str = "acquisition::butterworth_sections";
    if !(1..=8).contains(&order) {
        return Err(invalid(F, format!("order {order} is not 1..=8")));
    }
    if !(cutoff > 0.0 && cutoff.is_finite()) {
        return Err(invalid(F, format!("cutoff {cutoff} Hz is not positive")));
    }
    if cutoff >= 0.5 * fs {
        return Err(invalid(
            F,
            format!(
                "cutoff {cutoff} Hz is not below the Nyquist frequency {} Hz of the sampling",
                0.5 * fs
            ),
        ));
    }
    // Prewarped normalised cutoff: s/ω_c = (1 − z⁻¹)/(Ω (1 + z⁻¹)).
    let om = (PI * cutoff / fs).tan();
    let n = order as usize;
    let mut out = Vec::with_capacity(n.div_ceil(2));
    for k in 1..=n / 2 {
        let theta = PI * (2 * k + n - 1) as f64 / (2 * n) as f64;
        // s_n² + a s_n + 1, a = −2 cos θ_k > 0.
        let a = -2.0 * theta.cos();
        let a0 = 1.0 + a * om + om * om;
        let g = om * om / a0;
        out.push(Section {
            b: [g, 2.0 * g, g],
            a: [(2.0 * om * om - 2.0) / a0, (1.0 - a * om + om * om) / a0],
        });
    }
    if n % 2 == 1 {
        // s_n + 1.
        let a0 = 1.0 + om;
        out.push(Section {
            b: [om / a0, om / a0, 0.0],
            a: [(om - 1.0) / a0, 0.0],
        });
    }
    Ok(out)
}

/// Phase of the analog Butterworth prototype `H(jω)` of `order` at
/// `ν = f / f_c`: `−Σ_k atan2(−2 cos θ_k ν, 1 − ν²)` over the quadratic
/// factors, `− atan ν` for the first-order one of an odd order.
pub fn butterworth_analog_phase(order: u32, nu: f64) -> f64 {
    let n = order as usize;
    let mut ph = 0.0;
    for k in 1..=n / 2 {
        let theta = PI * (2 * k + n - 1) as f64 / (2 * n) as f64;
        ph -= (-2.0 * theta.cos() * nu).atan2(1.0 - nu * nu);
    }
    if n % 2 == 1 {
        ph -= nu.atan();
    }
    ph
}

/// Runs `x` through the sections in cascade, each started in the steady
/// state of `x[0]` (their DC gain is 1).
fn filter(sections: &[Section], x: &[f64]) -> Vec<f64> {
    let mut y = x.to_vec();
    let Some(&u) = x.first() else {
        return y;
    };
    for s in sections {
        let [b0, b1, b2] = s.b;
        let [a1, a2] = s.a;
        let mut z2 = (b2 - a2) * u;
        let mut z1 = (1.0 - b0) * u;
        for v in y.iter_mut() {
            let xi = *v;
            let yi = b0 * xi + z1;
            z1 = b1 * xi - a1 * yi + z2;
            z2 = b2 * xi - a2 * yi;
            *v = yi;
        }
    }
    y
}

/// Whether samples `time` are uniform (every step within 1e-6 of the
/// mean); the mean step if so.
fn uniform_step(time: &[f64]) -> Option<f64> {
    if time.len() < 2 {
        return None;
    }
    let dt = (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64;
    let ok = dt > 0.0
        && time
            .windows(2)
            .all(|w| ((w[1] - w[0]) - dt).abs() <= 1e-6 * dt);
    ok.then_some(dt)
}

/// `x` sampled at `time` through the acquisition `chain`: filter (uniform
/// sampling required), then gain and offset, then the delay. An empty or
/// single-sample signal is returned through gain and offset only.
pub fn apply(time: &[f64], x: &[f64], chain: &Chain) -> Result<Vec<f64>> {
    const F: &str = "acquisition::apply";
    if time.len() != x.len() {
        return Err(invalid(
            F,
            format!("{} times for {} samples", time.len(), x.len()),
        ));
    }
    if !(chain.gain.is_finite() && chain.offset.is_finite()) {
        return Err(invalid(F, "gain and offset must be finite"));
    }
    if !(chain.delay >= 0.0 && chain.delay.is_finite()) {
        return Err(invalid(F, format!("delay {} s is not ≥ 0", chain.delay)));
    }
    let mut y = match chain.filter {
        Some((order, cutoff)) if x.len() > 1 => {
            let dt = uniform_step(time).ok_or_else(|| {
                invalid(
                    F,
                    "the filter needs uniformly sampled, increasing time; resample first",
                )
            })?;
            filter(&butterworth_sections(order, cutoff, 1.0 / dt)?, x)
        }
        _ => x.to_vec(),
    };
    for v in &mut y {
        *v = chain.gain * *v + chain.offset;
    }
    if chain.delay > 0.0 && y.len() > 1 {
        if time.windows(2).any(|w| w[1] <= w[0]) {
            return Err(invalid(F, "the delay needs increasing time"));
        }
        let src = y.clone();
        let mut k = 0;
        for (i, v) in y.iter_mut().enumerate() {
            let t = time[i] - chain.delay;
            if t <= time[0] {
                *v = src[0];
                continue;
            }
            while k + 1 < time.len() && time[k + 1] < t {
                k += 1;
            }
            let (ta, tb) = (time[k], time[k + 1]);
            let s = (t - ta) / (tb - ta);
            *v = src[k] + s * (src[k + 1] - src[k]);
        }
    }
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(fs: f64, n: usize) -> Vec<f64> {
        (0..n).map(|k| k as f64 / fs).collect()
    }

    // Reference: prewarping maps the analog cutoff onto the digital one, so
    // |H(e^{j2πf_c/f_s})| = |H_a(jω_c)| = 1/√2 (−3.01 dB) for every order
    // (Oppenheim & Schafer §7.1.2); DC gain 1 (H_a(0) = 1).
    #[test]
    fn magnitude_at_cutoff_is_minus_3_db() {
        for order in 1..=8 {
            for (fc, fs) in [(1000.0, 100_000.0), (1000.0, 4000.0), (30.0, 1000.0)] {
                let s = butterworth_sections(order, fc, fs).unwrap();
                let h = |f: f64| {
                    s.iter().fold((1.0, 0.0), |(re, im), sec| {
                        let (a, b) = sec.response(f, fs);
                        (re * a - im * b, re * b + im * a)
                    })
                };
                let (re, im) = h(fc);
                let mag = (re * re + im * im).sqrt();
                assert!(
                    (mag - 0.5f64.sqrt()).abs() < 1e-12,
                    "order {order}, fc {fc}, fs {fs}: |H| = {mag}"
                );
                assert!((h(0.0).0 - 1.0).abs() < 1e-12);
            }
        }
    }

    /// Amplitude and phase of `y` against `sin(2π f t)`, by projection over
    /// the last `periods` whole periods.
    fn fit(t: &[f64], y: &[f64], f: f64, from: usize) -> (f64, f64) {
        let w = 2.0 * PI * f;
        let (mut a, mut b, mut n) = (0.0, 0.0, 0.0);
        for (ti, yi) in t[from..].iter().zip(&y[from..]) {
            a += yi * (w * ti).sin();
            b += yi * (w * ti).cos();
            n += 1.0;
        }
        let (a, b) = (2.0 * a / n, 2.0 * b / n);
        ((a * a + b * b).sqrt(), b.atan2(a))
    }

    // Reference: a sine of frequency f through H leaves as |H| sin(ωt + arg H);
    // well below cutoff the bilinear map's warping tan(πf/f_s)/tan(πf_c/f_s)
    // ≈ f/f_c (3e-5 relative at f_s = 100 f_c, f = f_c/10), so the measured
    // phase is the analog prototype's, arg H(jν) = −Σ_k atan2(−2 cos θ_k ν,
    // 1 − ν²) (− atan ν for odd n), θ_k = π(2k+n−1)/(2n), ν = f/f_c; and the
    // time-domain amplitude at f_c is 1/√2.
    #[test]
    fn sine_response_has_the_analog_butterworth_phase() {
        let (fc, fs) = (1000.0, 100_000.0);
        for order in [1, 2, 3, 4, 8] {
            // f = f_c/10: 1000 samples a period; 20 periods, the last 10 fitted.
            let f = fc / 10.0;
            let t = grid(fs, 20_000);
            let x: Vec<f64> = t.iter().map(|&ti| (2.0 * PI * f * ti).sin()).collect();
            let chain = Chain {
                filter: Some((order, fc)),
                ..Chain::default()
            };
            let y = apply(&t, &x, &chain).unwrap();
            let (amp, ph) = fit(&t, &y, f, 10_000);
            let want = butterworth_analog_phase(order, f / fc);
            assert!(
                (ph - want).abs() < 1e-3,
                "order {order}: phase {ph} rad, analog {want} rad"
            );
            let mag = 1.0 / (1.0 + (f / fc).powi(2 * order as i32)).sqrt();
            assert!((amp - mag).abs() < 1e-3, "order {order}: {amp} vs {mag}");
            // At the cutoff: 100 samples a period, 200 periods, last 100 fitted.
            let x: Vec<f64> = t.iter().map(|&ti| (2.0 * PI * fc * ti).sin()).collect();
            let y = apply(&t, &x, &chain).unwrap();
            let (amp, _) = fit(&t, &y, fc, 10_000);
            assert!(
                (amp - 0.5f64.sqrt()).abs() < 1e-3,
                "order {order}: amplitude at cutoff {amp}"
            );
        }
    }

    // Reference: linear interpolation of a ramp is exact, so a delay D turns
    // x = a t + c into a (t − D) + c for t ≥ t0 + D, and holds x(t0) before;
    // gain and offset act before the delay: y = g x + o.
    #[test]
    fn delay_shifts_a_ramp_exactly() {
        let t = grid(10_000.0, 200);
        let x: Vec<f64> = t.iter().map(|&ti| 3.0 * ti + 0.5).collect();
        for d in [5e-4, 2.5e-4, 1.23e-4] {
            let chain = Chain {
                gain: 1.02,
                offset: 0.1,
                delay: d,
                ..Chain::default()
            };
            let y = apply(&t, &x, &chain).unwrap();
            for (ti, yi) in t.iter().zip(&y) {
                let want = 1.02 * (3.0 * (ti - d).max(0.0) + 0.5) + 0.1;
                assert!(
                    (yi - want).abs() < 1e-12,
                    "delay {d}, t {ti}: {yi} vs {want}"
                );
            }
        }
    }

    // Reference: a constant input passes a unit-DC-gain filter unchanged
    // (sections started in steady state), and non-uniform time is refused.
    #[test]
    fn steady_start_and_non_uniform_time() {
        let t = grid(1000.0, 50);
        let x = vec![2.5; 50];
        let chain = Chain {
            filter: Some((4, 50.0)),
            ..Chain::default()
        };
        let y = apply(&t, &x, &chain).unwrap();
        assert!(y.iter().all(|v| (v - 2.5).abs() < 1e-12));
        let mut t2 = t.clone();
        t2[10] += 3e-4;
        let e = apply(&t2, &x, &chain).unwrap_err().to_string();
        assert!(e.contains("uniformly sampled"), "{e}");
        let e = apply(
            &t,
            &x,
            &Chain {
                filter: Some((4, 600.0)),
                ..chain
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("Nyquist"), "{e}");
    }
}
