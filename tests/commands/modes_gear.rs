//! `clonk mesh tube`, `clonk modes` and `clonk gear` end to end.
//!
//! References:
//! - First torsional mode of a clamped–clamped thin tube: the section turns
//!   rigidly, f = (1/2L)·sqrt(G/ρ) (G J θ'' = ρ J θ̈). With 24 flat facets
//!   around and 20 elements along, faceting lowers it by 0.29 % and the
//!   consistent mass raises it by 0.10 % (crates/fem/tests/tube_torsion.rs
//!   derives both); tolerance 0.5 % (issue 3).
//! - The gear figures of models/gear_fourth.toml against the same data
//!   worked independently through [ISO 6336-1] method B: ε_α 1.334,
//!   ε_β 1.097, c′ 12.31, c_γα 15.39 N/(mm·µm); tolerance 1e-3 relative
//!   (the file rounds the tips to 0.01 mm, which moves them < 0.1 %).

use crate::support::*;

use std::process::Command;

#[test]
fn tube_mesh_then_modes_gives_the_torsional_frequency() {
    let dir = scratch("modes");
    let (r, l) = (38.62e-3, 0.589);
    let msh = dir.join("tube.msh");
    let (code, out, err) = run(clonk()
        .args([
            "mesh", "tube", "--radius", "38.62mm", "--length", "589 mm", "--around", "24",
            "--along", "20", "--out",
        ])
        .arg(&msh));
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("504 nodes, 480 4-node quads"), "{out}");

    let comp = dir.join("tube.toml");
    std::fs::write(
        &comp,
        r#"[component]
name = "tube"
mesh = "tube.msh"
thickness = "1.65 mm"
material = { E = "210 GPa", nu = 0.3, rho = "7850 kg/m^3" }
modes = { fmax = "3 kHz" }
damping = 0.005

[[component.interface]]
name = "end_a"
nodes = "end_a"

[[component.interface]]
name = "end_b"
nodes = "end_b"

[component.boundary]
clamp = ["end_a", "end_b"]
"#,
    )
    .unwrap();
    let outdir = dir.join("out");
    let (code, out, err) = run(clonk().arg("modes").arg(&comp).arg("--out").arg(&outdir));
    assert_eq!(code, 0, "{out}{err}");

    let g = 210e9 / (2.0 * 1.3);
    let f_ref = (g / 7850.0f64).sqrt() / (2.0 * l);
    let csv = std::fs::read_to_string(outdir.join("modes.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("mode,freq_hz,kind,n,m"));
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert!(!rows.is_empty());
    let tors: Vec<f64> = rows
        .iter()
        .filter(|r| r[2] == "torsional")
        .map(|r| r[1].parse().unwrap())
        .collect();
    assert_eq!(
        tors.len(),
        1,
        "one torsional mode below 3 kHz expected:\n{csv}"
    );
    let rel = (tors[0] - f_ref) / f_ref;
    assert!(
        rel.abs() < 5e-3,
        "torsional {} Hz vs {f_ref} Hz ({rel:+.4})",
        tors[0]
    );
    // The lowest shell modes of this tube lie below its torsional mode
    // (seed 001: breathing 2304 Hz < torsional 2671 Hz); they must be
    // classified as shell modes with n >= 2 and come in pairs.
    let shells: Vec<&Vec<String>> = rows.iter().filter(|r| r[2] == "shell").collect();
    assert!(shells.len() >= 2, "{csv}");
    assert!(
        shells.iter().all(|r| r[3].parse::<usize>().unwrap() >= 2),
        "{csv}"
    );
    let _ = r;

    // The HDF5 file: the Rust reader checks the schema of a modes file.
    let h =
        clonk_h5::H5File::read_kind(&outdir.join("modes.h5"), clonk_h5::FileKind::Modes).unwrap();
    let (f, _) = h.f64("modes/frequency").unwrap();
    assert_eq!(f.len(), rows.len());
    // And h5py, where it is installed (CI requires it).
    let script = repo().join("scripts/check_h5.py");
    match Command::new("python3")
        .arg("-c")
        .arg("import h5py")
        .output()
        .map(|o| o.status)
    {
        Ok(s) if s.success() => {
            let (code, out, err) = run(Command::new("python3")
                .arg(&script)
                .arg(outdir.join("modes.h5")));
            assert_eq!(code, 0, "h5py check failed:\n{out}{err}");
        }
        _ => assert!(
            std::env::var_os("CLONK_REQUIRE_H5PY").is_none(),
            "CLONK_REQUIRE_H5PY is set but h5py is missing"
        ),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn modes_names_a_missing_node_set() {
    let dir = scratch("modes_bad");
    let msh = dir.join("tube.msh");
    let (code, _, _) = run(clonk()
        .args([
            "mesh", "tube", "--radius", "0.03", "--length", "0.2", "--around", "8", "--along", "4",
            "--out",
        ])
        .arg(&msh));
    assert_eq!(code, 0);
    let comp = dir.join("bad.toml");
    std::fs::write(
        &comp,
        "[component]\nname = \"t\"\nmesh = \"tube.msh\"\nthickness = \"1 mm\"\nmaterial = { E = \"210 GPa\", nu = 0.3, rho = \"7850 kg/m^3\" }\nmodes = { count = 4 }\n\n[[component.interface]]\nname = \"a\"\nnodes = \"end_c\"\n",
    )
    .unwrap();
    let (code, out, err) = run(clonk()
        .arg("modes")
        .arg(&comp)
        .arg("--out")
        .arg(dir.join("o")));
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        err.contains("bad.toml") && err.contains("end_c") && err.contains("end_a"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gear_json_reproduces_the_reference_set() {
    let (code, out, err) = run(clonk()
        .arg("gear")
        .arg(repo().join("models/gear_fourth.toml"))
        .arg("--json"));
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for (key, want) in [
        ("eps_alpha", 1.334),
        ("eps_beta", 1.097),
        ("c_prime", 12.31),
        ("c_gamma_alpha", 15.39),
    ] {
        let got = v[key].as_f64().unwrap();
        assert!(((got - want) / want).abs() < 1e-3, "{key}: {got} vs {want}");
    }
    let dir = scratch("gear");
    let csv = dir.join("k.csv");
    let (code, out, err) = run(clonk()
        .arg("gear")
        .arg(repo().join("models/gear_fourth.toml"))
        .arg("--curve")
        .arg(&csv)
        .args(["--samples", "90"]));
    assert_eq!(code, 0, "{out}{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 91);
    std::fs::remove_dir_all(&dir).unwrap();
}
