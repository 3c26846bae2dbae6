//! Mesh convergence of the front tube (seed 001; R = 38.62 mm, L = 589 mm,
//! t = 1.65 mm, clamped–clamped by RBE2 masters) for all modes below
//! `FMAX` Hz (default 12 000): the committed coarse (64 around × 6 mm),
//! standard (96 × 4 mm) and fine (128 × 3 mm) meshes, modes matched by
//! (kind, n, m) and rank, the standard mesh compared with the fine mesh and
//! with the Richardson extrapolation (order 2, standard and fine, size
//! ratio 4/3), plus the observed order from all three.
//!
//! Run: `cargo run --release -p clonk-fem --example convergence [FMAX]`

#[path = "../tests/support/tube_modes.rs"]
mod tube_modes;

use tube_modes::{clamped_modes, kind_name, match_three, observed_order, richardson};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let fmax: f64 = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 12_000.0,
    };
    let mut sols = Vec::new();
    for name in ["front_tube_coarse", "front_tube", "front_tube_fine"] {
        let s = clamped_modes(name, fmax)?;
        println!(
            "{name}: {} DOF, {} modes below {fmax} Hz (Sturm {}), total {:.1} s, eigen {:.1} s",
            s.dof,
            s.modes.len(),
            s.sturm,
            s.total_s,
            s.eigen_s
        );
        sols.push(s);
    }
    let (matched, missing) = match_three(&sols[0].modes, &sols[1].modes, &sols[2].modes);
    println!(
        "{:>10} {:>3} {:>3} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9} {:>5}",
        "kind", "n", "m", "coarse", "standard", "fine", "richardson", "std-fine%", "std-rich%", "p"
    );
    let (mut worst_f, mut worst_r) = (0.0f64, 0.0f64);
    for x in &matched {
        let rich = richardson(x.standard, x.fine, 4.0 / 3.0, 2.0);
        let ef = 100.0 * (x.standard / x.fine - 1.0);
        let er = 100.0 * (x.standard / rich - 1.0);
        worst_f = worst_f.max(ef.abs());
        worst_r = worst_r.max(er.abs());
        let p = observed_order(x.coarse, x.standard, x.fine, 1.5, 4.0 / 3.0)
            .map(|p| format!("{p:5.2}"))
            .unwrap_or_else(|| "  -  ".into());
        println!(
            "{:>10} {:>3} {:>3} {:10.2} {:10.2} {:10.2} {:10.2} {:+9.3} {:+9.3} {p}",
            kind_name(x.key.0),
            x.key.1,
            x.key.2,
            x.coarse,
            x.standard,
            x.fine,
            rich,
            ef,
            er
        );
    }
    println!(
        "matched {} of {} standard modes; max |standard - fine| {worst_f:.3} %, max |standard - Richardson| {worst_r:.3} %",
        matched.len(),
        sols[1].modes.len()
    );
    for (key, f) in &missing {
        println!(
            "unmatched: {} n={} m={} at {f:.2} Hz",
            kind_name(key.0),
            key.1,
            key.2
        );
    }
    Ok(())
}
