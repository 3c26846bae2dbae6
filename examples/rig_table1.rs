//! Seed 000 Table 1: the clunk yes/no of the 13 mass-release runs, with the
//! built rig models (`models/clunk_rig_case1.toml`, `clunk_rig_case2.toml`).
//!
//! Run: `cargo run --example rig_table1 --profile test [T_END]`.

use std::path::PathBuf;

fn main() {
    let t_end: Option<f64> = std::env::args().nth(1).map(|s| s.parse().unwrap());
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models"));
    let table: [(usize, u8, char); 13] = [
        (1, 1, 'N'),
        (2, 1, 'N'),
        (3, 1, 'N'),
        (4, 1, 'N'),
        (5, 1, 'Y'),
        (6, 2, 'N'),
        (7, 2, 'N'),
        (8, 2, 'Y'),
        (9, 2, 'Y'),
        (10, 2, 'Y'),
        (11, 2, 'Y'),
        (12, 2, 'Y'),
        (13, 2, 'Y'),
    ];
    let mut agree = 0;
    for (run, case, paper) in table {
        let m = clonk_model::load(&root.join(format!("clunk_rig_case{case}.toml"))).unwrap();
        let mut b = clonk_sim::build(&m, &format!("run{run}")).unwrap();
        let init = b.initial_state().unwrap();
        let t = t_end.unwrap_or(b.duration);
        let out = clonk_sim::run::run_until(&mut b, &init, t, &mut |_| {}).unwrap();
        let f = out.channel(&b, "mesh_force").unwrap();
        let fmin = f.iter().fold(f64::INFINITY, |a, &x| a.min(x.abs()));
        let clunk = if out.impacts() > 0 { 'Y' } else { 'N' };
        if clunk == paper {
            agree += 1;
        }
        println!(
            "run {run:2} case {case}: impacts {} (paper clunk {paper}, sim {clunk}), min |F| {fmin:.1} N, steps {}, wall {:.2} s{}",
            out.impacts(),
            out.stats.steps,
            out.wall_time,
            out.failure.as_ref().map(|f| format!(" FAILED at {:.4}: {}", f.t, f.reason)).unwrap_or_default()
        );
    }
    println!("agreement {agree}/13");
}
