//! Seed 000 Fig. 10 (no impact, Case 1 Run 4) and Fig. 12 (impact, Case 2
//! Run 9): driveshaft and axle torque over 2 s, simulated with the rig
//! models; also the friction torque and ring-gear velocity of Figs. 11/13.
//! Fig. 12 gets a third panel, the pinion angular acceleration, where the
//! clunk impulse shows (the measured counterpart is Fig. 6c). Writes
//! `docs/figures/fig10_case1_run4.png`, `fig11_case1_run4.png`,
//! `fig12_case2_run9.png`, `fig13_case2_run9.png` (or into the directory
//! given as the first argument) and prints the impact times.
//!
//! Run: `cargo run --example rig_figures --release` (or
//! `--profile test`, a faster build and about 20 s of running).

use clonk_signal::recording::{Channel, Recording};
use std::path::{Path, PathBuf};

/// Channel names as the paper's panel titles.
fn label(name: &str) -> &str {
    match name {
        "driveshaft_torque" => "driveshaft torque T23",
        "axle_torque" => "axle torque (both axles)",
        "friction_torque" => "final-drive friction torque Tf",
        "ring_gear_velocity" => "ring-gear (axle) angular velocity",
        "pinion_acceleration" => "pinion angular acceleration",
        "mesh_force" => "mesh force F34",
        other => other,
    }
}

fn main() {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models"));
    let out_dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/figures"))
        });
    let out = Path::new(&out_dir);
    std::fs::create_dir_all(out).unwrap();
    for (case, run, figs) in [(1, 4, (10, 11)), (2, 9, (12, 13))] {
        let m = clonk_model::load(&root.join(format!("clunk_rig_case{case}.toml"))).unwrap();
        let mut b = clonk_sim::build(&m, &format!("run{run}")).unwrap();
        let init = b.initial_state().unwrap();
        let r = clonk_sim::run::run_transient(&mut b, &init, &mut |_| {}).unwrap();
        let rec = Recording {
            source: PathBuf::from(format!("case{case}_run{run}")),
            time: r.time.clone(),
            fs: b.output_rate,
            channels: b
                .sensors
                .iter()
                .zip(&r.channels)
                .map(|(s, v)| Channel {
                    name: label(&s.name).to_string(),
                    unit: s.unit.to_string(),
                    values: v.clone(),
                })
                .collect(),
        };
        let kind = match r.impacts() {
            0 => "no impact".to_string(),
            1 => "1 flank closure".to_string(),
            n => format!("{n} flank closures"),
        };
        let p = out.join(format!("fig{}_case{case}_run{run}.png", figs.0));
        let mut panels = vec![label("driveshaft_torque"), label("axle_torque")];
        if case == 2 {
            panels.push(label("pinion_acceleration"));
        }
        clonk_signal::plot::time_history_png(
            &p,
            &rec,
            &panels,
            &format!(
                "clonk, Case {case} Run {run} ({kind}): as seed 000 Fig. {} (simulated)",
                figs.0
            ),
        )
        .unwrap();
        let p2 = out.join(format!("fig{}_case{case}_run{run}.png", figs.1));
        clonk_signal::plot::time_history_png(
            &p2,
            &rec,
            &[label("friction_torque"), label("ring_gear_velocity")],
            &format!(
                "clonk, Case {case} Run {run}: as seed 000 Fig. {} (simulated)",
                figs.1
            ),
        )
        .unwrap();
        for e in r.events.iter().filter(|e| e.kind == "impact") {
            println!(
                "  impact at {:.4} s on the {} flank, approach speed {:.4} {}",
                e.t, e.flank, e.value, e.unit
            );
        }
        println!(
            "case {case} run {run}: {} impacts, {} steps, {:.2} s wall; wrote {} and {}",
            r.impacts(),
            r.stats.steps,
            r.wall_time,
            p.display(),
            p2.display()
        );
    }
}
