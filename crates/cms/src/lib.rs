//! Component mode synthesis: Craig–Bampton superelements of shell
//! components, in the form a floating-frame multibody solver carries.
//!
//! Seed 001 (Gnanakumarr, Theodossiades, Rahnejat, Menday 2005,
//! "Impact-induced vibration in vehicular driveline systems", Proc. IMechE
//! Part K 219) §3.1, eq. 3–9, reduces each driveshaft tube with NASTRAN
//! (Craig & Bampton 1968) and hands it to ADAMS; this crate does the same
//! from a `clonk_fem` [`ShellModel`](clonk_fem::ShellModel):
//!
//! 1. Boundary DOFs are the six DOFs of each interface's RBE2 master node;
//!    every other retained DOF is interior.
//! 2. Constraint modes `Φ_IC = −K_II⁻¹ K_IB` (one sparse Cholesky of
//!    `K_II`), fixed-interface normal modes `Φ_IN` from
//!    [`clonk_fem::eigen::solve`], the Craig–Bampton basis (eq. 5) and the
//!    reduced `M̂ = Ψᵀ M Ψ`, `K̂ = Ψᵀ K Ψ` (eq. 6).
//! 3. Orthonormalisation (eq. 7–9): the six rigid-body motions are
//!    identified exactly in Craig–Bampton coordinates (`q_C` = rigid motion
//!    of the masters, `q_N = 0`), split off, and the reduced eigenproblem
//!    is solved on their `M̂`-orthogonal complement. The result is a set of
//!    elastic modes with `Φ*ᵀ M Φ* = I`, `Φ*ᵀ K Φ* = diag(ω²)` that carry
//!    no rigid motion; the floating frame of the multibody body carries it.
//! 4. The floating-frame inertia invariants (Shabana's set, here as
//!    `M`-bilinear forms of the consistent mass matrix, see [`Invariants`]).
//!
//! Everything is in SI (m, kg, s, rad) and in the component's own (mesh)
//! frame. [`Superelement`] holds only plain `f64` arrays so that the
//! multibody crate can consume it without depending on this crate; inside,
//! 3-vectors and 3 × 3 tensors are nalgebra's, matrices of the reduction
//! faer's.
//!
//! Modules: [`reduce`] (the stages of one reduction), `harmonic` (the
//! same algebra on a rotationally periodic interior), `invariants` (the
//! invariants from full-field modes), `nodal` (rigid motions and `e × v`
//! of nodal fields), `linalg` (dense helpers), [`io`] (the file),
//! [`ring`] (RBE2 ring interfaces).

pub mod error;
mod harmonic;
mod invariants;
pub mod io;
mod linalg;
mod nodal;
pub mod reduce;
pub mod ring;

pub use error::CmsError;
pub use invariants::Invariants;
pub use reduce::{
    reduce, reduce_with_basis, BasisReduction, CraigBampton, ReduceOptions, ReduceStats,
};
pub use ring::add_ring_interface;

use nalgebra::Vector3;

/// Names of the six components of a node motion, in storage order.
pub const COMPONENTS: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

/// How the kept modes were chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModeSelection {
    /// Keep this many elastic (orthonormalised) modes. With `k`
    /// interfaces the Craig–Bampton basis has `6k` constraint modes, of
    /// which six are rigid; so `count − 6(k − 1)` fixed-interface normal
    /// modes are computed (seed 001 Table 3: 91, 60, 85).
    Count(usize),
    /// Compute every fixed-interface normal mode below this frequency (Hz)
    /// and keep all resulting elastic modes (seed 001 §3.1: 12 kHz, about
    /// twice the band of interest).
    MaxFrequency(f64),
}

impl ModeSelection {
    /// A one-line description, e.g. `count = 91` or `fmax = 12000 Hz`.
    pub fn describe(&self) -> String {
        match self {
            ModeSelection::Count(n) => format!("count = {n}"),
            ModeSelection::MaxFrequency(f) => format!("fmax = {f} Hz"),
        }
    }
}

/// Mode shapes of one node of the superelement (an interface master node
/// or an output node).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeShapes {
    /// Interface or output name.
    pub name: String,
    /// The node's id in the mesh file (for messages and plots).
    pub node_id: u64,
    /// Undeformed position in the component frame (m).
    pub position: [f64; 3],
    /// Motion of the node per unit modal coordinate, `6 × nq` row-major:
    /// rows `ux uy uz` (m per unit q) then `rx ry rz` (rad per unit q),
    /// column j is mode j. Modal coordinates are mass-normalised, so q has
    /// the unit kg^½ m and these rows kg^-½ and kg^-½ m^-1 rad.
    pub shapes: Vec<f64>,
}

impl NodeShapes {
    /// Component `c` (0..6, [`COMPONENTS`]) of mode `j`.
    pub fn shape(&self, c: usize, j: usize) -> f64 {
        let nq = self.shapes.len() / 6;
        self.shapes[c * nq + j]
    }
}

/// How the mode set was chosen and what it reaches.
#[derive(Clone, Debug, PartialEq)]
pub struct SelectionRecord {
    /// The rule asked for.
    pub rule: ModeSelection,
    /// Number of fixed-interface normal modes computed.
    pub fixed_interface_modes: usize,
    /// Frequencies of the fixed-interface normal modes (Hz), ascending.
    pub fixed_interface_hz: Vec<f64>,
    /// Residual inertia vectors added to the interior basis (0 for a
    /// plain Craig–Bampton basis).
    pub residual_vectors: usize,
    /// Number of boundary (constraint-mode) coordinates, 6 per interface.
    pub boundary_dofs: usize,
    /// Rigid-body modes identified and removed (6 for a free component).
    pub rigid_modes: usize,
    /// Highest retained elastic frequency (Hz).
    pub highest_hz: f64,
}

/// Where the superelement came from (for the file and for reports).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Source {
    /// Mesh file, as given.
    pub mesh: String,
    /// Nodes of the mesh (with the interface master nodes).
    pub nodes: usize,
    /// DOFs of the full model after the RBE2 ties (boundary + interior).
    pub dofs: usize,
    /// Young's modulus (Pa), Poisson's ratio, density (kg/m³) and wall
    /// thickness (m) of the model's default section.
    pub e: f64,
    pub nu: f64,
    pub rho: f64,
    pub thickness: f64,
    /// Fingerprint of what the superelement was reduced from (mesh,
    /// component file, settings), set by whoever knows those files; empty
    /// when unknown. A file whose fingerprint differs from its sources' is
    /// stale.
    pub hash: String,
}

/// A reduced flexible component, ready for a floating-frame body.
///
/// Coordinates: the body's floating frame is the component (mesh) frame;
/// the elastic deformation is `u(x) = Σ_j φ_j(x) q_j` with `nq`
/// mass-normalised modal coordinates `q` (eq. 9 of seed 001), so the
/// generalised mass of the elastic coordinates is the identity and their
/// stiffness is `diag(ω²)`. The rigid-body motion is the frame's.
#[derive(Clone, Debug, PartialEq)]
pub struct Superelement {
    /// Component name.
    pub name: String,
    /// Modal stiffness ω_j² (rad²/s²), ascending; the modal mass is 1.
    pub omega2: Vec<f64>,
    /// Modal damping ratio ζ_j of each mode (modal damping `2 ζ_j ω_j`).
    pub damping: Vec<f64>,
    /// Interface (boundary) nodes: the RBE2 master nodes, 6 DOFs each.
    pub interfaces: Vec<NodeShapes>,
    /// Output nodes (e.g. a ring at mid-span for lateral responses).
    pub outputs: Vec<NodeShapes>,
    /// The inertia invariants.
    pub invariants: Invariants,
    /// How the modes were chosen.
    pub selection: SelectionRecord,
    /// What was reduced.
    pub source: Source,
}

impl Superelement {
    /// Number of modal (elastic) coordinates.
    pub fn modes(&self) -> usize {
        self.omega2.len()
    }

    /// Natural frequencies f_j = ω_j / 2π (Hz).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega2
            .iter()
            .map(|&w2| w2.max(0.0).sqrt() / std::f64::consts::TAU)
            .collect()
    }

    /// The interface called `name`.
    pub fn interface(&self, name: &str) -> Option<&NodeShapes> {
        self.interfaces.iter().find(|i| i.name == name)
    }

    /// The output node called `name`.
    pub fn output(&self, name: &str) -> Option<&NodeShapes> {
        self.outputs.iter().find(|i| i.name == name)
    }

    /// Static compliance (6 × 6, row-major; m/N, rad/(N m) …) of interface
    /// `free` when interface `fixed` is clamped, from the modal data alone:
    /// `C = D Ω⁻² Dᵀ` with `D = Φ_free − R_free R_fixed⁻¹ Φ_fixed`, where
    /// `R_i` is the rigid-body map of interface i. This is what a
    /// floating-frame model with these modes predicts statically; with the
    /// full Craig–Bampton set it equals the full model's compliance.
    pub fn interface_compliance(&self, fixed: &str, free: &str) -> Option<[[f64; 6]; 6]> {
        let a = self.interface(fixed)?;
        let b = self.interface(free)?;
        let nq = self.modes();
        // R_a⁻¹ for R = [[I, −x̃], [0, I]] is [[I, x̃], [0, I]].
        // Rigid motion α = (v, θ) moves a node at p by v + θ × p.
        // Clamping a: v + θ × p_a = −Φa_t q, θ = −Φa_r q.
        let pa = Vector3::from(a.position);
        let pb = Vector3::from(b.position);
        let mut d = vec![0.0; 6 * nq];
        for j in 0..nq {
            let th = -Vector3::new(a.shape(3, j), a.shape(4, j), a.shape(5, j));
            let ta = -Vector3::new(a.shape(0, j), a.shape(1, j), a.shape(2, j));
            // v = ta − θ × p_a
            let v = ta - th.cross(&pa);
            let tb = th.cross(&pb);
            for c in 0..3 {
                d[c * nq + j] = b.shape(c, j) + v[c] + tb[c];
                d[(3 + c) * nq + j] = b.shape(3 + c, j) + th[c];
            }
        }
        let mut cmat = [[0.0; 6]; 6];
        for (r, row) in cmat.iter_mut().enumerate() {
            for (s, v) in row.iter_mut().enumerate() {
                *v = (0..nq)
                    .map(|j| d[r * nq + j] * d[s * nq + j] / self.omega2[j])
                    .sum();
            }
        }
        Some(cmat)
    }
}
