//! Reduction of the front tube (meshes/front_tube.msh, 9-node shells,
//! 58 k DOFs) to the paper's 91 modes: assembly, the partition and the
//! cyclic check, constraint modes, the fixed-interface eigen solve,
//! projection and invariants (one `clonk_cms::reduce`). The three tubes
//! through the command line are timed by `benches/reduce_three.sh`.

use clonk_cms::{add_ring_interface, reduce, ModeSelection, ReduceOptions};
use clonk_fem::{Material, ShellModel, ShellSection};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let path = std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../meshes/front_tube.msh"
    ));
    let mut mesh = clonk_fem::mesh::read(&path).unwrap();
    let a = add_ring_interface(&mut mesh, "end_a").unwrap();
    let b = add_ring_interface(&mut mesh, "end_b").unwrap();
    let steel = Material {
        e: 210e9,
        nu: 0.3,
        rho: 7850.0,
    };
    let model = ShellModel::new(mesh, ShellSection::new(steel, 1.65e-3));
    let opts = ReduceOptions::new(
        "front_tube",
        vec![("end_a".into(), a), ("end_b".into(), b)],
        ModeSelection::Count(91),
    );
    let (_, stats) = reduce(&model, &opts).unwrap();
    eprintln!("front tube, 91 modes: {stats:?}");
    let mut g = c.benchmark_group("cms_reduce");
    g.sample_size(10);
    g.bench_function("front_tube_91", |bch| {
        bch.iter(|| reduce(&model, &opts).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
