//! From a meshed component to its classified natural modes: the pipeline
//! behind `clonk modes`, and the first half of `clonk reduce`.
//!
//! ```text
//! Mesh ──tie_interfaces──▶ Mesh + master nodes (RBE2 ring → centre)
//!      ──ShellModel──▶ Assembly (K, M) ──Reduction (RBE2, clamps)──▶ K_r, M_r
//!      ──eigen::solve (shift-invert Lanczos, Sturm check)──▶ modes
//!      ──expand──▶ full-field shapes ──classify──▶ kind, n, m, pairs
//! ```
//!
//! Every stage is timed, so a user sees where the time of a run goes.

use std::time::Instant;

use faer::Mat;

use crate::classify::{classify_all, ClassifiedMode, ClassifyError, Cylinder};
use crate::eigen::{self, EigenError, EigenOptions, Modes, Want};
use crate::{Assembly, Constraints, FemError, Group, Mesh, Rbe2, Reduction, ShellModel};

/// An interface of a component: a node set tied rigidly (RBE2) to one
/// master node that carries the interface's six boundary DOFs.
#[derive(Clone, Debug, PartialEq)]
pub struct Interface {
    /// Interface name (as the model file gives it).
    pub name: String,
    /// Node set: a group of the mesh (Gmsh physical group, NASTRAN set).
    pub group: String,
    /// Master node position (m); `None` puts it at the centroid of the set.
    pub master: Option<[f64; 3]>,
}

/// A mesh with its interfaces tied to master nodes.
#[derive(Clone, Debug)]
pub struct TiedMesh {
    pub mesh: Mesh,
    /// (interface name, master node index) in interface order.
    pub masters: Vec<(String, usize)>,
}

/// Errors of the modal pipeline; each names the stage and the item.
#[derive(Debug, thiserror::Error)]
pub enum ModalError {
    #[error("interface `{interface}`: the mesh has no node set `{group}` (it has: {available})")]
    UnknownGroup {
        interface: String,
        group: String,
        available: String,
    },
    #[error("interface `{interface}`: node set `{group}` is empty")]
    EmptyGroup { interface: String, group: String },
    #[error("interfaces `{a}` and `{b}` share node {node_id}; an RBE2 slave can belong to one interface only")]
    SharedNode { a: String, b: String, node_id: u64 },
    #[error("boundary condition clamps `{0}`, which is not an interface of the component")]
    UnknownClamp(String),
    #[error("{stage}: {source}")]
    Fem {
        stage: &'static str,
        #[source]
        source: FemError,
    },
    #[error("eigen solve: {0}")]
    Eigen(#[from] EigenError),
    #[error("mode classification: {0}")]
    Classify(#[from] ClassifyError),
}

/// Add one master node per interface, tied by an RBE2 to the interface's
/// node set. The master sits at `Interface::master`, or at the centroid of
/// the set (the ring centre for a tube end). New groups `NAME_master` hold
/// the master nodes.
pub fn tie_interfaces(mut mesh: Mesh, interfaces: &[Interface]) -> Result<TiedMesh, ModalError> {
    let mut owner: Vec<Option<usize>> = vec![None; mesh.nodes.len()];
    let mut masters = Vec::with_capacity(interfaces.len());
    let first_rbe2 = mesh.rbe2.iter().map(|r| r.id).max().unwrap_or(0) + 1;
    let first_node_id = mesh.node_ids.iter().copied().max().unwrap_or(0) + 1;
    for (k, itf) in interfaces.iter().enumerate() {
        let Some(group) = mesh.groups.get(&itf.group) else {
            return Err(ModalError::UnknownGroup {
                interface: itf.name.clone(),
                group: itf.group.clone(),
                available: if mesh.groups.is_empty() {
                    "no node sets at all".into()
                } else {
                    mesh.groups.keys().cloned().collect::<Vec<_>>().join(", ")
                },
            });
        };
        if group.nodes.is_empty() {
            return Err(ModalError::EmptyGroup {
                interface: itf.name.clone(),
                group: itf.group.clone(),
            });
        }
        let slaves = group.nodes.clone();
        for &n in &slaves {
            if let Some(other) = owner[n] {
                return Err(ModalError::SharedNode {
                    a: interfaces[other].name.clone(),
                    b: itf.name.clone(),
                    node_id: mesh.node_ids[n],
                });
            }
            owner[n] = Some(k);
        }
        let position = itf.master.unwrap_or_else(|| {
            let mut c = [0.0; 3];
            for &n in &slaves {
                for (ci, xi) in c.iter_mut().zip(mesh.nodes[n]) {
                    *ci += xi;
                }
            }
            c.map(|v| v / slaves.len() as f64)
        });
        let master = mesh.nodes.len();
        mesh.nodes.push(position);
        mesh.node_ids.push(first_node_id + k as u64);
        mesh.rbe2.push(Rbe2 {
            id: first_rbe2 + k as u64,
            master,
            slaves,
        });
        mesh.groups.insert(
            format!("{}_master", itf.name),
            Group {
                nodes: vec![master],
                elements: Vec::new(),
            },
        );
        masters.push((itf.name.clone(), master));
    }
    Ok(TiedMesh { mesh, masters })
}

/// Wall-clock seconds spent in each stage.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timings {
    pub assembly: f64,
    pub reduction: f64,
    pub eigen: f64,
    pub classify: f64,
}

impl Timings {
    pub fn total(&self) -> f64 {
        self.assembly + self.reduction + self.eigen + self.classify
    }
}

/// The modes of a component.
#[derive(Debug)]
pub struct ModalResult {
    /// Natural frequencies (Hz), ascending.
    pub frequencies_hz: Vec<f64>,
    /// Mode shapes on all nodes (6 DOF per node, `ux uy uz rx ry rz`),
    /// mass-normalised (`Φᵀ M Φ = I`), one column per mode.
    pub shapes: Mat<f64>,
    /// The solver's modes in the reduced DOFs, with residuals and stats.
    pub modes: Modes,
    /// Classification on the component's cylinder, if it is a tube.
    pub classes: Option<Vec<ClassifiedMode>>,
    /// The fitted cylinder axis used for classification.
    pub cylinder: Option<Cylinder>,
    /// DOFs before and after the RBE2 ties and clamps.
    pub ndof_full: usize,
    pub ndof_reduced: usize,
    pub timings: Timings,
    /// Sectors, when the harmonic solver of [`crate::cyclic`] was used.
    pub cyclic_sectors: Option<usize>,
    /// Why it was not (when it was asked for).
    pub cyclic_fallback: Option<String>,
    /// Harmonic index of each mode (harmonic solver only).
    pub harmonic: Option<Vec<usize>>,
}

/// Fit a cylinder axis to the nodes: [`Cylinder::fit`] (kept here for the
/// callers that found it with the modal pipeline).
pub fn principal_axis(nodes: &[[f64; 3]]) -> Option<Cylinder> {
    Cylinder::fit(nodes)
}

/// How [`analyse_with`] runs; the default classifies the modes and uses
/// the harmonic solver whenever the system is rotationally periodic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModalOptions {
    /// Classify the modes on the cylinder fitted to the shell's nodes
    /// (degenerate pairs within [`PAIR_TOL`] relative).
    pub classify: bool,
    /// Solve a rotationally periodic system harmonic by harmonic
    /// ([`crate::cyclic`], when the reduced K and M pass its check) instead
    /// of as one sparse problem.
    pub cyclic: bool,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            classify: true,
            cyclic: true,
        }
    }
}

/// Modal analysis of a tied mesh: assemble, apply RBE2 ties and the clamps
/// of the named interfaces, solve for the modes `want` asks for, expand to
/// all nodes and classify them ([`ModalOptions::default`]).
pub fn analyse(
    model: &ShellModel,
    masters: &[(String, usize)],
    clamp: &[String],
    want: Want,
) -> Result<ModalResult, ModalError> {
    analyse_with(model, masters, clamp, want, &ModalOptions::default())
}

/// [`analyse`] with the classification and the harmonic solver chosen by
/// `opts`.
pub fn analyse_with(
    model: &ShellModel,
    masters: &[(String, usize)],
    clamp: &[String],
    want: Want,
    opts: &ModalOptions,
) -> Result<ModalResult, ModalError> {
    let fem = |stage: &'static str| move |source: FemError| ModalError::Fem { stage, source };
    let mut timings = Timings::default();

    let t0 = Instant::now();
    let asm = Assembly::new(model).map_err(fem("assembly"))?;
    let k = asm.stiffness(model).map_err(fem("stiffness assembly"))?;
    let m = asm.mass(model).map_err(fem("mass assembly"))?;
    timings.assembly = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let mut cons = Constraints::from_mesh(&model.mesh).map_err(fem("constraints"))?;
    for name in clamp {
        let Some(&(_, node)) = masters.iter().find(|(n, _)| n == name) else {
            return Err(ModalError::UnknownClamp(name.clone()));
        };
        cons.clamp(node);
    }
    let red = Reduction::new(&model.mesh.nodes, &cons).map_err(fem("RBE2 and clamp reduction"))?;
    let (kr, mr) = red
        .reduce_pair(&k, &m)
        .map_err(fem("stiffness and mass reduction"))?;
    timings.reduction = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let (sym, cyclic_fallback) = if opts.cyclic {
        match crate::cyclic::Cyclic::detect(kr.as_ref(), mr.as_ref(), red.dofs(), &model.mesh.nodes)
        {
            Ok(c) => (Some(c), None),
            Err(e) => (None, Some(e.to_string())),
        }
    } else {
        (None, None)
    };
    let (modes, harmonic) = match &sym {
        Some(c) => {
            let cm = c.solve(&EigenOptions::new(want))?;
            (cm.modes, Some(cm.harmonic))
        }
        None => {
            let mut eo = EigenOptions::new(want);
            eo.ordering = eigen::Ordering::NestedDissection(std::sync::Arc::new(
                crate::ordering::DofPoints::of_reduction(&red, &model.mesh.nodes),
            ));
            (eigen::solve(kr.as_ref(), mr.as_ref(), &eo)?, None)
        }
    };
    timings.eigen = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let nmodes = modes.eigenvalues.len();
    let mut shapes = Mat::<f64>::zeros(red.nfull(), nmodes);
    let mut col = vec![0.0; red.nreduced()];
    for j in 0..nmodes {
        for (i, c) in col.iter_mut().enumerate() {
            *c = modes.vectors[(i, j)];
        }
        let u = red.expand(&col).map_err(fem("mode expansion"))?;
        for (i, ui) in u.into_iter().enumerate() {
            shapes[(i, j)] = ui;
        }
    }
    let frequencies_hz = modes.frequencies_hz();
    let (classes, cylinder) = if opts.classify {
        // Fit the axis to the shell's own nodes, not to the masters.
        let master_set: std::collections::BTreeSet<usize> = masters.iter().map(|m| m.1).collect();
        let shell_nodes: Vec<[f64; 3]> = model
            .mesh
            .nodes
            .iter()
            .enumerate()
            .filter(|(i, _)| !master_set.contains(i))
            .map(|(_, p)| *p)
            .collect();
        let cyl = principal_axis(&shell_nodes);
        match cyl {
            Some(c) => (
                Some(classify_all(
                    &model.mesh.nodes,
                    &c,
                    &frequencies_hz,
                    shapes.as_ref(),
                    PAIR_TOL,
                )?),
                Some(c),
            ),
            None => (None, None),
        }
    } else {
        (None, None)
    };
    timings.classify = t0.elapsed().as_secs_f64();

    Ok(ModalResult {
        frequencies_hz,
        shapes,
        ndof_full: red.nfull(),
        ndof_reduced: red.nreduced(),
        modes,
        classes,
        cylinder,
        timings,
        cyclic_sectors: sym.as_ref().map(|c| c.sectors()),
        cyclic_fallback,
        harmonic,
    })
}

/// Relative frequency difference below which two modes of the same kind,
/// n and m form a degenerate pair. A perfect axisymmetric mesh splits a
/// pair only by round-off (1e-10); a mesh of a real, slightly irregular
/// tube by far less than 0.1 %.
pub const PAIR_TOL: f64 = 1e-3;
