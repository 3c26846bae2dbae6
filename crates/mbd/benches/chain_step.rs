//! Cost of one generalized-α step of a planar pendulum chain of 10, 100
//! and 1000 rigid links on revolute joints (6 n velocity coordinates, 5 n
//! constraints), h = 1e-3 s, ρ∞ = 0.9, after a 20-step warm-up so that the
//! chain is moving and the Newton matrix is in its reuse regime.
use clonk_mbd::problems::PendulumChain;
use clonk_mbd::{GenAlpha, IntegratorOptions};
use criterion::{criterion_group, criterion_main, Criterion};

fn chain_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain_step");
    group.sample_size(10);
    for n in [10usize, 100, 1000] {
        let (mut sys, _) = PendulumChain::with_links(n).build().expect("chain");
        let (q0, v0) = sys.initial_state();
        let opts = IntegratorOptions {
            h: 1e-3,
            ..IntegratorOptions::default()
        };
        let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).expect("set-up");
        for _ in 0..20 {
            int.step(&mut sys, 1e-3).expect("warm-up");
        }
        group.bench_function(format!("{n}_links"), |b| {
            b.iter(|| int.step(&mut sys, 1e-3).expect("step"))
        });
        eprintln!("{n} links: {:?}", int.stats());
    }
    group.finish();
}

criterion_group!(benches, chain_step);
criterion_main!(benches);
