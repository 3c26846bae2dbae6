//! Component mode synthesis: Craig–Bampton superelements of shell
//! components, in the form a floating-frame multibody solver carries.
//!
//! Seed 001 §3.1 (eq. 3–9) reduces each driveshaft tube with NASTRAN and
//! hands it to ADAMS; this crate does the same from a `clonk_fem`
//! [`ShellModel`](clonk_fem::ShellModel):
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
//! multibody crate can consume it without depending on this crate.

pub mod error;
mod harmonic;
pub mod io;
pub mod reduce;
pub mod ring;

pub use error::CmsError;
pub use reduce::{reduce, reduce_with_basis, CraigBampton, ReduceOptions, ReduceStats};
pub use ring::add_ring_interface;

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

/// The floating-frame inertia invariants (Shabana, *Dynamics of Multibody
/// Systems*, 3rd ed., 2005, §5.5; the nine invariants of the ADAMS/Flex
/// modal neutral file follow the same definitions).
///
/// Notation: `x` the undeformed position of a material point in the body
/// frame, `φ_j` the displacement field of elastic mode j, `ã` the skew
/// matrix with `ã b = a × b`. With the consistent mass matrix `M` of the
/// shell model every integral `∫ρ a·b dV` is evaluated as `aᵀ M b` of the
/// nodal fields `a`, `b` (translations and the shell's rotations), so the
/// rotary inertia of the wall enters every invariant alike; `e_a × v` of a
/// nodal field is taken node by node on its translations and rotations.
///
/// | invariant | field | definition | shape |
/// |---|---|---|---|
/// | I1 | `mass` | `∫ρ dV` | scalar, kg |
/// | I2 | `first_moment` | `∫ρ x dV` | 3, kg m |
/// | I3 | `i3` | `∫ρ φ_j dV` | `3 × nq`, kg^½ |
/// | I4 | `i4` | `∫ρ x × φ_j dV` | `3 × nq`, kg^½ m |
/// | I5 | `i5` | `∫ρ φ_j × φ_k dV` | `(nq·3) × nq`, 1 (row `3j + a`, column k) |
/// | I6 | `i6` | `∫ρ φ_jᵀ φ_k dV` (= I) | `nq × nq`, 1 |
/// | I7 | `inertia` | `∫ρ x̃ᵀ x̃ dV` (about the frame origin) | `3 × 3`, kg m² |
/// | I8 | `i8` | `∫ρ x̃ φ̃_j dV` | `(nq·3) × 3`, kg^½ m (block j) |
/// | I9 | `i9` | `∫ρ φ̃_jᵀ φ̃_k dV` | `(3nq) × (3nq)`, 1 (block (j, k)) |
///
/// All matrices are flat, row-major. Because the elastic modes are
/// `M`-orthogonal to the rigid-body motions, I3 and I4 vanish (to
/// round-off): the modes satisfy the linearised mean-axis (Tisserand)
/// conditions, so the elastic coordinates do not move the centre of mass
/// and carry no angular momentum about it at first order.
#[derive(Clone, Debug, PartialEq)]
pub struct Invariants {
    /// I1, total mass (kg).
    pub mass: f64,
    /// I2, first moment of mass about the frame origin (kg m).
    pub first_moment: [f64; 3],
    /// I7, inertia tensor about the frame origin (kg m²).
    pub inertia: [[f64; 3]; 3],
    /// I3, `3 × nq` row-major.
    pub i3: Vec<f64>,
    /// I4, `3 × nq` row-major.
    pub i4: Vec<f64>,
    /// I5, `(3 nq) × nq` row-major: entry `(3j + a, k)` is
    /// `e_a · ∫ρ φ_j × φ_k dV`.
    pub i5: Vec<f64>,
    /// I6, modal mass `nq × nq` row-major (the identity for this basis).
    pub i6: Vec<f64>,
    /// I8, `(3 nq) × 3` row-major: rows `3j..3j+3` are the 3 × 3 matrix
    /// `∫ρ x̃ φ̃_j dV`.
    pub i8: Vec<f64>,
    /// I9, `(3 nq) × (3 nq)` row-major: block `(j, k)` is the 3 × 3
    /// matrix `∫ρ φ̃_jᵀ φ̃_k dV`. Empty when not computed
    /// ([`ReduceOptions::second_order_invariants`] false).
    pub i9: Vec<f64>,
}

impl Invariants {
    /// Centre of mass in the body frame (m).
    pub fn centre_of_mass(&self) -> [f64; 3] {
        let m = self.mass;
        [
            self.first_moment[0] / m,
            self.first_moment[1] / m,
            self.first_moment[2] / m,
        ]
    }

    /// Inertia tensor about the centre of mass (kg m²), by the parallel
    /// axis theorem `J_c = J_o − m (|c|² I − c cᵀ)`.
    pub fn inertia_about_centre(&self) -> [[f64; 3]; 3] {
        let c = self.centre_of_mass();
        let c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        let mut j = self.inertia;
        for (a, row) in j.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                let d = if a == b { c2 } else { 0.0 };
                *v -= self.mass * (d - c[a] * c[b]);
            }
        }
        j
    }

    /// Principal moments of inertia about the centre of mass (kg m²),
    /// ascending (Jacobi rotations of the 3 × 3 tensor).
    pub fn principal_inertia(&self) -> [f64; 3] {
        let mut e = sym3_eigenvalues(self.inertia_about_centre());
        e.sort_by(|a, b| a.total_cmp(b));
        e
    }
}

/// Eigenvalues of a symmetric 3 × 3 matrix by cyclic Jacobi rotations.
fn sym3_eigenvalues(mut a: [[f64; 3]; 3]) -> [f64; 3] {
    for _ in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let diag = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-32 * diag {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let mut g = [[0.0; 3]; 3];
            for (i, row) in g.iter_mut().enumerate() {
                row[i] = 1.0;
            }
            g[p][p] = c;
            g[q][q] = c;
            g[p][q] = s;
            g[q][p] = -s;
            // a ← gᵀ a g
            let mut ag = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    ag[i][j] = (0..3).map(|k| a[i][k] * g[k][j]).sum();
                }
            }
            for i in 0..3 {
                for j in 0..3 {
                    a[i][j] = (0..3).map(|k| g[k][i] * ag[k][j]).sum();
                }
            }
        }
    }
    [a[0][0], a[1][1], a[2][2]]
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
        let pa = a.position;
        let pb = b.position;
        let mut d = vec![0.0; 6 * nq];
        for j in 0..nq {
            let th = [-a.shape(3, j), -a.shape(4, j), -a.shape(5, j)];
            let ta = [-a.shape(0, j), -a.shape(1, j), -a.shape(2, j)];
            // v = ta − θ × p_a
            let tp = cross(th, pa);
            let v = [ta[0] - tp[0], ta[1] - tp[1], ta[2] - tp[2]];
            let tb = cross(th, pb);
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

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: a diagonal tensor rotated by 30° about z keeps its
    /// eigenvalues (1, 2, 3) exactly (similarity invariance).
    #[test]
    fn sym3_eigenvalues_of_rotated_diagonal() {
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let d = [1.0, 2.0, 3.0];
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = (0..3).map(|k| r[i][k] * d[k] * r[j][k]).sum();
            }
        }
        let mut e = sym3_eigenvalues(a);
        e.sort_by(|x, y| x.total_cmp(y));
        for k in 0..3 {
            assert!((e[k] - d[k]).abs() < 1e-14, "{e:?}");
        }
    }
}
