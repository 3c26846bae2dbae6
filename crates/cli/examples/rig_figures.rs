//! Seed 000 Fig. 10 (no impact, Case 1 Run 4) and Fig. 12 (impact, Case 2
//! Run 9): driveshaft and axle torque over 2 s, simulated with the rig
//! models; also the friction torque and ring-gear velocity of Figs. 11/13.
//! Writes `out/fig10_case1_run4.png`, `out/fig11_case1_run4.png`,
//! `out/fig12_case2_run9.png`, `out/fig13_case2_run9.png`.
//!
//! Run: `cargo run -p clonk-cli --example rig_figures --release`.

use clonk_signal::recording::{Channel, Recording};
use std::path::{Path, PathBuf};

fn main() {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models"));
    let out = Path::new("out");
    std::fs::create_dir_all(out).unwrap();
    for (case, run, figs) in [(1, 4, (10, 11)), (2, 9, (12, 13))] {
        let m = clonk_model::load(&root.join(format!("clunk_rig_case{case}.toml"))).unwrap();
        let mut b = clonk_model::build(&m, &format!("run{run}")).unwrap();
        let init = b.initial_state().unwrap();
        let r = clonk_model::run::run_transient(&mut b, &init, &mut |_| {}).unwrap();
        let rec = Recording {
            source: PathBuf::from(format!("case{case}_run{run}")),
            time: r.time.clone(),
            fs: b.output_rate,
            channels: b
                .sensors
                .iter()
                .zip(&r.channels)
                .map(|(s, v)| Channel {
                    name: s.name.clone(),
                    unit: s.unit.to_string(),
                    values: v.clone(),
                })
                .collect(),
        };
        let kind = if r.impacts() > 0 {
            "impact"
        } else {
            "no impact"
        };
        let p = out.join(format!("fig{}_case{case}_run{run}.png", figs.0));
        clonk_signal::plot::time_history_png(
            &p,
            &rec,
            &["driveshaft_torque", "axle_torque"],
            &format!(
                "Case {case}, Run {run} ({kind}): driveshaft and axle torque (seed 000 Fig. {})",
                figs.0
            ),
        )
        .unwrap();
        let p2 = out.join(format!("fig{}_case{case}_run{run}.png", figs.1));
        clonk_signal::plot::time_history_png(
            &p2,
            &rec,
            &["friction_torque", "ring_gear_velocity"],
            &format!("Case {case}, Run {run}: final-drive friction torque and ring-gear velocity (seed 000 Fig. {})", figs.1),
        )
        .unwrap();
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
