//! Cost of one generalized-α step of a planar pendulum chain of 10, 100
//! and 1000 rigid links on revolute joints (6 n velocity coordinates, 5 n
//! constraints), h = 1e-3 s, ρ∞ = 0.9, after a 20-step warm-up so that the
//! chain is moving and the Newton matrix is in its reuse regime. The chain
//! is restarted (outside the timing) whenever it reaches t = 1 s: later, the
//! fold of the falling chain reaches its free end and whips it faster than
//! a fixed 1 ms step can follow (a 100-link chain fails at t ≈ 1.45 s).
use std::time::{Duration, Instant};

use clonk_mbd::problems::PendulumChain;
use clonk_mbd::{GenAlpha, IntegratorOptions, System};
use criterion::{criterion_group, criterion_main, Criterion};

fn start(n: usize) -> (System, GenAlpha) {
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
    (sys, int)
}

fn chain_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain_step");
    group.sample_size(10);
    for n in [10usize, 100, 1000] {
        let (mut sys, mut int) = start(n);
        let mut steps = 0usize;
        let mut newton = 0usize;
        group.bench_function(format!("{n}_links"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    if int.state().t > 1.0 {
                        steps += int.stats().steps;
                        newton += int.stats().newton_iterations;
                        (sys, int) = start(n);
                    }
                    let t0 = Instant::now();
                    int.step(&mut sys, 1e-3).expect("step");
                    total += t0.elapsed();
                }
                total
            })
        });
        steps += int.stats().steps;
        newton += int.stats().newton_iterations;
        eprintln!(
            "{n} links: {} velocity coordinates, {} constraints, {:.2} Newton iterations per step",
            6 * n,
            5 * n,
            newton as f64 / steps as f64
        );
    }
    group.finish();
}

criterion_group!(benches, chain_step);
criterion_main!(benches);
