//! The clonk side of the Exudyn comparison (`benches/peers/exudyn_chain.py`):
//! a 100-link pendulum chain, 1 s at h = 1e-3 s, generalized-α ρ∞ = 0.9;
//! prints the wall time, solver statistics and the free end's position.
//! `cargo run --release -p clonk-mbd --example chain_peer [n [h [t_end]]]`
use clonk_mbd::problems::PendulumChain;
use clonk_mbd::rotation::V3;
use clonk_mbd::{GenAlpha, IntegratorOptions};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(100.0) as usize;
    let h = args.get(1).copied().unwrap_or(1e-3);
    let t_end = args.get(2).copied().unwrap_or(1.0);
    let chain = PendulumChain::with_links(n);
    let (mut sys, ids) = chain.build().expect("chain");
    let (q0, v0) = sys.initial_state();
    let opts = IntegratorOptions {
        h,
        rho_inf: 0.9,
        ..IntegratorOptions::default()
    };
    let start = std::time::Instant::now();
    let mut int = GenAlpha::new(&sys, 0.0, &q0, &v0, opts).expect("set-up");
    int.run(&mut sys, t_end, |_| {}).expect("run");
    let wall = start.elapsed().as_secs_f64();
    let q = int.state().q;
    let last = *ids.last().expect("links");
    let (qo, _) = sys.body_offsets(last);
    let r = sys.body_rotation(last, q);
    let tip = V3::new(q[qo], q[qo + 1], q[qo + 2]) + r * V3::new(0.5 * chain.link_length, 0.0, 0.0);
    let b10 = ids[9.min(n - 1)];
    let (qo10, _) = sys.body_offsets(b10);
    let p10 = V3::new(q[qo10], q[qo10 + 1], q[qo10 + 2])
        + sys.body_rotation(b10, q) * V3::new(0.5 * chain.link_length, 0.0, 0.0);
    println!(
        "{{\"code\": \"clonk\", \"n\": {n}, \"h\": {h}, \"t_end\": {t_end}, \"wall_s\": {wall:.6}, \
         \"tip\": [{:.12}, {:.12}, {:.12}], \"p10\": [{:.12}, {:.12}, {:.12}], \"steps\": {}, \"newton_iterations\": {}, \"factorizations\": {}}}",
        tip.x,
        tip.y,
        tip.z,
        p10.x,
        p10.y,
        p10.z,
        int.stats().steps,
        int.stats().newton_iterations,
        int.stats().factorizations
    );
}
