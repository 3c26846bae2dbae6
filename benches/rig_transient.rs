//! Cost of one 2 s transient of the seed-000 clunk rig (issue 7
//! performance): Case 2 Run 9 of `models/clunk_rig_case2.toml` (16 kg
//! released, one lash crossing with a single-sided impact, seed 000
//! Fig. 12), 2° lash, 5 kHz output, generalized-α with the load case's
//! max step of 0.2 ms. Each iteration builds the load case, solves the
//! static initial state and integrates to 2 s, i.e. the work of one cell of
//! the Table 4 sweep (`clonk sweep`), without the process start and the
//! HDF5 write.
use clonk_sim::run::run_transient;
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;

fn rig_transient(c: &mut Criterion) {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/clunk_rig_case2.toml"
    ));
    let model = clonk_model::load(&path).expect("rig model");
    let mut group = c.benchmark_group("rig_transient");
    group.sample_size(10);
    group.bench_function("case2_run9_2s", |b| {
        b.iter(|| {
            let mut built = clonk_sim::build(&model, "run9").expect("build");
            let init = built.initial_state().expect("initial state");
            let out = run_transient(&mut built, &init, &mut |_| {}).expect("transient");
            assert!(out.failure.is_none(), "solver stopped: {:?}", out.failure);
            assert!(out.impacts() >= 1, "run 9 clunks (seed 000 Table 1)");
            out.time.len()
        })
    });
    group.finish();
}

criterion_group!(benches, rig_transient);
criterion_main!(benches);
