//! A flexible component as a shell model: the bridge from a component
//! file (`[component]`) to `clonk_fem`. The mesh is read by `clonk_fem`
//! (Gmsh or NASTRAN by extension), the interfaces are tied to master nodes,
//! and the section comes from the component file, which overrides the
//! mesh's PSHELL/MAT1 cards where both are given.

use std::path::PathBuf;

use clonk_fem::mesh::MeshError;
use clonk_fem::modal::{tie_interfaces, Interface, ModalError};
use clonk_fem::{ShellModel, ShellSection};

use clonk_model::model::Component;

/// A component ready for modal analysis or reduction.
#[derive(Debug)]
pub struct ShellComponent {
    pub name: String,
    pub mesh_path: PathBuf,
    pub model: ShellModel,
    /// (interface name, master node index), in the file's interface order.
    pub masters: Vec<(String, usize)>,
    /// Interfaces clamped for the component's own modal analysis.
    pub clamp: Vec<String>,
    /// Output nodes: (name, node index, distance from the requested `at`
    /// point in m, 0 for a single-node set).
    pub outputs: Vec<(String, usize, f64)>,
}

/// Why a component could not be turned into a shell model.
#[derive(Debug, thiserror::Error)]
pub enum ComponentError {
    #[error("{file}: component `{name}` names no `mesh`")]
    NoMesh { file: PathBuf, name: String },
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("{file}: component `{name}`: {source}")]
    Interfaces {
        file: PathBuf,
        name: String,
        #[source]
        source: ModalError,
    },
    #[error("{file}: component `{name}`: no wall thickness, neither in the component file nor in the mesh's shell property")]
    NoThickness { file: PathBuf, name: String },
    #[error("{file}: component `{name}`: no material, neither in the component file nor in the mesh's material card")]
    NoMaterial { file: PathBuf, name: String },
    #[error("{file}: component `{name}`, output `{output}`: {reason}")]
    Output {
        file: PathBuf,
        name: String,
        output: String,
        reason: String,
    },
}

/// Read the component's mesh, tie its interfaces and attach its section.
pub fn shell_model(c: &Component) -> Result<ShellComponent, ComponentError> {
    let Some(mesh_path) = c.mesh.clone() else {
        return Err(ComponentError::NoMesh {
            file: c.source.clone(),
            name: c.name.clone(),
        });
    };
    let mesh = clonk_fem::mesh::read(&mesh_path)?;
    let file_prop = mesh.properties.values().next().copied();
    let thickness = c
        .thickness
        .or(file_prop.and_then(|p| p.thickness))
        .ok_or_else(|| ComponentError::NoThickness {
            file: c.source.clone(),
            name: c.name.clone(),
        })?;
    let material = c
        .material
        .map(|m| clonk_fem::Material {
            e: m.e,
            nu: m.nu,
            rho: m.rho,
        })
        .or(file_prop.and_then(|p| p.material))
        .ok_or_else(|| ComponentError::NoMaterial {
            file: c.source.clone(),
            name: c.name.clone(),
        })?;
    let interfaces: Vec<Interface> = c
        .interfaces
        .iter()
        .map(|i| Interface {
            name: i.name.clone(),
            group: i.nodes.clone(),
            master: i.master,
        })
        .collect();
    let tied = tie_interfaces(mesh, &interfaces).map_err(|source| ComponentError::Interfaces {
        file: c.source.clone(),
        name: c.name.clone(),
        source,
    })?;
    let mut outputs = Vec::new();
    for o in &c.outputs {
        let err = |reason: String| ComponentError::Output {
            file: c.source.clone(),
            name: c.name.clone(),
            output: o.name.clone(),
            reason,
        };
        // Candidates: the set's nodes, or every node on an element (the
        // master nodes added for the interfaces are on none).
        let candidates: Vec<usize> = match &o.nodes {
            Some(g) => match tied.mesh.group(g) {
                Some(set) => set.nodes.clone(),
                None => {
                    let known: Vec<&str> = tied.mesh.groups.keys().map(|s| s.as_str()).collect();
                    return Err(err(format!(
                        "the mesh has no node set `{g}` (it has: {})",
                        known.join(", ")
                    )));
                }
            },
            None => {
                let mut on = vec![false; tied.mesh.nodes.len()];
                for e in &tied.mesh.elements {
                    let k = e.kind.node_count();
                    for &n in &e.nodes[..k] {
                        on[n] = true;
                    }
                }
                (0..on.len()).filter(|&i| on[i]).collect()
            }
        };
        let (node, dist) = match (o.at, candidates.as_slice()) {
            (_, []) => return Err(err("the node set is empty".into())),
            (None, [one]) => (*one, 0.0),
            (None, many) => {
                return Err(err(format!(
                    "the node set has {} nodes; an output is one node: add `at` (the nearest node of the set is taken)",
                    many.len()
                )))
            }
            (Some(p), cand) => {
                let d = |i: usize| {
                    let x = tied.mesh.nodes[i];
                    ((x[0] - p[0]).powi(2) + (x[1] - p[1]).powi(2) + (x[2] - p[2]).powi(2)).sqrt()
                };
                let best = cand
                    .iter()
                    .copied()
                    .min_by(|&a, &b| d(a).total_cmp(&d(b)).then(a.cmp(&b)))
                    .unwrap_or(0);
                (best, d(best))
            }
        };
        outputs.push((o.name.clone(), node, dist));
    }
    let model = ShellModel::new(tied.mesh, ShellSection::new(material, thickness));
    Ok(ShellComponent {
        name: c.name.clone(),
        mesh_path,
        model,
        masters: tied.masters,
        clamp: c.clamp.clone(),
        outputs,
    })
}

/// A reduction: the shell model, its superelement and the work it took.
pub struct Reduction {
    pub shell: ShellComponent,
    pub superelement: clonk_cms::Superelement,
    pub stats: clonk_cms::ReduceStats,
}

/// Why a superelement could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    #[error(transparent)]
    Component(#[from] ComponentError),
    #[error("{file}: component `{name}` keeps no modes; give `modes = {{ count = ... }}` or `{{ fmax = ... }}`")]
    NoModes { file: PathBuf, name: String },
    #[error("{file}: component `{name}`: {source}")]
    Reduce {
        file: PathBuf,
        name: String,
        #[source]
        source: Box<clonk_cms::CmsError>,
    },
}

/// Craig–Bampton reduction of component `c`: the mode selection of the
/// component file (its `count` wins over its `fmax`) unless `selection`
/// overrides it, its damping and output nodes, the harmonic solver when
/// `cyclic` and the interior is rotationally periodic. The superelement
/// carries the component's [`fingerprint`].
pub fn reduce_component(
    c: &Component,
    selection: Option<clonk_cms::ModeSelection>,
    cyclic: bool,
) -> Result<Reduction, ReduceError> {
    let selection = selection
        .or(c.modes.count.map(clonk_cms::ModeSelection::Count))
        .or(c.modes.fmax.map(clonk_cms::ModeSelection::MaxFrequency))
        .ok_or_else(|| ReduceError::NoModes {
            file: c.source.clone(),
            name: c.name.clone(),
        })?;
    let shell = shell_model(c)?;
    let mut opts = clonk_cms::ReduceOptions::new(&shell.name, shell.masters.clone(), selection);
    opts.damping = c.damping;
    opts.cyclic = cyclic;
    opts.outputs = shell
        .outputs
        .iter()
        .map(|(n, i, _)| (n.clone(), *i))
        .collect();
    let (mut superelement, stats) =
        clonk_cms::reduce(&shell.model, &opts).map_err(|source| ReduceError::Reduce {
            file: c.source.clone(),
            name: c.name.clone(),
            source: Box::new(source),
        })?;
    superelement.source.hash = fingerprint(c).unwrap_or_default();
    Ok(Reduction {
        shell,
        superelement,
        stats,
    })
}

/// The fingerprint of what a component's superelement is reduced from: the
/// mesh file's bytes, the component file's bytes (its reduction settings)
/// and the component as checked (a component given inline in a model
/// file), as a 64-bit FNV-1a hash in hex with a format tag. `None` when the
/// files cannot be read.
pub fn fingerprint(c: &Component) -> Option<String> {
    const TAG: &[u8] = b"clonk superelement sources v1";
    let mut h = Fnv1a::default();
    h.write(TAG);
    for f in [c.mesh.as_ref()?, &c.source] {
        let bytes = std::fs::read(f).ok()?;
        h.write(&(bytes.len() as u64).to_le_bytes());
        h.write(&bytes);
    }
    let settings = format!(
        "{:?}",
        (
            c.thickness,
            c.material,
            &c.modes,
            c.damping,
            &c.interfaces,
            &c.outputs
        )
    );
    h.write(settings.as_bytes());
    Some(format!("fnv1a64:{:016x}", h.0))
}

/// 64-bit FNV-1a (Fowler, Noll, Vo): stable across runs and machines, which
/// is all a cache key needs (not a defence against crafted files).
struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// What [`ensure_superelement`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SuperelementState {
    /// The file is there and was reduced from the component's current
    /// sources.
    Current,
    /// It was (re)built now, for the reason given.
    Built { reason: String },
}

/// Makes sure the superelement file of component `c` exists and was
/// reduced from its current mesh and component file: reduces it (and
/// writes it atomically) when the file is missing, has no fingerprint, a
/// different one, or another mode count. `on_build` is told before a
/// reduction starts (it takes seconds).
pub fn ensure_superelement(
    c: &Component,
    on_build: &mut dyn FnMut(&str, &str),
) -> Result<SuperelementState, ReduceError> {
    let Some(path) = &c.superelement else {
        return Ok(SuperelementState::Current);
    };
    let want = fingerprint(c);
    let reason = if !path.exists() {
        Some("the file does not exist".to_string())
    } else {
        match clonk_cms::io::read(path) {
            Err(e) => Some(format!("the file cannot be used ({e})")),
            Ok(se) if se.source.hash.is_empty() => {
                Some("the file does not record what it was reduced from".into())
            }
            Ok(se) if Some(&se.source.hash) != want.as_ref() => {
                Some("the mesh or the component file changed since it was reduced".into())
            }
            Ok(se) if c.modes.count.is_some_and(|n| n != se.modes()) => Some(format!(
                "it has {} modes, the component keeps {:?}",
                se.modes(),
                c.modes.count
            )),
            Ok(_) => None,
        }
    };
    let Some(reason) = reason else {
        return Ok(SuperelementState::Current);
    };
    on_build(&c.name, &reason);
    let r = reduce_component(c, None, true)?;
    clonk_cms::io::write(&r.superelement, path).map_err(|source| ReduceError::Reduce {
        file: c.source.clone(),
        name: c.name.clone(),
        source: Box::new(source),
    })?;
    Ok(SuperelementState::Built { reason })
}

/// [`ensure_superelement`] for every component that a part of `model`
/// carries, in model order; `(component, state)` for each.
pub fn ensure_superelements(
    model: &clonk_model::Model,
    on_build: &mut dyn FnMut(&str, &str),
) -> Result<Vec<(String, SuperelementState)>, ReduceError> {
    let mut used: Vec<usize> = model.parts.iter().filter_map(|p| p.component).collect();
    used.sort_unstable();
    used.dedup();
    used.into_iter()
        .map(|c| {
            let comp = &model.components[c];
            Ok((comp.name.clone(), ensure_superelement(comp, on_build)?))
        })
        .collect()
}
