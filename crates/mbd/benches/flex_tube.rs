//! Cost of one generalized-α step of a free flexible tube spinning at
//! 1500 rpm (the driveshaft tube of `problems::beam`, 2 × m free–free
//! bending modes for m = 2 and 3), h = 2e-5 s, ρ∞ = 1, after a warm-up;
//! and, for a 91-mode tube body (the size of the driveline's tubes), the
//! cost of one assembly of its Newton-matrix block with the closed-form
//! inertia tangent against the earlier central differences, and of one
//! step that assembles and factorises a new Newton matrix.
use clonk_mbd::dae::{Dae, DaePoint};
use clonk_mbd::problems::beam::{driveshaft_tube, FREE_FREE};
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{
    FlexibleBody, GenAlpha, IntegratorOptions, MassPoint, MatrixFactors, ModalBodyData, Stamp,
    System,
};
use criterion::{criterion_group, criterion_main, Criterion};

const RPM1500: f64 = 1500.0 * std::f64::consts::TAU / 60.0;

fn flex_tube_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("flex_tube_step");
    group.sample_size(20);
    for m in [2usize, 3] {
        let data = driveshaft_tube(&FREE_FREE[..m]);
        let n = data.n_modes();
        let mut sys = System::new(V3::zeros());
        let mut eta = vec![0.0; n];
        eta[0] = 2e-4;
        sys.add_flexible_body(
            FlexibleBody::new(data)
                .at(V3::zeros(), Quat::identity())
                .moving(V3::zeros(), V3::new(RPM1500, 0.005 * RPM1500, 0.0))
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

/// A 91-mode tube (L = 0.6 m, mean radius 38 mm, 3.08 kg/m, on 120 stations
/// of four points each): along each of y, z and x, 30 patterns from
/// `cos(kπ(i + ½)/N)` (k = 1…30) made orthogonal to the rigid motions by
/// Gram–Schmidt (against x along y and z: the rotations), and one twist
/// `cos(π(i + ½)/N)`; frequencies 2π · 100 Hz · (j + 1). A cost model only
/// (the modes of a real superelement differ; the sizes and the dense
/// coupling do not).
fn tube91() -> ModalBodyData {
    let (l, r, rho_a, stations) = (0.6, 0.038, 3.08, 120usize);
    let xs: Vec<f64> = (0..stations)
        .map(|i| (i as f64 + 0.5) / stations as f64 * l - 0.5 * l)
        .collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let unit = |mut v: Vec<f64>| {
        let n = dot(&v, &v).sqrt();
        v.iter_mut().for_each(|x| *x /= n);
        v
    };
    let cosine = |k: usize| -> Vec<f64> {
        (0..stations)
            .map(|i| (k as f64 * std::f64::consts::PI * (i as f64 + 0.5) / stations as f64).cos())
            .collect()
    };
    // Patterns along y and z: orthogonal to constants (by construction)
    // and to the linear field (rotation of the frame), and to each other.
    let mut bending: Vec<Vec<f64>> = vec![unit(xs.clone())];
    for k in 1..=30 {
        let mut v = cosine(k);
        for b in &bending {
            let c = dot(&v, b);
            v.iter_mut().zip(b).for_each(|(x, y)| *x -= c * y);
        }
        bending.push(unit(v));
    }
    bending.remove(0);
    let axial: Vec<Vec<f64>> = (1..=30).map(cosine).collect();
    let twist = cosine(1);
    let mut points = Vec::new();
    for i in 0..stations {
        let mass = 0.25 * rho_a * l / stations as f64;
        for (dy, dz) in [(r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)] {
            let mut shape = Vec::with_capacity(91);
            for dir in [1usize, 2] {
                for b in &bending {
                    let mut s = [0.0; 3];
                    s[dir] = b[i];
                    shape.push(s);
                }
            }
            for a in &axial {
                shape.push([a[i], 0.0, 0.0]);
            }
            shape.push([0.0, -dz / r * twist[i], dy / r * twist[i]]);
            points.push(MassPoint {
                mass,
                position: [xs[i], dy, dz],
                shape,
            });
        }
    }
    let omega2 = (0..91)
        .map(|j| (std::f64::consts::TAU * 100.0 * (j as f64 + 1.0)).powi(2))
        .collect();
    ModalBodyData::from_mass_points("tube91", &points, omega2, vec![0.0; 91], vec![])
}

fn tube91_system() -> System {
    let mut sys = System::new(V3::zeros());
    let n = 91;
    let eta: Vec<f64> = (0..n).map(|k| 1e-5 / (k as f64 + 1.0)).collect();
    let etad: Vec<f64> = (0..n).map(|k| 1e-3 * ((k as f64).sin())).collect();
    sys.add_flexible_body(
        FlexibleBody::new(tube91())
            .moving(V3::zeros(), V3::new(RPM1500, 0.005 * RPM1500, 0.0))
            .deformed(eta, etad),
    )
    .expect("tube91");
    sys
}

fn tube91_tangent(c: &mut Criterion) {
    let mut group = c.benchmark_group("tube91");
    group.sample_size(20);
    for fd in [false, true] {
        let label = if fd { "differences" } else { "closed_form" };
        let mut sys = tube91_system();
        sys.set_flexible_tangent_by_differences(fd);
        let (q, v) = sys.initial_state();
        let s = sys.sizes();
        let vdot = vec![0.1; s.n_v];
        let x = DaePoint {
            t: 0.0,
            q: &q,
            v: &v,
            vdot: &vdot,
            lambda: &[],
        };
        let f = MatrixFactors {
            mass: 1.0,
            damping: 1e-3,
            stiffness: 1e-7,
        };
        let mut st = Stamp::new(s.n_v);
        sys.tangent_matrix(&x, f, &mut st);
        st.finish_recording().expect("pattern");
        group.bench_function(format!("newton_block_{label}"), |b| {
            b.iter(|| {
                st.begin_values();
                sys.tangent_matrix(&x, f, &mut st);
                st.end_values().expect("values");
            })
        });
        // One step with a new Newton matrix (assembled and factorised at the
        // predictor: `set_group_tangent` invalidates the stored one).
        let opts = IntegratorOptions {
            rho_inf: 1.0,
            h: 2e-5,
            ..IntegratorOptions::default()
        };
        let mut int = GenAlpha::new(&sys, 0.0, &q, &v, opts).expect("set-up");
        for _ in 0..5 {
            int.step(&mut sys, 2e-5).expect("warm-up");
        }
        group.bench_function(format!("step_new_matrix_{label}"), |b| {
            b.iter(|| {
                int.set_group_tangent(true);
                int.step(&mut sys, 2e-5).expect("step")
            })
        });
        let st = int.stats();
        eprintln!(
            "tube91 ({label}): {:.2} Newton iterations and {:.2} factorisations per step",
            st.newton_iterations as f64 / st.steps as f64,
            st.factorizations as f64 / st.steps as f64
        );
    }
    group.finish();
}

criterion_group!(benches, flex_tube_step, tube91_tangent);
criterion_main!(benches);
