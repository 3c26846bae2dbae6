//! Cost of one generalized-α step of a free flexible tube spinning at
//! 1500 rpm (the driveshaft tube of `problems::beam`, 2 × m free–free
//! bending modes for m = 2 and 3), h = 2e-5 s, ρ∞ = 1, after a warm-up.
use clonk_mbd::problems::beam::{driveshaft_tube, FREE_FREE};
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{FlexibleBody, GenAlpha, IntegratorOptions, System};
use criterion::{criterion_group, criterion_main, Criterion};

fn flex_tube_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("flex_tube_step");
    group.sample_size(20);
    let w = 1500.0 * std::f64::consts::TAU / 60.0;
    for m in [2usize, 3] {
        let data = driveshaft_tube(&FREE_FREE[..m]);
        let n = data.n_modes();
        let mut sys = System::new(V3::zeros());
        let mut eta = vec![0.0; n];
        eta[0] = 2e-4;
        sys.add_flexible_body(
            FlexibleBody::new(data)
                .at(V3::zeros(), Quat::identity())
                .moving(V3::zeros(), V3::new(w, 0.005 * w, 0.0))
                .deformed(eta, vec![0.0; n]),
        )
        .expect("tube");
        let (q0, v0) = sys.initial_state();
        let opts = IntegratorOptions {
            rho_inf: 1.0,
            h: 2e-5,
            ..IntegratorOptions::default()
        };
        let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).expect("set-up");
        for _ in 0..20 {
            int.step(&mut sys, 2e-5).expect("warm-up");
        }
        group.bench_function(format!("{n}_modes"), |b| {
            b.iter(|| int.step(&mut sys, 2e-5).expect("step"))
        });
    }
    group.finish();
}

criterion_group!(benches, flex_tube_step);
criterion_main!(benches);
