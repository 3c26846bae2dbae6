//! `clonk reduce COMPONENT.toml --out meshes/NAME.se.h5`: Craig–Bampton
//! superelement of a flexible component (clonk_cms), written as a
//! superelement HDF5 file (docs/hdf5-schema.md). `clonk check` of a model
//! compares it with the part it becomes (seed 001 Table 1 in the driveline).

use std::path::Path;
use std::time::Instant;

use clonk_cms::ModeSelection;
use clonk_model::units::Dim;
use clonk_sim::component::{reduce_component, ReduceError};

use crate::units::quantity;
use crate::Outcome;

pub struct ReduceArgs<'a> {
    pub component: &'a Path,
    pub out: &'a Path,
    pub count: Option<usize>,
    pub fmax: Option<&'a str>,
    /// Use the harmonic solver when the interior is rotationally periodic.
    pub cyclic: bool,
}

pub fn run(a: &ReduceArgs<'_>) -> anyhow::Result<Outcome> {
    let t0 = Instant::now();
    let comp = match clonk_model::load_component(a.component) {
        Ok(c) => c,
        Err(e) => {
            for d in e.diagnostics() {
                eprintln!("error: {d}");
            }
            return Ok(Outcome::BadInput);
        }
    };
    // The output place is checked before minutes of computing.
    if let Err(e) = clonk_h5::prepare_output_file(a.out) {
        eprintln!("error: {e}");
        return Ok(Outcome::BadInput);
    }
    let fmax = match a.fmax.map(|f| quantity(f, Dim::FREQUENCY, "--fmax")) {
        None => None,
        Some(Ok(v)) => Some(v),
        Some(Err(e)) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
    };
    let selection = match (a.count, fmax) {
        (Some(_), Some(_)) => {
            eprintln!("error: give --count or --fmax, not both");
            return Ok(Outcome::BadInput);
        }
        (Some(n), None) => Some(ModeSelection::Count(n)),
        (None, Some(f)) => Some(ModeSelection::MaxFrequency(f)),
        (None, None) => None,
    };
    let r = match reduce_component(&comp, selection, a.cyclic) {
        Ok(r) => r,
        Err(e @ (ReduceError::Component(_) | ReduceError::NoModes { .. })) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::Failed);
        }
    };
    let (sc, se, stats) = (&r.shell, &r.superelement, &r.stats);
    for (n, i, d) in &sc.outputs {
        let x = sc.model.mesh.nodes[*i];
        println!(
            "output {n}: node {} at ({:.2}, {:.2}, {:.2}) mm, {:.2} mm from the requested point",
            sc.model.mesh.node_ids.get(*i).copied().unwrap_or(*i as u64),
            1e3 * x[0],
            1e3 * x[1],
            1e3 * x[2],
            1e3 * d
        );
    }
    if let Err(e) = clonk_cms::io::write(se, a.out) {
        eprintln!("error: {e}");
        return Ok(Outcome::Failed);
    }
    let inv = &se.invariants;
    let c = inv.centre_of_mass();
    let j = inv.inertia_about_centre();
    println!(
        "{}: {} ({} nodes, {} DOFs)",
        se.name,
        sc.mesh_path.display(),
        se.source.nodes,
        se.source.dofs
    );
    println!(
        "  modes kept       {} elastic ({}: {} fixed-interface up to {:.1} Hz + {} residual inertia vectors + {} boundary - 6 rigid)",
        se.modes(),
        se.selection.rule.describe(),
        se.selection.fixed_interface_modes,
        se.selection.fixed_interface_hz.last().copied().unwrap_or(0.0),
        se.selection.residual_vectors,
        se.selection.boundary_dofs
    );
    let f = se.frequencies_hz();
    println!(
        "  frequencies      first {:.1} Hz, highest {:.1} Hz",
        f.first().copied().unwrap_or(0.0),
        se.selection.highest_hz
    );
    println!("  mass             {:.6} kg", inv.mass);
    println!(
        "  centre of mass   [{:.6}, {:.6}, {:.6}] m",
        c[0], c[1], c[2]
    );
    println!(
        "  inertia (cm)     Ixx {:.4e}  Iyy {:.4e}  Izz {:.4e}  Ixy {:.1e}  Iyz {:.1e}  Izx {:.1e} kg m^2",
        j[0][0], j[1][1], j[2][2], j[0][1], j[1][2], j[2][0]
    );
    println!(
        "  checks           max|M-I| {:.1e}, max|K-diag| {:.1e} (rel), rigid residual {:.1e}",
        stats.orthonormality_mass, stats.orthonormality_stiffness, stats.rigid_residual
    );
    println!(
        "  time             {:.2} s (assembly {:.2}, partition and symmetry {:.2}, constraint modes {:.2}, eigen {:.2}, projection {:.2}, invariants {:.2}); total with I/O {:.2} s",
        stats.total.as_secs_f64(),
        stats.assembly.as_secs_f64(),
        stats.partition.as_secs_f64(),
        stats.constraint_modes.as_secs_f64(),
        stats.eigen.as_secs_f64(),
        stats.projection.as_secs_f64(),
        stats.invariants.as_secs_f64(),
        t0.elapsed().as_secs_f64()
    );
    let es = &stats.eigen_stats;
    println!(
        "  interior         {}",
        clonk_sim::output::solver_path(stats.cyclic_sectors, stats.cyclic_fallback.as_deref())
    );
    println!(
        "  eigen work       {} factorisations (nnz(L) {}, {:.2e} multiply-adds each) {:.2} s, {} Lanczos runs, {} block steps, {} operator columns (solves {:.2} s)",
        es.factorizations,
        es.factor_nnz,
        es.factor_flops,
        es.factor_time.as_secs_f64(),
        es.runs,
        es.block_steps,
        es.operator_columns,
        es.solve_time.as_secs_f64()
    );
    println!("  wrote            {}", a.out.display());
    Ok(Outcome::Ok)
}
