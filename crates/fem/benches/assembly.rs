//! Assembly of K and M of the front driveshaft tube (R = 38.62 mm,
//! L = 589 mm, t = 1.65 mm, steel) at three mesh sizes, n around × m along.

use clonk_fem::{Assembly, Material, ShellModel, ShellSection};
use criterion::{criterion_group, criterion_main, Criterion};

mod tube;

fn bench(c: &mut Criterion) {
    let section = ShellSection::new(
        Material {
            e: 210e9,
            nu: 0.3,
            rho: 7850.0,
        },
        1.65e-3,
    );
    let mut group = c.benchmark_group("front_tube");
    group.sample_size(10);
    for (n, m) in [(32, 64), (64, 128), (96, 192)] {
        let model = ShellModel::new(tube::tube(38.62e-3, 0.589, n, m), section);
        group.bench_function(format!("pattern_{n}x{m}"), |b| {
            b.iter(|| Assembly::new(&model).unwrap())
        });
        let asm = Assembly::new(&model).unwrap();
        let mut val = vec![0.0; asm.symbolic().row_idx().len()];
        group.bench_function(format!("stiffness_{n}x{m}"), |b| {
            b.iter(|| asm.stiffness_values_into(&model, &mut val).unwrap())
        });
        group.bench_function(format!("mass_{n}x{m}"), |b| {
            b.iter(|| asm.mass_values_into(&model, &mut val).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
