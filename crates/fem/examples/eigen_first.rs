//! Work and time of the eigen solver on a committed tube mesh, clamped by
//! RBE2 masters (the fixed-interface problem of a Craig–Bampton reduction):
//! `Want::First(n)` or `Want::Below(f)`, with the solver's counters.
//!
//! Run: `cargo run --release -p clonk-fem --example eigen_first [MESH] [N | FHz] [BLOCK] [amd | nd]`
//! (default: front_tube, 73 modes, block 3, nested dissection — the front
//! tube's 91-mode reduction needs the first 73 fixed-interface modes).
//! Prints wall and process CPU time of the solve, nnz(L) and the
//! multiply–adds of one factorisation.

#[path = "../tests/support/tube_modes.rs"]
mod tube_modes;

use std::sync::Arc;
use std::time::Instant;

use clonk_fem::eigen::{solve, EigenOptions, Ordering, Want};
use clonk_fem::ordering::DofPoints;
use clonk_fem::{mesh, Assembly, Reduction, ShellModel, ShellSection};
use tube_modes::{clamp_by_rbe2, mesh_path, STEEL, THICKNESS};

#[path = "common/cpu.rs"]
mod cpu;
use cpu::cpu_seconds;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("front_tube");
    let want = match args.get(2).map(String::as_str) {
        Some(a) if a.ends_with("Hz") => Want::below_hz(a.trim_end_matches("Hz").parse()?),
        Some(a) => Want::First(a.parse()?),
        None => Want::First(73),
    };
    let block: usize = args.get(3).map(|a| a.parse()).transpose()?.unwrap_or(3);
    let nd = match args.get(4).map(String::as_str) {
        None | Some("nd") => true,
        Some("amd") => false,
        Some(o) => return Err(format!("ordering {o:?}: expected amd or nd").into()),
    };
    let mut mesh = mesh::read(&mesh_path(name))?;
    let (c, _) = clamp_by_rbe2(&mut mesh)?;
    let model = ShellModel::new(mesh, ShellSection::new(STEEL, THICKNESS));
    let asm = Assembly::new(&model)?;
    let k = asm.stiffness(&model)?;
    let m = asm.mass(&model)?;
    let red = Reduction::new(&model.mesh.nodes, &c)?;
    let kr = red.reduce_matrix(&k)?;
    let mr = red.reduce_matrix(&m)?;
    let mut o = EigenOptions::new(want);
    o.block_size = block;
    if nd {
        o.ordering =
            Ordering::NestedDissection(Arc::new(DofPoints::of_reduction(&red, &model.mesh.nodes)));
    }
    let t = Instant::now();
    let cpu0 = cpu_seconds();
    let modes = solve(kr.as_ref(), mr.as_ref(), &o)?;
    let cpu = cpu_seconds() - cpu0;
    let s = &modes.stats;
    let f = modes.frequencies_hz();
    println!(
        "{name}: {} DOF, {:?}, block {block}, {}: {} modes, {:.1} .. {:.1} Hz, {:.2} s wall, {cpu:.2} s CPU",
        red.nreduced(),
        want,
        if nd { "nested dissection" } else { "AMD" },
        f.len(),
        f.first().copied().unwrap_or(0.0),
        f.last().copied().unwrap_or(0.0),
        t.elapsed().as_secs_f64()
    );
    println!(
        "  {} factorisations {:.2} s, solves {:.2} s, {} runs, {} block steps, {} operator columns, max residual {:.1e}",
        s.factorizations,
        s.factor_time.as_secs_f64(),
        s.solve_time.as_secs_f64(),
        s.runs,
        s.block_steps,
        s.operator_columns,
        modes.residuals.iter().cloned().fold(0.0, f64::max)
    );
    println!(
        "  nnz(L) {}, {:.3e} multiply-adds per factorisation, ordering + symbolic {:.2} s, {:.3} s per factorisation, {:.1} ms per operator column",
        s.factor_nnz,
        s.factor_flops,
        s.symbolic_time.as_secs_f64(),
        s.factor_time.as_secs_f64() / s.factorizations.max(1) as f64,
        1e3 * s.solve_time.as_secs_f64() / s.operator_columns.max(1) as f64
    );
    Ok(())
}
