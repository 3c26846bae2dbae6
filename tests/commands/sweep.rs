//! `clonk sweep` on the seed-000 rig, Case 2 run 10 (seed 000 Table 1:
//! T1 = -228.5 N m released, measured clunk: Y), over the final-drive lash.
//!
//! References: (1) by construction, a mesh without lash (δ = 0) never opens
//! a gap, so the contact-event log has zero impacts; with the model's lash
//! (1.13658 mm, 2° of pinion rotation) the released torque reverses the
//! mesh and the teeth cross the lash: at least one impact (seed 000 Table 1
//! run 10 clunks). (2) Sharding is a partition of the grid: the merge of
//! shards 0/2 and 1/2 equals the unsharded sweep bit for bit
//! (docs/sweep/README.md).

use crate::support::*;

use clonk_diagnose::sweep::SweepTable;
use std::path::PathBuf;

fn sweep(out: &PathBuf, shard: Option<&str>) {
    let mut c = clonk();
    c.current_dir(repo()).args([
        "sweep",
        "models/clunk_rig_case2.toml",
        "--case",
        "run10",
        "--over",
        "gear_pair.final_drive.backlash=0,1.13658e-3",
        "--metric",
        "impacts",
        "--metric",
        "peak:mesh_force",
        "--duration",
        "0.4",
        "--out",
    ]);
    c.arg(out);
    if let Some(s) = shard {
        c.args(["--shard", s]);
    }
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn lash_sweep_impacts_and_shard_merge() {
    let dir = std::env::temp_dir().join(format!("clonk_sweep_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let full = dir.join("full.h5");
    sweep(&full, None);
    let t = SweepTable::read(&full).unwrap();
    let impacts = t.metric("impacts").unwrap();
    assert_eq!(t.cases, vec![0, 1]);
    assert_eq!(impacts[0], 0.0, "no lash: no impact");
    assert!(impacts[1] >= 1.0, "lash 1.137 mm: impacts {}", impacts[1]);

    let s0 = dir.join("s0.h5");
    let s1 = dir.join("s1.h5");
    sweep(&s0, Some("0/2"));
    sweep(&s1, Some("1/2"));
    let merged = dir.join("merged.h5");
    let o = clonk()
        .args(["sweep", "merge"])
        .arg(&s0)
        .arg(&s1)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = SweepTable::read(&merged).unwrap();
    assert_eq!(m.cases, t.cases);
    assert_eq!(m.metrics.len(), t.metrics.len());
    for (a, b) in m.metrics.iter().zip(&t.metrics) {
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }
    assert_eq!(m.values, t.values);
    let _ = std::fs::remove_dir_all(&dir);
}
