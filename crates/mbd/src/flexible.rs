//! Floating-frame-of-reference flexible bodies with modal coordinates.
//!
//! A material point of undeformed body-frame position `u0` moves to
//! `r = x + R (u0 + Φ(u0) η)`: `x`, `R` are the floating reference frame
//! (same Lie-group update as a rigid body) and `η` the `n` modal
//! coordinates. Configuration `[x (3), quaternion (4), η (n)]`, velocity
//! `[ẋ world (3), Ω body (3), η̇ (n)]`.
//!
//! The inertia coupling is exact for the linear deformation field: every
//! term of `∫ρ δrᵀ r̈ dV` (Shabana, *Dynamics of Multibody Systems*, 3rd
//! ed., ch. 5) is written with the volume-integral invariants of
//! [`ModalBodyData`], all as functions of η:
//!
//! ```text
//! S(η)   = ∫ρ u      = S0 + Σ_k S1_k η_k
//! P_k(η) = ∫ρ u Φ_kᵀ = Q_k + Σ_l η_l W_lk          (3 × 3)
//! I(η)   = ∫ρ u uᵀ   = I0 + Σ_k η_k (Q_kᵀ + P_k),  J = tr(I) 1 − I
//! c_k    = ∫ρ u × Φ_k = axial(P_k),   G_lk = ∫ρ Φ_l × Φ_k = axial(W_lk)
//! M_ηη,kl = tr W_kl
//! ```
//!
//! Equations (body-frame `a = Rᵀ ẍ`, `g_b = Rᵀ g`):
//!
//! ```text
//! x: m ẍ + R [Ω̇ × S + Ω × (Ω × S) + 2 Ω × S1 η̇ + S1 η̈] − m g
//! θ: S × (a − g_b) + J Ω̇ + Ω × J Ω + 2 Σ_k η̇_k (tr(P_k) Ω − P_kᵀ Ω) + Σ_k c_k η̈_k
//! η_k: S1_k·(a − g_b) + c_k·Ω̇ + Ωᵀ P_k Ω − |Ω|² tr P_k + 2 Ω·Σ_l η̇_l G_lk
//!      + Σ_l M_kl η̈_l + K_k η_k + D_k η̇_k + (K_g(s) η)_k
//! ```
//!
//! Geometric (stress) stiffening: a linear modal basis misses the
//! stiffening of a member by the inertial loads it carries (the spin-up
//! beam of Kane, Ryan & Banerjee 1987 diverges without it). As in the SID
//! standard input data of Wallrapp (1994), the body may carry reduced
//! geometric stiffness matrices `K_g,j = Φᵀ K_σ(σ_j) Φ` of twelve unit
//! inertial load cases, and `K_g(s) = Σ_j s_j K_g,j` with
//! `s = (a − g_b (3), Ω̇ (3), Ωx², Ωy², Ωz², ΩxΩy, ΩyΩz, ΩzΩx)`. Load case j
//! is the body-force density `f_j = −ρ ∂/∂s_j [a + Ω̇ × u0 + Ω × (Ω × u0)]`,
//! e.g. for `ΩzΩz`: `f = ρ (x, y, 0)` (the centrifugal field of unit spin
//! about z); see [`InertialLoad`].
//!
//! Markers at interface nodes follow the node's deformation: origin
//! `x + R (p0 + Φ_t η)`, orientation `R exp((Φ_r η)^) R_local`, so joints
//! and force elements attach to a flexible body exactly as to a rigid one.

#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]

use crate::error::{MbdError, Result};
use crate::marker::{body_rotation, JacobianColumn, MarkerKinematics, MarkerState, Pose};
use crate::rotation::{exp_so3, skew, tangent_operator, Quat, M3, V3};
use serde::{Deserialize, Serialize};

/// The twelve unit inertial load cases of the geometric stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InertialLoad {
    /// Frame acceleration minus gravity along body x (f = −ρ e_x).
    AccelX,
    /// Along body y.
    AccelY,
    /// Along body z.
    AccelZ,
    /// Angular acceleration about body x (f = −ρ e_x × u0).
    AngAccelX,
    /// About body y.
    AngAccelY,
    /// About body z.
    AngAccelZ,
    /// Ωx² (f = ρ (0, y, z)).
    SpinXX,
    /// Ωy² (f = ρ (x, 0, z)).
    SpinYY,
    /// Ωz² (f = ρ (x, y, 0)).
    SpinZZ,
    /// ΩxΩy (f = −ρ (y, x, 0)).
    SpinXY,
    /// ΩyΩz (f = −ρ (0, z, y)).
    SpinYZ,
    /// ΩzΩx (f = −ρ (z, 0, x)).
    SpinZX,
}

impl InertialLoad {
    fn index(self) -> usize {
        self as usize
    }
}

/// One reduced geometric stiffness matrix `Φᵀ K_σ Φ` (n × n, row-major)
/// of a unit inertial load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeometricStiffness {
    /// The load case.
    pub load: InertialLoad,
    /// `n × n` matrix, row-major \[N m per unit load per unit η²\].
    pub matrix: Vec<f64>,
}

/// An interface node of a modal body (a superelement boundary node).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalNode {
    /// Node name (unique in the body).
    pub name: String,
    /// Undeformed position, body frame \[m\].
    pub position: [f64; 3],
    /// `shape[k] = [ux, uy, uz, rx, ry, rz]`: translation and small
    /// rotation of the node, body frame, per unit modal coordinate k.
    pub shape: Vec<[f64; 6]>,
}

/// The plain-data description of a floating-frame modal body: what a
/// Craig–Bampton superelement (or any modal reduction) must supply.
/// All integrals over the body in its undeformed state, body frame;
/// `Φ_k(u0)` is the displacement field of mode k.
///
/// The modes must be mass-orthogonal (`tr W_kl = 0` for k ≠ l); the modal
/// stiffness is `K = diag(ω_k² m_k)` and the damping `D = diag(2 ζ_k ω_k m_k)`
/// with `m_k = tr W_kk` the modal mass (1 for mass-normalised modes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalBodyData {
    /// Body name.
    pub name: String,
    /// Mass ∫ρ \[kg\].
    pub mass: f64,
    /// First moment ∫ρ u0 \[kg m\] (mass × centre of mass).
    pub s0: [f64; 3],
    /// Second moment ∫ρ u0 u0ᵀ \[kg m²\] (the inertia about the frame
    /// origin is `tr(I0) 1 − I0`).
    pub i0: [[f64; 3]; 3],
    /// `s1[k] = ∫ρ Φ_k` \[kg m\].
    pub s1: Vec<[f64; 3]>,
    /// `q[k] = ∫ρ u0 Φ_kᵀ` \[kg m²\], `q[k][a][b] = ∫ρ u0_a Φ_k,b`.
    pub q: Vec<[[f64; 3]; 3]>,
    /// `w[k n + l] = ∫ρ Φ_k Φ_lᵀ` \[kg m²\].
    pub w: Vec<[[f64; 3]; 3]>,
    /// Squared natural frequencies ω_k² of the modes \[rad²/s²\].
    pub omega2: Vec<f64>,
    /// Modal damping ratios ζ_k.
    pub damping_ratio: Vec<f64>,
    /// Geometric stiffness of unit inertial loads (may be empty).
    pub geometric_stiffness: Vec<GeometricStiffness>,
    /// Interface nodes.
    pub nodes: Vec<ModalNode>,
}

/// A point mass with its modal displacements, for building
/// [`ModalBodyData`] by summation (a lumped-mass or quadrature rule).
#[derive(Debug, Clone, PartialEq)]
pub struct MassPoint {
    /// Mass (or quadrature weight × density) \[kg\].
    pub mass: f64,
    /// Undeformed position, body frame \[m\].
    pub position: [f64; 3],
    /// Displacement of the point per unit modal coordinate, per mode.
    pub shape: Vec<[f64; 3]>,
}

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

fn m3(a: &[[f64; 3]; 3]) -> M3 {
    M3::new(
        a[0][0], a[0][1], a[0][2], a[1][0], a[1][1], a[1][2], a[2][0], a[2][1], a[2][2],
    )
}

fn arr(m: &M3) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// `axial(P) = (P23 − P32, P31 − P13, P12 − P21)`: for `P = ∫ a bᵀ`, `∫ a × b`.
fn axial(p: &M3) -> V3 {
    V3::new(
        p[(1, 2)] - p[(2, 1)],
        p[(2, 0)] - p[(0, 2)],
        p[(0, 1)] - p[(1, 0)],
    )
}

impl ModalBodyData {
    /// Number of modes.
    pub fn n_modes(&self) -> usize {
        self.omega2.len()
    }

    /// Invariants by summation over mass points (exact for a lumped-mass
    /// model; a quadrature rule for a continuum). `omega2`, `damping_ratio`
    /// and `nodes` are taken as given.
    pub fn from_mass_points(
        name: impl Into<String>,
        points: &[MassPoint],
        omega2: Vec<f64>,
        damping_ratio: Vec<f64>,
        nodes: Vec<ModalNode>,
    ) -> Self {
        let n = omega2.len();
        let mut mass = 0.0;
        let mut s0 = V3::zeros();
        let mut i0 = M3::zeros();
        let mut s1 = vec![V3::zeros(); n];
        let mut q = vec![M3::zeros(); n];
        let mut w = vec![M3::zeros(); n * n];
        for p in points {
            let u = v3(p.position);
            mass += p.mass;
            s0 += u * p.mass;
            i0 += u * u.transpose() * p.mass;
            for k in 0..n {
                let fk = v3(p.shape[k]);
                s1[k] += fk * p.mass;
                q[k] += u * fk.transpose() * p.mass;
                for l in 0..n {
                    w[k * n + l] += fk * v3(p.shape[l]).transpose() * p.mass;
                }
            }
        }
        Self {
            name: name.into(),
            mass,
            s0: s0.into(),
            i0: arr(&i0),
            s1: s1.iter().map(|x| (*x).into()).collect(),
            q: q.iter().map(arr).collect(),
            w: w.iter().map(arr).collect(),
            omega2,
            damping_ratio,
            geometric_stiffness: Vec::new(),
            nodes,
        }
    }

    /// Checks sizes, signs and the mass-orthogonality of the modes.
    pub fn validate(&self) -> Result<()> {
        let n = self.n_modes();
        let bad = |what: &str, value: f64, reason: &'static str| MbdError::InvalidParameter {
            name: format!("{}.{what}", self.name),
            value,
            reason,
        };
        let dim = |what: &'static str, expected: usize, got: usize| {
            if expected != got {
                Err(MbdError::Dimension {
                    what,
                    expected,
                    got,
                })
            } else {
                Ok(())
            }
        };
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(bad("mass", self.mass, "must be positive"));
        }
        dim("modal body damping_ratio", n, self.damping_ratio.len())?;
        dim("modal body s1", n, self.s1.len())?;
        dim("modal body q", n, self.q.len())?;
        dim("modal body w", n * n, self.w.len())?;
        for (k, &o) in self.omega2.iter().enumerate() {
            if !(o.is_finite() && o >= 0.0) {
                return Err(bad(
                    &format!("omega2[{k}]"),
                    o,
                    "must be finite and non-negative",
                ));
            }
            let z = self.damping_ratio[k];
            if !(z.is_finite() && z >= 0.0) {
                return Err(bad(
                    &format!("damping_ratio[{k}]"),
                    z,
                    "must be finite and non-negative",
                ));
            }
        }
        let j0 = {
            let i = m3(&self.i0);
            M3::identity() * i.trace() - i
        };
        if !j0.symmetric_eigenvalues().iter().all(|&x| x > 0.0) {
            return Err(bad(
                "i0",
                j0.trace(),
                "inertia about the frame origin must be positive definite",
            ));
        }
        let mk: Vec<f64> = (0..n).map(|k| m3(&self.w[k * n + k]).trace()).collect();
        for k in 0..n {
            if mk[k].is_nan() || mk[k] <= 0.0 {
                return Err(bad(&format!("modal mass[{k}]"), mk[k], "must be positive"));
            }
            for l in 0..n {
                let off = m3(&self.w[k * n + l]).trace();
                if l != k && off.abs() > 1e-6 * (mk[k] * mk[l]).sqrt() {
                    return Err(bad(
                        &format!("modal mass[{k}][{l}]"),
                        off,
                        "modes must be mass-orthogonal",
                    ));
                }
            }
        }
        for g in &self.geometric_stiffness {
            dim("geometric stiffness matrix", n * n, g.matrix.len())?;
        }
        for node in &self.nodes {
            dim("interface node mode shapes", n, node.shape.len())?;
        }
        Ok(())
    }
}

/// A flexible body: its modal data and initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexibleBody {
    /// Modal data (the name is the body's name).
    pub data: ModalBodyData,
    /// Initial frame origin, world \[m\].
    pub position: V3,
    /// Initial frame orientation (body → world).
    pub orientation: Quat,
    /// Initial frame-origin velocity, world \[m/s\].
    pub velocity: V3,
    /// Initial angular velocity, body axes \[rad/s\].
    pub omega_local: V3,
    /// Initial modal coordinates.
    pub eta: Vec<f64>,
    /// Initial modal velocities.
    pub eta_dot: Vec<f64>,
}

impl FlexibleBody {
    /// At rest, undeformed, frame at the world origin.
    #[must_use]
    pub fn new(data: ModalBodyData) -> Self {
        let n = data.n_modes();
        Self {
            data,
            position: V3::zeros(),
            orientation: Quat::identity(),
            velocity: V3::zeros(),
            omega_local: V3::zeros(),
            eta: vec![0.0; n],
            eta_dot: vec![0.0; n],
        }
    }
    /// Sets the initial frame pose.
    #[must_use]
    pub fn at(mut self, position: V3, orientation: Quat) -> Self {
        self.position = position;
        self.orientation = orientation;
        self
    }
    /// Sets the initial frame velocities.
    #[must_use]
    pub fn moving(mut self, velocity: V3, omega_local: V3) -> Self {
        self.velocity = velocity;
        self.omega_local = omega_local;
        self
    }
    /// Sets the initial modal coordinates and velocities.
    #[must_use]
    pub fn deformed(mut self, eta: Vec<f64>, eta_dot: Vec<f64>) -> Self {
        self.eta = eta;
        self.eta_dot = eta_dot;
        self
    }
}

/// Runtime form of a flexible body: invariants as nalgebra types.
#[derive(Debug, Clone)]
pub(crate) struct FlexDyn {
    pub name: String,
    pub n: usize,
    mass: f64,
    s0: V3,
    i0: M3,
    s1: Vec<V3>,
    q: Vec<M3>,
    w: Vec<M3>,
    mee: Vec<f64>,
    g: Vec<V3>,
    pub k: Vec<f64>,
    pub d: Vec<f64>,
    kg: Vec<(usize, Vec<f64>)>,
    pub nodes: Vec<ModalNode>,
}

/// Work arrays of one residual evaluation.
#[derive(Debug, Clone, Default)]
pub(crate) struct FlexWork {
    p: Vec<M3>,
    c: Vec<V3>,
}

/// Velocity-level quantities of a flexible body evaluation.
pub(crate) struct FlexState<'a> {
    pub r: M3,
    pub eta: &'a [f64],
    pub xd: V3,
    pub om: V3,
    pub etad: &'a [f64],
}

impl FlexDyn {
    pub fn new(data: &ModalBodyData) -> Result<Self> {
        data.validate()?;
        let n = data.n_modes();
        let w: Vec<M3> = data.w.iter().map(m3).collect();
        let mee: Vec<f64> = w.iter().map(|x| x.trace()).collect();
        let g: Vec<V3> = w.iter().map(axial).collect();
        let mut k = vec![0.0; n];
        let mut d = vec![0.0; n];
        for i in 0..n {
            let mk = mee[i * n + i];
            k[i] = data.omega2[i] * mk;
            d[i] = 2.0 * data.damping_ratio[i] * data.omega2[i].sqrt() * mk;
        }
        Ok(Self {
            name: data.name.clone(),
            n,
            mass: data.mass,
            s0: v3(data.s0),
            i0: m3(&data.i0),
            s1: data.s1.iter().map(|x| v3(*x)).collect(),
            q: data.q.iter().map(m3).collect(),
            w,
            mee,
            g,
            k,
            d,
            kg: data
                .geometric_stiffness
                .iter()
                .map(|x| (x.load.index(), x.matrix.clone()))
                .collect(),
            nodes: data.nodes.clone(),
        })
    }

    fn prepare(&self, eta: &[f64], work: &mut FlexWork) -> (V3, M3) {
        let n = self.n;
        work.p.resize(n, M3::zeros());
        work.c.resize(n, V3::zeros());
        let mut s = self.s0;
        let mut i = self.i0;
        for k in 0..n {
            s += self.s1[k] * eta[k];
            let mut p = self.q[k];
            for (l, &e) in eta.iter().enumerate() {
                if e != 0.0 {
                    p += self.w[l * n + k] * e;
                }
            }
            work.p[k] = p;
            work.c[k] = axial(&p);
        }
        for k in 0..n {
            if eta[k] != 0.0 {
                i += (self.q[k].transpose() + work.p[k]) * eta[k];
            }
        }
        let j = M3::identity() * i.trace() - i;
        (s, j)
    }

    /// Inertial, gravity and geometric-stiffness residual (without the
    /// linear modal K η + D η̇), `out` of length 6 + n.
    pub fn residual_nonlinear(
        &self,
        gravity: &V3,
        st: &FlexState<'_>,
        xdd: &V3,
        omd: &V3,
        etadd: &[f64],
        work: &mut FlexWork,
        out: &mut [f64],
    ) {
        let n = self.n;
        let (s, j) = self.prepare(st.eta, work);
        let om = st.om;
        let mut s1d = V3::zeros();
        let mut s1dd = V3::zeros();
        for k in 0..n {
            s1d += self.s1[k] * st.etad[k];
            s1dd += self.s1[k] * etadd[k];
        }
        let rt = st.r.transpose();
        let ab = rt * xdd;
        let gb = rt * gravity;
        let fx = xdd * self.mass
            + st.r * (omd.cross(&s) + om.cross(&om.cross(&s)) + om.cross(&s1d) * 2.0 + s1dd)
            - gravity * self.mass;
        let mut ft = s.cross(&(ab - gb)) + j * omd + om.cross(&(j * om));
        for k in 0..n {
            let p = &work.p[k];
            ft += (om * p.trace() - p.transpose() * om) * (2.0 * st.etad[k]) + work.c[k] * etadd[k];
        }
        out[..3].copy_from_slice(fx.as_slice());
        out[3..6].copy_from_slice(ft.as_slice());
        let om2 = om.norm_squared();
        for k in 0..n {
            let p = &work.p[k];
            let mut f = self.s1[k].dot(&(ab - gb)) + work.c[k].dot(omd) + om.dot(&(p * om))
                - om2 * p.trace();
            let mut gsum = V3::zeros();
            for l in 0..n {
                gsum += self.g[l * n + k] * st.etad[l];
                f += self.mee[k * n + l] * etadd[l];
            }
            f += 2.0 * om.dot(&gsum);
            out[6 + k] = f;
        }
        if !self.kg.is_empty() {
            let a = ab - gb;
            let loads = [
                a.x,
                a.y,
                a.z,
                omd.x,
                omd.y,
                omd.z,
                om.x * om.x,
                om.y * om.y,
                om.z * om.z,
                om.x * om.y,
                om.y * om.z,
                om.z * om.x,
            ];
            for (idx, mat) in &self.kg {
                let sj = loads[*idx];
                if sj == 0.0 {
                    continue;
                }
                for k in 0..n {
                    let mut acc = 0.0;
                    for l in 0..n {
                        acc += mat[k * n + l] * st.eta[l];
                    }
                    out[6 + k] += sj * acc;
                }
            }
        }
    }

    /// Velocity and configuration derivatives of
    /// [`FlexDyn::residual_nonlinear`] in closed form, row-major `(6 + n)²`:
    /// `cmat = ∂r/∂(ẋ, Ω, η̇)`, `kmat = ∂r/∂(x, θ, η)` with θ the right
    /// (body-frame) rotation perturbation `R ← R exp(δθ̂)`. Cost O(n²) (the
    /// inertia terms are at most quadratic in η and in the velocities).
    /// `work` is scratch (filled with P_k, c_k at `st.eta`).
    pub fn tangent_nonlinear(
        &self,
        gravity: &V3,
        st: &FlexState<'_>,
        xdd: &V3,
        omd: &V3,
        etadd: &[f64],
        work: &mut FlexWork,
        cmat: &mut [f64],
        kmat: &mut [f64],
    ) {
        let n = self.n;
        let nv = 6 + n;
        let (s, j) = self.prepare(st.eta, work);
        cmat[..nv * nv].iter_mut().for_each(|x| *x = 0.0);
        kmat[..nv * nv].iter_mut().for_each(|x| *x = 0.0);
        let om = st.om;
        let r = st.r;
        let rt = r.transpose();
        let a = rt * (xdd - gravity);
        let mut s1d = V3::zeros();
        let mut s1dd = V3::zeros();
        for k in 0..n {
            s1d += self.s1[k] * st.etad[k];
            s1dd += self.s1[k] * etadd[k];
        }
        let put = |m: &mut [f64], row: usize, col: usize, b: &M3| {
            for x in 0..3 {
                for y in 0..3 {
                    m[(row + x) * nv + col + y] += b[(x, y)];
                }
            }
        };
        let so = skew(&om);
        let ss = skew(&s);
        let sa = skew(&a);
        // ---- velocity derivatives ----
        // x rows: R [Ω × (Ω × S) + 2 Ω × ṡ1].
        put(
            cmat,
            0,
            3,
            &(r * (-skew(&om.cross(&s)) - so * ss - skew(&s1d) * 2.0)),
        );
        // θ rows: Ω × JΩ + 2 Σ η̇_k (tr P_k Ω − P_kᵀ Ω).
        let mut ct = so * j - skew(&(j * om));
        for k in 0..n {
            let p = &work.p[k];
            if st.etad[k] != 0.0 {
                ct += (M3::identity() * p.trace() - p.transpose()) * (2.0 * st.etad[k]);
            }
        }
        put(cmat, 3, 3, &ct);
        for m in 0..n {
            let col = 6 + m;
            let fx = r * om.cross(&self.s1[m]) * 2.0;
            let p = &work.p[m];
            let ft = (om * p.trace() - p.transpose() * om) * 2.0;
            for x in 0..3 {
                cmat[x * nv + col] = fx[x];
                cmat[(3 + x) * nv + col] = ft[x];
            }
        }
        // η rows: Ωᵀ P_k Ω − |Ω|² tr P_k + 2 Ω · Σ_l η̇_l G_lk (+ K_g spin loads).
        for k in 0..n {
            let p = &work.p[k];
            let mut gsum = V3::zeros();
            for l in 0..n {
                if st.etad[l] != 0.0 {
                    gsum += self.g[l * n + k] * st.etad[l];
                }
                cmat[(6 + k) * nv + 6 + l] = 2.0 * om.dot(&self.g[l * n + k]);
            }
            let d = (p + p.transpose()) * om - om * (2.0 * p.trace()) + gsum * 2.0;
            for x in 0..3 {
                cmat[(6 + k) * nv + 3 + x] = d[x];
            }
        }
        // ---- configuration derivatives ----
        // θ: R X → −R X̂ δθ; a = Rᵀ(ẍ − g) → a + â δθ.
        let xb = omd.cross(&s) + om.cross(&om.cross(&s)) + om.cross(&s1d) * 2.0 + s1dd;
        put(kmat, 0, 3, &(-(r * skew(&xb))));
        put(kmat, 3, 3, &(ss * sa));
        for k in 0..n {
            let row = self.s1[k].transpose() * sa;
            for x in 0..3 {
                kmat[(6 + k) * nv + 3 + x] = row[x];
            }
        }
        // η_m: ∂S = S1_m, ∂P_k = W_mk, ∂c_k = G_mk, ∂I = Q_mᵀ + P_m + Σ_k η_k W_mk.
        let om2 = om.norm_squared();
        for m in 0..n {
            let col = 6 + m;
            let s1m = self.s1[m];
            let fx = r * (omd.cross(&s1m) + om.cross(&om.cross(&s1m)));
            let mut di = self.q[m].transpose() + work.p[m];
            let mut wd = M3::zeros();
            let mut gdd = V3::zeros();
            for k in 0..n {
                let w = &self.w[m * n + k];
                if st.eta[k] != 0.0 {
                    di += w * st.eta[k];
                }
                if st.etad[k] != 0.0 {
                    wd += w * st.etad[k];
                }
                if etadd[k] != 0.0 {
                    gdd += self.g[m * n + k] * etadd[k];
                }
                // η rows: G_mk · Ω̇ + Ωᵀ W_mk Ω − |Ω|² tr W_mk.
                kmat[(6 + k) * nv + col] =
                    self.g[m * n + k].dot(omd) + om.dot(&(w * om)) - om2 * w.trace();
            }
            let dj = M3::identity() * di.trace() - di;
            let ft = s1m.cross(&a)
                + dj * omd
                + om.cross(&(dj * om))
                + (om * wd.trace() - wd.transpose() * om) * 2.0
                + gdd;
            for x in 0..3 {
                kmat[x * nv + col] = fx[x];
                kmat[(3 + x) * nv + col] = ft[x];
            }
        }
        if !self.kg.is_empty() {
            let loads = [
                a.x,
                a.y,
                a.z,
                omd.x,
                omd.y,
                omd.z,
                om.x * om.x,
                om.y * om.y,
                om.z * om.z,
                om.x * om.y,
                om.y * om.z,
                om.z * om.x,
            ];
            // ∂(load)/∂Ω for the spin cases, ∂(load)/∂θ = row of â for a.
            let dspin = |idx: usize| -> V3 {
                match idx {
                    6 => V3::new(2.0 * om.x, 0.0, 0.0),
                    7 => V3::new(0.0, 2.0 * om.y, 0.0),
                    8 => V3::new(0.0, 0.0, 2.0 * om.z),
                    9 => V3::new(om.y, om.x, 0.0),
                    10 => V3::new(0.0, om.z, om.y),
                    _ => V3::new(om.z, 0.0, om.x),
                }
            };
            for (idx, mat) in &self.kg {
                let sj = loads[*idx];
                for k in 0..n {
                    let mut acc = 0.0;
                    for l in 0..n {
                        let v = mat[k * n + l];
                        acc += v * st.eta[l];
                        kmat[(6 + k) * nv + 6 + l] += sj * v;
                    }
                    if *idx < 3 {
                        for x in 0..3 {
                            kmat[(6 + k) * nv + 3 + x] += acc * sa[(*idx, x)];
                        }
                    } else if *idx >= 6 {
                        let d = dspin(*idx);
                        for x in 0..3 {
                            cmat[(6 + k) * nv + 3 + x] += acc * d[x];
                        }
                    }
                }
            }
        }
    }

    /// Mass matrix (6 + n square, row-major) at `(R, η)`.
    pub fn mass_matrix(&self, r: &M3, eta: &[f64], work: &mut FlexWork, out: &mut [f64]) {
        let n = self.n;
        let nv = 6 + n;
        let (s, j) = self.prepare(eta, work);
        out[..nv * nv].iter_mut().for_each(|x| *x = 0.0);
        let mxt = -(r * skew(&s));
        for a in 0..3 {
            out[a * nv + a] = self.mass;
            for b in 0..3 {
                out[a * nv + 3 + b] = mxt[(a, b)];
                out[(3 + b) * nv + a] = mxt[(a, b)];
                out[(3 + a) * nv + 3 + b] = j[(a, b)];
            }
        }
        for k in 0..n {
            let rs = r * self.s1[k];
            let c = work.c[k];
            for a in 0..3 {
                out[a * nv + 6 + k] = rs[a];
                out[(6 + k) * nv + a] = rs[a];
                out[(3 + a) * nv + 6 + k] = c[a];
                out[(6 + k) * nv + 3 + a] = c[a];
            }
            for l in 0..n {
                out[(6 + k) * nv + 6 + l] = self.mee[k * n + l];
            }
        }
    }

    /// Kinetic energy ½ vᵀ M v.
    pub fn kinetic_energy(
        &self,
        r: &M3,
        eta: &[f64],
        v: &[f64],
        work: &mut FlexWork,
        buf: &mut Vec<f64>,
    ) -> f64 {
        let nv = 6 + self.n;
        buf.resize(nv * nv, 0.0);
        self.mass_matrix(r, eta, work, buf);
        let mut e = 0.0;
        for a in 0..nv {
            for b in 0..nv {
                e += v[a] * buf[a * nv + b] * v[b];
            }
        }
        0.5 * e
    }

    /// Strain energy ½ ηᵀ K η.
    pub fn strain_energy(&self, eta: &[f64]) -> f64 {
        eta.iter().zip(&self.k).map(|(e, k)| 0.5 * k * e * e).sum()
    }

    /// Linear and angular momentum (world; angular about the world origin).
    pub fn momentum(&self, x: &V3, st: &FlexState<'_>, work: &mut FlexWork) -> (V3, V3) {
        let (s, j) = self.prepare(st.eta, work);
        let mut s1d = V3::zeros();
        let mut hm = V3::zeros();
        for k in 0..self.n {
            s1d += self.s1[k] * st.etad[k];
            hm += work.c[k] * st.etad[k];
        }
        let rt = st.r.transpose();
        let p_rel = st.r * (st.om.cross(&s) + s1d);
        let p = st.xd * self.mass + p_rel;
        let h = x.cross(&p) + st.r * (s.cross(&(rt * st.xd)) + j * st.om + hm);
        (p, h)
    }
}

/// A marker at an interface node of a flexible body: it translates and
/// rotates with the node's modal deformation.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexNodeMarker {
    /// Body slot index (for local perturbations).
    pub body: usize,
    /// Offset of the body in q.
    pub q_offset: usize,
    /// Offset of the body in v.
    pub v_offset: usize,
    /// Undeformed node position, body frame \[m\].
    pub p0: V3,
    /// Node translation per mode, body frame.
    pub phi_t: Vec<V3>,
    /// Node rotation per mode, body frame.
    pub phi_r: Vec<V3>,
    /// Marker orientation relative to the (rotated) node frame.
    pub r_local: M3,
}

impl FlexNodeMarker {
    fn eta<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[self.q_offset + 7..self.q_offset + 7 + self.phi_t.len()]
    }
    fn deformation(&self, eta: &[f64]) -> (V3, V3) {
        let mut u = self.p0;
        let mut th = V3::zeros();
        for (k, &e) in eta.iter().enumerate() {
            u += self.phi_t[k] * e;
            th += self.phi_r[k] * e;
        }
        (u, th)
    }
}

impl MarkerKinematics for FlexNodeMarker {
    fn pose(&self, q: &[f64]) -> Pose {
        let o = self.q_offset;
        let r = body_rotation(q, o);
        let (u, th) = self.deformation(self.eta(q));
        let e = exp_so3(&th).to_rotation_matrix().into_inner();
        Pose {
            p: V3::new(q[o], q[o + 1], q[o + 2]) + r * u,
            r: r * e * self.r_local,
        }
    }
    fn state(&self, q: &[f64], v: &[f64]) -> MarkerState {
        let o = self.q_offset;
        let r = body_rotation(q, o);
        let eta = self.eta(q);
        let (u, th) = self.deformation(eta);
        let e = exp_so3(&th).to_rotation_matrix().into_inner();
        let w = self.v_offset;
        let xd = V3::new(v[w], v[w + 1], v[w + 2]);
        let om = V3::new(v[w + 3], v[w + 4], v[w + 5]);
        let etad = &v[w + 6..w + 6 + self.phi_t.len()];
        let (ud, thd) = self.deformation_rate(etad);
        let t = tangent_operator(&th);
        MarkerState {
            pose: Pose {
                p: V3::new(q[o], q[o + 1], q[o + 2]) + r * u,
                r: r * e * self.r_local,
            },
            vel: xd + r * (om.cross(&u) + ud),
            omega: r * (om + e * t * thd),
        }
    }
    fn n_columns(&self) -> usize {
        6 + self.phi_t.len()
    }
    fn column(&self, q: &[f64], k: usize) -> JacobianColumn {
        if k < 3 {
            let mut e = V3::zeros();
            e[k] = 1.0;
            return JacobianColumn {
                dof: self.v_offset + k,
                lin: e,
                ang: V3::zeros(),
            };
        }
        let r = body_rotation(q, self.q_offset);
        let eta = self.eta(q);
        if k < 6 {
            let (u, _) = self.deformation(eta);
            let mut e = V3::zeros();
            e[k - 3] = 1.0;
            return JacobianColumn {
                dof: self.v_offset + k,
                lin: r * e.cross(&u),
                ang: r * e,
            };
        }
        let m = k - 6;
        let (_, th) = self.deformation(eta);
        let e = exp_so3(&th).to_rotation_matrix().into_inner();
        JacobianColumn {
            dof: self.v_offset + k,
            lin: r * self.phi_t[m],
            ang: r * e * tangent_operator(&th) * self.phi_r[m],
        }
    }
    fn pose_and_columns(&self, q: &[f64], cols: &mut [JacobianColumn]) -> Pose {
        let o = self.q_offset;
        let r = body_rotation(q, o);
        let (u, th) = self.deformation(self.eta(q));
        let e = exp_so3(&th).to_rotation_matrix().into_inner();
        let ret = r * e * tangent_operator(&th);
        for k in 0..3 {
            let mut ek = V3::zeros();
            ek[k] = 1.0;
            cols[k] = JacobianColumn {
                dof: self.v_offset + k,
                lin: ek,
                ang: V3::zeros(),
            };
            cols[3 + k] = JacobianColumn {
                dof: self.v_offset + 3 + k,
                lin: r * ek.cross(&u),
                ang: r * ek,
            };
        }
        for (m, c) in cols[6..].iter_mut().enumerate() {
            *c = JacobianColumn {
                dof: self.v_offset + 6 + m,
                lin: r * self.phi_t[m],
                ang: ret * self.phi_r[m],
            };
        }
        Pose {
            p: V3::new(q[o], q[o + 1], q[o + 2]) + r * u,
            r: r * e * self.r_local,
        }
    }
    fn body(&self) -> Option<usize> {
        Some(self.body)
    }
}

impl FlexNodeMarker {
    fn deformation_rate(&self, etad: &[f64]) -> (V3, V3) {
        let mut u = V3::zeros();
        let mut th = V3::zeros();
        for (k, &e) in etad.iter().enumerate() {
            u += self.phi_t[k] * e;
            th += self.phi_r[k] * e;
        }
        (u, th)
    }
}
