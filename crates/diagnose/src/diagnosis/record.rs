//! The recording as the diagnosis sees it: the channels that name a model
//! sensor, on the recording's own time base inside the simulated span, the
//! fitting and held-out parts, and each channel's noise level.

use clonk_model::Model;
use clonk_signal::recording::{Recording, UNIT_UNKNOWN};

use crate::{DiagnoseError, Result};

/// One recorded channel compared with a model sensor.
#[derive(Debug, Clone)]
pub struct Compared {
    /// Channel name = sensor name.
    pub name: String,
    /// Index of the sensor in the model.
    pub sensor: usize,
    /// SI unit of the values.
    pub unit: String,
    /// The recorded samples at [`Record::time`].
    pub measured: Vec<f64>,
    /// Standard deviation of the measurement noise (see [`noise_sigma`]).
    pub sigma: f64,
    /// Standard deviation of the recorded values about their mean.
    pub spread: f64,
}

/// The recording, aligned and split.
#[derive(Debug, Clone)]
pub struct Record {
    /// Sample instants used (s): the recording's own, inside the model's
    /// simulated span.
    pub time: Vec<f64>,
    /// Samples fitted and samples held out: the time span is cut into
    /// [`BLOCKS`] equal windows and `held_out × BLOCKS` of them, spread
    /// evenly over the span, are held out (a transient's event and its
    /// decay are then both in each part).
    pub fit: Vec<usize>,
    pub held: Vec<usize>,
    /// The held-out windows (s).
    pub held_windows: Vec<[f64; 2]>,
    pub channels: Vec<Compared>,
    /// Recording channels that name no model sensor (reported, ignored).
    pub ignored: Vec<String>,
    /// Model sensors the recording does not have (concealed).
    pub unrecorded: Vec<String>,
    /// Samples after the end of the load case, not compared (never
    /// extrapolated).
    pub dropped_after_end: usize,
    /// Sample rate of the recording (Hz).
    pub fs: f64,
}

/// Number of time windows of the fitting/held-out split.
pub const BLOCKS: usize = 10;

impl Record {
    /// Every sample index.
    pub fn all(&self) -> Vec<usize> {
        (0..self.time.len()).collect()
    }
}

/// The held-out windows for fraction `h`: `m = round(h·BLOCKS)` (at least
/// one) windows at `floor((k + ½)·BLOCKS/m)`.
fn held_blocks(h: f64) -> Vec<usize> {
    let m = ((h * BLOCKS as f64).round() as usize).clamp(1, BLOCKS - 1);
    (0..m)
        .map(|k| (((k as f64 + 0.5) * BLOCKS as f64 / m as f64) as usize).min(BLOCKS - 1))
        .collect()
}

/// Noise standard deviation of a sampled signal from the scatter of its
/// fourth differences: for white noise of variance σ² the fourth
/// difference has variance C(8,4)·σ² = 70 σ²; a signal whose content lies
/// well below the Nyquist rate contributes (2 sin(π f/fs))⁸ of its power,
/// 1e-7 of it at f = fs/100. The median absolute value (× 1.4826 for a
/// normal distribution) keeps impacts and steps from inflating it.
pub fn noise_sigma(x: &[f64]) -> f64 {
    if x.len() < 8 {
        return 0.0;
    }
    let mut d: Vec<f64> = x
        .windows(5)
        .map(|w| (w[0] - 4.0 * w[1] + 6.0 * w[2] - 4.0 * w[3] + w[4]).abs())
        .collect();
    // Differences at the rounding level of the values count as zero.
    let floor = 64.0 * f64::EPSILON * x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    if *m > floor {
        return 1.4826 * *m / 70f64.sqrt();
    }
    // Quantised samples (an encoder, a coarse ADC) change by whole steps
    // and most fourth differences vanish: the noise is then the
    // quantisation error of the smallest step q, uniform with σ = q/√12.
    let q = x
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > floor)
        .fold(f64::INFINITY, f64::min);
    if q.is_finite() {
        q / 12f64.sqrt()
    } else {
        0.0
    }
}

fn spread(x: &[f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// Aligns `rec` with the sensors of `model` for load case `case`: keeps
/// the channels named like a sensor (their unit must be the sensor
/// quantity's SI unit or unstated), the samples inside the case's span,
/// and splits off the last `held_out` fraction of the time span.
pub fn align(model: &Model, case: &str, rec: &Recording, held_out: f64) -> Result<Record> {
    let file = rec.source.display().to_string();
    let bad = |reason: String| DiagnoseError::Spec {
        item: format!("recording {file}"),
        reason,
    };
    let lc = model
        .load_case(case)
        .ok_or_else(|| bad(format!("the model has no load case `{case}`")))?;
    if !(0.0..0.9).contains(&held_out) {
        return Err(bad(format!(
            "held-out fraction {held_out} must be in [0, 0.9)"
        )));
    }
    let fs = rec.fs.ok_or_else(|| {
        bad("the time stamps are not uniform; the diagnosis needs one sample rate".into())
    })?;
    let keep: Vec<usize> = (0..rec.time.len())
        .filter(|&i| rec.time[i] >= 0.0 && rec.time[i] <= lc.duration * (1.0 + 1e-12))
        .collect();
    let dropped_after_end = rec.time.iter().filter(|&&t| t > lc.duration).count();
    if keep.len() < 16 {
        return Err(bad(format!(
            "only {} samples fall inside the load case `{case}` (0 to {} s)",
            keep.len(),
            lc.duration
        )));
    }
    let time: Vec<f64> = keep.iter().map(|&i| rec.time[i]).collect();
    let mut channels = Vec::new();
    let mut ignored = Vec::new();
    for ch in &rec.channels {
        let Some(sensor) = model.sensors.iter().position(|s| s.name == ch.name) else {
            ignored.push(ch.name.clone());
            continue;
        };
        let si = model.sensors[sensor].quantity.si_unit();
        if ch.unit != UNIT_UNKNOWN && ch.unit != si {
            return Err(bad(format!(
                "channel `{}` is in {} but sensor `{}` measures {} in {si}",
                ch.name,
                ch.unit,
                ch.name,
                model.sensors[sensor].quantity.as_str()
            )));
        }
        let measured: Vec<f64> = keep.iter().map(|&i| ch.values[i]).collect();
        if measured.iter().all(|v| *v == measured[0]) {
            // A constant channel carries no information on the dynamics and
            // has no noise scale: reported and left out.
            ignored.push(format!("{} (constant)", ch.name));
            continue;
        }
        if let Some(i) = measured.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!(
                "channel `{}` sample {} (t = {} s) is {}",
                ch.name, keep[i], time[i], measured[i]
            )));
        }
        let sigma = noise_sigma(&measured);
        channels.push(Compared {
            name: ch.name.clone(),
            sensor,
            unit: si.to_string(),
            spread: spread(&measured),
            sigma,
            measured,
        });
    }
    if channels.is_empty() {
        return Err(bad(format!(
            "no channel names a model sensor (channels: {}; sensors: {})",
            rec.channels
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            model
                .sensors
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    // A noiseless channel (synthetic records) is weighted as if its noise
    // were 1e-6 of its spread, so that weights stay finite.
    for c in &mut channels {
        c.sigma = c.sigma.max(1e-6 * c.spread).max(f64::MIN_POSITIVE);
    }
    let unrecorded = model
        .sensors
        .iter()
        .filter(|s| !channels.iter().any(|c| c.name == s.name))
        .map(|s| s.name.clone())
        .collect();
    let (t0, t1) = (time[0], time[time.len() - 1]);
    let width = (t1 - t0) / BLOCKS as f64;
    let blocks = held_blocks(held_out);
    let block_of = |t: f64| (((t - t0) / width) as usize).min(BLOCKS - 1);
    let (held, fit): (Vec<usize>, Vec<usize>) =
        (0..time.len()).partition(|&i| blocks.contains(&block_of(time[i])));
    let held_windows = blocks
        .iter()
        .map(|&b| [t0 + b as f64 * width, t0 + (b + 1) as f64 * width])
        .collect();
    Ok(Record {
        time,
        fit,
        held,
        held_windows,
        channels,
        ignored,
        unrecorded,
        dropped_after_end,
        fs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gaussian noise by Box–Muller from a fixed linear congruential
    /// sequence (Knuth MMIX constants).
    fn noise(n: usize, sigma: f64) -> Vec<f64> {
        let mut s: u64 = 12345;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| sigma * (-2.0 * u().ln()).sqrt() * (2.0 * std::f64::consts::PI * u()).cos())
            .collect()
    }

    #[test]
    fn noise_level_of_white_noise_on_a_slow_sine() {
        // σ = 0.02 on a unit sine at fs/200: the estimate must be within
        // the sampling scatter of a median of 20 000 values (≈ 1.5 %) plus
        // the sine's contribution (2 sin(π/200))⁸ ≈ 4e-11 of its power.
        let n = 20_000;
        let e = noise(n, 0.02);
        let x: Vec<f64> = (0..n)
            .map(|i| (2.0 * std::f64::consts::PI * i as f64 / 200.0).sin() + e[i])
            .collect();
        let s = noise_sigma(&x);
        assert!((s / 0.02 - 1.0).abs() < 0.05, "sigma {s}");
    }

    #[test]
    fn noise_level_of_a_quantised_channel_is_its_rounding_error() {
        // A slow sine rounded to steps of 1e-3: the rounding error is
        // uniform on ±q/2, σ = q/√12 (Widrow & Kollár, Quantization Noise,
        // 2008, ch. 4).
        let q = 1e-3;
        let x: Vec<f64> = (0..20_000)
            .map(|i| {
                ((0.05 * (2.0 * std::f64::consts::PI * i as f64 / 20_000.0).sin()) / q).round() * q
            })
            .collect();
        let s = noise_sigma(&x);
        assert!((s / (q / 12f64.sqrt()) - 1.0).abs() < 1e-6, "sigma {s}");
    }

    #[test]
    fn noise_level_ignores_a_step() {
        let n = 4000;
        let e = noise(n, 0.01);
        let x: Vec<f64> = (0..n)
            .map(|i| if i < n / 2 { 0.0 } else { 5.0 } + e[i])
            .collect();
        assert!((noise_sigma(&x) / 0.01 - 1.0).abs() < 0.08);
    }
}
