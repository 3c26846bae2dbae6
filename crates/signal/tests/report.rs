//! The spectra pipeline end to end.

use std::path::Path;

use clonk_h5::{FileKind, H5File};
use clonk_signal::recording::{CsvOptions, Recording};
use clonk_signal::report::{write_spectra, SpectraConfig};

// Reference: the mean square of A sin(2π f t) is A²/2, and the Welch
// integral equals the average windowed mean square (Parseval), which for
// a tone of many periods per segment (25 Hz, 4096 samples at 1 kHz: 102
// periods) differs from A²/2 by the window's end effect, below 1e-3
// relative (measured here). Channels: 3 sin(2π·25 t) N m and
// 0.5 sin(2π·120 t) + 0.2 rad/s (mean removed by the detrend, so A²/2 =
// 0.125). Besides: the file is a valid run file (Rust read_kind), and one
// PSD plot is drawn per unit.
#[test]
fn write_spectra_end_to_end() {
    let fs = 1000.0;
    let text: String = std::iter::once("time_s,torque_Nm,speed_rad_s\n".to_string())
        .chain((0..20_000).map(|i| {
            let t = i as f64 / fs;
            let pi2 = 2.0 * std::f64::consts::PI;
            format!(
                "{t},{},{}\n",
                3.0 * (pi2 * 25.0 * t).sin(),
                0.5 * (pi2 * 120.0 * t).sin() + 0.2
            )
        }))
        .collect();
    let rec =
        Recording::from_csv_str(&text, Path::new("bench.csv"), &CsvOptions::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("clonk_signal_report_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = write_spectra(&rec, &SpectraConfig::default(), &dir).unwrap();
    let f = H5File::read_kind(&out.h5, FileKind::Run).unwrap();
    let df = f.f64("spectra/torque/freq").unwrap().0[1];
    let integral = |ch: &str| {
        f.f64(&format!("spectra/{ch}/psd"))
            .unwrap()
            .0
            .iter()
            .sum::<f64>()
            * df
    };
    let (tq, sp) = (integral("torque"), integral("speed"));
    println!("∫PSD torque {tq} (4.5), speed {sp} (0.125)");
    assert!((tq - 4.5).abs() / 4.5 < 1e-3);
    assert!((sp - 0.125).abs() / 0.125 < 1e-3);
    assert_eq!(
        f.dataset("spectra/torque/psd").unwrap().unit(),
        Some("(N m)^2/Hz")
    );
    let (amp, _) = f.f64("spectra/torque/amplitude").unwrap();
    let k = amp
        .iter()
        .enumerate()
        .fold(0, |b, (i, &v)| if v > amp[b] { i } else { b });
    let fa = f.f64("spectra/torque/amplitude_freq").unwrap().0;
    assert_eq!(fa[k], 25.0);
    assert!((amp[k] - 3.0).abs() < 1e-9, "{}", amp[k]);
    let names: Vec<String> = out
        .plots
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        vec![
            "time_history.png",
            "spectrogram_torque.png",
            "spectrogram_speed.png",
            "psd_N_m.png",
            "psd_rad_s.png"
        ]
    );
    for p in &out.plots {
        assert!(std::fs::metadata(p).unwrap().len() > 10_000);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// Reference: issue 20. Channels `a.b` and `a_b` (both valid names) used to
// slug to the same `spectrogram_a_b.png`, the second overwriting the
// first. Each channel now has its own file, named by clonk_h5's
// unique_file_stems (names kept as written when usable), and every file
// listed exists.
#[test]
fn channels_that_slug_alike_get_their_own_spectrograms() {
    let text: String = std::iter::once("time_s,a.b,a_b\n".to_string())
        .chain((0..256).map(|i| format!("{},{},{}\n", i as f64 / 100.0, i % 7, i % 5)))
        .collect();
    let rec =
        Recording::from_csv_str(&text, Path::new("dots.csv"), &CsvOptions::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("clonk_signal_stems_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = write_spectra(&rec, &SpectraConfig::default(), &dir).unwrap();
    let names: Vec<String> = out
        .plots
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        vec![
            "time_history.png",
            "spectrogram_a.b.png",
            "spectrogram_a_b.png",
            "psd_unknown.png"
        ]
    );
    for p in &out.plots {
        assert!(p.exists(), "{}", p.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
