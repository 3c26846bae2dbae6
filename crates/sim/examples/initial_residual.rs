//! Where an initial state is not steady: the accelerations it implies.
//!
//! `cargo run --release -p clonk-sim --example initial_residual -- MODEL CASE [N]`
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
    let b = clonk_sim::build(&m, &args[2]).unwrap_or_else(|e| panic!("{e}"));
    let init = b.initial_state().unwrap_or_else(|e| panic!("{e}"));
    let sys = &b.system;
    let s = sys.sizes();
    let (nv, nc) = (s.n_v, s.n_c);
    let zc = vec![0.0; nc];
    let mut r0 = vec![0.0; nv];
    let x0 = DaePoint {
        t: 0.0,
        q: &init.q,
        v: &init.v,
        vdot: &vec![0.0; nv],
        lambda: &zc,
    };
    sys.residual_into(&x0, &mut r0);
    let mm = clonk_mbd::assembly::mass_matrix(sys, 0.0, &init.q);
    let bd = clonk_mbd::fdcheck::stamped_constraint_jacobian(sys, 0.0, &init.q).unwrap();
    let n = nv + nc;
    let kkt = faer::Mat::from_fn(n, n, |i, j| match (i < nv, j < nv) {
        (true, true) => mm[(i, j)],
        (true, false) => bd[(j - nv) * nv + i],
        (false, true) => bd[(i - nv) * nv + j],
        _ => 0.0,
    });
    let rhs: Vec<f64> = (0..n).map(|i| if i < nv { -r0[i] } else { 0.0 }).collect();
    let x = clonk_mbd::assembly::pinv_solve(&kkt, &rhs, 1e-12).unwrap();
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
