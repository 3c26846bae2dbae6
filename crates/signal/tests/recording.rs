//! Recordings: CSV (with malformed-file messages), WAV, UFF58, HDF5, and
//! the real recordings in shared/data/real.

use std::path::{Path, PathBuf};

use clonk_h5::{FileKind, H5File};
use clonk_signal::recording::{CsvOptions, Recording, UNIT_UNKNOWN};

fn p(name: &str) -> PathBuf {
    PathBuf::from(name)
}

// Reference: the CSV header conventions of this crate (recording.rs docs)
// and exact arithmetic: values are parsed by Rust's correctly rounded
// `f64::from_str` and scaled by the SI factor of their unit (ms → s ×1e-3,
// rpm → rad/s ×π/30, deg → rad ×π/180), so the comparison is exact to one
// rounding of the product (`==` on the same expression).
#[test]
fn csv_headers_units_and_time_base() {
    let text = "# bench run 3\n\
                time_ms,torque_Nm,speed [rpm],angle (deg),raw,shaft_rad_s\n\
                0,1.5,600,90,7,1\n\
                1,-2.25,1200,180,8,2\n\
                2,0,1800,270,9,3\n";
    let opts = CsvOptions::default().with_unit("raw", "V");
    let r = Recording::from_csv_str(text, &p("bench.csv"), &opts).unwrap();
    assert_eq!(r.time, vec![0.0, 1e-3, 2.0 * 1e-3]);
    assert!((r.fs.unwrap() - 1000.0).abs() < 1e-9);
    let names: Vec<_> = r
        .channels
        .iter()
        .map(|c| (c.name.as_str(), c.unit.as_str()))
        .collect();
    assert_eq!(
        names,
        vec![
            ("torque", "N m"),
            ("speed", "rad/s"),
            ("angle", "rad"),
            ("raw", "V"),
            ("shaft", "rad/s")
        ]
    );
    assert_eq!(r.channel("torque").unwrap().values, vec![1.5, -2.25, 0.0]);
    assert_eq!(
        r.channel("speed").unwrap().values[1],
        1200.0 * (std::f64::consts::PI / 30.0)
    );
    assert_eq!(
        r.channel("angle").unwrap().values[0],
        90.0 * (std::f64::consts::PI / 180.0)
    );
    // Semicolon-separated, no time column: fs from the options.
    let r = Recording::from_csv_str(
        "a;b\n1;2\n3;4\n",
        &p("x.csv"),
        &CsvOptions {
            fs: Some(50.0),
            ..CsvOptions::default()
        },
    )
    .unwrap();
    assert_eq!(r.time, vec![0.0, 0.02]);
    assert_eq!(r.channels[0].unit, UNIT_UNKNOWN);
    // Non-uniform time stamps: no fs.
    let r = Recording::from_csv_str(
        "t,x\n0,1\n0.1,2\n0.3,3\n",
        &p("x.csv"),
        &CsvOptions::default(),
    )
    .unwrap();
    assert_eq!(r.fs, None);
    let e = r.channel("y").unwrap_err().to_string();
    assert!(e.contains("no channel \"y\"; channels: x"), "{e}");
}

// Reference: the error contract of the crate (file:line:column, 1-based
// lines counting comments, 1-based field columns), one case per kind of
// defect. Each expected message is written out in full.
#[test]
fn csv_malformed_files_are_named_precisely() {
    let o = CsvOptions::default();
    let cases = [
        ("", "bad.csv:1:1: empty file: no header line"),
        ("time,x\n", "bad.csv:2:1: no data rows after the header"),
        (
            "time,x\n0,1\n1,2,3\n",
            "bad.csv:3:3: 3 fields, the header has 2",
        ),
        (
            "time,x\n0,1\n1\n",
            "bad.csv:3:2: 1 fields, the header has 2",
        ),
        (
            "# c\ntime,x\n0,1\n1,abc\n",
            "bad.csv:4:2: cannot read \"abc\" as a number (column \"x\")",
        ),
        (
            "time,x\n0,1\n1,\n",
            "bad.csv:3:2: empty field in column \"x\"",
        ),
        (
            "time,x\n0,1\n0,2\n",
            "bad.csv:3:1: time 0 s does not increase (previous 0 s)",
        ),
        (
            "time,x,x\n0,1,2\n",
            "bad.csv:1:3: column name \"x\" appears twice",
        ),
        (
            "0,1\n1,2\n",
            "bad.csv:1:1: header expected, found the number \"0\"",
        ),
        (
            "x,y\n0,1\n",
            "bad.csv:1:1: no time column (first column `time` or `t`) and no sample rate given",
        ),
        (
            "time [N],x\n0,1\n",
            "bad.csv:1:1: time column in \"N\", which is not a time unit",
        ),
    ];
    for (text, want) in cases {
        let e = Recording::from_csv_str(text, &p("bad.csv"), &o)
            .unwrap_err()
            .to_string();
        assert_eq!(e, want, "for input {text:?}");
    }
    let e = Recording::from_csv(Path::new("/nonexistent/run.csv"), &o)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("/nonexistent/run.csv: cannot read:"), "{e}");
}

/// The shared reference data: `shared/` beside the repository (CI, main),
/// or CLONK_SHARED. The data is not in the repository (ORIGIN.md).
fn shared() -> Option<PathBuf> {
    if let Some(s) = std::env::var_os("CLONK_SHARED") {
        return Some(PathBuf::from(s));
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    [root.join("../shared"), root.join("../../shared")]
        .into_iter()
        .find(|c| c.join("data/real/ORIGIN.md").exists())
}

// Reference: shared/data/real/ORIGIN.md and diagnosis-protocol.md. EMPS
// (Janot, Gautier & Brunot 2019): 24 841 samples at 1 kHz, first row
// `0,7.45e-06,0.00010782208,2.53862809`. Two-mass bench (FdiTools): fs =
// 2500 Hz, 50 000 samples, first theta_mx −7.456285. The time stamps of
// EMPS jitter by ~2e-8 s (single-precision stamps), inside the 1e-3·dt
// uniformity tolerance, so fs is found: 1000 Hz to 1e-6 relative.
#[test]
fn real_recordings_read() {
    let Some(shared) = shared() else {
        eprintln!("real-recording leg SKIPPED: shared/data/real not found (set CLONK_SHARED)");
        return;
    };
    let emps = shared.join("data/real/emps/estimation.csv");
    let opts = CsvOptions::default()
        .with_unit("qm", "m")
        .with_unit("qg", "m")
        .with_unit("vir", "V");
    let r = Recording::from_csv(&emps, &opts).unwrap();
    assert_eq!(r.len(), 24_841);
    assert!((r.fs.unwrap() - 1000.0).abs() < 1e-3, "{:?}", r.fs);
    assert_eq!(r.channel("qm").unwrap().values[0], 7.45e-06);
    assert_eq!(r.channel("vir").unwrap().values[0], 2.53862809);
    assert_eq!(r.channel("qm").unwrap().unit, "m");
    let pulses =
        Recording::from_csv(&shared.join("data/real/emps/validation_pulses.csv"), &opts).unwrap();
    assert_eq!(pulses.channel("pulses").unwrap().unit, "N"); // header `pulses_N`
    let bench =
        Recording::read(&shared.join("data/real/two_mass_bench/MultisineTypeA.csv")).unwrap();
    assert_eq!(bench.len(), 50_000);
    assert!((bench.fs.unwrap() - 2500.0).abs() < 2.5e-3);
    assert_eq!(bench.channel("theta_mx").unwrap().values[0], -7.456285);
    // `theta_mx`, `omega_max` are names, not unit suffixes.
    assert_eq!(bench.channel("omega_max").unwrap().unit, UNIT_UNKNOWN);
}

fn wav(tag: u16, channels: u16, rate: u32, bits: u16, data: &[u8]) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&tag.to_le_bytes());
    b.extend_from_slice(&channels.to_le_bytes());
    b.extend_from_slice(&rate.to_le_bytes());
    let align = channels * bits / 8;
    b.extend_from_slice(&(rate * u32::from(align)).to_le_bytes());
    b.extend_from_slice(&align.to_le_bytes());
    b.extend_from_slice(&bits.to_le_bytes());
    b.extend_from_slice(b"data");
    b.extend_from_slice(&(data.len() as u32).to_le_bytes());
    b.extend_from_slice(data);
    b
}

// Reference: the RIFF WAVE layout (Microsoft/IBM, Multimedia Programming
// Interface and Data Specifications 1.0, 1991): interleaved little-endian
// frames; 16-bit PCM full scale 32768, 24-bit 2²³, IEEE float as is.
// Exact: every value is a dyadic fraction.
#[test]
fn wav_pcm_and_float() {
    let samples: [i16; 6] = [0, 16384, -32768, 32767, -1, 8192];
    let data: Vec<u8> = samples.iter().flat_map(|s| s.to_le_bytes()).collect();
    let r = Recording::from_wav_bytes(&wav(1, 2, 48_000, 16, &data), &p("a.wav")).unwrap();
    assert_eq!(r.fs, Some(48_000.0));
    assert_eq!(r.channels.len(), 2);
    assert_eq!(
        r.channel("ch1").unwrap().values,
        vec![0.0, -1.0, -1.0 / 32768.0]
    );
    assert_eq!(
        r.channel("ch2").unwrap().values,
        vec![0.5, 32767.0 / 32768.0, 0.25]
    );
    assert_eq!(r.time[2], 2.0 / 48_000.0);
    let d24: Vec<u8> = vec![0x00, 0x00, 0x80, 0xff, 0xff, 0x7f, 0x00, 0x00, 0x40];
    let r = Recording::from_wav_bytes(&wav(1, 1, 8000, 24, &d24), &p("b.wav")).unwrap();
    assert_eq!(
        r.channels[0].values,
        vec![-1.0, 8_388_607.0 / 8_388_608.0, 0.5]
    );
    let f: Vec<u8> = [0.125f32, -3.5]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let r = Recording::from_wav_bytes(&wav(3, 1, 100, 32, &f), &p("c.wav")).unwrap();
    assert_eq!(r.channels[0].values, vec![0.125, -3.5]);
    // Defects named with the byte offset.
    let mut cut = wav(1, 2, 48_000, 16, &data);
    cut.truncate(cut.len() - 4);
    let e = Recording::from_wav_bytes(&cut, &p("cut.wav"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "cut.wav: byte 44: data chunk truncated: header says 12 bytes, 8 present"
    );
    let e = Recording::from_wav_bytes(b"RIFX....WAVE", &p("x.wav"))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "x.wav: byte 0: not a RIFF/WAVE file");
    let e = Recording::from_wav_bytes(&wav(2, 1, 8000, 4, &[0, 0]), &p("adpcm.wav"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("adpcm.wav: byte 36: unsupported sample format (tag 2, 4 bits)"),
        "{e}"
    );
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

// Reference: fixtures written by pyuff 2.5.8 (an independent UFF writer;
// tests/data/make_uff.py). two_channels.uff: torque 12.5 sin(2π·10 t) N m
// and acceleration 0.25 cos(2π·20 t) + 0.1 m/s², t = 0.1 + 0.002 i s,
// i < 50, in %20.11e (12 significant digits): half a unit of the 12th
// digit of values up to 12.5 is 6.25e-11, tolerance 1e-10 absolute. single_uneven.uff: %13.5e, exact for the values used.
#[test]
fn uff58_from_an_independent_writer() {
    let r = Recording::read(&fixture("two_channels.uff")).unwrap();
    assert_eq!(r.len(), 50);
    assert!((r.fs.unwrap() - 500.0).abs() < 1e-9);
    assert!((r.time[0] - 0.1).abs() < 1e-15);
    let tq = r.channel("torque_in").unwrap();
    let acc = r.channel("accel_case").unwrap();
    assert_eq!((tq.unit.as_str(), acc.unit.as_str()), ("N m", "m/s^2"));
    let mut worst = 0.0f64;
    for (i, &t) in r.time.iter().enumerate() {
        let pi2 = 2.0 * std::f64::consts::PI;
        worst = worst.max((tq.values[i] - 12.5 * (pi2 * 10.0 * t).sin()).abs());
        worst = worst.max((acc.values[i] - (0.25 * (pi2 * 20.0 * t).cos() + 0.1)).abs());
    }
    println!("UFF58 worst deviation {worst:.2e}");
    assert!(worst < 1e-10);
    let u = Recording::from_uff58(&fixture("single_uneven.uff")).unwrap();
    assert_eq!(u.time, vec![0.0, 0.001, 0.003, 0.006, 0.010, 0.015, 0.021]);
    assert_eq!(u.fs, None);
    assert_eq!(
        u.channel("force_uneven").unwrap().values,
        vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    );
    assert_eq!(u.channels[0].unit, "N");
    // A data record with a letter in it, and a dataset cut short.
    let text = std::fs::read_to_string(fixture("two_channels.uff")).unwrap();
    let bad = text.replacen("1.56666541955e+00", "1.56666541X55e+00", 1);
    let e = Recording::from_uff58_str(&bad, &p("bad.uff"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "bad.uff:14:21: cannot read \"1.56666541X55e+00\" as a number"
    );
    let lines: Vec<&str> = text.lines().collect();
    // Drop the last six data records of the first dataset (5 × 4 + 2 values).
    let short = [&lines[..20], &lines[26..]].concat().join("\n");
    let e = Recording::from_uff58_str(&short, &p("short.uff"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(
            "short.uff:21:1: 28 values in the data records, record 7 announces 50 points"
        ),
        "{e}"
    );
}

// Reference: identity through the HDF5 run-file layout (docs/hdf5-schema.md
// `/run/time`, `/run/sensors/*`): a recording written and read back is the
// same bit for bit (f64 stored as IEEE binary64).
#[test]
fn recording_through_hdf5() {
    let text = "time_s,torque_Nm,speed_rad_s\n0,1.25,3\n0.001,-0.5,3.5\n0.002,0.1,4\n";
    let r = Recording::from_csv_str(text, &p("in.csv"), &CsvOptions::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("clonk_signal_rec_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.h5");
    let mut f = H5File::of_kind(FileKind::Run);
    r.add_to_h5(&mut f, "run").unwrap();
    f.write(&path).unwrap();
    let back = Recording::read(&path).unwrap();
    assert_eq!(back.time, r.time);
    assert_eq!(back.channels, r.channels);
    assert_eq!(back.fs, r.fs);
    H5File::read_kind(&path, FileKind::Run).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}
