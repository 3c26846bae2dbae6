//! Sweep grids, shards and merges. The metrics are closed-form functions of
//! the grid point (m0 = a·b, m1 = a + b²), so every stored number has a
//! known value; the shard tests check that shards merge to exactly (bit for
//! bit, file for file) the unsharded result.

use std::path::PathBuf;

use clonk_diagnose::sweep::{
    merge, merge_files, run, Axis, CaseOutcome, Grid, Shard, SweepSpec, SweepTable,
};
use clonk_h5::H5File;

fn spec() -> SweepSpec {
    SweepSpec {
        base_model: "models/clunk_rig_case2.toml".into(),
        load_case: "release".into(),
        grid: Grid::parse(&["run=8:13:6", "lash=2,4,6,8,10"]).unwrap(),
        metric_names: vec!["m0".into(), "m1".into()],
        metric_units: vec!["1".into(), "1".into()],
    }
}

fn case(c: usize, p: &[f64]) -> Result<CaseOutcome, String> {
    if p[0] == 11.0 && p[1] == 6.0 {
        return Err("integrator diverged at t = 0.3 s".into());
    }
    Ok(CaseOutcome {
        metrics: vec![p[0] * p[1], p[0] + p[1] * p[1]],
        case_file: Some(format!("case_{c:04}.h5")),
    })
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clonk_sweep_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Axis syntax: lists and ranges with their ends exact; bad specs name the
/// item and the fault.
#[test]
fn axis_and_shard_syntax() {
    let a = Axis::parse("k34=1e8:2e8:5").unwrap();
    assert_eq!(a.values, vec![1e8, 1.25e8, 1.5e8, 1.75e8, 2e8]);
    assert_eq!(
        Axis::parse("lash = 2, 4,6").unwrap().values,
        vec![2.0, 4.0, 6.0]
    );
    let e = Axis::parse("lash=2,x,6").unwrap_err().to_string();
    assert!(
        e.contains("lash=2,x,6") && e.contains("value 2 \"x\" is not a number"),
        "{e}"
    );
    assert!(Axis::parse("lash").is_err());
    assert!(Axis::parse("lash=1:2").is_err());
    assert_eq!(Shard::parse("3/8").unwrap(), Shard { index: 3, count: 8 });
    let e = Shard::parse("8/8").unwrap_err().to_string();
    assert!(e.contains("0-based"), "{e}");
    let g = spec().grid;
    assert_eq!(g.len(), 30);
    // Row-major, last axis fastest: case 7 = run index 1, lash index 2.
    assert_eq!(g.point(7), vec![9.0, 6.0]);
    assert_eq!(
        Shard::parse("1/4").unwrap().cases(&g),
        vec![1, 5, 9, 13, 17, 21, 25, 29]
    );
}

/// Unsharded run: 30 rows in case order, metrics equal to the closed form,
/// one failed case with NaN metrics and its reason.
#[test]
fn unsharded_run_has_closed_form_metrics() {
    let t = run(&spec(), None, case).unwrap();
    assert_eq!(t.cases, (0..30).collect::<Vec<_>>());
    for r in 0..30 {
        let p = &t.values[r];
        if t.status[r] == "ok" {
            assert_eq!(t.metrics[r], vec![p[0] * p[1], p[0] + p[1] * p[1]]);
        } else {
            assert_eq!(p, &vec![11.0, 6.0]);
            assert!(t.metrics[r].iter().all(|m| m.is_nan()));
            assert_eq!(t.status[r], "failed: integrator diverged at t = 0.3 s");
        }
    }
    assert_eq!(t.status.iter().filter(|s| *s != "ok").count(), 1);
    let table = t.text_table();
    assert_eq!(table.lines().count(), 31);
    assert!(table.lines().next().unwrap().contains("lash [-]"));
}

/// Four shards, written to files, read back and merged: the merged table
/// equals the unsharded one, and so do the HDF5 trees written from them.
#[test]
fn shards_merge_to_exactly_the_unsharded_result() {
    let dir = tmpdir("merge");
    let whole = run(&spec(), None, case).unwrap();
    let mut paths = Vec::new();
    for i in [2, 0, 3, 1] {
        let s = Shard { index: i, count: 4 };
        let t = run(&spec(), Some(s), case).unwrap();
        assert_eq!(t.cases, s.cases(&spec().grid));
        let p = dir.join(format!("shard_{i}.h5"));
        t.write(&p).unwrap();
        paths.push(p);
    }
    let merged = merge_files(&paths, false).unwrap();
    assert_eq!(merged, whole);
    let a = dir.join("whole.h5");
    let b = dir.join("merged.h5");
    whole.write(&a).unwrap();
    merged.write(&b).unwrap();
    assert_eq!(H5File::read(&a).unwrap(), H5File::read(&b).unwrap());
    assert_eq!(SweepTable::read(&a).unwrap(), whole);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Inconsistent parts are refused with a message saying why.
#[test]
fn inconsistent_shards_are_refused() {
    let sp = spec();
    let s = |i, n| Some(Shard { index: i, count: n });
    let p0 = run(&sp, s(0, 3), case).unwrap();
    let p1 = run(&sp, s(1, 3), case).unwrap();
    let p2 = run(&sp, s(2, 3), case).unwrap();
    let l = |n: &[&str]| n.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let err = |parts: &[SweepTable]| {
        merge(parts, &l(&["a.h5", "b.h5", "c.h5"]), false)
            .unwrap_err()
            .to_string()
    };
    // Missing shard.
    let e = err(&[p0.clone(), p2.clone()]);
    assert!(e.contains("missing shard 1/3 of 3"), "{e}");
    // ... accepted as partial on request.
    let part = merge(&[p0.clone(), p2.clone()], &[], true).unwrap();
    assert_eq!(part.cases.len(), 20);
    // Duplicate shard.
    let e = err(&[p0.clone(), p1.clone(), p1.clone()]);
    assert!(e.contains("shard 1/3 given twice (b.h5 and c.h5)"), "{e}");
    // Another grid.
    let mut other = sp.clone();
    other.grid = Grid::parse(&["run=8:13:6", "lash=2,4,6,8,12"]).unwrap();
    let q1 = run(&other, s(1, 3), case).unwrap();
    let e = err(&[p0.clone(), q1, p2.clone()]);
    assert!(e.contains("a.h5 and b.h5 differ in grid"), "{e}");
    // Other metrics.
    let mut other = sp.clone();
    other.metric_names[1] = "rattle".into();
    let q1 = run(&other, s(1, 3), case).unwrap();
    assert!(err(&[p0.clone(), q1, p2.clone()]).contains("differ in metrics"));
    // Mixed shard counts.
    let r1 = run(&sp, s(1, 4), case).unwrap();
    assert!(err(&[p0.clone(), r1, p2.clone()]).contains("mixed shard counts"));
    // Tampered parameter values.
    let mut bad = p1.clone();
    bad.values[0][1] = 3.0;
    let e = err(&[p0, bad, p2]);
    assert!(
        e.contains("b.h5: case 1 has parameter values [8.0, 3.0]"),
        "{e}"
    );
}

/// A Table 4 style map from impact counts stored as metrics: cells are
/// `solution_type(doubles, singles)`; a missing case reads `?`, a failed
/// one `failed`. Here doubles = run − 8 for lash 2 and singles = lash / 2
/// (a made-up closed form, so each cell is known).
#[test]
fn pivot_gives_a_table4_style_map() {
    let sp = SweepSpec {
        metric_names: vec!["impacts_double".into(), "impacts_single".into()],
        ..spec()
    };
    let t = run(&sp, None, |_, p| {
        if p == [13.0, 10.0] {
            return Err("diverged".into());
        }
        let d = if p[1] == 2.0 { p[0] - 8.0 } else { 0.0 };
        Ok(CaseOutcome {
            metrics: vec![d, p[1] / 2.0],
            case_file: None,
        })
    })
    .unwrap();
    let map = t
        .pivot(|m| clonk_diagnose::impact::solution_type(m[0] as usize, m[1] as usize))
        .unwrap();
    let lines: Vec<&str> = map.lines().collect();
    assert_eq!(lines.len(), 7, "{map}");
    assert!(lines[0].trim_start().starts_with("run \\ lash"), "{map}");
    assert!(lines[1].trim_start().starts_with("8 "), "{map}");
    assert!(
        lines[1].contains("S(1)") && lines[1].contains("S(5)"),
        "{map}"
    );
    assert!(lines[3].contains("D(2)+S(1)"), "{map}");
    assert!(lines[6].ends_with("failed"), "{map}");
    assert_eq!(t.metric("impacts_single").unwrap()[4], 5.0);
    let half = merge(
        &[run(&sp, Some(Shard { index: 0, count: 2 }), |_, p| {
            Ok(CaseOutcome {
                metrics: vec![0.0, p[1]],
                case_file: None,
            })
        })
        .unwrap()],
        &[],
        true,
    )
    .unwrap();
    assert!(half.pivot(|_| "x".into()).unwrap().contains('?'));
}
