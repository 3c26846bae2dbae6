//! Targets against closed-form responses: a damped oscillator's free decay
//! (time history) and a two-degree-of-freedom chain's modes.

use clonk_diagnose::lsq::{LmOptions, Parameter};
use clonk_diagnose::target::{
    evaluate, fit, mac_magnitude, Channel, MeasuredMode, ModalTarget, Mode, Objective, Response,
    Target, TimeHistoryTarget,
};

/// Free decay from x0 at rest of a viscously damped oscillator (any
/// vibration text, e.g. Inman, "Engineering Vibration", eq. 1.36):
/// x = x0 e^{−ζωt} (cos ω_d t + ζ/√(1−ζ²) sin ω_d t), ω_d = ω √(1−ζ²).
fn decay(fn_hz: f64, zeta: f64, t: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * fn_hz;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    (-zeta * w * t).exp() * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
}

fn simulate_decay(p: &[f64]) -> Result<Response, String> {
    // The "model" samples at 1 kHz on a grid offset from the measurement's,
    // so the target must interpolate.
    let time: Vec<f64> = (0..2001).map(|i| 0.0003 + 1e-3 * f64::from(i)).collect();
    let values = time.iter().map(|&t| decay(p[0], p[1], t)).collect();
    Ok(Response {
        mode_sets: vec![],
        modes: vec![],
        channels: vec![Channel {
            name: "x".into(),
            time,
            values,
        }],
    })
}

/// Noise-free: the truth (2.2 Hz, ζ = 0.0372, seed 000 Table 3 mode 1) is
/// recovered from (2.0 Hz, 0.06) to 1e-6 in frequency and 1e-4 in damping
/// (measured: 2.4e-8 and 3.7e-5);
/// what is left is the bias of linear interpolation of a 1 kHz simulation
/// (error ≤ h²/8 |ẍ| = 2.4e-5 of the amplitude).
#[test]
fn time_history_recovers_damped_oscillator() {
    let (f0, z0) = (2.2, 0.0372);
    let time: Vec<f64> = (0..400).map(|i| 0.005 * f64::from(i)).collect();
    let values: Vec<f64> = time.iter().map(|&t| decay(f0, z0, t)).collect();
    let target = TimeHistoryTarget::new("decay", "x", time, values, 0.01)
        .unwrap()
        .with_window(0.0975, 1.9025)
        .unwrap();
    assert_eq!(target.len(), 361);
    let obj = Objective::new().with(target);
    let params = vec![
        Parameter::positive("f", 2.0),
        Parameter::interval("zeta", 0.06, 0.0, 1.0),
    ];
    let out = fit(&obj, params, simulate_decay, &LmOptions::default()).unwrap();
    println!("{}", out.report);
    let f = out.report.values[0];
    let z = out.report.values[1];
    assert!((f - f0).abs() / f0 < 1e-6, "f = {f}");
    assert!((z - z0).abs() / z0 < 1e-4, "zeta = {z}");
    assert!(out.after[0].rms < 1e-2 * out.before[0].rms);
}

/// With deterministic pseudo-random noise of σ = 0.01 (uniform, scaled to
/// that standard deviation) the fitted values lie within 3 reported
/// standard uncertainties of the truth and the RMS weighted residual is
/// ≈ 1 (χ²/n of a correct model).
#[test]
fn time_history_uncertainty_covers_truth_under_noise() {
    let (f0, z0) = (2.2, 0.0372);
    let mut state = 12345u64;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.01 * 12f64.sqrt()
    };
    let time: Vec<f64> = (0..400).map(|i| 0.005 * f64::from(i)).collect();
    let values: Vec<f64> = time.iter().map(|&t| decay(f0, z0, t) + noise()).collect();
    let target = TimeHistoryTarget::new("decay", "x", time, values, 0.01)
        .unwrap()
        .with_window(0.001, 1.999)
        .unwrap();
    let obj = Objective::new().with(target);
    let params = vec![
        Parameter::positive("f", 2.1),
        Parameter::interval("zeta", 0.05, 0.0, 1.0),
    ];
    let out = fit(&obj, params, simulate_decay, &LmOptions::default()).unwrap();
    let r = &out.report;
    assert!((r.values[0] - f0).abs() < 3.0 * r.std_errors[0], "{r}");
    assert!((r.values[1] - z0).abs() < 3.0 * r.std_errors[1], "{r}");
    assert!((out.after[0].rms - 1.0).abs() < 0.1, "{:?}", out.after);
    // Held out: the noise-free decay from 2 to 4 s (simulated on a longer
    // grid) is predicted by the fitted values to within 0.2 σ RMS (measured
    // 0.09 σ after, 20.9 σ at the start values): the noise-driven parameter
    // errors grow when extrapolated, but stay far below the noise.
    let time: Vec<f64> = (0..200).map(|i| 2.0 + 0.01 * f64::from(i)).collect();
    let values: Vec<f64> = time.iter().map(|&t| decay(f0, z0, t)).collect();
    let held =
        Objective::new().with(TimeHistoryTarget::new("held", "x", time, values, 0.01).unwrap());
    let long = |p: &[f64]| {
        let time: Vec<f64> = (0..4001).map(|i| 1e-3 * f64::from(i)).collect();
        let values = time.iter().map(|&t| decay(p[0], p[1], t)).collect();
        Ok(Response {
            mode_sets: vec![],
            modes: vec![],
            channels: vec![Channel {
                name: "x".into(),
                time,
                values,
            }],
        })
    };
    let before = evaluate(&held, long, &[2.1, 0.05]).unwrap();
    let after = evaluate(&held, long, &r.values).unwrap();
    assert!(
        after[0].rms < 0.2 && before[0].rms > 1.0,
        "{before:?} -> {after:?}"
    );
}

/// Two-DOF chain, ground–k1–m1–k2–m2, stiffness-proportional damping C = βK.
/// det(K − λM) = 0: m1 m2 λ² − (m1 k2 + m2 (k1 + k2)) λ + k1 k2 = 0, shape
/// φ = (k2, k1 + k2 − λ m1), ζᵢ = β ωᵢ / 2, f_d = f_n √(1 − ζ²) (closed form).
fn chain_modes(k1: f64, k2: f64, m1: f64, m2: f64, beta: f64) -> Vec<Mode> {
    let a = m1 * m2;
    let b = m1 * k2 + m2 * (k1 + k2);
    let c = k1 * k2;
    let disc = (b * b - 4.0 * a * c).sqrt();
    [(b - disc) / (2.0 * a), (b + disc) / (2.0 * a)]
        .iter()
        .map(|&lam| {
            let w = lam.sqrt();
            let zeta = beta * w / 2.0;
            Mode {
                frequency: w / (2.0 * std::f64::consts::PI) * (1.0 - zeta * zeta).sqrt(),
                damping_ratio: zeta,
                shape: vec![k2, k1 + k2 - lam * m1],
            }
        })
        .collect()
}

fn measured_chain() -> ModalTarget {
    let modes = chain_modes(1000.0, 500.0, 1.0, 2.0, 2e-3)
        .into_iter()
        .map(|m| MeasuredMode {
            frequency: m.frequency,
            damping_ratio: Some(m.damping_ratio),
            shape: Some(m.shape.iter().map(|x| x.abs()).collect()),
        })
        .collect();
    ModalTarget::new("chain", modes).unwrap()
}

/// k1, k2 and β from frequencies, damping ratios and shape magnitudes with
/// the masses known: recovered to 1e-6 from a start 30 % off.
#[test]
fn modal_target_recovers_stiffness_and_damping() {
    let obj = Objective::new().with(measured_chain());
    assert_eq!(obj.len(), 2 * (1 + 1 + 2));
    let params = vec![
        Parameter::positive("k1", 700.0),
        Parameter::positive("k2", 650.0),
        Parameter::positive("beta", 1.4e-3),
    ];
    let sim = |p: &[f64]| {
        Ok(Response {
            mode_sets: vec![],
            modes: chain_modes(p[0], p[1], 1.0, 2.0, p[2]),
            channels: vec![],
        })
    };
    let out = fit(&obj, params, sim, &LmOptions::default()).unwrap();
    let v = &out.report.values;
    for (x, t) in v.iter().zip([1000.0, 500.0, 2e-3]) {
        assert!((x - t).abs() / t < 1e-6, "{}", out.report);
    }
    assert!(out.report.identifiable());
}

/// Frequencies and shapes are invariant under K → cK, M → cM (and β fixed:
/// ζ = βω/2 unchanged), so k1, k2, m1, m2 together have one free direction
/// with equal relative components. The report must name it and give no
/// finite uncertainty.
#[test]
fn modal_target_reports_overall_scale_as_free() {
    let obj = Objective::new().with(measured_chain());
    let params = vec![
        Parameter::positive("k1", 900.0),
        Parameter::positive("k2", 600.0),
        Parameter::positive("m1", 1.1),
        Parameter::positive("m2", 1.8),
    ];
    let sim = |p: &[f64]| {
        Ok(Response {
            mode_sets: vec![],
            modes: chain_modes(p[0], p[1], p[2], p[3], 2e-3),
            channels: vec![],
        })
    };
    let out = fit(&obj, params, sim, &LmOptions::default()).unwrap();
    let r = &out.report;
    println!("{r}");
    assert_eq!(r.free_directions.len(), 1, "{r}");
    let c = &r.free_directions[0].components;
    assert_eq!(c.len(), 4);
    assert!(c.iter().all(|(_, x)| (x - 1.0).abs() < 1e-4), "{c:?}");
    assert!(r.std_errors.iter().all(|s| s.is_infinite()));
    // The identifiable ratios are fitted: k1/m1 and k2/m2 as in the truth.
    assert!((r.values[0] / r.values[2] - 1000.0).abs() < 1e-4);
    assert!((r.values[1] / r.values[3] - 250.0).abs() < 1e-4);
}

/// MAC pairing finds partners whatever the order the model lists modes in:
/// at the truth, with the simulated modes reversed, every residual is zero
/// (to rounding), and the paired MACs are 1.
#[test]
fn mac_pairing_is_order_independent() {
    let t = measured_chain();
    let mut modes = chain_modes(1000.0, 500.0, 1.0, 2.0, 2e-3);
    modes.reverse();
    let pairs = t.pair(&modes).unwrap();
    assert_eq!(pairs.iter().map(|p| p.0).collect::<Vec<_>>(), vec![1, 0]);
    assert!(pairs.iter().all(|p| (p.1 - 1.0).abs() < 1e-12));
    let mut r = Vec::new();
    t.residuals_into(
        &Response {
            mode_sets: vec![],
            modes,
            channels: vec![],
        },
        &mut r,
    )
    .unwrap();
    assert!(r.iter().all(|x| x.abs() < 1e-9), "{r:?}");
    // MAC of orthogonal-magnitude shapes is 0, of proportional ones 1.
    assert_eq!(mac_magnitude(&[1.0, 0.0], &[0.0, 2.0]), 0.0);
    assert!((mac_magnitude(&[1.0, -2.0], &[-2.0, 4.0]) - 1.0).abs() < 1e-15);
}

/// A simulated channel that does not cover the target's window is an error
/// naming the target, the channel and the times.
#[test]
fn uncovered_window_is_an_error() {
    let t =
        TimeHistoryTarget::new("torque", "T_ds", vec![0.0, 1.0, 2.0], vec![0.0; 3], 1.0).unwrap();
    let resp = Response {
        mode_sets: vec![],
        modes: vec![],
        channels: vec![Channel {
            name: "T_ds".into(),
            time: vec![0.0, 1.5],
            values: vec![0.0, 0.0],
        }],
    };
    let mut out = Vec::new();
    let e = t.residuals_into(&resp, &mut out).unwrap_err().to_string();
    assert!(
        e.contains("torque") && e.contains("T_ds") && e.contains("2 s"),
        "{e}"
    );
    let e = TimeHistoryTarget::new("x", "x", vec![0.0, 0.0], vec![1.0, 1.0], 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not strictly increasing at sample 1"), "{e}");
}
