//! A flexible component as a shell model: the bridge from a component
//! file (`[component]`) to `clonk_fem`. The mesh is read by `clonk_fem`
//! (Gmsh or NASTRAN by extension), the interfaces are tied to master nodes,
//! and the section comes from the component file, which overrides the
//! mesh's PSHELL/MAT1 cards where both are given.

use std::path::PathBuf;

use clonk_fem::mesh::MeshError;
use clonk_fem::modal::{tie_interfaces, Interface, ModalError};
use clonk_fem::{ShellModel, ShellSection};

use crate::model::Component;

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
    let model = ShellModel::new(tied.mesh, ShellSection::new(material, thickness));
    Ok(ShellComponent {
        name: c.name.clone(),
        mesh_path,
        model,
        masters: tied.masters,
        clamp: c.clamp.clone(),
    })
}
