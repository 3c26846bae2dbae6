//! Eigen solve of the fixed–fixed spring–mass chain (tests/eigen.rs has the
//! analytic spectrum) at three sizes, all modes below the bound that holds
//! 60 of them: the cost of factorisation, Lanczos and locking as N grows.

use clonk_fem::eigen::{solve, EigenOptions, Want};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::sparse::{SparseColMat, Triplet};

const K: f64 = 1.0e6; // N/m
const MASS: f64 = 0.1; // kg

fn chain(n: usize) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let mut kt = Vec::new();
    let mut mt = Vec::new();
    for i in 0..n {
        kt.push(Triplet::new(i, i, 2.0 * K));
        if i + 1 < n {
            kt.push(Triplet::new(i, i + 1, -K));
            kt.push(Triplet::new(i + 1, i, -K));
        }
        mt.push(Triplet::new(i, i, MASS));
    }
    (
        SparseColMat::try_new_from_triplets(n, n, &kt).unwrap(),
        SparseColMat::try_new_from_triplets(n, n, &mt).unwrap(),
    )
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("eigen_chain_60_modes");
    g.sample_size(10);
    for n in [2_000usize, 20_000, 100_000] {
        let (k, m) = chain(n);
        let w = 2.0
            * (K / MASS).sqrt()
            * (60.5 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0))).sin();
        let opts = EigenOptions::new(Want::Below(w * w));
        let probe = solve(k.as_ref(), m.as_ref(), &opts).unwrap();
        assert_eq!(probe.eigenvalues.len(), 60);
        eprintln!(
            "N = {n}: runs {}, factorizations {}, block steps {}, OP columns {}",
            probe.stats.runs,
            probe.stats.factorizations,
            probe.stats.block_steps,
            probe.stats.operator_columns
        );
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| solve(k.as_ref(), m.as_ref(), &opts).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
