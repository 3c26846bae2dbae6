//! The clonk HDF5 layer: round trip, the h5py leg, refusal of corrupt and
//! truncated files, atomic writes.

use std::path::{Path, PathBuf};
use std::process::Command;

use clonk_h5::H5Error;
use clonk_h5::{Attr, Data, FileKind, H5File, SCHEMA_VERSION};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("clonk_h5_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A file exercising the whole subset: nested groups, f64/i64/u32 1-D and
/// 2-D, strings, attributes of every kind, awkward IEEE values.
fn sample() -> H5File {
    let mut f = H5File::new();
    let n = 2000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 1000.0).collect();
    let torque: Vec<f64> = t
        .iter()
        .map(|&t| 12.5 * (2.0 * std::f64::consts::PI * 7.0 * t).sin())
        .collect();
    f.add_f64("run/time", &t, &[n], "s", "sample times")
        .unwrap();
    f.add_f64(
        "run/sensors/torque_shaft",
        &torque,
        &[n],
        "N m",
        "torque in the half shaft",
    )
    .unwrap();
    // 3 x 4 row-major, with values that a lossy path would change.
    let m = [
        1.0,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        f64::MIN_POSITIVE / 4.0,
        f64::MAX,
        -f64::MAX,
        1e-300,
        std::f64::consts::PI,
        -std::f64::consts::E,
        0.1,
        1.0 / 3.0,
    ];
    f.add_f64(
        "superelement/M_reduced",
        &m,
        &[3, 4],
        "kg",
        "reduced mass matrix (test values)",
    )
    .unwrap();
    f.add_i64(
        "events/step",
        &[i64::MIN, -1, 0, 1, i64::MAX],
        &[5],
        "1",
        "step index of each event",
    )
    .unwrap();
    f.add_u32(
        "modes/n",
        &[0, 1, u32::MAX, 7, 8, 9],
        &[2, 3],
        "1",
        "mode counts",
    )
    .unwrap();
    f.add_strings(
        "events/kind",
        &["impact", "lash_open", "Drehmoment Nm·s", ""],
        "event kinds",
    )
    .unwrap();
    f.add_f64("run/empty", &[], &[0], "s", "no samples")
        .unwrap();
    f.set_attr("run", "integrator", Attr::Str("HHT-alpha".into()))
        .unwrap();
    f.set_attr("run", "alpha", Attr::F64(-0.05)).unwrap();
    f.set_attr("run", "steps", Attr::I64(123_456)).unwrap();
    f.set_attr("run/sensors/torque_shaft", "fs", Attr::F64(1000.0))
        .unwrap();
    f.set_attr("modes", "freqs_hint", Attr::F64s(vec![1.5, 2.5]))
        .unwrap();
    f.set_attr("modes", "ids", Attr::I64s(vec![3, 4])).unwrap();
    f.set_attr("", "channels", Attr::Strs(vec!["a".into(), "bb".into()]))
        .unwrap();
    f
}

// Reference: identity. HDF5 stores f64 as H5T_IEEE_F64LE and the integers
// as two's-complement little-endian, so a write/read cycle must return the
// same bits (NaN, -0.0, subnormals, extremes included). Tolerance: none;
// `Data`'s equality compares f64 by `to_bits`.
#[test]
fn round_trip_is_bit_exact() {
    let dir = scratch("round_trip");
    let path = dir.join("sample.h5");
    let f = sample();
    f.write(&path).unwrap();
    let back = H5File::read(&path).unwrap();
    assert_eq!(back, f);
    let (m, shape) = back.f64("superelement/M_reduced").unwrap();
    assert_eq!(shape, &[3, 4]);
    assert_eq!(m[1].to_bits(), (-0.0f64).to_bits());
    assert!(m[2].is_nan());
    assert_eq!(m[4], f64::MIN_POSITIVE / 4.0);
    assert_eq!(back.i64("events/step").unwrap().0[0], i64::MIN);
    assert_eq!(back.u32("modes/n").unwrap().0[2], u32::MAX);
    assert_eq!(back.strings("events/kind").unwrap()[2], "Drehmoment Nm·s");
    assert_eq!(
        back.attr("", "clonk_schema").unwrap().as_i64(),
        Some(SCHEMA_VERSION)
    );
    assert_eq!(
        back.dataset("run/sensors/torque_shaft").unwrap().unit(),
        Some("N m")
    );
    // No temporary file is left beside the output.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("sample.h5")]);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn json_values(d: &Data) -> serde_json::Value {
    match d {
        Data::F64(v) => serde_json::json!(v
            .iter()
            .map(|x| if x.is_finite() {
                serde_json::json!(x)
            } else {
                serde_json::Value::Null
            })
            .collect::<Vec<_>>()),
        Data::I64(v) => serde_json::json!(v),
        Data::U32(v) => serde_json::json!(v),
        Data::Str(v) => serde_json::json!(v),
    }
}

/// Is python3 with h5py here? CI installs it and sets CLONK_REQUIRE_H5PY=1,
/// which turns a missing h5py into a failure instead of a skip.
fn h5py_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import h5py"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var_os("CLONK_REQUIRE_H5PY").is_none(),
            "CLONK_REQUIRE_H5PY is set but python3 with h5py is not available"
        );
        eprintln!("h5py leg SKIPPED: python3 with h5py not available (pip install h5py)");
    }
    ok
}

fn check_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/check_h5.py")
}

fn run_check(file: &Path, spec: &serde_json::Value, dir: &Path) -> (bool, String) {
    let spec_path = dir.join("spec.json");
    std::fs::write(&spec_path, serde_json::to_string_pretty(spec).unwrap()).unwrap();
    let out = Command::new("python3")
        .arg(check_script())
        .arg(file)
        .arg("--spec")
        .arg(&spec_path)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

// Reference: an independent reader, h5py 3.x over the C libhdf5. The spec
// lists every dataset of the sample with its dtype, shape, unit,
// description and values (finite f64 compared exactly: JSON carries f64 by
// shortest round-trip decimal, so rtol = 0 is attainable; non-finite
// entries are written as null and skipped). A negative control with one
// value changed by one ulp must make the script fail, so the leg can fail.
#[test]
fn h5py_reads_what_we_write() {
    if !h5py_available() {
        return;
    }
    let dir = scratch("h5py");
    let path = dir.join("sample.h5");
    let f = sample();
    f.write(&path).unwrap();

    let mut datasets = serde_json::Map::new();
    fn walk(
        g: &clonk_h5::Group,
        prefix: &str,
        out: &mut serde_json::Map<String, serde_json::Value>,
    ) {
        for (name, d) in &g.datasets {
            let dtype = match d.data {
                Data::F64(_) => "f64",
                Data::I64(_) => "i64",
                Data::U32(_) => "u32",
                Data::Str(_) => "string",
            };
            // Values: the finite prefix of an f64 dataset; all of the others.
            let values = match &d.data {
                Data::F64(v) => {
                    serde_json::json!(v.iter().take_while(|x| x.is_finite()).collect::<Vec<_>>())
                }
                other => json_values(other),
            };
            out.insert(
                format!("{prefix}{name}"),
                serde_json::json!({
                    "dtype": dtype, "shape": d.shape, "unit": d.unit().unwrap(),
                    "description": d.description().unwrap(), "values": values,
                }),
            );
        }
        for (name, sub) in &g.groups {
            walk(sub, &format!("{prefix}{name}/"), out);
        }
    }
    walk(&f.root, "", &mut datasets);
    assert_eq!(datasets.len(), 7);
    datasets["run/sensors/torque_shaft"]["attrs"] = serde_json::json!({"fs": 1000.0});
    let spec = serde_json::json!({
        "root_attrs": {"clonk_schema": 1},
        "groups": ["run", "run/sensors", "superelement", "events", "modes"],
        "group_attrs": {"run": {"integrator": "HHT-alpha", "alpha": -0.05, "steps": 123456}},
        "datasets": datasets,
    });
    let (ok, text) = run_check(&path, &spec, &dir);
    println!("{text}");
    assert!(ok, "h5py check failed:\n{text}");
    assert!(text.contains("7 datasets checked"), "{text}");

    // Negative control: one ulp off in the torque must be caught.
    let mut bad = spec.clone();
    let v = f.f64("run/sensors/torque_shaft").unwrap().0[3];
    bad["datasets"]["run/sensors/torque_shaft"]["values"] = serde_json::json!([
        0.0,
        f.f64("run/sensors/torque_shaft").unwrap().0[1],
        f.f64("run/sensors/torque_shaft").unwrap().0[2],
        f64::from_bits(v.to_bits() + 1)
    ]);
    let (ok, text) = run_check(&path, &bad, &dir);
    assert!(!ok, "a one-ulp difference went unnoticed:\n{text}");
    assert!(text.contains("torque_shaft[3]"), "{text}");

    // h5dump (Debian hdf5-tools), when present, must also parse the file.
    if let Ok(out) = Command::new("h5dump")
        .arg("-d")
        .arg("/modes/n")
        .arg(&path)
        .output()
    {
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "h5dump failed: {s}");
        assert!(s.contains("4294967295"), "{s}");
    } else {
        eprintln!("h5dump leg SKIPPED: h5dump not installed (apt-get install hdf5-tools)");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn small() -> H5File {
    let mut f = H5File::new();
    f.add_f64("run/time", &[0.0, 0.5, 1.0, 1.5], &[4], "s", "t")
        .unwrap();
    f.add_f64("run/k", &[1.0, 2.0, 3.0, 4.0], &[2, 2], "N/m", "stiffness")
        .unwrap();
    f.add_strings("run/names", &["a", "b"], "names").unwrap();
    f.set_attr("run", "note", Attr::Str("x".into())).unwrap();
    f
}

// Reference: the HDF5 format guarantees used here. Version-3 superblocks,
// version-2 object headers and fletcher32-filtered chunks all carry
// checksums, and the superblock records the end-of-file address. So every
// single-byte change anywhere in the file, and every truncation, must be
// refused (exhaustively, over all offsets of a small file): the count of
// accepted corruptions must be exactly 0.
#[test]
fn corrupt_and_truncated_files_are_refused() {
    let dir = scratch("corrupt");
    let path = dir.join("small.h5");
    small().write(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut accepted = Vec::new();
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x20;
        if H5File::from_bytes(b, &path).is_ok() {
            accepted.push(i);
        }
    }
    assert_eq!(accepted, Vec::<usize>::new(), "byte flips not detected");
    let mut truncations_accepted = 0;
    for n in 0..bytes.len() {
        if H5File::from_bytes(bytes[..n].to_vec(), &path).is_ok() {
            truncations_accepted += 1;
        }
    }
    assert_eq!(truncations_accepted, 0);

    // The messages name the file and what is wrong.
    let cut = dir.join("cut.h5");
    std::fs::write(&cut, &bytes[..bytes.len() - 100]).unwrap();
    let e = H5File::read(&cut).unwrap_err().to_string();
    assert!(
        e.contains("cut.h5") && e.contains("truncated") && e.contains(&format!("{}", bytes.len())),
        "{e}"
    );

    let empty = dir.join("empty.h5");
    std::fs::write(&empty, b"").unwrap();
    let e = H5File::read(&empty).unwrap_err().to_string();
    assert!(
        e.contains("empty.h5") && e.contains("no HDF5 signature"),
        "{e}"
    );

    let csv = dir.join("not.h5");
    std::fs::write(&csv, "time,torque\n0,1\n").unwrap();
    assert!(matches!(H5File::read(&csv), Err(H5Error::File { .. })));

    // A flipped byte inside the data of /run/k: caught by fletcher32.
    let k_bytes: Vec<u8> = 3.0f64.to_le_bytes().to_vec();
    let at = bytes
        .windows(8)
        .position(|w| w == k_bytes.as_slice())
        .unwrap();
    let mut b = bytes.clone();
    b[at] ^= 1;
    let flipped = dir.join("flipped.h5");
    std::fs::write(&flipped, &b).unwrap();
    let e = H5File::read(&flipped).unwrap_err().to_string();
    assert!(e.contains("flipped.h5") && e.contains("/run/k"), "{e}");

    std::fs::remove_dir_all(&dir).unwrap();
}

// Reference: the clonk schema rules (docs/hdf5-schema.md): a file without
// clonk_schema, or with a newer version than this reader, is refused by
// `read`; a tree with a dataset lacking its description is never written,
// and the file already at the target path stays as it was.
#[test]
fn schema_rules_and_atomic_write() {
    let dir = scratch("schema");
    let path = dir.join("a.h5");
    let mut f = small();
    f.root.attrs.remove("clonk_schema");
    f.to_bytes().unwrap_err();
    let mut future = small();
    future
        .set_attr("", "clonk_schema", Attr::I64(SCHEMA_VERSION + 1))
        .unwrap();
    future.write(&path).unwrap();
    let e = H5File::read(&path).unwrap_err().to_string();
    assert!(e.contains("clonk_schema 2"), "{e}");
    H5File::read_unchecked(&path).unwrap();

    let good = small();
    good.write(&path).unwrap();
    let before = std::fs::read(&path).unwrap();
    let mut bad = small();
    bad.root
        .groups
        .get_mut("run")
        .unwrap()
        .datasets
        .get_mut("time")
        .unwrap()
        .attrs
        .remove("description");
    let e = bad.write(&path).unwrap_err().to_string();
    assert!(e.contains("/run/time") && e.contains("description"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), before);

    // Shape and data must agree; rank 3 is outside the subset.
    let mut g = H5File::new();
    assert!(g.add_f64("x", &[1.0, 2.0, 3.0], &[2, 2], "1", "x").is_err());
    assert!(g.add_f64("y", &[1.0; 8], &[2, 2, 2], "1", "y").is_err());
    // Writing into a directory that does not exist names the file.
    let e = good
        .write(&dir.join("missing/b.h5"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// One small file of each kind, as docs/hdf5-schema.md lays them out.
fn kinds() -> Vec<(FileKind, H5File)> {
    let mut run = H5File::of_kind(FileKind::Run);
    run.add_f64("run/time", &[0.0, 0.1, 0.2], &[3], "s", "output instants")
        .unwrap();
    run.add_f64(
        "run/sensors/shaft_torque",
        &[1.0, 2.0, 3.0],
        &[3],
        "N m",
        "half-shaft torque",
    )
    .unwrap();
    run.add_f64("run/events/time", &[0.15], &[1], "s", "event instants")
        .unwrap();
    run.add_strings("run/events/kind", &["impact"], "event kinds")
        .unwrap();
    run.add_i64("run/statistics/steps", &[42], &[1], "1", "accepted steps")
        .unwrap();

    let mut modes = H5File::of_kind(FileKind::Modes);
    modes
        .add_u32("modes/n", &[4], &[1], "1", "degrees of freedom")
        .unwrap();
    modes.add_u32("modes/m", &[2], &[1], "1", "modes").unwrap();
    modes
        .add_f64(
            "modes/frequency",
            &[0.0, 812.5],
            &[2],
            "Hz",
            "natural frequencies",
        )
        .unwrap();
    modes
        .add_strings("modes/kind", &["rigid", "elastic"], "mode kinds")
        .unwrap();
    modes
        .add_f64(
            "modes/shapes",
            &[0.5; 8],
            &[4, 2],
            "mixed",
            "mass-normalised shapes",
        )
        .unwrap();

    let mut se = H5File::of_kind(FileKind::Superelement);
    se.add_strings(
        "superelement/dof_names",
        &["a.ux", "mode_1"],
        "reduced coordinates",
    )
    .unwrap();
    se.add_f64(
        "superelement/M",
        &[2.0, 0.1, 0.1, 1.0],
        &[2, 2],
        "mixed",
        "reduced mass",
    )
    .unwrap();
    se.add_f64(
        "superelement/K",
        &[5e6, 0.0, 0.0, 2.6e7],
        &[2, 2],
        "mixed",
        "reduced stiffness",
    )
    .unwrap();
    se.add_f64(
        "superelement/invariants/mass",
        &[2.0],
        &[1],
        "kg",
        "total mass",
    )
    .unwrap();

    let mut sweep = H5File::of_kind(FileKind::Sweep);
    sweep
        .add_strings(
            "sweep/parameters/names",
            &["second.backlash"],
            "swept parameters",
        )
        .unwrap();
    sweep
        .add_f64(
            "sweep/parameters/values",
            &[5e-5, 7.5e-5, 1e-4],
            &[3, 1],
            "mixed",
            "values per case",
        )
        .unwrap();
    sweep
        .add_strings(
            "sweep/metrics/names",
            &["peak_torque", "rattle_index"],
            "metrics",
        )
        .unwrap();
    sweep
        .add_f64(
            "sweep/metrics/values",
            &[1.0, 2.0, 3.0, 4.0, f64::NAN, f64::NAN],
            &[3, 2],
            "mixed",
            "metrics per case",
        )
        .unwrap();
    sweep
        .add_strings(
            "sweep/status",
            &["ok", "ok", "failed: Newton diverged at t = 0.31 s"],
            "case status",
        )
        .unwrap();
    vec![
        (FileKind::Run, run),
        (FileKind::Modes, modes),
        (FileKind::Superelement, se),
        (FileKind::Sweep, sweep),
    ]
}

// Reference: docs/hdf5-schema.md, "Checking a file": the required members
// of each kind and the agreement of their shapes. Each well-formed sample
// passes both checkers (Rust `read_kind`, and check_h5.py with h5py); a
// copy with one shape broken (one row too few in the 2-D member) is
// refused by both, naming the member.
#[test]
fn file_kinds_follow_the_schema() {
    let dir = scratch("kinds");
    let with_h5py = h5py_available();
    for (kind, f) in kinds() {
        let path = dir.join(format!("{}.h5", kind.as_str()));
        f.write(&path).unwrap();
        let back = H5File::read_kind(&path, kind).unwrap();
        assert_eq!(back, f);
        let other = if kind == FileKind::Run {
            FileKind::Sweep
        } else {
            FileKind::Run
        };
        let e = H5File::read_kind(&path, other).unwrap_err().to_string();
        assert!(
            e.contains(&format!(
                "a {} file, expected a {} file",
                kind.as_str(),
                other.as_str()
            )),
            "{e}"
        );
        if with_h5py {
            let (ok, text) = run_check(
                &path,
                &serde_json::json!({"root_attrs": {"clonk_file": kind.as_str()}}),
                &dir,
            );
            assert!(ok, "{text}");
        }
        // Break one shape.
        let (member, broken) = match kind {
            FileKind::Run => ("run/sensors/shaft_torque", vec![2usize]),
            FileKind::Modes => ("modes/shapes", vec![3, 2]),
            FileKind::Superelement => ("superelement/K", vec![1, 2]),
            FileKind::Sweep => ("sweep/metrics/values", vec![2, 2]),
        };
        let mut bad = f.clone();
        let mut parts: Vec<&str> = member.split('/').collect();
        let leaf = parts.pop().unwrap();
        let g = bad.group_mut(&parts.join("/")).unwrap();
        let d = g.datasets.get_mut(leaf).unwrap();
        let n: usize = broken.iter().product();
        d.data = match &d.data {
            Data::F64(v) => Data::F64(v[..n].to_vec()),
            _ => unreachable!("all broken members are f64"),
        };
        d.shape = broken;
        let e = bad.check_kind().unwrap_err().to_string();
        assert!(e.contains(member), "{e}");
        let bad_path = dir.join(format!("bad_{}.h5", kind.as_str()));
        bad.write(&bad_path).unwrap();
        assert!(H5File::read_kind(&bad_path, kind).is_err());
        if with_h5py {
            let (ok, text) = run_check(&bad_path, &serde_json::json!({}), &dir);
            assert!(!ok && text.contains(member), "{kind:?}: {text}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every size and shape through h5py (libhdf5 2.x refuses chunk layouts
/// whose dimension field is wider than its minimum: 65 536 elements and up
/// were unreadable before the chunk shape kept every dimension below
/// 65 536). Values are ramps `offset + step · i`, exact in f64, i64 and
/// u32 at these sizes, so h5py compares every element without a JSON copy.
/// Reference: h5py 3.x over the C libhdf5 (an independent reader), and
/// h5dump where it is installed.
#[test]
fn h5py_reads_every_size_and_shape() {
    if !h5py_available() {
        return;
    }
    let dir = scratch("sizes");
    let mut cases: Vec<(String, Vec<usize>, &str)> = Vec::new();
    for n in [1usize, 65_535, 65_536, 1_000_000, 10_000_000] {
        cases.push((format!("f64_{n}"), vec![n], "f64"));
        if n >= 8 {
            cases.push((format!("f64_{n}_rows"), vec![n / 8, 8], "f64"));
            cases.push((format!("f64_{n}_cols"), vec![8, n / 8], "f64"));
        }
        if n <= 1_000_000 {
            cases.push((format!("f64_{n}_column"), vec![n, 1], "f64"));
            cases.push((format!("f64_{n}_row"), vec![1, n], "f64"));
            cases.push((format!("i64_{n}"), vec![n], "i64"));
            cases.push((format!("u32_{n}"), vec![n], "u32"));
        }
    }
    let mut checked = 0;
    for (name, shape, dtype) in &cases {
        let n: usize = shape.iter().product();
        let mut f = H5File::new();
        let path = format!("data/{name}");
        match *dtype {
            "f64" => {
                let v: Vec<f64> = (0..n).map(|i| -3.0 + 0.25 * i as f64).collect();
                f.add_f64(&path, &v, shape, "m", "ramp").unwrap();
            }
            "i64" => {
                let v: Vec<i64> = (0..n).map(|i| -3 + 7 * i as i64).collect();
                f.add_i64(&path, &v, shape, "1", "ramp").unwrap();
            }
            _ => {
                let v: Vec<u32> = (0..n).map(|i| 3 + 2 * i as u32).collect();
                f.add_u32(&path, &v, shape, "1", "ramp").unwrap();
            }
        }
        let ramp = match *dtype {
            "f64" => [-3.0, 0.25],
            "i64" => [-3.0, 7.0],
            _ => [3.0, 2.0],
        };
        let file = dir.join(format!("{name}.h5"));
        f.write(&file).unwrap();
        let spec = serde_json::json!({"datasets": {path.clone(): {
            "dtype": dtype, "shape": shape, "unit": f.dataset(&path).unwrap().unit().unwrap(),
            "ramp": ramp,
        }}});
        let (ok, text) = run_check(&file, &spec, &dir);
        assert!(ok, "{name} {shape:?}: h5py: {text}");
        if h5dump_available() {
            let out = Command::new("h5dump")
                .args(["-H"])
                .arg(&file)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{name}: h5dump -H failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        // Our own reader agrees, bit for bit.
        assert_eq!(H5File::read(&file).unwrap(), f, "{name}");
        std::fs::remove_file(&file).unwrap();
        checked += 1;
    }
    assert_eq!(checked, cases.len());

    // Strings: 100 000 of them, and one longer than a chunk dimension may be.
    let mut f = H5File::new();
    let names: Vec<String> = (0..100_000).map(|i| format!("channel_{i:06}")).collect();
    f.add_strings("names", &names, "many strings").unwrap();
    let long = "x".repeat(70_000);
    f.add_strings("long", &[long.as_str(), "short"], "one long string")
        .unwrap();
    let file = dir.join("strings.h5");
    f.write(&file).unwrap();
    let spec = serde_json::json!({"datasets": {
        "names": {"dtype": "string", "shape": [100_000], "values": ["channel_000000", "channel_000001"]},
        "long": {"dtype": "string", "shape": [2], "values": [long, "short"]},
    }});
    let (ok, text) = run_check(&file, &spec, &dir);
    assert!(ok, "strings: h5py: {text}");
    assert_eq!(H5File::read(&file).unwrap(), f);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn h5dump_available() -> bool {
    Command::new("h5dump")
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

// Reference: the h5py fixture crates/signal/tests/data/plain_root.h5
// (written by crates/signal/tests/data/make_h5.py): a scalar dataset `fs`
// (rank 0, outside the subset) beside 1-D datasets. The strict reader
// refuses the file for it; the lenient one keeps the rest, with the
// values the script wrote, and lists `/fs` as skipped.
#[test]
fn lenient_read_skips_what_lies_outside_the_subset() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../signal/tests/data/plain_root.h5");
    let e = H5File::read_unchecked(&path).unwrap_err().to_string();
    assert!(
        e.ends_with("/fs: rank 0 outside the clonk subset (1 or 2)"),
        "{e}"
    );
    let (f, skipped) = H5File::read_lenient(&path).unwrap();
    assert!(
        skipped.contains(&"/fs: rank 0 outside the clonk subset (1 or 2)".to_string()),
        "{skipped:?}"
    );
    assert!(!f.root.datasets.contains_key("fs"));
    assert_eq!(f.f64("time").unwrap().0, &[0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(f.i64("counts").unwrap().0, &[1, 2, 3, 4, 5]);
    assert_eq!(
        f.dataset("torque").unwrap().attrs["units"],
        Attr::Str("N m".into())
    );
}
