//! Where an initial state is not steady: the accelerations it implies.
//!
//! `cargo run --release -p clonk-model --example initial_residual -- MODEL CASE [N]`
//!
//! Builds the load case's initial state, then solves the accelerations at
//! t = 0 from the equations of motion, M v̇ + Φ_qᵀλ = −r(q, v, 0) with
//! Φ_q v̇ = −(Φ_q v)˙ left out (a steady spin has none to speak of), by least
//! squares on the KKT system, and prints the N coordinates with the largest
//! |v̇| by name, and the largest generalized forces of the residual.
use clonk_mbd::{Dae, DaePoint};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: initial_residual MODEL CASE [N]");
        std::process::exit(2);
    }
    let n_show: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(15);
    let m = clonk_model::load(std::path::Path::new(&args[1])).unwrap_or_else(|e| panic!("{e}"));
    let b = clonk_model::build(&m, &args[2]).unwrap_or_else(|e| panic!("{e}"));
    let init = b.initial_state().unwrap_or_else(|e| panic!("{e}"));
    let sys = &b.system;
    let s = sys.sizes();
    let (nv, nc) = (s.n_v, s.n_c);
    let zv = vec![0.0; nv];
    let zc = vec![0.0; nc];
    let mut r0 = vec![0.0; nv];
    let eval = |vd: &[f64], out: &mut [f64]| {
        let x = DaePoint {
            t: 0.0,
            q: &init.q,
            v: &init.v,
            vdot: vd,
            lambda: &zc,
        };
        sys.residual_into(&x, out);
    };
    eval(&zv, &mut r0);
    // M by unit probes in v̇ (the residual is affine in v̇).
    let mut mm = faer::Mat::<f64>::zeros(nv, nv);
    let mut e = zv.clone();
    let mut r = vec![0.0; nv];
    for j in 0..nv {
        e[j] = 1.0;
        eval(&e, &mut r);
        e[j] = 0.0;
        for i in 0..nv {
            mm[(i, j)] = r[i] - r0[i];
        }
    }
    let bd = clonk_mbd::fdcheck::stamped_constraint_jacobian(sys, 0.0, &init.q).unwrap();
    let n = nv + nc;
    let kkt = faer::Mat::from_fn(n, n, |i, j| match (i < nv, j < nv) {
        (true, true) => mm[(i, j)],
        (true, false) => bd[(j - nv) * nv + i],
        (false, true) => bd[(i - nv) * nv + j],
        _ => 0.0,
    });
    let rhs = faer::Mat::from_fn(n, 1, |i, _| if i < nv { -r0[i] } else { 0.0 });
    let svd = kkt.thin_svd().unwrap();
    let (u, sv, vv) = (svd.U(), svd.S().column_vector(), svd.V());
    let smax = (0..sv.nrows()).map(|k| sv[k]).fold(0.0f64, f64::max);
    let mut x = vec![0.0; n];
    for k in 0..sv.nrows() {
        if sv[k] <= 1e-12 * smax {
            continue;
        }
        let c: f64 = (0..n).map(|i| u[(i, k)] * rhs[(i, 0)]).sum::<f64>() / sv[k];
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += vv[(i, k)] * c;
        }
    }
    let mut idx: Vec<usize> = (0..nv).collect();
    idx.sort_by(|&a, &b| x[b].abs().total_cmp(&x[a].abs()));
    println!("largest accelerations at t = 0 (v̇, SI):");
    for &i in idx.iter().take(n_show) {
        println!("  {:>12.4e}  {}", x[i], sys.coordinate_name(i));
    }
    idx.sort_by(|&a, &b| r0[b].abs().total_cmp(&r0[a].abs()));
    println!("largest residual forces r(q, v, 0) (N, N m; modal: modal force):");
    for &i in idx.iter().take(n_show) {
        println!("  {:>12.4e}  {}", r0[i], sys.coordinate_name(i));
    }
}
