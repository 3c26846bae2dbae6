//! `clonk modes COMPONENT.toml`: natural modes of a flexible component,
//! classified on its cylinder (torsional, axial, bending n = 1, shell
//! n ≥ 2 with n and m), to `DIR/modes.csv` and `DIR/modes.h5`.

use std::path::Path;
use std::time::Instant;

use clonk_fem::eigen::Want;
use clonk_fem::modal::{analyse_with, ModalOptions, ModalResult};
use clonk_h5::{prepare_output_dir, write_atomic};
use clonk_model::units::Dim;
use clonk_sim::component::shell_model;
use clonk_sim::output::{kind_name, modes_csv, modes_file, solver_path};

use crate::units::quantity;
use crate::Outcome;

pub struct ModesArgs<'a> {
    pub component: &'a Path,
    pub fmax: Option<&'a str>,
    pub count: Option<usize>,
    pub out: &'a Path,
    /// Use the harmonic solver when the system is rotationally periodic.
    pub cyclic: bool,
}

pub fn run(a: &ModesArgs<'_>) -> anyhow::Result<Outcome> {
    let comp = match clonk_model::load_component(a.component) {
        Ok(c) => c,
        Err(e) => {
            for d in e.diagnostics() {
                eprintln!("error: {d}");
            }
            return Ok(Outcome::BadInput);
        }
    };
    // The output place is checked before the solve.
    if let Err(e) = prepare_output_dir(a.out) {
        eprintln!("error: {e}");
        return Ok(Outcome::BadInput);
    }
    let want = match (a.fmax, a.count) {
        (Some(_), Some(_)) => {
            eprintln!("error: give --fmax or --count, not both");
            return Ok(Outcome::BadInput);
        }
        (Some(f), None) => match quantity(f, Dim::FREQUENCY, "--fmax") {
            Ok(v) => Want::below_hz(v),
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(Outcome::BadInput);
            }
        },
        (None, Some(n)) => Want::First(n),
        (None, None) => match (comp.modes.fmax, comp.modes.count) {
            (Some(f), _) => Want::below_hz(f),
            (None, Some(n)) => Want::First(n),
            (None, None) => {
                eprintln!(
                    "error: {}: component `{}` keeps no modes; give `modes = {{ fmax = ... }}` or --fmax/--count",
                    a.component.display(),
                    comp.name
                );
                return Ok(Outcome::BadInput);
            }
        },
    };
    let t_load = Instant::now();
    let sc = match shell_model(&comp) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
    };
    let load_s = t_load.elapsed().as_secs_f64();
    let boundary = if sc.clamp.is_empty() {
        "free".to_string()
    } else {
        format!("clamped at {}", sc.clamp.join(", "))
    };
    eprintln!(
        "component `{}`: {} nodes, {} elements, {} DOF, {boundary}; solving for {} …",
        sc.name,
        sc.model.mesh.nodes.len(),
        sc.model.mesh.elements.len(),
        sc.model.ndof(),
        match want {
            Want::Below(l) => format!("all modes below {:.0} Hz", l.sqrt() / std::f64::consts::TAU),
            Want::First(n) => format!("the first {n} modes"),
        }
    );
    let opts = ModalOptions {
        cyclic: a.cyclic,
        ..ModalOptions::default()
    };
    let res = match analyse_with(&sc.model, &sc.masters, &sc.clamp, want, &opts) {
        Ok(r) => r,
        Err(e) => {
            eprintln!(
                "error: {}: modal analysis failed: {e}",
                a.component.display()
            );
            return Ok(Outcome::Failed);
        }
    };
    let csv = modes_csv(&res);
    write_atomic(&a.out.join("modes.csv"), csv.as_bytes())?;
    modes_file(&comp, &sc, &res, &boundary)?.write(&a.out.join("modes.h5"))?;

    print_table(&res);
    println!(
        "{}",
        solver_path(res.cyclic_sectors, res.cyclic_fallback.as_deref())
    );
    let t = &res.timings;
    println!(
        "{} modes, {} → {} DOF after RBE2 ties and clamps; time {:.2} s (mesh {:.2}, assembly {:.2}, reduction {:.2}, eigen {:.2} with {} factorisations, classification {:.2})",
        res.frequencies_hz.len(),
        res.ndof_full,
        res.ndof_reduced,
        load_s + t.total(),
        load_s,
        t.assembly,
        t.reduction,
        t.eigen,
        res.modes.stats.factorizations,
        t.classify
    );
    println!(
        "wrote {} and {}",
        a.out.join("modes.csv").display(),
        a.out.join("modes.h5").display()
    );
    Ok(Outcome::Ok)
}

fn print_table(res: &ModalResult) {
    println!(" mode    freq [Hz]  kind        n   m  pair  purity");
    for (j, &f) in res.frequencies_hz.iter().enumerate() {
        let c = res.classes.as_ref().and_then(|c| c.get(j));
        let kind = kind_name(f, c);
        match c {
            Some(c) if kind != "rigid" => println!(
                "{:5} {:12.2}  {:<10} {:2} {:3}  {:>4}  {:.2}",
                j + 1,
                f,
                kind,
                c.class.n,
                c.class.m,
                c.partner.map(|p| (p + 1).to_string()).unwrap_or_default(),
                c.class.purity
            ),
            _ => println!("{:5} {:12.2}  {:<10}", j + 1, f, kind),
        }
    }
}
