//! Shared by `tests/tube_convergence.rs` and
//! `examples/tube_modes.rs`: modes of a committed tube mesh, clamped–clamped
//! as in seed 001 sec. 3.1 (each end ring tied by an RBE2 to a master node
//! at the ring centre, the masters clamped), classified about the tube axis,
//! and the matching of modes between meshes by (kind, n, m).

#![allow(dead_code)]

use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clonk_fem::classify::{classify_all, ClassifiedMode, Cylinder, ModeKind};
use clonk_fem::cyclic::Cyclic;
use clonk_fem::eigen::{solve, EigenOptions, Want};
use clonk_fem::{
    mesh, Assembly, Constraints, Material, Mesh, Rbe2, Reduction, ShellModel, ShellSection,
};
use faer::Mat;

/// Wall thickness of the three tubes (seed 001 sec. 3.1).
pub const THICKNESS: f64 = 1.65e-3;
/// Steel, E = 210 GPa, ν = 0.3, ρ = 7850 kg/m³ (the values the tube
/// geometry is derived with from Gnanakumarr et al. 2005, Table 1).
pub const STEEL: Material = Material {
    e: 210e9,
    nu: 0.3,
    rho: 7850.0,
};

/// The committed mesh `meshes/NAME.msh`.
pub fn mesh_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../meshes")
        .join(format!("{name}.msh"))
}

/// Modes of one solve.
pub struct TubeModes {
    pub modes: Vec<ClassifiedMode>,
    /// Reduced DOFs.
    pub dof: usize,
    /// Mesh read to classified modes (s).
    pub total_s: f64,
    /// Eigen solve alone (s).
    pub eigen_s: f64,
    /// Sturm count at the bound (modes that must exist below it).
    pub sturm: usize,
}

/// Adds a master node at the centre of each end ring (`end_a`, `end_b`)
/// with an RBE2 tie of the ring to it and clamps the masters. The tube axis
/// is x (the generator's convention); returns the masters' indices.
pub fn clamp_by_rbe2(mesh: &mut Mesh) -> Result<(Constraints, [usize; 2]), String> {
    let mut masters = [0; 2];
    for (k, g) in ["end_a", "end_b"].into_iter().enumerate() {
        let ring = mesh
            .group(g)
            .ok_or_else(|| format!("mesh has no group {g:?}"))?
            .nodes
            .clone();
        let mut c = [0.0; 3];
        for &n in &ring {
            for (ci, xi) in c.iter_mut().zip(mesh.nodes[n]) {
                *ci += xi / ring.len() as f64;
            }
        }
        let master = mesh.nodes.len();
        mesh.nodes.push(c);
        mesh.node_ids.push(900_000_001 + k as u64);
        mesh.rbe2.push(Rbe2 {
            id: k as u64 + 1,
            master,
            slaves: ring,
        });
        masters[k] = master;
    }
    let mut c = Constraints::from_mesh(mesh).map_err(|e| e.to_string())?;
    for &m in &masters {
        c.clamp(m);
    }
    Ok((c, masters))
}

/// All modes below `fmax` (Hz) of the committed mesh `name`, clamped by
/// RBE2 masters, classified.
pub fn clamped_modes(name: &str, fmax: f64) -> Result<TubeModes, String> {
    let t0 = Instant::now();
    let mut mesh = mesh::read(&mesh_path(name)).map_err(|e| e.to_string())?;
    let (c, _) = clamp_by_rbe2(&mut mesh)?;
    let model = ShellModel::new(mesh, ShellSection::new(STEEL, THICKNESS));
    let asm = Assembly::new(&model).map_err(|e| e.to_string())?;
    let k = asm.stiffness(&model).map_err(|e| e.to_string())?;
    let m = asm.mass(&model).map_err(|e| e.to_string())?;
    let red = Reduction::new(&model.mesh.nodes, &c).map_err(|e| e.to_string())?;
    let kr = red.reduce_matrix(&k).map_err(|e| e.to_string())?;
    let mr = red.reduce_matrix(&m).map_err(|e| e.to_string())?;
    // The committed tubes are rotationally periodic: solved harmonic by
    // harmonic (clonk_fem::cyclic, checked against the general solver in
    // tests/cyclic.rs); any other mesh as one sparse problem.
    let opts = EigenOptions::new(Want::below_hz(fmax));
    let modes = match Cyclic::detect(kr.as_ref(), mr.as_ref(), red.dofs(), &model.mesh.nodes) {
        Ok(c) => c.solve(&opts).map_err(|e| e.to_string())?.modes,
        Err(_) => solve(kr.as_ref(), mr.as_ref(), &opts).map_err(|e| e.to_string())?,
    };
    let freqs = modes.frequencies_hz();
    let mut shapes = Mat::zeros(model.ndof(), freqs.len());
    let mut v = vec![0.0; red.nreduced()];
    for j in 0..freqs.len() {
        for (i, x) in v.iter_mut().enumerate() {
            *x = modes.vectors[(i, j)];
        }
        let u = red.expand(&v).map_err(|e| e.to_string())?;
        for (i, x) in u.into_iter().enumerate() {
            shapes[(i, j)] = x;
        }
    }
    let cyl = Cylinder {
        origin: Vector3::zeros(),
        axis: Vector3::x(),
    };
    let classes = classify_all(&model.mesh.nodes, &cyl, &freqs, shapes.as_ref(), 1e-3)
        .map_err(|e| e.to_string())?;
    Ok(TubeModes {
        modes: classes,
        dof: red.nreduced(),
        total_s: t0.elapsed().as_secs_f64(),
        eigen_s: modes.stats.time.as_secs_f64(),
        sturm: modes.stats.sturm_count,
    })
}

/// Mode key: kind, n, m.
pub type Key = (u8, usize, usize);

pub fn kind_code(k: ModeKind) -> u8 {
    match k {
        ModeKind::Torsional => 0,
        ModeKind::Axial => 1,
        ModeKind::Radial => 2,
        ModeKind::Bending => 3,
        ModeKind::Shell => 4,
    }
}

pub fn kind_name(code: u8) -> &'static str {
    ["torsional", "axial", "radial", "bending", "shell"][code as usize]
}

/// Frequencies by key, ascending (a degenerate pair gives two entries).
pub fn by_key(modes: &[ClassifiedMode]) -> BTreeMap<Key, Vec<f64>> {
    let mut map: BTreeMap<Key, Vec<f64>> = BTreeMap::new();
    for c in modes {
        map.entry((kind_code(c.class.kind), c.class.n, c.class.m))
            .or_default()
            .push(c.frequency);
    }
    map
}

/// One mode followed through three meshes.
#[derive(Clone, Debug)]
pub struct Matched {
    pub key: Key,
    pub coarse: f64,
    pub standard: f64,
    pub fine: f64,
}

/// Modes of the standard mesh that have a partner of the same key and rank
/// in the coarse and the fine mesh; second list: keys of standard modes
/// without one (classification differs near the bound, or the mode crossed
/// the bound).
pub fn match_three(
    coarse: &[ClassifiedMode],
    standard: &[ClassifiedMode],
    fine: &[ClassifiedMode],
) -> (Vec<Matched>, Vec<(Key, f64)>) {
    let (c, s, f) = (by_key(coarse), by_key(standard), by_key(fine));
    let mut out = Vec::new();
    let mut missing = Vec::new();
    for (key, fs) in &s {
        for (r, &fs_r) in fs.iter().enumerate() {
            match (
                c.get(key).and_then(|v| v.get(r)),
                f.get(key).and_then(|v| v.get(r)),
            ) {
                (Some(&fc), Some(&ff)) => out.push(Matched {
                    key: *key,
                    coarse: fc,
                    standard: fs_r,
                    fine: ff,
                }),
                _ => missing.push((*key, fs_r)),
            }
        }
    }
    out.sort_by(|a, b| a.standard.total_cmp(&b.standard));
    (out, missing)
}

/// Richardson extrapolation of the fine-mesh value from the standard and
/// fine values for element-size ratio `ratio` = h_standard / h_fine and
/// order `p`: f∞ = f_f + (f_f − f_s) / (ratio^p − 1).
pub fn richardson(standard: f64, fine: f64, ratio: f64, p: f64) -> f64 {
    fine + (fine - standard) / (ratio.powf(p) - 1.0)
}

/// Observed order p from three meshes with size ratios r_cs = h_c / h_s and
/// r_sf = h_s / h_f (not necessarily equal). Model f_h = f∞ + a h^p with
/// h_f = 1, h_s = r_sf, h_c = r_sf r_cs, hence
/// (f_c − f_s) / (f_s − f_f) = r_sf^p (r_cs^p − 1) / (r_sf^p − 1), solved for
/// p by bisection on [0.05, 12]. `None` when the differences change sign
/// (no monotone, asymptotic convergence) or no root lies in the bracket.
pub fn observed_order(c: f64, s: f64, f: f64, r_cs: f64, r_sf: f64) -> Option<f64> {
    let e1 = c - s;
    let e2 = s - f;
    if e1 * e2 <= 0.0 {
        return None;
    }
    let q = e1 / e2;
    let g = |p: f64| r_sf.powf(p) * (r_cs.powf(p) - 1.0) / (r_sf.powf(p) - 1.0) - q;
    let (mut lo, mut hi) = (0.05, 12.0);
    if g(lo) * g(hi) > 0.0 {
        return None;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if g(lo) * g(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}
