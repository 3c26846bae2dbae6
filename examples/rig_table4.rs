//! Seed 000 Table 4 (solution types of Case 2 runs 8–13 × lash 2–10°),
//! Table 5 (pinion peak-to-peak acceleration after each impact) and the
//! Fig. 15 RSS severity, from ONE `clonk sweep` file, cell by cell against
//! the paper (`models/targets/rig_table4.toml`).
//!
//! The sweep (what `benches/table4_sweep.sh` runs) has the load-case axis
//! `case` (run8…run13) and the lash axis `gear_pair.final_drive.backlash`
//! (degrees of pinion rotation × r3, the reading of models/README.md);
//! its metrics must include `impacts_single`, `impacts_double`,
//! `effective_pp_accel` and `pp:S1…S3`, `pp:D1.1…pp:D2.2`.
//!
//! Run: `benches/table4_sweep.sh`, or on an existing file
//! `cargo run --release --example rig_table4 -- out/table4.h5`.

use clonk_diagnose::impact::{severity_rss, solution_type};
use clonk_diagnose::sweep::SweepTable;
use std::path::{Path, PathBuf};

struct PaperRun {
    run: i64,
    load_case: String,
    t1: f64,
    types: Vec<String>,
}

struct PaperPp {
    run: i64,
    lash_deg: Vec<i64>,
    s: Vec<f64>,
    d: Vec<(f64, f64)>,
}

fn ints(v: &toml::Value) -> Vec<i64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_integer().unwrap())
        .collect()
}

fn floats(v: &toml::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap())
        .collect()
}

fn read_paper(root: &Path) -> (Vec<i64>, Vec<PaperRun>, Vec<PaperPp>) {
    let path = root.join("models/targets/rig_table4.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: toml::Value =
        toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let lash = ints(&v["lash_deg"]);
    let runs = v["run"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| PaperRun {
            run: r["run"].as_integer().unwrap(),
            load_case: r["load_case"].as_str().unwrap().to_string(),
            t1: r["t1"].as_integer().unwrap() as f64,
            types: r["types"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap().to_string())
                .collect(),
        })
        .collect();
    let pp = v["pp"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| PaperPp {
            run: r["run"].as_integer().unwrap(),
            lash_deg: ints(&r["lash_deg"]),
            s: floats(&r["s"]),
            d: r["d"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    let p = floats(p);
                    (p[0], p[1])
                })
                .collect(),
        })
        .collect();
    (lash, runs, pp)
}

/// One cell of the sweep.
struct Cell {
    label: String,
    s: Vec<f64>,
    d: Vec<(f64, f64)>,
    rss: f64,
    first: f64,
}

fn fmt_pp(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.0}")
    } else {
        "-".into()
    }
}

fn main() {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let file = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("out/table4.h5"));
    let t = SweepTable::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let (lashes, runs, pps) = read_paper(&root);

    let model = clonk_model::load(&root.join("models/clunk_rig_case2.toml")).unwrap();
    let r3 = model.gear_pairs[0].data.radii.expect("rig mesh by radii")[0];

    let cases: Vec<&str> = t.spec.load_case.split(',').collect();
    let names = t.spec.grid.names();
    assert_eq!(
        names,
        ["case", "gear_pair.final_drive.backlash"],
        "{}: expected the axes case × backlash",
        file.display()
    );
    let metric = |n: &str| {
        t.metric(n)
            .unwrap_or_else(|| panic!("{}: no metric `{n}`", file.display()))
    };
    let singles = metric("impacts_single");
    let doubles = metric("impacts_double");
    let rss = metric("effective_pp_accel");
    let first = metric("first_impact_time");
    let gap_min = metric("impact_gap_min")
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let rebound_max = metric("rebound_gap_max")
        .into_iter()
        .fold(f64::NAN, f64::max);
    let ps: Vec<Vec<f64>> = (1..=3).map(|k| metric(&format!("pp:S{k}"))).collect();
    let pd: Vec<(Vec<f64>, Vec<f64>)> = (1..=2)
        .map(|k| (metric(&format!("pp:D{k}.1")), metric(&format!("pp:D{k}.2"))))
        .collect();

    // (load case, lash in whole degrees) -> cell
    let mut cells = std::collections::HashMap::new();
    for (r, vals) in t.values.iter().enumerate() {
        let case = cases[vals[0] as usize].to_string();
        let deg = (vals[1] / r3).to_degrees();
        let key = (case, deg.round() as i64);
        assert!(
            (deg - deg.round()).abs() < 1e-3,
            "lash {} m = {deg}° of pinion rotation is not a whole degree",
            vals[1]
        );
        let cell = if t.status[r] != "ok" {
            Cell {
                label: t.status[r].clone(),
                s: vec![],
                d: vec![],
                rss: f64::NAN,
                first: f64::NAN,
            }
        } else {
            let (nd, ns) = (doubles[r] as usize, singles[r] as usize);
            Cell {
                label: solution_type(nd, ns),
                s: ps.iter().map(|c| c[r]).take(ns).collect(),
                d: pd.iter().map(|c| (c.0[r], c.1[r])).take(nd).collect(),
                rss: rss[r],
                first: first[r],
            }
        };
        cells.insert(key, cell);
    }

    println!(
        "Seed 000 Table 4 from {} ({} cases, model {}, load cases {})",
        file.display(),
        t.cases.len(),
        t.spec.base_model,
        t.spec.load_case
    );
    println!("cell: clonk / paper (= agrees)\n");
    let mut head = format!("{:>4} {:>6}", "run", "T1");
    for l in &lashes {
        head += &format!(
            "  {:>24}",
            format!("{l}° ({:.3} mm)", r3 * (*l as f64).to_radians() * 1e3)
        );
    }
    println!("{head}");
    let mut agree = 0;
    let mut total = 0;
    let mut disagree = Vec::new();
    for pr in &runs {
        let mut line = format!("{:>4} {:>6}", pr.run, pr.t1);
        for (j, l) in lashes.iter().enumerate() {
            let c = cells.get(&(pr.load_case.clone(), *l));
            let sim = c.map_or("missing".to_string(), |c| c.label.clone());
            let paper = &pr.types[j];
            total += 1;
            let ok = &sim == paper;
            if ok {
                agree += 1;
            } else {
                disagree.push(format!("run {} {l}°: clonk {sim}, paper {paper}", pr.run));
            }
            let txt = if ok {
                format!("= {sim}")
            } else {
                format!("{sim} / {paper}")
            };
            line += &format!("  {txt:>24}");
        }
        println!("{line}");
    }
    println!("\nTable 4 agreement: {agree}/{total} cells");
    println!(
        "impacts: rebounds merged were at most {:.2} ms after the impact before them; distinct impacts at least {:.1} ms apart",
        rebound_max * 1e3,
        gap_min * 1e3
    );
    for d in &disagree {
        println!("  differs: {d}");
    }

    // Table 5 and Fig. 15.
    println!(
        "\nTable 5: pinion peak-to-peak acceleration after each impact [rad/s²], clonk / paper"
    );
    println!(
        "{:>4} {:>5}  {:>11} {:>11} {:>11}  {:>17} {:>17}  {:>13}  {:>8}",
        "run",
        "lash",
        "S1",
        "S2",
        "S3",
        "D1 (1st, 2nd)",
        "D2 (1st, 2nd)",
        "RSS (Fig.15)",
        "1st hit"
    );
    let pair = |a: Option<&f64>, b: Option<&f64>| {
        format!(
            "{}/{}",
            a.map_or("-".into(), |x| fmt_pp(*x)),
            b.map_or("-".into(), |x| fmt_pp(*x))
        )
    };
    let dpair = |a: Option<&(f64, f64)>, b: Option<&(f64, f64)>| {
        let f = |x: Option<&(f64, f64)>| {
            x.map_or("-".into(), |p| format!("{},{}", fmt_pp(p.0), fmt_pp(p.1)))
        };
        format!("{}/{}", f(a), f(b))
    };
    let mut ratios = Vec::new();
    for pp in &pps {
        let pr = runs.iter().find(|r| r.run == pp.run).unwrap();
        for l in &pp.lash_deg {
            let Some(c) = cells.get(&(pr.load_case.clone(), *l)) else {
                continue;
            };
            let paper_all: Vec<f64> =
                pp.s.iter()
                    .copied()
                    .chain(pp.d.iter().flat_map(|p| [p.0, p.1]))
                    .collect();
            let paper_rss = severity_rss(&paper_all);
            if c.label == pr.types[lashes.iter().position(|x| x == l).unwrap()] {
                for (a, b) in c.s.iter().zip(&pp.s) {
                    ratios.push(a / b);
                }
                for (a, b) in c.d.iter().zip(&pp.d) {
                    ratios.push(a.0 / b.0);
                    ratios.push(a.1 / b.1);
                }
            }
            println!(
                "{:>4} {:>4}°  {:>11} {:>11} {:>11}  {:>17} {:>17}  {:>13}  {:>8}",
                pp.run,
                l,
                pair(c.s.first(), pp.s.first()),
                pair(c.s.get(1), pp.s.get(1)),
                pair(c.s.get(2), pp.s.get(2)),
                dpair(c.d.first(), pp.d.first()),
                dpair(c.d.get(1), pp.d.get(1)),
                format!("{}/{}", fmt_pp(c.rss), fmt_pp(paper_rss)),
                if c.first.is_finite() {
                    format!("{:.3} s", c.first)
                } else {
                    "-".into()
                }
            );
        }
    }
    if !ratios.is_empty() {
        ratios.sort_by(|a, b| a.total_cmp(b));
        let med = ratios[ratios.len() / 2];
        println!(
            "\nTable 5 values of the agreeing cells: {} pairs, clonk/paper ratio median {med:.2}, range {:.2}–{:.2}",
            ratios.len(),
            ratios[0],
            ratios[ratios.len() - 1]
        );
    }
}
