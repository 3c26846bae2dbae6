//! The superelement file: HDF5 through `clonk_h5`, schema in
//! `docs/hdf5-schema.md` ("Superelement file"), versioned by the root
//! `clonk_schema` and by the `/superelement` attribute
//! `superelement_schema` ([`SUPERELEMENT_SCHEMA`]).
//!
//! The file is a pure function of the [`Superelement`]: groups and
//! attributes are written in sorted order, there is no time stamp, so the
//! same reduction gives the same bytes.

use std::path::Path;

use clonk_h5::{Attr, FileKind, H5File};

use crate::error::CmsError;
use crate::{Invariants, ModeSelection, NodeShapes, SelectionRecord, Source, Superelement};

/// Version of the superelement part of the schema.
pub const SUPERELEMENT_SCHEMA: i64 = 1;

const G: &str = "superelement";

fn tree(path: &Path) -> impl Fn(clonk_h5::H5Error) -> CmsError + '_ {
    move |e| {
        // The HDF5 layer's messages already start with the file name.
        let text = e.to_string();
        let prefix = format!("{}: ", path.display());
        let reason = text.strip_prefix(&prefix).unwrap_or(&text).to_string();
        CmsError::File {
            file: path.to_path_buf(),
            reason,
        }
    }
}

/// The HDF5 tree of a superelement.
///
/// One statement per attribute or dataset, in the order of the schema:
/// long because the schema is, not because it mixes steps; kept in one
/// piece so that it reads line by line against docs/hdf5-schema.md.
pub fn to_h5(se: &Superelement) -> Result<H5File, clonk_h5::H5Error> {
    let mut f = H5File::of_kind(FileKind::Superelement);
    let nq = se.modes();
    let s = &se.selection;
    f.set_attr(G, "name", Attr::Str(se.name.clone()))?;
    f.set_attr(G, "method", Attr::Str("craig_bampton".into()))?;
    f.set_attr(G, "basis", Attr::Str("orthonormal_elastic".into()))?;
    f.set_attr(G, "superelement_schema", Attr::I64(SUPERELEMENT_SCHEMA))?;
    f.set_attr(G, "source_mesh", Attr::Str(se.source.mesh.clone()))?;
    f.set_attr(
        G,
        "source_modes",
        Attr::Str(format!(
            "clonk_fem::eigen fixed-interface, {}",
            s.rule.describe()
        )),
    )?;
    let (rule, value) = match s.rule {
        ModeSelection::Count(n) => ("count", n as f64),
        ModeSelection::MaxFrequency(fm) => ("fmax", fm),
    };
    f.set_attr(G, "selection", Attr::Str(rule.into()))?;
    f.set_attr(G, "selection_value", Attr::F64(value))?;
    f.set_attr(
        G,
        "fixed_interface_modes",
        Attr::I64(s.fixed_interface_modes as i64),
    )?;
    f.set_attr(G, "residual_vectors", Attr::I64(s.residual_vectors as i64))?;
    f.set_attr(G, "boundary_dofs", Attr::I64(s.boundary_dofs as i64))?;
    f.set_attr(G, "rigid_modes", Attr::I64(s.rigid_modes as i64))?;
    f.set_attr(G, "source_nodes", Attr::I64(se.source.nodes as i64))?;
    f.set_attr(G, "source_dofs", Attr::I64(se.source.dofs as i64))?;
    if !se.source.hash.is_empty() {
        f.set_attr(G, "source_hash", Attr::Str(se.source.hash.clone()))?;
    }

    let inv = &se.invariants;
    let eye: Vec<f64> = inv.i6.clone();
    f.add_f64(
        &format!("{G}/M"),
        &eye,
        &[nq, nq],
        "1",
        "modal mass of the elastic coordinates (mass-normalised: the identity), invariant I6",
    )?;
    let mut k = vec![0.0; nq * nq];
    for j in 0..nq {
        k[j * nq + j] = se.omega2[j];
    }
    f.add_f64(
        &format!("{G}/K"),
        &k,
        &[nq, nq],
        "1/s^2",
        "modal stiffness of the elastic coordinates, diag(omega^2)",
    )?;
    let names: Vec<String> = (1..=nq).map(|j| format!("mode_{j}")).collect();
    f.add_strings(
        &format!("{G}/dof_names"),
        &names,
        "elastic modal coordinates, in order",
    )?;
    let units = vec!["kg^0.5 m".to_string(); nq];
    f.add_strings(
        &format!("{G}/dof_units"),
        &units,
        "unit of each modal coordinate (mass-normalised modes)",
    )?;
    f.add_f64(
        &format!("{G}/omega2"),
        &se.omega2,
        &[nq],
        "1/s^2",
        "modal stiffness omega^2 per unit modal mass",
    )?;
    let hz = se.frequencies_hz();
    f.add_f64(
        &format!("{G}/mode_frequency"),
        &hz,
        &[nq],
        "Hz",
        "natural frequencies of the elastic modes, free-free",
    )?;
    f.add_f64(
        &format!("{G}/damping_ratio"),
        &se.damping,
        &[nq],
        "1",
        "modal damping ratio of each mode",
    )?;
    f.add_f64(
        &format!("{G}/fixed_interface_frequency"),
        &s.fixed_interface_hz,
        &[s.fixed_interface_hz.len()],
        "Hz",
        "fixed-interface normal mode frequencies of the Craig-Bampton basis",
    )?;
    f.add_f64(
        &format!("{G}/highest_frequency"),
        &[s.highest_hz],
        &[1],
        "Hz",
        "highest retained elastic frequency",
    )?;

    let src = &se.source;
    f.add_f64(
        &format!("{G}/material/E"),
        &[src.e],
        &[1],
        "Pa",
        "Young's modulus",
    )?;
    f.add_f64(
        &format!("{G}/material/nu"),
        &[src.nu],
        &[1],
        "1",
        "Poisson's ratio",
    )?;
    f.add_f64(
        &format!("{G}/material/rho"),
        &[src.rho],
        &[1],
        "kg/m^3",
        "density",
    )?;
    f.add_f64(
        &format!("{G}/material/thickness"),
        &[src.thickness],
        &[1],
        "m",
        "shell wall thickness",
    )?;

    let ig = format!("{G}/invariants");
    f.add_f64(
        &format!("{ig}/mass"),
        &[inv.mass],
        &[1],
        "kg",
        "I1, total mass",
    )?;
    f.add_f64(
        &format!("{ig}/first_moment"),
        &inv.first_moment,
        &[3],
        "kg m",
        "I2, integral of rho x dV in the body frame",
    )?;
    let j: Vec<f64> = inv.inertia.iter().flatten().copied().collect();
    f.add_f64(
        &format!("{ig}/inertia"),
        &j,
        &[3, 3],
        "kg m^2",
        "I7, inertia tensor about the body-frame origin",
    )?;
    f.add_f64(
        &format!("{ig}/S_t"),
        &inv.i3,
        &[3, nq],
        "kg^0.5",
        "I3, integral of rho phi_j dV (zero for mean-axis modes)",
    )?;
    f.add_f64(
        &format!("{ig}/S_r"),
        &inv.i4,
        &[3, nq],
        "kg^0.5 m",
        "I4, integral of rho x cross phi_j dV (zero for mean-axis modes)",
    )?;
    f.add_f64(
        &format!("{ig}/I5"),
        &inv.i5,
        &[3 * nq, nq],
        "1",
        "I5, row 3j+a column k: e_a . integral of rho phi_j cross phi_k dV",
    )?;
    f.add_f64(
        &format!("{ig}/I6"),
        &inv.i6,
        &[nq, nq],
        "1",
        "I6, modal mass integral of rho phi_j . phi_k dV",
    )?;
    f.add_f64(
        &format!("{ig}/I8"),
        &inv.i8,
        &[3 * nq, 3],
        "kg^0.5 m",
        "I8, rows 3j..3j+3: integral of rho skew(x) skew(phi_j) dV",
    )?;
    if !inv.i9.is_empty() {
        f.add_f64(
            &format!("{ig}/I9"),
            &inv.i9,
            &[3 * nq, 3 * nq],
            "1",
            "I9, block (j,k): integral of rho skew(phi_j)^T skew(phi_k) dV",
        )?;
    }

    for (group, list) in [("interfaces", &se.interfaces), ("outputs", &se.outputs)] {
        if list.is_empty() {
            continue;
        }
        let gp = format!("{G}/{group}");
        f.group_mut(&gp)?;
        let order: Vec<String> = list.iter().map(|n| n.name.clone()).collect();
        f.set_attr(&gp, "order", Attr::Strs(order))?;
        for n in list.iter() {
            let p = format!("{gp}/{}", n.name);
            f.add_f64(
                &format!("{p}/position"),
                &n.position,
                &[3],
                "m",
                "undeformed node position in the body frame",
            )?;
            f.add_u32(
                &format!("{p}/node"),
                &[n.node_id as u32],
                &[1],
                "-",
                "mesh node id",
            )?;
            f.add_f64(&format!("{p}/shapes"), &n.shapes, &[6, nq], "mixed", "node motion per modal coordinate, rows ux uy uz (kg^-0.5) rx ry rz (kg^-0.5 m^-1 rad)")?;
        }
    }
    Ok(f)
}

/// Writes the superelement file atomically (temporary name, rename).
pub fn write(se: &Superelement, path: &Path) -> Result<(), CmsError> {
    let f = to_h5(se).map_err(tree(path))?;
    f.write(path).map_err(tree(path))
}

/// The bytes of the superelement file.
pub fn to_bytes(se: &Superelement) -> Result<Vec<u8>, CmsError> {
    let p = Path::new("<memory>");
    to_h5(se).and_then(|f| f.to_bytes()).map_err(tree(p))
}

/// Reads a superelement file, checking the schema, every shape and that
/// every number is finite.
pub fn read(path: &Path) -> Result<Superelement, CmsError> {
    let f = H5File::read_kind(path, FileKind::Superelement).map_err(tree(path))?;
    from_h5(&f, path)
}

/// Parses a superelement from an HDF5 tree; `path` names it in errors.
///
/// The mirror of [`to_h5`], with a shape and finiteness check per dataset:
/// one piece for the same reason.
pub fn from_h5(f: &H5File, path: &Path) -> Result<Superelement, CmsError> {
    let bad = |what: &str, reason: String| CmsError::File {
        file: path.to_path_buf(),
        reason: format!("{what}: {reason}"),
    };
    let sig = |what: &str| {
        let what = what.to_string();
        move |e: clonk_h5::H5Error| CmsError::File {
            file: path.to_path_buf(),
            reason: format!("{what}: {e}"),
        }
    };
    let version = f
        .attr(G, "superelement_schema")
        .map_err(sig("/superelement"))?
        .as_i64()
        .ok_or_else(|| {
            bad(
                "/superelement attribute superelement_schema",
                "not an integer".into(),
            )
        })?;
    if !(1..=SUPERELEMENT_SCHEMA).contains(&version) {
        return Err(bad(
            "/superelement attribute superelement_schema",
            format!("version {version} is not one this reader knows (1..={SUPERELEMENT_SCHEMA})"),
        ));
    }
    let sattr = |name: &str| -> Result<String, CmsError> {
        f.attr(G, name)
            .map_err(sig("/superelement"))?
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| {
                bad(
                    &format!("/superelement attribute {name}"),
                    "not a string".into(),
                )
            })
    };
    let iattr = |name: &str| -> Result<usize, CmsError> {
        let v = f
            .attr(G, name)
            .map_err(sig("/superelement"))?
            .as_i64()
            .ok_or_else(|| {
                bad(
                    &format!("/superelement attribute {name}"),
                    "not an integer".into(),
                )
            })?;
        usize::try_from(v).map_err(|_| {
            bad(
                &format!("/superelement attribute {name}"),
                format!("{v} is negative"),
            )
        })
    };
    let nq = f
        .strings(&format!("{G}/dof_names"))
        .map_err(sig("dof_names"))?
        .len();
    let get = |name: &str, shape: &[usize]| -> Result<Vec<f64>, CmsError> {
        let p = format!("{G}/{name}");
        let (v, s) = f.f64(&p).map_err(sig(&p))?;
        if s != shape {
            return Err(bad(&p, format!("shape {s:?}, expected {shape:?}")));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(bad(&p, format!("element {i} is not finite ({})", v[i])));
        }
        Ok(v.to_vec())
    };
    let omega2 = get("omega2", &[nq])?;
    if let Some(j) = omega2.windows(2).position(|w| w[1] < w[0]) {
        return Err(bad(
            "/superelement/omega2",
            format!("not ascending at mode {}", j + 2),
        ));
    }
    if let Some(j) = omega2.iter().position(|&w| w <= 0.0) {
        return Err(bad(
            "/superelement/omega2",
            format!("mode {} has omega^2 <= 0", j + 1),
        ));
    }
    let damping = get("damping_ratio", &[nq])?;
    let nfix = iattr("fixed_interface_modes")?;
    let fixed_hz = get("fixed_interface_frequency", &[nfix])?;
    let highest = get("highest_frequency", &[1])?[0];
    let rule = match sattr("selection")?.as_str() {
        "count" => {
            let v = f
                .attr(G, "selection_value")
                .map_err(sig("/superelement"))?
                .as_f64()
                .unwrap_or(-1.0);
            ModeSelection::Count(v as usize)
        }
        "fmax" => ModeSelection::MaxFrequency(
            f.attr(G, "selection_value")
                .map_err(sig("/superelement"))?
                .as_f64()
                .unwrap_or(f64::NAN),
        ),
        other => {
            return Err(bad(
                "/superelement attribute selection",
                format!("{other:?} is not count or fmax"),
            ))
        }
    };
    let mass = get("invariants/mass", &[1])?[0];
    if mass <= 0.0 {
        return Err(bad(
            "/superelement/invariants/mass",
            format!("{mass} kg is not positive"),
        ));
    }
    let fm = get("invariants/first_moment", &[3])?;
    let j = get("invariants/inertia", &[3, 3])?;
    let i9 = if f.dataset(&format!("{G}/invariants/I9")).is_ok() {
        get("invariants/I9", &[3 * nq, 3 * nq])?
    } else {
        Vec::new()
    };
    let invariants = Invariants {
        mass,
        first_moment: [fm[0], fm[1], fm[2]],
        inertia: [[j[0], j[1], j[2]], [j[3], j[4], j[5]], [j[6], j[7], j[8]]],
        i3: get("invariants/S_t", &[3, nq])?,
        i4: get("invariants/S_r", &[3, nq])?,
        i5: get("invariants/I5", &[3 * nq, nq])?,
        i6: get("invariants/I6", &[nq, nq])?,
        i8: get("invariants/I8", &[3 * nq, 3])?,
        i9,
    };
    let mut lists: Vec<Vec<NodeShapes>> = Vec::new();
    for group in ["interfaces", "outputs"] {
        let gp = format!("{G}/{group}");
        if group == "outputs" && f.group(&gp).is_err() {
            lists.push(Vec::new());
            continue;
        }
        let order: Vec<String> = match f.attr(&gp, "order").map_err(sig(&gp))? {
            Attr::Strs(v) => v.clone(),
            Attr::Str(v) => vec![v.clone()],
            _ => return Err(bad(&gp, "attribute order is not a string array".into())),
        };
        let mut list = Vec::new();
        for name in order {
            let p = format!("{group}/{name}");
            let pos = get(&format!("{p}/position"), &[3])?;
            let shapes = get(&format!("{p}/shapes"), &[6, nq])?;
            let (id, _) = f.u32(&format!("{G}/{p}/node")).map_err(sig(&p))?;
            list.push(NodeShapes {
                name,
                node_id: id.first().copied().unwrap_or(0) as u64,
                position: [pos[0], pos[1], pos[2]],
                shapes,
            });
        }
        lists.push(list);
    }
    let outputs = lists.pop().unwrap_or_default();
    let interfaces = lists.pop().unwrap_or_default();
    if interfaces.is_empty() {
        return Err(bad("/superelement/interfaces", "no interface".into()));
    }
    let source = Source {
        mesh: sattr("source_mesh")?,
        nodes: iattr("source_nodes")?,
        dofs: iattr("source_dofs")?,
        e: get("material/E", &[1])?[0],
        nu: get("material/nu", &[1])?[0],
        rho: get("material/rho", &[1])?[0],
        thickness: get("material/thickness", &[1])?[0],
        // Optional: files reduced without knowing their sources have none.
        hash: f
            .attr(G, "source_hash")
            .ok()
            .and_then(|a| a.as_str().map(str::to_string))
            .unwrap_or_default(),
    };
    Ok(Superelement {
        name: sattr("name")?,
        omega2,
        damping,
        interfaces,
        outputs,
        invariants,
        selection: SelectionRecord {
            rule,
            fixed_interface_modes: nfix,
            fixed_interface_hz: fixed_hz,
            // Schema 1 files written before the attribute existed hold a
            // plain Craig–Bampton basis.
            residual_vectors: if f.attr(G, "residual_vectors").is_ok() {
                iattr("residual_vectors")?
            } else {
                0
            },
            boundary_dofs: iattr("boundary_dofs")?,
            rigid_modes: iattr("rigid_modes")?,
            highest_hz: highest,
        },
        source,
    })
}
