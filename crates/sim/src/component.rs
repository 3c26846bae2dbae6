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
