//! Convergence study of Andrews' mechanism: error at t = 0.03 s against the
//! published reference for a sequence of fixed steps.
//! `cargo run --release -p clonk-mbd --example andrews_study [newton_tol [refresh_contraction]]`
use clonk_mbd::problems::Andrews;
use clonk_mbd::{GenAlpha, IntegratorOptions};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let tol = args.first().copied().unwrap_or(1e-16);
    let refresh = args.get(1).copied().unwrap_or(0.05);
    for h in [1e-5, 5e-6, 2.5e-6, 1.25e-6] {
        let opts = IntegratorOptions {
            rho_inf: 0.9,
            h,
            newton_tol: tol,
            refresh_contraction: refresh,
            max_newton_iterations: 20,
            ..IntegratorOptions::default()
        };
        let mut dae = Andrews;
        let mut int = GenAlpha::new(&dae, 0.0, &Andrews::Q0, &[0.0; 7], opts).expect("set-up");
        int.set_accelerations(&Andrews::VDOT0, &Andrews::LAMBDA0)
            .expect("sizes");
        int.run(&mut dae, Andrews::T_END, |_| {}).expect("run");
        let e = int
            .state()
            .q
            .iter()
            .zip(Andrews::Q_REF.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!(
            "h = {h:.3e}  max err = {e:.4e}  e/h^2 = {:.4e}  {:?}",
            e / (h * h),
            int.stats()
        );
    }
}
