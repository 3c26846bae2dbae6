//! Craig–Bampton reduction and orthonormalisation (Craig & Bampton 1968;
//! seed 001 §3.1, eq. 3–9).
//!
//! Data flow (one call of [`reduce`]), one stage per submodule:
//!
//! ```text
//! ReduceOptions ──plan──▶ ModePlan (validated nodes, how many fixed-interface modes)
//! ShellModel ──system──▶ K, M (full, 6/node) ──RBE2 (T)──▶ K_r, M_r
//!   partition r = B (masters, 6k) ∪ I (interior); cyclic check of K_II, M_II
//! basis (sparse_path or harmonic_path):
//!   K_II = L Lᵀ (sparse Cholesky, once) ──▶ Φ_IC = −K_II⁻¹ K_IB   (constraint modes)
//!   eigen(K_II, M_II) ──▶ Φ_IN, λ                                  (fixed-interface modes)
//!   X = K_II⁻¹ (M_II Φ_IC + M_IB), M_II-orthonormalised             (residual vectors)
//!   Ψ = [[I, 0], [Φ_IC, Φ_IN, X]]  (eq. 5);  M̂ = Ψᵀ M_r Ψ,  K̂ = Ψᵀ K_r Ψ  (eq. 6)
//! orthonormal:
//!   q = G p,  p = (α rigid, β relative boundary, q_N)                (rigid modes exact)
//!   elastic: K_ee x = λ (M_ee − M_er M_rr⁻¹ M_re) x                   (eq. 7, deflated)
//!   N = G [−M_rr⁻¹ M_re X; X]  (eq. 8)
//! recovery:
//!   Φ* = T Ψ N (eq. 9) at the rows needed; invariants; interface and output shapes
//! ```

mod harmonic_path;
mod orthonormal;
mod plan;
mod recovery;
mod sparse_path;
mod system;

use std::time::{Duration, Instant};

use clonk_fem::eigen;
use clonk_fem::ShellModel;
use faer::sparse::SparseColMat;
use faer::Mat;
use nalgebra::Vector3;

use crate::error::CmsError;
use crate::harmonic;
use crate::{ModeSelection, SelectionRecord, Source, Superelement};

/// What to reduce and how.
#[derive(Clone, Debug)]
pub struct ReduceOptions {
    /// Component name (for the superelement and for messages).
    pub name: String,
    /// Interfaces: name and mesh node index of the RBE2 master node (the
    /// mesh's RBE2 ties must tie the ring to it; see
    /// [`crate::add_ring_interface`]). Order = order of the boundary DOFs.
    pub interfaces: Vec<(String, usize)>,
    /// Output nodes: name and mesh node index (not a slave of a tie is
    /// not required: any node's motion is recovered from the full field).
    pub outputs: Vec<(String, usize)>,
    /// How many modes to keep.
    pub selection: ModeSelection,
    /// Modal damping ratio of every kept mode.
    pub damping: f64,
    /// Compute I9 (`(3nq)²` numbers, the second-order term of the inertia
    /// tensor; ADAMS leaves it out by default).
    pub second_order_invariants: bool,
    /// Augment the interior basis with the residual inertia vectors (see
    /// `sparse_path::residual_inertia_vectors`): the static interior response to the
    /// inertia loads of the constraint modes, made orthogonal to the kept
    /// fixed-interface modes. With a mode count, they take the place of
    /// the highest fixed-interface modes, so the count is unchanged; a
    /// count below `6(k−1) + 6k` (k interfaces) keeps the plain basis.
    pub residual_vectors: bool,
    /// Use the harmonic (cyclic-symmetry) solver of [`clonk_fem::cyclic`]
    /// for the constraint modes and the fixed-interface modes when the
    /// interior is rotationally periodic (checked on K and M; otherwise the
    /// general sparse path runs and the reason is recorded).
    pub cyclic: bool,
    /// On the harmonic path, also compute the invariants from the
    /// full-field modes with the sparse mass matrix (the general path's
    /// products) and record the largest difference in
    /// [`ReduceStats::invariant_check`]: a check, at the cost the harmonic
    /// path avoids.
    pub check_invariants: bool,
}

impl Default for ReduceOptions {
    /// No interfaces yet (a reduction needs at least one), no output nodes,
    /// every fixed-interface mode below 12 kHz (seed 001 §3.1: twice the
    /// band of interest), 0.5 % damping, all nine invariants, residual
    /// inertia vectors, the harmonic path where it applies.
    fn default() -> Self {
        Self {
            name: String::new(),
            interfaces: Vec::new(),
            outputs: Vec::new(),
            selection: ModeSelection::MaxFrequency(12_000.0),
            damping: 0.005,
            second_order_invariants: true,
            residual_vectors: true,
            cyclic: true,
            check_invariants: false,
        }
    }
}

impl ReduceOptions {
    /// The [`Default`] options with a name, interfaces and a mode selection.
    pub fn new(name: &str, interfaces: Vec<(String, usize)>, selection: ModeSelection) -> Self {
        Self {
            name: name.to_string(),
            interfaces,
            selection,
            ..Self::default()
        }
    }
}

/// Work figures and checks of one reduction.
#[derive(Clone, Debug, Default)]
pub struct ReduceStats {
    /// Element assembly of K, M and the RBE2 elimination `TᵀKT`, `TᵀMT`.
    pub assembly: Duration,
    /// Partition into boundary and interior, and the symmetry check.
    pub partition: Duration,
    /// Sparse Cholesky of K_II and the constraint-mode solves.
    pub constraint_modes: Duration,
    /// Fixed-interface eigen solve.
    pub eigen: Duration,
    /// Ψ, M̂, K̂.
    pub projection: Duration,
    /// Rigid-body split and the reduced eigen solve.
    pub orthonormalisation: Duration,
    /// Full-field shapes and invariants.
    pub invariants: Duration,
    /// The whole call.
    pub total: Duration,
    /// Eigen solver work (factorisations, Lanczos runs).
    pub eigen_stats: eigen::EigenStats,
    /// Sectors of the cyclic solver, when it was used.
    pub cyclic_sectors: Option<usize>,
    /// Why the cyclic solver was not used (when it was asked for).
    pub cyclic_fallback: Option<String>,
    /// With [`ReduceOptions::check_invariants`] on the harmonic path: the
    /// largest difference between the harmonic and the full-field
    /// invariants, relative to the largest entry of each invariant.
    pub invariant_check: Option<f64>,
    /// max |Nᵀ M̂ N − I|.
    pub orthonormality_mass: f64,
    /// max |Nᵀ K̂ N − diag ω²| / max ω².
    pub orthonormality_stiffness: f64,
    /// ‖K̂ R‖ / ‖K̂‖ for the six rigid-body vectors R (round-off only).
    pub rigid_residual: f64,
}

/// The Craig–Bampton matrices of eq. 6 and the rigid-body vectors, for
/// checks: coordinates are `6k` boundary DOFs (interface order, `ux…rz`)
/// followed by the fixed-interface modal coordinates.
#[derive(Clone, Debug)]
pub struct CraigBampton {
    /// `M̂ = Ψᵀ M_r Ψ` (eq. 6; not block diagonal).
    pub m_hat: Mat<f64>,
    /// `K̂ = Ψᵀ K_r Ψ` (eq. 6).
    pub k_hat: Mat<f64>,
    /// The six rigid-body motions (about the frame origin) in these
    /// coordinates, `r × 6`: `q_C` = rigid motion of the masters, `q_N = 0`.
    pub rigid: Mat<f64>,
    /// Fixed-interface eigenvalues λ = ω² (rad²/s²).
    pub fixed_interface_eigenvalues: Vec<f64>,
    /// Orthonormal elastic modes in these coordinates, `r × nq` (eq. 8).
    pub elastic_modes: Mat<f64>,
}

/// What [`reduce_with_basis`] returns.
#[derive(Clone, Debug)]
pub struct BasisReduction {
    /// The superelement, as [`reduce`] returns it.
    pub superelement: Superelement,
    /// Work figures and checks.
    pub stats: ReduceStats,
    /// The Craig–Bampton matrices behind it.
    pub craig_bampton: CraigBampton,
}

/// Builds the crate's errors with the component's name (and selection).
#[derive(Clone, Copy, Debug)]
pub(super) struct ErrorContext<'a> {
    component: &'a str,
    selection: ModeSelection,
}

impl ErrorContext<'_> {
    /// An interface or output node (or an option) is not usable.
    fn node(&self, item: &str, reason: String) -> CmsError {
        CmsError::Node {
            component: self.component.to_string(),
            item: item.to_string(),
            reason,
        }
    }

    /// The requested mode set cannot be built.
    fn selection(&self, reason: String) -> CmsError {
        CmsError::Selection {
            component: self.component.to_string(),
            selection: self.selection.describe(),
            reason,
        }
    }

    /// A numerical step failed.
    fn numerical(&self, step: &'static str, reason: String) -> CmsError {
        CmsError::Numerical {
            component: self.component.to_string(),
            step,
            reason,
        }
    }

    /// The factorisation of `K_II` (or a static solve with it) failed: the
    /// interfaces do not restrain the interior.
    fn restraint(&self, e: String) -> CmsError {
        self.numerical(
            "factorisation of K_II",
            format!("{e}: the interior is not restrained by the interfaces (a mechanism)"),
        )
    }

    /// The shell model could not be assembled or constrained.
    fn fem(&self, source: clonk_fem::FemError) -> CmsError {
        CmsError::Fem {
            component: self.component.to_string(),
            source,
        }
    }

    /// The fixed-interface eigen solve failed.
    fn eigen(&self, source: eigen::EigenError) -> CmsError {
        CmsError::Eigen {
            component: self.component.to_string(),
            source,
        }
    }
}

/// The reduction basis Ψ: dense reduced-DOF columns, or fields through
/// the harmonics (with the harmonic blocks of M for the invariants).
pub(super) enum Basis<'a> {
    Dense(Mat<f64>),
    Harmonic {
        cyclic: &'a clonk_fem::cyclic::Cyclic,
        psi: harmonic::Fields,
        m_blocks: Vec<SparseColMat<usize, f64>>,
    },
}

/// Wall time of the basis stages (see [`ReduceStats`]).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct BasisTimes {
    pub constraint_modes: Duration,
    pub eigen: Duration,
    pub projection: Duration,
}

/// The Craig–Bampton basis with its projections (eq. 5–6).
pub(super) struct ProjectedBasis<'a> {
    pub basis: Basis<'a>,
    pub m_hat: Mat<f64>,
    pub k_hat: Mat<f64>,
    /// λ = ω² of the kept fixed-interface modes, ascending.
    pub fixed_interface_eigenvalues: Vec<f64>,
    pub eigen_stats: eigen::EigenStats,
    /// Residual inertia vectors in Ψ.
    pub residual_vectors: usize,
    pub times: BasisTimes,
}

/// Reduces `model` to a superelement.
pub fn reduce(
    model: &ShellModel,
    opts: &ReduceOptions,
) -> Result<(Superelement, ReduceStats), CmsError> {
    let r = reduce_with_basis(model, opts)?;
    Ok((r.superelement, r.stats))
}

/// [`reduce`], also returning the Craig–Bampton matrices.
pub fn reduce_with_basis(
    model: &ShellModel,
    opts: &ReduceOptions,
) -> Result<BasisReduction, CmsError> {
    let t_start = Instant::now();
    let err = ErrorContext {
        component: &opts.name,
        selection: opts.selection,
    };
    let mesh = &model.mesh;
    let plan = plan::ModePlan::check(model, opts, &err)?;

    let t0 = Instant::now();
    let tied = system::TiedSystem::assemble(model, &err)?;
    let t_asm = t0.elapsed();

    let dofs = system::DofPartition::new(&tied.red, mesh, &opts.interfaces, &err)?;
    let t0 = Instant::now();
    let k = system::Blocks::split(&tied.kr, &dofs);
    let m = system::Blocks::split(&tied.mr, &dofs);
    let interior = system::CyclicInterior::detect(opts.cyclic, &tied.red, &dofs, &k, &m, mesh);
    let t_part = t0.elapsed();

    let projected = match &interior.cyclic {
        Some(cyc) => harmonic_path::basis(cyc, &k, &m, &plan, &err)?,
        None => sparse_path::basis(&tied, &dofs, &k, &m, mesh, &plan, &err)?,
    };

    let t0 = Instant::now();
    let positions: Vec<Vector3<f64>> = opts
        .interfaces
        .iter()
        .map(|(_, n)| Vector3::from(mesh.nodes[*n]))
        .collect();
    let elastic =
        orthonormal::orthonormalise(&projected.m_hat, &projected.k_hat, &positions, &err)?;
    let t_orth = t0.elapsed();

    let t0 = Instant::now();
    let ProjectedBasis {
        basis,
        m_hat,
        k_hat,
        fixed_interface_eigenvalues,
        eigen_stats,
        residual_vectors,
        times,
    } = projected;
    let recovered = recovery::recover(basis, &elastic, &tied, &dofs, model, opts);
    let t_inv = t0.elapsed();

    let selection = selection_record(
        opts,
        &fixed_interface_eigenvalues,
        residual_vectors,
        &elastic.omega2,
    );
    let superelement = superelement(
        model,
        opts,
        &tied,
        selection,
        &elastic.omega2,
        recovered.shapes,
        recovered.invariants,
    );
    let stats = ReduceStats {
        assembly: t_asm,
        partition: t_part,
        constraint_modes: times.constraint_modes,
        eigen: times.eigen,
        projection: times.projection,
        orthonormalisation: t_orth,
        invariants: t_inv,
        total: t_start.elapsed(),
        eigen_stats,
        invariant_check: recovered.invariant_check,
        cyclic_sectors: interior.cyclic.as_ref().map(|c| c.sectors()),
        cyclic_fallback: interior.fallback,
        orthonormality_mass: elastic.orthonormality_mass,
        orthonormality_stiffness: elastic.orthonormality_stiffness,
        rigid_residual: elastic.rigid_residual,
    };
    let craig_bampton = CraigBampton {
        m_hat,
        k_hat,
        rigid: elastic.rigid,
        fixed_interface_eigenvalues,
        elastic_modes: elastic.modes,
    };
    Ok(BasisReduction {
        superelement,
        stats,
        craig_bampton,
    })
}

/// How the modes were chosen and what they reach.
fn selection_record(
    opts: &ReduceOptions,
    fixed_interface_eigenvalues: &[f64],
    residual_vectors: usize,
    omega2: &[f64],
) -> SelectionRecord {
    let fixed_hz: Vec<f64> = fixed_interface_eigenvalues
        .iter()
        .map(|&l| l.signum() * l.abs().sqrt() / std::f64::consts::TAU)
        .collect();
    let highest_hz = omega2
        .last()
        .map(|w| w.sqrt() / std::f64::consts::TAU)
        .unwrap_or(0.0);
    SelectionRecord {
        rule: opts.selection,
        fixed_interface_modes: fixed_interface_eigenvalues.len(),
        fixed_interface_hz: fixed_hz,
        residual_vectors,
        boundary_dofs: 6 * opts.interfaces.len(),
        rigid_modes: 6,
        highest_hz,
    }
}

/// The superelement from the stages' results.
fn superelement(
    model: &ShellModel,
    opts: &ReduceOptions,
    tied: &system::TiedSystem,
    selection: SelectionRecord,
    omega2: &[f64],
    shapes: recovery::NodeShapeSets,
    invariants: crate::Invariants,
) -> Superelement {
    let mesh = &model.mesh;
    let section = &model.section;
    Superelement {
        name: opts.name.clone(),
        damping: vec![opts.damping; omega2.len()],
        omega2: omega2.to_vec(),
        interfaces: shapes.interfaces,
        outputs: shapes.outputs,
        invariants,
        selection,
        source: Source {
            mesh: mesh
                .source
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            nodes: mesh.nodes.len(),
            dofs: tied.red.nreduced(),
            e: section.material.e,
            nu: section.material.nu,
            rho: section.material.rho,
            thickness: section.thickness,
            hash: String::new(),
        },
    }
}
