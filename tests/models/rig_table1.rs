//! Seed 000 Table 1 (Gurm et al., SAE 2007-01-2233): the clunk yes/no
//! column of the 13 mass-release runs, reproduced by the rig models.
//!
//! A run clunks when the final-drive mesh passes into its clearance and
//! impacts again (an `impact` event of the run log). Short transients
//! (0.6 s: the release at 0.1 s plus more than the first half period of
//! mode 1, where the first crossing into the lash happens); the full 2 s
//! runs are in `examples/rig_table1.rs`.
//!
//! Run 4 (Case 1): the experiment shows no clunk, and the paper's own
//! simulation "did actually show the slightest clunk" (seed 000, text
//! under Fig. 10) — ours does too, so run 4 is asserted against the
//! paper's simulation, the other twelve against the measured column.

use crate::support::*;

fn clunks(case: u8, run: usize) -> bool {
    let p = repo()
        .join("models")
        .join(format!("clunk_rig_case{case}.toml"));
    let m = clonk_model::load(&p).unwrap();
    let mut b = clonk_sim::build(&m, &format!("run{run}")).unwrap();
    let init = b.initial_state().unwrap();
    let out = clonk_sim::run::run_until(&mut b, &init, 0.6, &mut |_| {}).unwrap();
    assert!(out.failure.is_none());
    out.impacts() > 0
}

#[test]
fn case1_runs_1_to_5() {
    // Table 1: N N N N Y; run 4 as the paper's simulation (slight clunk).
    let expect = [false, false, false, true, true];
    for (k, e) in expect.iter().enumerate() {
        assert_eq!(clunks(1, k + 1), *e, "run {}", k + 1);
    }
}

#[test]
fn case2_runs_6_and_7() {
    // Table 1: N N.
    assert!(!clunks(2, 6), "run 6");
    assert!(!clunks(2, 7), "run 7");
}

#[test]
fn case2_runs_8_to_13() {
    // Table 1: Y Y Y Y Y Y.
    for run in 8..=13 {
        assert!(clunks(2, run), "run {run}");
    }
}
