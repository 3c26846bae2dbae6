//! Torsional, bending and lowest breathing (n ≥ 2 shell) frequencies of the
//! three driveshaft tubes of seed 001 next to the paper's values.
//!
//! Model as in Gnanakumarr et al. 2005 (seed 001), sec. 3.1: shells of
//! 1.65 mm steel, clamped–clamped by RBE2 ties of each end ring to a master
//! node at the ring centre, the masters clamped; the committed standard
//! MITC9 meshes (40 around). Geometry from the paper's Table 1 (R from Ixx,
//! L from the mass, for t = 1.65 mm steel). Paper (sec. 4): torsional 2671 / 3644 / 2724 Hz; breathing
//! modes seen in the spectra 2304, 2354, 2667 Hz (front), 2082, 2994 Hz
//! (middle), 2347, 3311 Hz (rear). Nothing is tuned to match.
//!
//! Run: `cargo run --release -p clonk-fem --example tube_modes [FMAX]`

#[path = "../tests/support/tube_modes.rs"]
mod tube_modes;

use clonk_fem::classify::ModeKind;
use tube_modes::clamped_modes;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let fmax: f64 = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 5_000.0,
    };
    let tubes: [(&str, f64, &[f64]); 3] = [
        ("front_tube", 2671.0, &[2304.0, 2354.0, 2667.0]),
        ("middle_tube", 3644.0, &[2082.0, 2994.0]),
        ("rear_tube", 2724.0, &[2347.0, 3311.0]),
    ];
    for (name, torsion_paper, breathing_paper) in tubes {
        let s = clamped_modes(name, fmax)?;
        println!(
            "\n{name}: {} DOF, {} modes below {fmax} Hz, {:.1} s (eigen {:.1} s)",
            s.dof,
            s.modes.len(),
            s.total_s,
            s.eigen_s
        );
        let first = |k: ModeKind| s.modes.iter().find(|c| c.class.kind == k);
        match first(ModeKind::Torsional) {
            Some(t) => println!(
                "  torsional  {:8.1} Hz (m = {})   paper {torsion_paper:.0} Hz ({:+.1} %)",
                t.frequency,
                t.class.m,
                100.0 * (t.frequency / torsion_paper - 1.0)
            ),
            None => println!("  torsional: none below {fmax} Hz   paper {torsion_paper:.0} Hz"),
        }
        match first(ModeKind::Bending) {
            Some(b) => println!(
                "  bending    {:8.1} Hz (n = 1, m = {}, pair: {})",
                b.frequency,
                b.class.m,
                b.partner.is_some()
            ),
            None => println!("  bending: none below {fmax} Hz"),
        }
        let paper: Vec<String> = breathing_paper.iter().map(|f| format!("{f:.0}")).collect();
        println!("  breathing (paper: {} Hz):", paper.join(", "));
        let mut shown = 0;
        for c in s.modes.iter().filter(|c| c.class.kind == ModeKind::Shell) {
            if c.partner.is_some_and(|p| p < c.index) {
                continue; // second member of a pair
            }
            let nearest = breathing_paper
                .iter()
                .min_by(|a, b| {
                    (*a - c.frequency)
                        .abs()
                        .total_cmp(&(*b - c.frequency).abs())
                })
                .copied()
                .unwrap_or(f64::NAN);
            println!(
                "    {:8.1} Hz  n = {} m = {}{}   nearest paper {nearest:.0} Hz ({:+.1} %)",
                c.frequency,
                c.class.n,
                c.class.m,
                if c.partner.is_some() { " (pair)" } else { "" },
                100.0 * (c.frequency / nearest - 1.0)
            );
            shown += 1;
            if shown == 6 {
                break;
            }
        }
    }
    Ok(())
}
