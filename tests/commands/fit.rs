//! `clonk fit` recovers a perturbed stiffness of the seed-000 rig.
//!
//! Reference: models/clunk_rig_case1.toml holds k23 = 21088.2 N m/rad,
//! identified from seed 000 Table 3 (Gurm et al., SAE 2007-01-2233) by
//! examples/rig_identify.rs. Perturbing k23 by +20 % and
//! fitting it alone to the Table 3 targets (models/targets/rig_table3.toml:
//! frequencies, damping ratios, shape magnitudes) must return it within
//! 1 % (issue 7 item 2), and the updated file must keep every other line.

use crate::support::*;

use std::path::PathBuf;
use std::process::Command;

#[test]
fn recovers_driveshaft_stiffness_from_table3() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let base = std::fs::read_to_string(repo.join("models/clunk_rig_case1.toml")).unwrap();
    let k23 = 21088.2;
    let old = "stiffness = { value = \"21088.2 N m/rad\"";
    assert_eq!(base.matches(old).count(), 1);
    let perturbed = base.replace(old, "stiffness = { value = \"25305.84 N m/rad\"");
    let dir = std::env::temp_dir().join(format!("clonk_fit_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The rig file names no other files, so it can live in the temp dir.
    let model = dir.join("perturbed.toml");
    std::fs::write(&model, &perturbed).unwrap();
    let out = dir.join("updated.toml");
    let o = clonk()
        .current_dir(&repo)
        .arg("fit")
        .arg(&model)
        .args([
            "--case",
            "modal",
            "--targets",
            "models/targets/rig_table3.toml",
            "--param",
            "force.driveshaft.stiffness=25305.84:1000..100000",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let updated = clonk_model::load(&out).unwrap();
    let k = clonk_model::params::get(&updated, "force.driveshaft.stiffness").unwrap();
    assert!(
        (k / k23 - 1.0).abs() < 0.01,
        "k23 fitted {k}, reference {k23}"
    );
    // Every other line kept byte for byte; the one changed line carries
    // the new value and a provenance naming the fit and the old value.
    let text = std::fs::read_to_string(&out).unwrap();
    let changed: Vec<(&str, &str)> = perturbed
        .lines()
        .zip(text.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert_eq!(perturbed.lines().count(), text.lines().count());
    let line = changed[0].1;
    assert!(
        line.contains("fitted by clonk fit ") && line.contains("was 25305.84 N m/rad"),
        "{line}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Time-history target. Reference: a recording of the unperturbed rig
/// (Case 2 run 10, shortened to 0.4 s, `clonk simulate`; k23 = 21088.2
/// N m/rad) is reproduced exactly by that k23, so the fit from +20 % must
/// return it to far better than 1 % (here: the integrator is deterministic,
/// the residual vanishes at the reference value).
#[test]
fn recovers_driveshaft_stiffness_from_a_recording() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let base = std::fs::read_to_string(repo.join("models/clunk_rig_case2.toml")).unwrap();
    let i = base.find("name = \"run10\"").unwrap();
    let d = "duration = { value = \"2.0 s\"";
    let j = i + base[i..].find(d).unwrap();
    let short = format!(
        "{}duration = {{ value = \"0.4 s\"{}",
        &base[..j],
        &base[j + d.len()..]
    );
    let dir = std::env::temp_dir().join(format!("clonk_fit_th_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let reference = dir.join("reference.toml");
    std::fs::write(&reference, &short).unwrap();
    let old = "value = \"21088.2 N m/rad\"";
    assert_eq!(short.matches(old).count(), 1);
    let perturbed = dir.join("perturbed.toml");
    std::fs::write(
        &perturbed,
        short.replace(old, "value = \"25305.84 N m/rad\""),
    )
    .unwrap();
    let clonk = env!("CARGO_BIN_EXE_clonk");
    let o = Command::new(clonk)
        .arg("simulate")
        .arg(&reference)
        .args(["--case", "run10", "--out"])
        .arg(dir.join("ref"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(
        dir.join("targets.toml"),
        "[[time_history]]\nname = \"run10_driveshaft\"\nrecording = \"ref/run.h5\"\nchannel = \"driveshaft_torque\"\nsigma = 1.0\n",
    )
    .unwrap();
    let out = dir.join("updated.toml");
    let o = Command::new(clonk)
        .arg("fit")
        .arg(&perturbed)
        .args(["--case", "run10", "--targets"])
        .arg(dir.join("targets.toml"))
        .args([
            "--param",
            "force.driveshaft.stiffness=25305.84:1000..100000",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let updated = clonk_model::load(&out).unwrap();
    let k = clonk_model::params::get(&updated, "force.driveshaft.stiffness").unwrap();
    assert!((k / 21088.2 - 1.0).abs() < 1e-3, "k23 fitted {k}");
    let _ = std::fs::remove_dir_all(&dir);
}
