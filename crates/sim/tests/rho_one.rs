//! Generalized-α with ρ∞ = 1 (no numerical damping) on the seed-000 rig
//! (models/clunk_rig_case1.toml, load case `run1`, 2 s with the lash
//! impacts of the mass release): issue 20 found the step size collapsing
//! to 1e-154 s and the run stopping with NaN (0.87 s here). It must run to
//! the end, at the case's largest step (0.2 ms → 10 000 steps: the error
//! estimate must not be what limits the step; with the collapse it took
//! 3.6 million steps to reach 0.87 s).
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn rig_runs_with_rho_inf_one() {
    let src = std::fs::read_to_string(repo().join("models/clunk_rig_case1.toml")).unwrap();
    let text = src.replacen(
        "integrator = { rho_inf = 0.8,",
        "integrator = { rho_inf = 1.0,",
        1,
    );
    assert_ne!(src, text);
    let dir = std::env::temp_dir().join(format!("clonk_rho1_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("rig.toml");
    std::fs::write(&p, text).unwrap();
    let m = clonk_model::load(&p).unwrap();
    let mut b = clonk_sim::build(&m, "run1").unwrap();
    assert_eq!(b.integrator.rho_inf, 1.0);
    let init = b.initial_state().unwrap();
    let out = clonk_sim::run_transient(&mut b, &init, &mut |_| {}).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert!((out.time.last().unwrap() - 2.0).abs() < 1e-12);
    assert!(out.stats.steps <= 10_100, "{:?}", out.stats);
    assert!(out.channels.iter().flatten().all(|x| x.is_finite()));
}
