//! Andrews' squeezing mechanism through the integrator trait directly.
//!
//! Reference: Bari IVP test set (Mazzia, Magherini, Iavernaro, release 2.4,
//! problem "andrews", subroutine `andsoln`; PSIDE on a Cray C90 with
//! rtol = atol = 1e-14; [IVP test set] in docs/references.md). Units: rad.
//! The published positions are good to ~1e-9 rad (an independent
//! recomputation by long-double extrapolation agrees to 1.5e-9),
//! far below the tolerances used here.
//!
//! Tolerances: (1) at h = 7.5e-7 s the index-3 generalized-α error
//! (≈ 8.3e5 h² rad for ρ∞ = 0.9, measured on this problem) is ≈ 5e-7 rad, so the brief's 1e-6 rad
//! bound on all seven angles is a genuine check of the scheme and of the
//! Arnold–Brüls scaling at a small step. (2) Second order: the observed
//! order log2(e(2h)/e(h)) must lie in 2 ± 0.1.

use clonk_mbd::problems::Andrews;
use clonk_mbd::{GenAlpha, IntegratorOptions};

fn solve(h: f64) -> ([f64; 7], clonk_mbd::SolverStats) {
    let dae = Andrews;
    let opts = IntegratorOptions {
        rho_inf: 0.9,
        h,
        // Iterate Newton down to round-off: a systematic remainder δ of the
        // position correction leaves a velocity error γ′δ ∝ δ/h per step that
        // accumulates over the 4e4 steps of the tight run.
        newton_tol: 1e-16,
        refresh_contraction: 0.05,
        max_newton_iterations: 20,
        ..IntegratorOptions::default()
    };
    let mut int = GenAlpha::new(&dae, 0.0, &Andrews::Q0, &[0.0; 7], opts).expect("set-up");
    int.set_accelerations(&Andrews::VDOT0, &Andrews::LAMBDA0)
        .expect("sizes");
    let mut dae = dae;
    int.run(&mut dae, Andrews::T_END, |_| {})
        .expect("integration");
    let mut q = [0.0; 7];
    q.copy_from_slice(int.state().q);
    (q, int.stats())
}

fn max_err(q: &[f64; 7]) -> f64 {
    q.iter()
        .zip(Andrews::Q_REF.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn andrews_tight_step_matches_reference() {
    let (q, stats) = solve(7.5e-7);
    let e = max_err(&q);
    eprintln!("h = 7.5e-7: max |q - q_ref| = {e:.3e} rad, stats {stats:?}");
    assert!(e < 1e-6, "max angle error {e:e} rad");
}

#[test]
fn andrews_second_order() {
    let (q1, s1) = solve(2e-5);
    let (q2, s2) = solve(1e-5);
    let (e1, e2) = (max_err(&q1), max_err(&q2));
    let p = (e1 / e2).log2();
    eprintln!("e(2e-5) = {e1:.4e}, e(1e-5) = {e2:.4e}, order {p:.4}; stats {s1:?} {s2:?}");
    assert!((p - 2.0).abs() < 0.1, "observed order {p}");
    // Regression figure from an independent generalized-α implementation
    // (fixed step, Arnold–Brüls form, run against the same reference):
    // gen-α ρ∞ = 0.9, h = 1e-5 gives max err 8.30e-5 rad.
    assert!(e2 < 1.5e-4, "h = 1e-5 error {e2:e}");
    // Cost pin: Newton driven to round-off costs at most 6 iterations per
    // step on average here (measured 5.5 at h = 1e-5).
    assert!(s2.newton_iterations <= 6 * s2.steps, "{s2:?}");
}
