//! `clonk modes COMPONENT.toml`: natural modes of a flexible component,
//! classified on its cylinder (torsional, axial, bending n = 1, shell
//! n ≥ 2 with n and m), to `DIR/modes.csv` and `DIR/modes.h5`.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use clonk_fem::classify::{ClassifiedMode, ModeKind};
use clonk_fem::eigen::Want;
use clonk_fem::modal::{analyse_with, ModalOptions, ModalResult};
use clonk_model::component::shell_model;
use clonk_model::units::Dim;
use clonk_signal::h5::{Attr, FileKind, H5File};

use crate::io::{create_dir, write_atomic};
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

/// Frequencies below this are rigid-body modes of a free component (Hz):
/// the solver returns them at |f| ~ 1e-3 Hz, the first elastic mode of a
/// driveline tube lies above 100 Hz.
const RIGID_HZ: f64 = 1.0;

pub fn kind_name(f: f64, class: Option<&ClassifiedMode>) -> &'static str {
    if f.abs() < RIGID_HZ {
        return "rigid";
    }
    match class.map(|c| c.class.kind) {
        Some(ModeKind::Torsional) => "torsional",
        Some(ModeKind::Axial) => "axial",
        Some(ModeKind::Radial) => "radial",
        Some(ModeKind::Bending) => "bending",
        Some(ModeKind::Shell) => "shell",
        None => "elastic",
    }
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
    create_dir(a.out)?;
    let csv = modes_csv(&res);
    write_atomic(&a.out.join("modes.csv"), csv.as_bytes())?;
    let h5 = modes_h5(&comp, &sc, &res, &boundary)?;
    h5.write(&a.out.join("modes.h5"))?;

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

fn class_of(res: &ModalResult, j: usize) -> Option<&ClassifiedMode> {
    res.classes.as_ref().and_then(|c| c.get(j))
}

fn modes_csv(res: &ModalResult) -> String {
    let mut s = String::from("mode,freq_hz,kind,n,m\n");
    for (j, &f) in res.frequencies_hz.iter().enumerate() {
        let c = class_of(res, j);
        let kind = kind_name(f, c);
        let (n, m) = match (kind, c) {
            ("rigid" | "elastic", _) | (_, None) => (String::new(), String::new()),
            (_, Some(c)) => (c.class.n.to_string(), c.class.m.to_string()),
        };
        let _ = writeln!(s, "{},{:.6},{kind},{n},{m}", j + 1, f);
    }
    s
}

fn print_table(res: &ModalResult) {
    println!(" mode    freq [Hz]  kind        n   m  pair  purity");
    for (j, &f) in res.frequencies_hz.iter().enumerate() {
        let c = class_of(res, j);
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

fn modes_h5(
    comp: &clonk_model::model::Component,
    sc: &clonk_model::component::ShellComponent,
    res: &ModalResult,
    boundary: &str,
) -> anyhow::Result<H5File> {
    let mut h = H5File::of_kind(FileKind::Modes);
    let m = res.frequencies_hz.len();
    let nfull = res.ndof_full;
    let sec = &sc.model.section;
    h.set_attr("component", "name", Attr::Str(sc.name.clone()))?;
    h.set_attr(
        "component",
        "mesh",
        Attr::Str(sc.mesh_path.display().to_string()),
    )?;
    h.set_attr("component", "boundary", Attr::Str(boundary.to_string()))?;
    h.set_attr("component/material", "E", Attr::F64(sec.material.e))?;
    h.set_attr("component/material", "nu", Attr::F64(sec.material.nu))?;
    h.set_attr("component/material", "rho", Attr::F64(sec.material.rho))?;
    h.add_f64(
        "component/thickness",
        &[sec.thickness],
        &[1],
        "m",
        "shell wall thickness",
    )?;
    h.add_u32(
        "modes/n",
        &[nfull as u32],
        &[1],
        "1",
        "degrees of freedom of the component (rows of /modes/shapes)",
    )?;
    h.add_u32("modes/m", &[m as u32], &[1], "1", "number of modes")?;
    h.add_f64(
        "modes/frequency",
        &res.frequencies_hz,
        &[m],
        "Hz",
        "natural frequencies, ascending",
    )?;
    let kinds: Vec<&str> = (0..m)
        .map(|j| kind_name(res.frequencies_hz[j], class_of(res, j)))
        .collect();
    h.add_strings(
        "modes/kind",
        &kinds,
        "rigid, torsional, axial, radial, bending (n = 1), shell (n >= 2) or elastic (unclassified)",
    )?;
    let cn: Vec<u32> = (0..m)
        .map(|j| class_of(res, j).map_or(0, |c| c.class.n as u32))
        .collect();
    let cm: Vec<u32> = (0..m)
        .map(|j| class_of(res, j).map_or(0, |c| c.class.m as u32))
        .collect();
    let partner: Vec<i64> = (0..m)
        .map(|j| {
            class_of(res, j)
                .and_then(|c| c.partner)
                .map_or(-1, |p| p as i64 + 1)
        })
        .collect();
    h.add_u32(
        "modes/circumferential_n",
        &cn,
        &[m],
        "1",
        "circumferential wavenumber n of each mode",
    )?;
    h.add_u32(
        "modes/axial_m",
        &cm,
        &[m],
        "1",
        "number of axial half-waves m of each mode",
    )?;
    h.add_i64(
        "modes/partner",
        &partner,
        &[m],
        "-",
        "1-based mode number of the degenerate partner, -1 if none",
    )?;
    h.add_f64(
        "modes/damping_ratio",
        &vec![comp.damping; m],
        &[m],
        "1",
        "modal damping ratio (component file)",
    )?;
    h.add_f64(
        "modes/residual",
        &res.modes.residuals,
        &[m],
        "1",
        "relative residual of K phi = omega^2 M phi per mode",
    )?;
    let mut data = Vec::with_capacity(nfull * m);
    for i in 0..nfull {
        for j in 0..m {
            data.push(res.shapes[(i, j)]);
        }
    }
    h.add_f64(
        "modes/shapes",
        &data,
        &[nfull, m],
        "mixed",
        "mass-normalised mode shapes, column j is mode j; row units in dof_kind",
    )?;
    let nn = nfull / 6;
    let node_ids: Vec<u32> = (0..nn)
        .flat_map(|n| std::iter::repeat_n(sc.model.mesh.node_ids[n] as u32, 6))
        .collect();
    let kinds6 = ["ux", "uy", "uz", "rx", "ry", "rz"];
    let dof_kind: Vec<&str> = (0..nn * 6).map(|i| kinds6[i % 6]).collect();
    h.add_u32(
        "modes/dof_node",
        &node_ids,
        &[nn * 6],
        "-",
        "mesh node id of each row of shapes",
    )?;
    h.add_strings(
        "modes/dof_kind",
        &dof_kind,
        "ux, uy, uz (kg^-1/2 m) or rx, ry, rz (kg^-1/2 rad)",
    )?;
    Ok(h)
}

/// Which eigen path ran, for `clonk modes` and `clonk reduce`: the harmonic
/// split of a rotationally periodic system, or one sparse problem and why.
pub(crate) fn solver_path(sectors: Option<usize>, fallback: Option<&str>) -> String {
    match (sectors, fallback) {
        (Some(n), _) => format!(
            "rotationally periodic, {n} sectors: solved in {} harmonics (harmonic index = n)",
            n / 2 + 1
        ),
        (None, Some(why)) => format!("general sparse solve ({why})"),
        (None, None) => "general sparse solve (harmonic solver off)".to_string(),
    }
}
