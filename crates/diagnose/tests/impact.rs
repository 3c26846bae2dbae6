//! Impact classification on synthetic transients whose events are known by
//! construction: a mesh displacement x(t) = m + A(t) cos 2πt with a linearly
//! decaying amplitude, lash δ = 1, m = 0.7, A = 2.05 − 0.5 t, 0 ≤ t < 4 s.
//! The dips m − A at t ≈ k + ½ are −1.1, −0.6 (past −δ/2: double-sided),
//! −0.1, 0.4 (inside the clearance: single-sided), so the solution type is
//! D(2)+S(2) in the notation of seed 000 Table 4. The event times are found
//! here independently, by bisection on the analytic x(t); the pinion
//! acceleration is a 250 Hz burst of amplitude B_k = 100 (k + 1) rad/s²
//! starting at each impact, so its peak-to-peak is 2 B_k.

use clonk_diagnose::impact::{
    classify, severity_rss, solution_type, ImpactKind, ImpactOptions, MeshSignal, Side,
};

const FS: f64 = 20_000.0;
const M: f64 = 0.7;

fn x_of(t: f64) -> f64 {
    M + (2.05 - 0.5 * t) * (2.0 * std::f64::consts::PI * t).cos()
}

/// Roots of x(t) − level in [0, 4) with the sign of the crossing, by a scan
/// at 1 µs and bisection to 1e-12 s.
fn crossings(level: f64) -> Vec<(f64, bool)> {
    let mut out = Vec::new();
    let h = 1e-6;
    let mut t = 0.0;
    while t + h < 4.0 {
        let (a, b) = (x_of(t) - level, x_of(t + h) - level);
        if a.signum() != b.signum() && a != 0.0 {
            let (mut lo, mut hi) = (t, t + h);
            while hi - lo > 1e-12 {
                let mid = 0.5 * (lo + hi);
                if (x_of(mid) - level).signum() == a.signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push((hi, b > a));
        }
        t += h;
    }
    out
}

/// Expected impacts: (time, side) in time order.
fn expected_impacts() -> Vec<(f64, Side)> {
    let mut v: Vec<(f64, Side)> = crossings(0.5)
        .into_iter()
        .filter(|c| c.1)
        .map(|c| (c.0, Side::Drive))
        .chain(
            crossings(-0.5)
                .into_iter()
                .filter(|c| !c.1)
                .map(|c| (c.0, Side::Coast)),
        )
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Time, displacement, acceleration and the expected impacts.
type Signals = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<(f64, Side)>);

fn signals() -> Signals {
    let n = (4.0 * FS) as usize;
    let time: Vec<f64> = (0..n).map(|i| i as f64 / FS).collect();
    let x: Vec<f64> = time.iter().map(|&t| x_of(t)).collect();
    let imp = expected_impacts();
    let accel: Vec<f64> = time
        .iter()
        .map(|&t| {
            imp.iter()
                .enumerate()
                .map(|(k, &(tk, _))| {
                    let tau = t - tk;
                    if (0.0..0.02).contains(&tau) {
                        100.0 * (k + 1) as f64 * (2.0 * std::f64::consts::PI * 250.0 * tau).sin()
                    } else {
                        0.0
                    }
                })
                .sum()
        })
        .collect();
    (time, x, accel, imp)
}

/// Events, classes, Table 4 label, Table 5 style values and the Fig. 15
/// severity. Times within one sample after the true crossing; peak-to-peak
/// within 1e-3 of 2 B_k (a sampled 250 Hz sine at 20 kHz misses its peak by
/// at most 1 − cos(π·250/20000) = 7.7e-4).
#[test]
fn displacement_channel_gives_d2_s2() {
    let (time, x, accel, imp) = signals();
    assert_eq!(imp.len(), 6, "{imp:?}");
    let a = classify(
        &time,
        MeshSignal::Displacement { x: &x, lash: 1.0 },
        Some(&accel),
        &ImpactOptions::default(),
    )
    .unwrap();
    assert_eq!(a.initial, Some(Side::Drive));
    assert_eq!(a.solution_type, "D(2)+S(2)");
    assert_eq!((a.doubles, a.singles), (2, 2));
    assert_eq!(a.losses.len(), 6);
    let kinds: Vec<ImpactKind> = a.impacts.iter().map(|i| i.kind).collect();
    assert_eq!(
        kinds,
        vec![
            ImpactKind::DoubleFirst(1),
            ImpactKind::DoubleSecond(1),
            ImpactKind::DoubleFirst(2),
            ImpactKind::DoubleSecond(2),
            ImpactKind::Single,
            ImpactKind::Single
        ]
    );
    for (k, (got, want)) in a.impacts.iter().zip(&imp).enumerate() {
        assert_eq!(got.side, want.1);
        assert!(
            got.time >= want.0 && got.time - want.0 <= 1.0 / FS,
            "impact {k}: {} vs {}",
            got.time,
            want.0
        );
        let b2 = 200.0 * (k + 1) as f64;
        assert!(
            (got.peak_to_peak - b2).abs() <= 1e-3 * b2,
            "impact {k}: {}",
            got.peak_to_peak
        );
    }
    assert_eq!(a.double_pp.len(), 2);
    assert!((a.double_pp[1].1.unwrap() - 800.0).abs() < 0.8);
    assert!((a.single_pp[0] - 1000.0).abs() < 1.0);
    let want: f64 = (1..=6)
        .map(|k| (200.0 * k as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!((a.severity_rss - want).abs() <= 1e-3 * want);
}

/// The same transient through a mesh-force channel F = k (x ∓ δ/2) outside
/// the lash, 0 inside: the same events at the same samples.
#[test]
fn force_channel_gives_the_same_events() {
    let (time, x, accel, _) = signals();
    let f: Vec<f64> = x
        .iter()
        .map(|&v| {
            if v > 0.5 {
                1e6 * (v - 0.5)
            } else if v < -0.5 {
                1e6 * (v + 0.5)
            } else {
                0.0
            }
        })
        .collect();
    let opts = ImpactOptions::default();
    let by_x = classify(
        &time,
        MeshSignal::Displacement { x: &x, lash: 1.0 },
        Some(&accel),
        &opts,
    )
    .unwrap();
    let by_f = classify(
        &time,
        MeshSignal::Force {
            force: &f,
            threshold: 0.0,
        },
        Some(&accel),
        &opts,
    )
    .unwrap();
    assert_eq!(by_f.solution_type, "D(2)+S(2)");
    let ix: Vec<usize> = by_x.impacts.iter().map(|i| i.index).collect();
    let ifo: Vec<usize> = by_f.impacts.iter().map(|i| i.index).collect();
    assert_eq!(ix, ifo);
}

/// A 0.5 ms spurious separation inside a contact (chatter of a smoothed
/// contact law) adds a loss and a single-sided impact; a 1 ms dwell
/// requirement removes them again.
#[test]
fn debouncing_removes_chatter() {
    let (time, mut x, _, _) = signals();
    let i0 = (0.1 * FS) as usize;
    for v in &mut x[i0..i0 + 10] {
        *v = 0.0;
    }
    let raw = classify(
        &time,
        MeshSignal::Displacement { x: &x, lash: 1.0 },
        None,
        &ImpactOptions::default(),
    )
    .unwrap();
    assert_eq!(raw.solution_type, "D(2)+S(3)");
    assert_eq!(raw.impacts[0].index, i0 + 10);
    assert!(raw.severity_rss.is_nan());
    let opts = ImpactOptions {
        min_dwell: 1e-3,
        ..ImpactOptions::default()
    };
    let deb = classify(
        &time,
        MeshSignal::Displacement { x: &x, lash: 1.0 },
        None,
        &opts,
    )
    .unwrap();
    assert_eq!(deb.solution_type, "D(2)+S(2)");
}

/// A transient that never leaves contact (seed 000 Case 1 Run 4 is such a
/// "no-impact test"), the Table 4 notation, the RSS of seed 000 Table 5
/// Run 13 at 2° lash (S1 480, D1 1273/1209, D2 399/780 rad/s²:
/// √(480² + 1273² + 1209² + 399² + 780²) = 2019.95 rad/s², hand-computed),
/// and bad input.
#[test]
fn no_impact_notation_and_errors() {
    let time: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-3).collect();
    let x: Vec<f64> = time.iter().map(|t| 2.0 + (10.0 * t).sin()).collect();
    let a = classify(
        &time,
        MeshSignal::Displacement { x: &x, lash: 1.0 },
        None,
        &ImpactOptions::default(),
    )
    .unwrap();
    assert_eq!(a.solution_type, "none");
    assert!(a.impacts.is_empty() && a.losses.is_empty());
    assert_eq!(solution_type(1, 2), "D(1)+S(2)");
    assert_eq!(solution_type(0, 3), "S(3)");
    assert!((severity_rss(&[480.0, 1273.0, 1209.0, 399.0, 780.0]) - 2019.953).abs() < 1e-3);
    let e = classify(
        &time[..10],
        MeshSignal::Displacement { x: &x, lash: 1.0 },
        None,
        &ImpactOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("10 times but 1000 displacements"), "{e}");
    let e = classify(
        &time,
        MeshSignal::Displacement { x: &x, lash: 0.0 },
        None,
        &ImpactOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("lash 0 must be > 0"), "{e}");
}

/// Rebounds, by construction: a mesh force held on the coast side, then
/// clearance from 0.10 to 0.40 s, a first closure at 0.40 s lasting 1 ms,
/// 2 ms of clearance, closure again at 0.403 s (the bounce of a stiff,
/// undamped mesh), a second separation at 0.90 s and a closure at 1.20 s.
/// Without merging that is three single-sided impacts, S(3); with
/// `rebound = 20 ms` the bounce joins the first impact: S(2), the first
/// with one rebound, the peak-to-peak window from 0.40 s over the bounce
/// (acceleration +300 at 0.4005 s and −500 at 0.4035 s: 800 rad/s²; the
/// unmerged first impact sees only its own 3 ms: 300 rad/s²), and one
/// contact loss fewer. A bounce on the other side is never merged.
#[test]
fn rebounds_merge_into_one_impact() {
    let fs = 10_000.0;
    let time: Vec<f64> = (0..15_000).map(|i| i as f64 / fs).collect();
    let contact =
        |t: f64| t < 0.10 || (0.40..0.401).contains(&t) || (0.403..0.90).contains(&t) || t >= 1.20;
    let force: Vec<f64> = time
        .iter()
        .map(|&t| if contact(t) { -1000.0 } else { 0.0 })
        .collect();
    let mut accel = vec![0.0; time.len()];
    accel[4005] = 300.0;
    accel[4035] = -500.0;
    let mesh = MeshSignal::Force {
        force: &force,
        threshold: 1e-3,
    };
    let raw = classify(&time, mesh, Some(&accel), &ImpactOptions::default()).unwrap();
    assert_eq!(raw.solution_type, "S(3)");
    assert_eq!(raw.losses.len(), 3);
    assert_eq!(raw.single_pp[0], 300.0);
    let opts = ImpactOptions {
        rebound: 0.02,
        ..ImpactOptions::default()
    };
    let merged = classify(&time, mesh, Some(&accel), &opts).unwrap();
    assert_eq!(merged.solution_type, "S(2)");
    assert_eq!(merged.losses.len(), 2);
    assert_eq!(merged.impacts[0].rebounds, 1);
    assert_eq!(merged.impacts[1].rebounds, 0);
    assert!((merged.impacts[0].time - 0.40).abs() < 1e-9);
    assert!((merged.impacts[1].time - 1.20).abs() < 1e-9);
    assert_eq!(merged.single_pp[0], 800.0);

    // The bounce on the other flank: a double-sided impact, kept.
    let flip: Vec<f64> = time
        .iter()
        .zip(&force)
        .map(|(&t, &f)| {
            if (0.40..0.401).contains(&t) {
                1000.0
            } else {
                f
            }
        })
        .collect();
    let mesh = MeshSignal::Force {
        force: &flip,
        threshold: 1e-3,
    };
    let d = classify(&time, mesh, None, &opts).unwrap();
    assert_eq!(d.solution_type, "D(1)+S(1)");
}
