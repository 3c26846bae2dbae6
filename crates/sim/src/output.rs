//! The files of a run and of a modal analysis (docs/hdf5-schema.md): the
//! run file (`run.h5`: model summary, sampled sensors, contact events,
//! solver statistics, and the run's status), and the modes file
//! (`modes.h5`, `modes.csv`: classified shell modes with their shapes).
//!
//! A run file always says how the run ended: root attribute `status` is
//! `complete`, `failed` or `interrupted`; a run that did not complete also
//! carries `status_reason` and `t_reached` (s), so that partial results are
//! never mistaken for a good run.

use std::fmt::Write as _;
use std::path::Path;

use clonk_fem::classify::{ClassifiedMode, ModeKind};
use clonk_fem::modal::ModalResult;
use clonk_h5::{Attr, FileKind, H5File, Result};
use clonk_model::Model;

use crate::component::ShellComponent;
use crate::run::RunOutput;
use crate::Simulation;

/// Frequencies below this are rigid-body modes of a free component (Hz):
/// the solver returns them at |f| ~ 1e-3 Hz, the first elastic mode of a
/// driveline tube lies above 100 Hz.
pub const RIGID_HZ: f64 = 1.0;

/// The kind name of mode `f` (Hz) in the modes files: `rigid` below
/// [`RIGID_HZ`], else the classification (`elastic` when unclassified).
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

fn class_of(res: &ModalResult, j: usize) -> Option<&ClassifiedMode> {
    res.classes.as_ref().and_then(|c| c.get(j))
}

/// `modes.csv`: mode, frequency, kind, n, m.
pub fn modes_csv(res: &ModalResult) -> String {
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

/// The modes file of a modal analysis of `sc` (component `comp`), with
/// `boundary` as written in the summary (`free`, `clamped at …`).
pub fn modes_file(
    comp: &clonk_model::model::Component,
    sc: &ShellComponent,
    res: &ModalResult,
    boundary: &str,
) -> Result<H5File> {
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
pub fn solver_path(sectors: Option<usize>, fallback: Option<&str>) -> String {
    match (sectors, fallback) {
        (Some(n), _) => format!(
            "rotationally periodic, {n} sectors: solved in {} harmonics (harmonic index = n)",
            n / 2 + 1
        ),
        (None, Some(why)) => format!("general sparse solve ({why})"),
        (None, None) => "general sparse solve (harmonic solver off)".to_string(),
    }
}

/// The run file of `out`, a run of `sim` (built from `model`, read from
/// `path`) started at `started` (UTC, [`clonk_h5::output::utc_timestamp`]).
pub fn run_file(
    model: &Model,
    path: &Path,
    sim: &Simulation,
    out: &RunOutput,
    started: &str,
) -> Result<H5File> {
    let mut f = H5File::of_kind(FileKind::Run);
    let s = |x: &str| Attr::Str(x.to_string());
    f.set_attr("", "status", s(out.status().as_str()))?;
    if let Some(fail) = &out.failure {
        f.set_attr("", "status_reason", s(&fail.reason))?;
        f.set_attr("", "t_reached", Attr::F64(fail.t))?;
    }
    f.set_attr("model", "name", s(&model.name))?;
    f.set_attr("model", "file", s(&path.display().to_string()))?;
    f.set_attr("model", "load_case", s(&sim.case))?;
    let sizes = clonk_mbd::Dae::sizes(&sim.system);
    let (nv, nc) = (sizes.n_v, sizes.n_c);
    f.set_attr("model", "n_parts", Attr::I64(model.parts.len() as i64))?;
    f.set_attr("model", "n_joints", Attr::I64(model.joints.len() as i64))?;
    f.set_attr("model", "n_constraints", Attr::I64(nc as i64))?;
    f.set_attr("model", "n_coordinates", Attr::I64(nv as i64))?;
    f.set_attr("model", "dof", Attr::I64(nv as i64 - nc as i64))?;
    let pn: Vec<&str> = model.parts.iter().map(|p| p.name.as_str()).collect();
    f.add_strings("model/part_names", &pn, "part names, in model order")?;
    let pm: Vec<f64> = model.parts.iter().map(|p| p.mass).collect();
    f.add_f64("model/part_mass", &pm, &[pm.len()], "kg", "part masses")?;
    let jn: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    f.add_strings("model/joint_names", &jn, "joint names")?;
    let jk: Vec<&str> = model.joints.iter().map(|j| j.kind.as_str()).collect();
    f.add_strings("model/joint_kind", &jk, "joint kinds")?;
    f.set_attr(
        "run",
        "integrator",
        s(&format!(
            "generalized-alpha rho_inf = {}",
            sim.integrator.rho_inf
        )),
    )?;
    f.set_attr("run", "started", s(started))?;
    let n = out.time.len();
    f.add_f64("run/time", &out.time, &[n], "s", "output instants")?;
    for (sc, v) in sim.sensors.iter().zip(&out.channels) {
        let p = format!("run/sensors/{}", sc.name);
        f.add_f64(
            &p,
            v,
            &[n],
            sc.unit,
            &format!("sensor {} ({})", sc.name, sc.quantity.as_str()),
        )?;
        f.set_attr(&p, "quantity", s(sc.quantity.as_str()))?;
        f.set_attr(&p, "where", s(&sc.target))?;
    }
    f.set_attr(
        "run/sensors",
        "order",
        Attr::Strs(sim.sensors.iter().map(|s| s.name.clone()).collect()),
    )?;
    let ne = out.events.len();
    let et: Vec<f64> = out.events.iter().map(|e| e.t).collect();
    f.add_f64("run/events/time", &et, &[ne], "s", "event instants")?;
    // An empty string dataset cannot be stored; a run without events
    // (no contact change, e.g. a release that never crosses the lash)
    // has the numeric datasets with e = 0 and no string datasets.
    let ek: Vec<&str> = out.events.iter().map(|e| e.kind).collect();
    let el: Vec<&str> = out.events.iter().map(|e| e.element.as_str()).collect();
    if ne > 0 {
        f.add_strings("run/events/kind", &ek, "event kinds")?;
        f.add_strings("run/events/element", &el, "model element of each event")?;
    }
    let ev: Vec<f64> = out.events.iter().map(|e| e.value).collect();
    f.add_f64(
        "run/events/value",
        &ev,
        &[ne],
        "mixed",
        "event magnitude (impact: approach speed)",
    )?;
    let eu: Vec<&str> = out.events.iter().map(|e| e.unit).collect();
    if ne > 0 {
        f.add_strings("run/events/value_unit", &eu, "unit of each event value")?;
    }
    let st = &out.stats;
    for (name, v, d) in [
        ("steps", st.steps, "accepted steps"),
        (
            "rejected_steps",
            st.rejected_error + st.rejected_newton,
            "rejected steps",
        ),
        (
            "newton_iterations",
            st.newton_iterations,
            "total Newton iterations",
        ),
        ("jacobians", st.jacobian_evaluations, "Jacobian evaluations"),
        ("factorisations", st.factorizations, "LU factorisations"),
    ] {
        f.add_i64(&format!("run/statistics/{name}"), &[v as i64], &[1], "1", d)?;
    }
    f.add_f64(
        "run/statistics/wall_time",
        &[out.wall_time],
        &[1],
        "s",
        "wall-clock time of the run",
    )?;
    f.add_f64(
        "run/statistics/max_constraint_residual",
        &[out.max_constraint_residual],
        &[1],
        "1",
        "largest position-constraint residual at the samples",
    )?;
    Ok(f)
}
