//! Order analysis by computed order tracking (Fyfe & Munck 1997): a
//! channel sampled in time is resampled at equal increments of shaft
//! angle, where a component locked to the shaft at order `q` (q cycles per
//! revolution) is a pure sinusoid whatever the speed does; its spectrum
//! over a whole number of revolutions is the order spectrum.
//!
//! The shaft angle comes from an angle channel (rad; wrapped angles are
//! unwrapped) or from a speed channel (rad/s, integrated by the trapezoidal
//! rule from θ = 0). The angle must be strictly monotonic over the record:
//! orders are undefined while the shaft stands still. The channel is
//! interpolated at the target angles by a cubic Lagrange polynomial through
//! the four nearest samples, in the angle coordinate.

use crate::error::{invalid, Result};
use crate::spectrum::{FramePlan, Window};

/// Where the shaft angle comes from.
#[derive(Debug, Clone, Copy)]
pub enum Shaft<'a> {
    /// Shaft angle, rad, one value per sample of the channel.
    Angle(&'a [f64]),
    /// Shaft speed, rad/s, one value per sample of the channel.
    Speed(&'a [f64]),
}

/// A channel resampled in the angle domain.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleDomain {
    /// Shaft angle of each sample, rad, from the first sample's angle.
    pub angle: Vec<f64>,
    /// Channel values at those angles.
    pub values: Vec<f64>,
    pub samples_per_rev: usize,
}

/// Order spectrum: peak amplitude per order.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderSpectrum {
    /// Orders (cycles per revolution) of the bins; resolution `1/revolutions`.
    pub orders: Vec<f64>,
    /// Peak amplitude, unit of the channel.
    pub values: Vec<f64>,
    /// Whole revolutions analysed.
    pub revolutions: usize,
}

/// Shaft angle (rad) of each sample, monotonically increasing, from the
/// shaft description. A decreasing shaft is mirrored (orders do not care
/// about the sense of rotation).
pub fn shaft_angle(shaft: Shaft<'_>, fs: f64, n: usize) -> Result<Vec<f64>> {
    let mut theta = match shaft {
        Shaft::Angle(a) => {
            if a.len() != n {
                return Err(invalid(
                    "shaft_angle",
                    format!("{} angle samples for a channel of {n}", a.len()),
                ));
            }
            // Unwrap jumps larger than π (an angle given modulo 2π).
            let mut out = Vec::with_capacity(n);
            let mut offset = 0.0;
            for (i, &v) in a.iter().enumerate() {
                if i > 0 {
                    let d = v + offset - out[i - 1];
                    if d > std::f64::consts::PI {
                        offset -= 2.0 * std::f64::consts::PI;
                    } else if d < -std::f64::consts::PI {
                        offset += 2.0 * std::f64::consts::PI;
                    }
                }
                out.push(v + offset);
            }
            out
        }
        Shaft::Speed(w) => {
            if w.len() != n {
                return Err(invalid(
                    "shaft_angle",
                    format!("{} speed samples for a channel of {n}", w.len()),
                ));
            }
            let dt = 1.0 / fs;
            let mut out = Vec::with_capacity(n);
            let mut th = 0.0;
            for (i, &v) in w.iter().enumerate() {
                if i > 0 {
                    th += 0.5 * (w[i - 1] + v) * dt;
                }
                out.push(th);
            }
            out
        }
    };
    if theta.len() >= 2 && theta[theta.len() - 1] < theta[0] {
        for t in &mut theta {
            *t = -*t;
        }
    }
    if let Some(i) = theta
        .windows(2)
        .position(|w| w[1] <= w[0] || !w[1].is_finite())
    {
        return Err(invalid(
            "shaft_angle",
            format!(
                "shaft angle not strictly monotonic at sample {} (t = {:.6} s): the shaft stops or reverses, orders are undefined there",
                i + 1,
                (i + 1) as f64 / fs
            ),
        ));
    }
    Ok(theta)
}

/// Resample `x` (sampled at `fs`) at `samples_per_rev` equal angle steps
/// per revolution over the angle range the record covers.
pub fn resample_to_angle(
    x: &[f64],
    fs: f64,
    shaft: Shaft<'_>,
    samples_per_rev: usize,
) -> Result<AngleDomain> {
    if x.len() < 4 {
        return Err(invalid(
            "resample_to_angle",
            format!("{} samples < 4", x.len()),
        ));
    }
    if samples_per_rev < 4 {
        return Err(invalid(
            "resample_to_angle",
            format!("{samples_per_rev} samples per revolution < 4"),
        ));
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(invalid("resample_to_angle", format!("sample rate {fs} Hz")));
    }
    let theta = shaft_angle(shaft, fs, x.len())?;
    let d_theta = 2.0 * std::f64::consts::PI / samples_per_rev as f64;
    let span = theta[theta.len() - 1] - theta[0];
    let count = (span / d_theta).floor() as usize + 1;
    // The resampled signal must not alias: compare the angle step with the
    // largest angle travelled per time sample.
    let max_step = theta.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    if max_step > 4.0 * d_theta {
        return Err(invalid(
            "resample_to_angle",
            format!(
                "the shaft turns up to {:.4} rad per time sample, more than 4 angle steps of {d_theta:.4} rad: raise fs or samples_per_rev",
                max_step
            ),
        ));
    }
    let mut angle = Vec::with_capacity(count);
    let mut values = Vec::with_capacity(count);
    let mut i = 0usize; // theta[i] <= target < theta[i+1]
    let n = x.len();
    for j in 0..count {
        let target = theta[0] + j as f64 * d_theta;
        while i + 2 < n && theta[i + 1] <= target {
            i += 1;
        }
        // Four-point stencil around [i, i+1], shifted inside the record.
        let s = i.saturating_sub(1).min(n - 4);
        let knots = &theta[s..s + 4];
        let mut v = 0.0;
        for m in 0..4 {
            let mut l = 1.0;
            for q in 0..4 {
                if q != m {
                    l *= (target - knots[q]) / (knots[m] - knots[q]);
                }
            }
            v += l * x[s + m];
        }
        angle.push(j as f64 * d_theta);
        values.push(v);
    }
    Ok(AngleDomain {
        angle,
        values,
        samples_per_rev,
    })
}

/// Order spectrum of `x` over the whole revolutions the record covers.
pub fn order_spectrum(
    x: &[f64],
    fs: f64,
    shaft: Shaft<'_>,
    samples_per_rev: usize,
    window: Window,
) -> Result<OrderSpectrum> {
    let ad = resample_to_angle(x, fs, shaft, samples_per_rev)?;
    let revolutions = (ad.values.len() - 1) / samples_per_rev;
    if revolutions < 1 {
        return Err(invalid(
            "order_spectrum",
            "the record covers less than one revolution",
        ));
    }
    let m = revolutions * samples_per_rev;
    let mut plan = FramePlan::new(m, window)?;
    let mut values = vec![0.0; plan.bins()];
    plan.amplitude_into(&ad.values[..m], &mut values)?;
    let orders = (0..values.len())
        .map(|k| k as f64 / revolutions as f64)
        .collect();
    Ok(OrderSpectrum {
        orders,
        values,
        revolutions,
    })
}
