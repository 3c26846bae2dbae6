//! Three cells of seed 000 Table 4 (Gurm et al., SAE 2007-01-2233: the
//! simulated solution types of Case 2 runs 8–13 × lash 2–10°) through one
//! `clonk sweep` over the load-case axis and the lash axis, with same-flank
//! rebounds within 20 ms merged into one impact (`--rebound 0.02`):
//!
//! - run 8 (T1 = −161 N m) at 2°: S(1) — one single-sided impact;
//! - run 10 (T1 = −229 N m) at 2°: D(1)+S(1) — the teeth cross the lash,
//!   hit the opposite flank, come back, and impact once more;
//! - run 10 at 10°: S(2) — with the larger lash the opposite flank is not
//!   reached.
//!
//! These are cells where clonk agrees with the paper and where the label
//! does not hinge on a marginal crossing (docs/validation.md gives the
//! whole map, the cells that differ and why). Lash in degrees of pinion
//! rotation (models/README.md): backlash = r3 · lash, r3 = 0.0325607 m.
//! The paper's D(1) impacts are "spaced at around 0.15 s": checked here
//! against the gap between the first two impacts of run 10 at 2°.

use crate::support::*;

use clonk_diagnose::impact::solution_type;
use clonk_diagnose::sweep::SweepTable;

const R3: f64 = 0.0325607;

#[test]
fn table4_cells_run8_and_run10() {
    let dir = std::env::temp_dir().join(format!("clonk_table4_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("cells.h5");
    let lash = |deg: f64| R3 * deg.to_radians();
    let o = clonk()
        .current_dir(repo())
        .args([
            "sweep",
            "models/clunk_rig_case2.toml",
            "--case",
            "run8,run10",
            "--over",
            &format!(
                "gear_pair.final_drive.backlash={},{}",
                lash(2.0),
                lash(10.0)
            ),
            "--rebound",
            "0.02",
            "--metric",
            "impacts_single",
            "--metric",
            "impacts_double",
            "--metric",
            "impact_gap_min",
            "--metric",
            "rebound_gap_max",
            "--metric",
            "first_impact_time",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let t = SweepTable::read(&out).unwrap();
    assert_eq!(t.spec.load_case, "run8,run10");
    assert_eq!(
        t.spec.grid.names(),
        ["case", "gear_pair.final_drive.backlash"]
    );
    let s = t.metric("impacts_single").unwrap();
    let d = t.metric("impacts_double").unwrap();
    let label = |r: usize| solution_type(d[r] as usize, s[r] as usize);
    // Rows: (run8, 2°), (run8, 10°), (run10, 2°), (run10, 10°).
    assert_eq!(t.cases, vec![0, 1, 2, 3]);
    assert_eq!(label(0), "S(1)", "run 8, 2°: seed 000 Table 4");
    assert_eq!(label(1), "S(1)", "run 8, 10°: seed 000 Table 4");
    assert_eq!(label(2), "D(1)+S(1)", "run 10, 2°: seed 000 Table 4");
    assert_eq!(label(3), "S(2)", "run 10, 10°: seed 000 Table 4");
    // The merged bounces are a few ms, the distinct impacts ≥ 0.1 s apart:
    // the 20 ms window sits well inside the gap.
    let gap = t.metric("impact_gap_min").unwrap();
    let bounce = t.metric("rebound_gap_max").unwrap();
    for (r, b) in bounce.iter().enumerate().take(4) {
        assert!(*b < 5e-3, "row {r}: rebound gap {b} s");
    }
    // Run 10 at 2°: D(1) = two impacts ~0.15 s apart (seed 000 conclusion).
    assert!(
        (0.08..0.25).contains(&gap[2]),
        "run 10, 2°: D(1) impacts {} s apart",
        gap[2]
    );
    // Run 8 at 2° and 10°: below the lash-crossing limit the lash does not
    // change the response (seed 000 text under Table 4): same first impact.
    let first = t.metric("first_impact_time").unwrap();
    assert!((first[0] - first[1]).abs() < 1e-9, "{first:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
