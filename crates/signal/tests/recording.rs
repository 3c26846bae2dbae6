//! Recordings: CSV (with malformed-file messages, commented headers, units
//! rows, sidecar unit tables), WAV, UFF58 and 58b, clonk and plain HDF5,
//! validation of what users bring, resampling, and the real recordings in
//! shared/data/real.

use std::f64::consts::PI;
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
            "bad.csv:3:1: time 0 s repeats the previous stamp",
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

// Reference: numpy.savetxt's documented defaults (fmt '%.18e', comments
// '# ', the header written as a comment line, a newline in the header
// giving a second comment line), and the unit table of recording.rs: the
// values are exact decimal fractions scaled by their SI factor, so the
// comparison is `==` on the same expression.
#[test]
fn csv_commented_header_and_units_row() {
    let o = CsvOptions::default();
    // np.savetxt(f, a, delimiter=",", header="time,torque_Nm,speed [rpm]")
    let numpy = "# time,torque_Nm,speed [rpm]\n\
                 0.000000000000000000e+00,1.500000000000000000e+00,6.000000000000000000e+02\n\
                 1.000000000000000021e-03,-2.250000000000000000e+00,1.200000000000000000e+03\n";
    let r = Recording::from_csv_str(numpy, &p("np.csv"), &o).unwrap();
    assert_eq!(r.time, vec![0.0, 1e-3]);
    assert_eq!(r.channel("torque").unwrap().values, vec![1.5, -2.25]);
    assert_eq!(r.channel("torque").unwrap().unit, "N m");
    assert_eq!(
        r.channel("speed").unwrap().values,
        vec![600.0 * (PI / 30.0), 1200.0 * (PI / 30.0)]
    );
    // header="time,speed,torque\ns,rpm,kNm": names, then units, both comments.
    let numpy2 = "# time,speed,torque\n# s,rpm,kNm\n0,600,1.5\n0.5,1200,2\n";
    let r = Recording::from_csv_str(numpy2, &p("np2.csv"), &o).unwrap();
    assert_eq!(r.time, vec![0.0, 0.5]);
    assert_eq!(r.channel("speed").unwrap().unit, "rad/s");
    assert_eq!(
        r.channel("torque").unwrap().values,
        vec![1.5 * 1e3, 2.0 * 1e3]
    );
    // An ordinary comment above a real header is still only a comment.
    let r = Recording::from_csv_str("# bench 3\ntime,x\n0,1\n1,2\n", &p("c.csv"), &o).unwrap();
    assert_eq!(r.channel("x").unwrap().values, vec![1.0, 2.0]);
    // Units row, plain and bracketed, below an uncommented header.
    for (text, unit_speed) in [
        ("time,speed,torque\ns,rad/s,N m\n0,3,1.5\n0.001,4,2\n", 1.0),
        (
            "time,speed,torque\n[s],[rpm],[N m]\n0,3,1.5\n0.001,4,2\n",
            PI / 30.0,
        ),
        ("time;speed;torque\nms;rpm;Nm\n0;3;1.5\n1;4;2\n", PI / 30.0),
    ] {
        let r = Recording::from_csv_str(text, &p("u.csv"), &o).unwrap();
        assert_eq!(r.time, vec![0.0, 0.001], "{text:?}");
        assert_eq!(r.len(), 2, "the units row is not a sample: {text:?}");
        assert_eq!(
            r.channel("speed").unwrap().values,
            vec![3.0 * unit_speed, 4.0 * unit_speed],
            "{text:?}"
        );
        assert_eq!(r.channel("torque").unwrap().unit, "N m", "{text:?}");
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clonk_signal_rec_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

// Reference: the sidecar contract (recording.rs `from_csv`): `REC.units.toml`
// beside `REC.csv`, a TOML table `channel = "unit"`; units from the unit
// table (kNm → N m ×1e3, rpm → rad/s ×π/30), exact products.
#[test]
fn csv_sidecar_unit_table() {
    let d = scratch("sidecar");
    let csv = d.join("run.csv");
    std::fs::write(&csv, "time,torque,speed,raw\n0,1.5,600,7\n0.01,2,1200,8\n").unwrap();
    std::fs::write(
        d.join("run.units.toml"),
        "torque = \"kNm\"\nspeed = \"rpm\"\n",
    )
    .unwrap();
    let r = Recording::from_csv(&csv, &CsvOptions::default()).unwrap();
    assert_eq!(
        r.channel("torque").unwrap().values,
        vec![1.5 * 1e3, 2.0 * 1e3]
    );
    assert_eq!(r.channel("torque").unwrap().unit, "N m");
    assert_eq!(r.channel("speed").unwrap().values[1], 1200.0 * (PI / 30.0));
    assert_eq!(r.channel("raw").unwrap().unit, UNIT_UNKNOWN);
    // Read through the entry point `clonk diagnose` uses, too.
    assert_eq!(Recording::read(&csv).unwrap(), r);
    // A sidecar that contradicts the header, or names no column.
    std::fs::write(&csv, "time,torque [N m]\n0,1.5\n0.01,2\n").unwrap();
    std::fs::write(d.join("run.units.toml"), "torque = \"kNm\"\n").unwrap();
    let e = Recording::read(&csv).unwrap_err().to_string();
    assert!(
        e.ends_with("run.units.toml: the sidecar gives column \"torque\" the unit \"kNm\", which contradicts \"N m\" stated before"),
        "{e}"
    );
    std::fs::write(d.join("run.units.toml"), "torq = \"N m\"\n").unwrap();
    let e = Recording::read(&csv).unwrap_err().to_string();
    assert!(
        e.contains("run.units.toml: names channel \"torq\", which"),
        "{e}"
    );
    assert!(e.ends_with("does not have (columns: time, torque)"), "{e}");
    std::fs::write(d.join("run.units.toml"), "torque = 3\n").unwrap();
    let e = Recording::read(&csv).unwrap_err().to_string();
    assert!(
        e.ends_with("entry \"torque\" is not a string (expected `torque = \"unit\"`)"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

// Reference: issue 19's list of defects, each with the place (file, line
// and column, or dataset and sample) and the problem. Table-driven: input
// text → the expected message (a substring where the message goes on to
// list the unit table).
#[test]
fn recording_defects_are_refused_with_their_place() {
    let o = CsvOptions::default();
    let cases = [
        // repeated and non-monotonic time
        ("time,x\n0,1\n0,2\n", "bad.csv:3:1: time 0 s repeats the previous stamp"),
        (
            "time,x\n0,1\n1,2\n0.5,3\n",
            "bad.csv:4:1: time 0.5 s goes back from the previous stamp 1 s (time must increase)",
        ),
        // a gap: median step 1 s, one step of 2 s (> 1.5 × median)
        (
            "time,x\n0,1\n1,1\n2,1\n3,1\n5,1\n6,1\n",
            "bad.csv:6:1: gap in time: step of 2 s from 3 s to 5 s is 2.0 times the median step 1 s",
        ),
        // NaN and inf, row and column
        (
            "time,x\n0,1\n1,nan\n",
            "bad.csv:3:2: nan in column \"x\" (data row 2): values must be finite numbers",
        ),
        (
            "time,x,y\n0,1,-inf\n",
            "bad.csv:2:3: -inf in column \"y\" (data row 1): values must be finite numbers",
        ),
        (
            "time,x\nNaN,1\n",
            "bad.csv:2:1: NaN in column \"time\" (data row 1): values must be finite numbers",
        ),
        // text in numbers
        (
            "time,x\n0,1\n1,1.2.3\n",
            "bad.csv:3:2: cannot read \"1.2.3\" as a number (column \"x\")",
        ),
        ("time,x\n0,1\n1,abc\n", "bad.csv:3:2: cannot read \"abc\" as a number"),
        // rows of mismatched length
        ("time,x\n0,1\n1,2,3\n", "bad.csv:3:3: 3 fields, the header has 2"),
        ("time,x\n0,1\n1\n", "bad.csv:3:2: 1 fields, the header has 2"),
        (
            "time,x\ns,V,A\n0,1\n",
            "bad.csv:2:3: units row has 3 fields, the header has 2",
        ),
        // units clonk does not convert, in the header and in a units row
        (
            "time,p [psi]\n0,1\n",
            "bad.csv:1:2: unit \"psi\" of column \"p\" is not one clonk converts to SI (known: s, ms,",
        ),
        (
            "time,p\ns,psi\n0,1\n",
            "bad.csv:2:2: unit \"psi\" of column \"p\" is not one clonk converts to SI",
        ),
        (
            "time,a,b\ns,rpm,m\n0,1,2\n",
            "",
        ),
        (
            "time [N m],x\n0,1\n",
            "bad.csv:1:1: time column in \"N m\", which is not a time unit",
        ),
    ];
    for (text, want) in cases {
        let got = Recording::from_csv_str(text, &p("bad.csv"), &o);
        if want.is_empty() {
            got.unwrap_or_else(|e| panic!("{text:?} must read: {e}"));
            continue;
        }
        let e = got.unwrap_err().to_string();
        assert!(
            e.starts_with(want),
            "for input {text:?}:\n got {e}\nwant {want}"
        );
    }
    // The same defects in plain HDF5 files (fixtures by h5py,
    // tests/data/make_h5.py), named by dataset and sample.
    let h5_cases = [
        ("bad_length.h5", "bad_length.h5: /x: 4 samples, /time has 5"),
        ("nan_value.h5", "nan_value.h5: /x sample 2: NaN is not a finite number"),
        (
            "gap.h5",
            "gap.h5: /time sample 3: gap in time: step of 3 s from 2 s to 5 s is 3.0 times the median step 1 s",
        ),
        (
            "bad_unit.h5",
            "bad_unit.h5: /p: unit \"psi\" of /p is not one clonk converts to SI",
        ),
        (
            "no_layout.h5",
            "no_layout.h5: valid HDF5, but no recording layout clonk knows",
        ),
    ];
    // And in UFF 58 (edits of the pyuff fixture ascii_same.uff): a NaN
    // value, an ordinate unit clonk does not convert, a 58b dataset whose
    // binary data is not followed by its delimiter.
    let uff = std::fs::read_to_string(fixture("ascii_same.uff")).unwrap();
    let nan = uff.replacen("-2.25000000000e+00", "               nan", 1);
    let psi = uff.replacen("N m                 ", "psi                 ", 1);
    let uff_cases = [
        (
            Recording::from_uff58_str(&nan, &p("nan.uff")),
            "nan.uff: dataset 58 at line 2 (\"torque\"), point 2: NaN is not a finite number",
        ),
        (
            Recording::from_uff58_str(&psi, &p("psi.uff")),
            "psi.uff:11:48: record 9: unit \"psi\" of the ordinate of \"torque\" is not one clonk converts to SI",
        ),
    ];
    for (got, want) in uff_cases {
        let e = got.unwrap_err().to_string();
        assert!(e.starts_with(want), "\n got {e}\nwant {want}");
    }
    let mut extra = std::fs::read(fixture("binary_mixed.uff")).unwrap();
    let at = extra
        .iter()
        .enumerate()
        .filter(|(_, &c)| c == b'\n')
        .nth(12)
        .unwrap()
        .0
        + 1;
    extra.insert(at + 64, b'X');
    let e = Recording::from_uff58_bytes(&extra, &p("x.uff"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("x.uff: dataset 58b at line 2 (\"torque\"): no closing `    -1` after the 64 bytes of binary data that record 7 implies (8 points × 1 values × 8 bytes); the ID line states 64 bytes"),
        "{e}"
    );
    for (name, want) in h5_cases {
        let e = Recording::read(&fixture(name)).unwrap_err().to_string();
        let e = e
            .rsplit_once("/tests/data/")
            .map_or(e.clone(), |(_, r)| r.to_string());
        assert!(e.starts_with(want), "{name}:\n got {e}\nwant {want}");
    }
}

// Reference: the values written by tests/data/make_h5.py (h5py over
// libhdf5), exact binary fractions, scaled by the SI factors of their
// units (rpm → rad/s ×π/30, ms → s ×1e-3, mm → m ×1e-3): `==`.
#[test]
fn plain_hdf5_from_h5py() {
    let r = Recording::read(&fixture("plain_root.h5")).unwrap();
    assert_eq!(r.time, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(r.fs, Some(4.0));
    let names: Vec<_> = r
        .channels
        .iter()
        .map(|c| (c.name.as_str(), c.unit.as_str()))
        .collect();
    // By name (HDF5 lists members alphabetically); the string dataset
    // `label` is not a channel.
    assert_eq!(
        names,
        vec![
            ("counts", UNIT_UNKNOWN),
            ("speed", "rad/s"),
            ("torque", "N m")
        ]
    );
    assert_eq!(
        r.channel("torque").unwrap().values,
        vec![1.5, -2.25, 0.0, 3.0, 4.125]
    );
    assert_eq!(
        r.channel("counts").unwrap().values,
        vec![1.0, 2.0, 3.0, 4.0, 5.0]
    );
    let k = PI / 30.0;
    assert_eq!(
        r.channel("speed").unwrap().values,
        vec![600.0 * k, 1200.0 * k, 1800.0 * k, 2400.0 * k, 3000.0 * k]
    );
    let g = Recording::read(&fixture("plain_group.h5")).unwrap();
    assert_eq!(g.time, vec![0.0, 2.0 * 1e-3, 4.0 * 1e-3, 6.0 * 1e-3]);
    assert_eq!(g.channel("x").unwrap().unit, "m");
    assert_eq!(
        g.channel("x").unwrap().values,
        vec![0.5 * 1e-3, 1.0 * 1e-3, 1.5 * 1e-3, 2.0 * 1e-3]
    );
    // A valid HDF5 file of another layout: named as such, with its datasets.
    let e = Recording::read(&fixture("no_layout.h5"))
        .unwrap_err()
        .to_string();
    assert!(!e.contains("not a readable HDF5 file"), "{e}");
    assert!(
        e.ends_with(
            "datasets found: /a [2, 3] f64, /g/b [3] f64; \
             skipped (outside what clonk reads): /s: rank 0 outside the clonk subset (1 or 2)"
        ),
        "{e}"
    );
}

// Reference: pyuff 2.5.8 wrote the same data as binary 58b and as ASCII 58
// (tests/data/make_uff58b.py); the values are exact in %20.11e, so both
// must read to identical f64s, and equal the script's formulas (torque
// list; speed (100 + 2.5 i) rpm; accel (−1)^i (i + 0.5)/4; complex
// z = (i + 0.5) − 0.25 i j). A big-endian copy (byte order field 2, every
// double byte-swapped) reads the same; a truncated one is refused.
#[test]
fn uff58b_binary_equals_ascii() {
    let b = Recording::read(&fixture("binary_mixed.uff")).unwrap();
    let a = Recording::read(&fixture("ascii_same.uff")).unwrap();
    assert_eq!(b.time, a.time);
    assert_eq!(b.channels, a.channels);
    let t: Vec<f64> = (0..8).map(|i| 0.25 + i as f64 * 0.125).collect();
    assert_eq!(b.time, t);
    assert_eq!(
        b.channel("torque").unwrap().values,
        vec![1.5, -2.25, 0.125, 3.0, 4.125, -0.0625, 1024.5, 7.0]
    );
    let k = PI / 30.0;
    let speed: Vec<f64> = (0..8).map(|i| (100.0 + 2.5 * i as f64) * k).collect();
    assert_eq!(b.channel("speed").unwrap().values, speed);
    let accel: Vec<f64> = (0..8)
        .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 } * (i as f64 + 0.5) / 4.0)
        .collect();
    assert_eq!(b.channel("accel").unwrap().values, accel);
    assert_eq!(b.channel("accel").unwrap().unit, "m/s^2");
    let cb = Recording::read(&fixture("complex_binary.uff")).unwrap();
    let ca = Recording::read(&fixture("complex_ascii.uff")).unwrap();
    assert_eq!(cb.channels, ca.channels);
    let re: Vec<f64> = (0..8).map(|i| i as f64 + 0.5).collect();
    let im: Vec<f64> = (0..8).map(|i| -0.25 * i as f64).collect();
    assert_eq!(cb.channel("volts.re").unwrap().values, re);
    assert_eq!(cb.channel("volts.im").unwrap().values, im);
    // Big endian: flip the byte-order field and every double of dataset 1.
    let mut bytes = std::fs::read(fixture("binary_mixed.uff")).unwrap();
    let nl: Vec<usize> = bytes
        .iter()
        .enumerate()
        .filter(|(_, &c)| c == b'\n')
        .map(|(i, _)| i)
        .collect();
    let id_line = nl[0] + 1; // `    58b     1     2 ...`
    assert_eq!(&bytes[id_line..id_line + 13], b"    58b     1");
    bytes[id_line + 12] = b'2';
    let data = nl[12] + 1; // after the -1, ID and 11 header lines
    for c in bytes[data..data + 64].chunks_mut(8) {
        c.reverse();
    }
    let be = Recording::from_uff58_bytes(&bytes, &p("be.uff")).unwrap();
    assert_eq!(be.channels, b.channels);
    // Single precision (ordinate type 2): 4-byte floats; the torque values
    // are exact in f32. Record 7 is line 9 of the file.
    let mut single = std::fs::read(fixture("binary_mixed.uff")).unwrap();
    let r7 = nl[7] + 1;
    assert_eq!(&single[r7..r7 + 10], b"         4");
    single[r7 + 9] = b'2';
    let le: Vec<u8> = b
        .channel("torque")
        .unwrap()
        .values
        .iter()
        .flat_map(|&v| (v as f32).to_le_bytes())
        .collect();
    single.splice(data..data + 64, le);
    let s32 = Recording::from_uff58_bytes(&single, &p("f32.uff")).unwrap();
    assert_eq!(s32.channels, b.channels);
    // Cut inside the binary data of the first dataset.
    let e = Recording::from_uff58_bytes(&bytes[..data + 40], &p("cut.uff"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "cut.uff: dataset 58b at line 2 (\"torque\"): file ends inside the binary data: 8 points need 64 bytes, 40 remain"
    );
}

// Reference: linear interpolation is exact (to rounding) for a linear
// signal, and for f = sin(2π·5 t) sampled at h = 1 ms its error is at
// most h²/8 · max|f''| = h²/8 · (2π·5)² = 1.23e-4 (the interpolation
// remainder bound). Instants outside the span are refused.
#[test]
fn resample_to_interpolates_and_refuses_extrapolation() {
    let w = 2.0 * PI * 5.0;
    let text: String = std::iter::once("time,lin,sine\n".to_string())
        .chain((0..=1000).map(|i| {
            let t = i as f64 * 1e-3;
            format!("{t},{},{}\n", 3.0 * t + 2.0, (w * t).sin())
        }))
        .collect();
    let r = Recording::from_csv_str(&text, &p("s.csv"), &CsvOptions::default()).unwrap();
    let at: Vec<f64> = (0..997).map(|k| 0.0003 + k as f64 * 0.001_002_7).collect();
    let mut at = at;
    at.push(0.0);
    at.push(r.time[1000]);
    let v = r.resample_to(&at).unwrap();
    assert_eq!(v.len(), 2);
    let bound = 1e-6 * 1e-6 / 8.0 * 1e6 * w * w; // h²/8 · w², h = 1e-3
    let (mut lin, mut sine) = (0.0f64, 0.0f64);
    for (k, &t) in at.iter().enumerate() {
        lin = lin.max((v[0][k] - (3.0 * t + 2.0)).abs());
        sine = sine.max((v[1][k] - (w * t).sin()).abs());
    }
    println!("resample: linear error {lin:.1e}, sine error {sine:.2e} (bound {bound:.2e})");
    assert!(lin < 1e-12, "{lin}");
    assert!(sine <= bound * (1.0 + 1e-9), "{sine} > {bound}");
    assert!(
        sine > 0.1 * bound,
        "a sine between samples must show interpolation error"
    );
    // Samples themselves come back exactly.
    assert_eq!(v[1][997], r.channels[1].values[0]);
    assert_eq!(v[1][998], r.channels[1].values[1000]);
    let e = r.resample_to(&[0.5, 1.0001]).unwrap_err().to_string();
    assert_eq!(
        e,
        "resample_to: instant 1 (1.0001 s) lies outside s.csv (0 s to 1 s); extrapolation is refused"
    );
    assert!(r.resample_to(&[-1e-9]).is_err());
    assert!(r.resample_to(&[f64::NAN]).is_err());
}
