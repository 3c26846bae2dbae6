//! A gear mesh as a force element of `clonk_mbd`.
//!
//! The element acts on four markers: for each gear a reference marker on
//! the part that carries its bearing (the housing, or the ground) and a
//! marker on the gear body, both with z along the gear's axis and equal
//! orientation in the reference configuration. The shaft angle φ of each
//! gear is the twist of its body marker about the reference marker's z
//! (`atan2(x_b·y_r, x_b·x_r)`, as the joints of `clonk_mbd` measure it) and
//! ω its relative rate. [`GearMesh::evaluate_into`] gives the mesh torques
//! T1 = −R1 F, T2 = R2 F; they act as pure torques about z on the gear
//! markers with the reactions on the reference markers. The line-of-action
//! force itself is carried by the bearings through the revolute joints of
//! the solver (the torsional reading of a mesh; [`GearMesh::spatial`] keeps
//! the 3-D wrench for bearing-load outputs).
//!
//! The Jacobian is in closed form (the twist gradients and the rotation of
//! the reference axis under the torque), checked against the central
//! differences of `clonk_mbd::force::fd_wrench_jacobian` in the tests.
//!
//! [`MeshFriction`] is the final-drive dry friction of seed 000 eq. 3:
//! T_f = −μ |T_gear| tanh(ω/ω_r) on one gear's bearing, with T_gear the
//! mesh torque on that gear, on the same four markers.
//!
//! Angles: φ is wrapped to (−π, π]; a toothed mesh (one with a stiffness
//! curve and a tooth count) takes its deflection x to the nearest tooth pair
//! ([`GearMesh::base_pitch`]), so a spinning driveline's wrapping shaft
//! angles leave it unchanged. A lash mesh given by radii has no pitch and
//! serves meshes whose angles stay within half a turn (the seed-000 rig).
//! Gaps: the contact memory
//! (impact speed of the episode) is held at its default, so a restitution
//! below 1 uses the law's reference impact speed.

use crate::contact::ContactMemory;
use crate::mesh::{GearMesh, MeshInput, MeshOutput};
use clonk_mbd::force::ForceElement;
use clonk_mbd::marker::{MarkerId, MarkerState};
use clonk_mbd::rotation::{skew, M3, V3};
use clonk_mbd::Wrench;

/// Twist of `b` about `r`'s z axis, its rate, and the gradients of the
/// angle with respect to the small rotations δφ_r, δφ_b (world) and of the
/// rate with respect to δφ_r (the axis turns with the reference marker).
#[derive(Clone, Copy, Debug)]
struct Twist {
    phi: f64,
    omega: f64,
    z: V3,
    dphi_dr: V3,
    dphi_db: V3,
    domega_dr: V3,
}

fn twist(r: &MarkerState, b: &MarkerState) -> Twist {
    let (xr, yr, z, xb) = (
        r.pose.axis(0),
        r.pose.axis(1),
        r.pose.axis(2),
        b.pose.axis(0),
    );
    let s = xb.dot(&yr);
    let c = xb.dot(&xr);
    let n = s * s + c * c;
    // δs = δφ_b·(x_b × y_r) + δφ_r·(y_r × x_b), likewise δc.
    let gb = (xb.cross(&yr) * c - xb.cross(&xr) * s) / n;
    let dw = b.omega - r.omega;
    Twist {
        phi: s.atan2(c),
        omega: dw.dot(&z),
        z,
        dphi_dr: -gb,
        dphi_db: gb,
        domega_dr: z.cross(&dw),
    }
}

/// A gear mesh between two gears on bearings, as a `clonk_mbd` force element.
#[derive(Clone, Debug)]
pub struct GearPairElement {
    name: String,
    /// `[pinion reference, pinion, wheel reference, wheel]`.
    markers: [MarkerId; 4],
    /// The mesh law.
    pub mesh: GearMesh,
    /// Contact memory used in every evaluation.
    pub memory: ContactMemory,
}

impl GearPairElement {
    /// The mesh `mesh` between the pinion (marker `pinion` on the gear,
    /// `pinion_ref` on its bearing part) and the wheel.
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        pinion_ref: MarkerId,
        pinion: MarkerId,
        wheel_ref: MarkerId,
        wheel: MarkerId,
        mesh: GearMesh,
    ) -> Self {
        Self {
            name: name.into(),
            markers: [pinion_ref, pinion, wheel_ref, wheel],
            mesh,
            memory: ContactMemory::default(),
        }
    }

    /// Shaft angles and rates read from the four marker states.
    pub fn input(states: &[MarkerState]) -> MeshInput {
        let p = twist(&states[0], &states[1]);
        let w = twist(&states[2], &states[3]);
        MeshInput {
            phi: [p.phi, w.phi],
            omega: [p.omega, w.omega],
        }
    }

    /// The full mesh evaluation (force, torques, deflection, state) at the
    /// four marker states.
    pub fn evaluate(&self, states: &[MarkerState]) -> MeshOutput {
        let mut out = MeshOutput::default();
        self.mesh
            .evaluate_into(&Self::input(states), &self.memory, &mut out);
        out
    }
}

/// Shaft torques on the two gears and their partial derivatives.
#[derive(Clone, Copy, Debug)]
struct ShaftTorques {
    /// T_g (N·m).
    torque: [f64; 2],
    /// ∂T_g/∂φ_h, row g.
    dphi: [[f64; 2]; 2],
    /// ∂T_g/∂ω_h, row g.
    domega: [[f64; 2]; 2],
}

impl ShaftTorques {
    fn of_mesh(o: &MeshOutput) -> Self {
        Self {
            torque: o.torque,
            dphi: o.dtorque_dphi,
            domega: o.dtorque_domega,
        }
    }
}

/// Writes the wrench Jacobian of torques `T_g z_g` on gear markers (1, 3)
/// with reactions on reference markers (0, 2), scaled by the integrator's
/// coefficients `c_k` (position) and `c_c` (velocity).
fn torque_jacobian(tw: &[Twist; 2], t: &ShaftTorques, c_k: f64, c_c: f64, out: &mut [f64]) {
    let (torque, dt_dphi, dt_domega) = (t.torque, t.dphi, t.domega);
    let n = 24;
    out[..n * n].iter_mut().for_each(|x| *x = 0.0);
    // Gradient of φ_h and ω_h with respect to each marker's (δp, δφ, v, ω).
    // Returns (∂/∂δφ, ∂/∂ω) of quantity `h` at marker `m`.
    let grads = |h: usize, m: usize| -> (V3, V3, V3) {
        // (dφ/dδφ_m, dω/dδφ_m, dω/dω_m)
        let t = &tw[h];
        if m == 2 * h {
            (t.dphi_dr, t.domega_dr, -t.z)
        } else if m == 2 * h + 1 {
            (t.dphi_db, V3::zeros(), t.z)
        } else {
            (V3::zeros(), V3::zeros(), V3::zeros())
        }
    };
    for g in 0..2 {
        let z = tw[g].z;
        for (a, sign) in [(2 * g, -1.0), (2 * g + 1, 1.0)] {
            // W_a = sign T_g z_g (torque rows 3..6 of marker a).
            for b in 0..4 {
                let mut d_rot = V3::zeros(); // ∂T_g/∂δφ_b
                let mut d_w = V3::zeros(); // ∂T_g/∂ω_b
                for h in 0..2 {
                    let (dphi, domega_rot, domega_w) = grads(h, b);
                    d_rot += dphi * dt_dphi[g][h] + domega_rot * dt_domega[g][h];
                    d_w += domega_w * dt_domega[g][h];
                }
                // ∂(T z)/∂δφ_b = z ⊗ ∂T/∂δφ_b + T ∂z/∂δφ_b, ∂z/∂δφ_r = −ẑ.
                let mut m_rot: M3 = z * d_rot.transpose();
                if b == 2 * g {
                    m_rot -= skew(&z) * torque[g];
                }
                let m_w: M3 = z * d_w.transpose();
                for r in 0..3 {
                    for c in 0..3 {
                        let row = (6 * a + 3 + r) * n;
                        out[row + 6 * b + 3 + c] -= sign * c_k * m_rot[(r, c)];
                        out[row + 6 * b + 3 + c] -= sign * c_c * m_w[(r, c)];
                    }
                }
            }
        }
    }
}

impl ForceElement for GearPairElement {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, _t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let o = self.evaluate(s);
        for g in 0..2 {
            let z = s[2 * g].pose.axis(2);
            let tq = z * o.torque[g];
            out[2 * g] = Wrench {
                force: V3::zeros(),
                torque: -tq,
            };
            out[2 * g + 1] = Wrench {
                force: V3::zeros(),
                torque: tq,
            };
        }
    }
    fn jacobian(&self, _t: f64, s: &[MarkerState], c_k: f64, c_c: f64, out: &mut [f64]) {
        let tw = [twist(&s[0], &s[1]), twist(&s[2], &s[3])];
        let input = MeshInput {
            phi: [tw[0].phi, tw[1].phi],
            omega: [tw[0].omega, tw[1].omega],
        };
        let mut o = MeshOutput::default();
        self.mesh.evaluate_into(&input, &self.memory, &mut o);
        torque_jacobian(&tw, &ShaftTorques::of_mesh(&o), c_k, c_c, out);
    }
}

/// Which gear of a pair a bearing friction acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GearSide {
    /// The pinion (index 0).
    Pinion,
    /// The wheel (index 1).
    Wheel,
}

/// Load-dependent dry friction on one gear's bearing (seed 000 eq. 3):
/// `T_f = −μ |T_g| tanh(ω_g / ω_r)` about the gear axis, T_g the mesh
/// torque on that gear, ω_g its rate relative to its reference marker.
#[derive(Clone, Debug)]
pub struct MeshFriction {
    name: String,
    markers: [MarkerId; 4],
    /// The mesh whose load sets the friction level.
    pub mesh: GearMesh,
    /// The gear whose bearing carries the friction.
    pub side: GearSide,
    /// Kinetic coefficient μ_k.
    pub coefficient: f64,
    /// Regularisation rate ω_r of the tanh (rad/s); seed 000 uses 1/500.
    pub smoothing: f64,
}

impl MeshFriction {
    /// Friction on `side` of the pair on the markers of [`GearPairElement`].
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        markers: [MarkerId; 4],
        mesh: GearMesh,
        side: GearSide,
        coefficient: f64,
        smoothing: f64,
    ) -> Self {
        Self {
            name: name.into(),
            markers,
            mesh,
            side,
            coefficient,
            smoothing,
        }
    }

    /// Friction torque on the gear about its axis (N m) and the mesh output.
    pub fn torque(&self, s: &[MarkerState]) -> (f64, MeshOutput) {
        let mut o = MeshOutput::default();
        self.mesh.evaluate_into(
            &GearPairElement::input(s),
            &ContactMemory::default(),
            &mut o,
        );
        let g = match self.side {
            GearSide::Pinion => 0,
            GearSide::Wheel => 1,
        };
        let w = twist(&s[2 * g], &s[2 * g + 1]).omega;
        (
            -self.coefficient * o.torque[g].abs() * (w / self.smoothing).tanh(),
            o,
        )
    }
}

impl ForceElement for MeshFriction {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, _t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let (tf, _) = self.torque(s);
        let g = match self.side {
            GearSide::Pinion => 0,
            GearSide::Wheel => 1,
        };
        for w in out.iter_mut().take(4) {
            *w = Wrench::default();
        }
        let tq = s[2 * g].pose.axis(2) * tf;
        out[2 * g] = Wrench {
            force: V3::zeros(),
            torque: -tq,
        };
        out[2 * g + 1] = Wrench {
            force: V3::zeros(),
            torque: tq,
        };
    }
    fn jacobian(&self, _t: f64, s: &[MarkerState], c_k: f64, c_c: f64, out: &mut [f64]) {
        let tw = [twist(&s[0], &s[1]), twist(&s[2], &s[3])];
        let input = MeshInput {
            phi: [tw[0].phi, tw[1].phi],
            omega: [tw[0].omega, tw[1].omega],
        };
        let mut o = MeshOutput::default();
        self.mesh
            .evaluate_into(&input, &ContactMemory::default(), &mut o);
        let g = match self.side {
            GearSide::Pinion => 0,
            GearSide::Wheel => 1,
        };
        // T_f = −μ |T_g| th(ω_g/ω_r).
        let th = (tw[g].omega / self.smoothing).tanh();
        let sg = if o.torque[g] == 0.0 {
            0.0
        } else {
            o.torque[g].signum()
        };
        let mu = self.coefficient;
        let mut torque = [0.0; 2];
        let mut dphi = [[0.0; 2]; 2];
        let mut domega = [[0.0; 2]; 2];
        torque[g] = -mu * o.torque[g].abs() * th;
        for h in 0..2 {
            dphi[g][h] = -mu * sg * o.dtorque_dphi[g][h] * th;
            domega[g][h] = -mu * sg * o.dtorque_domega[g][h] * th;
        }
        domega[g][g] -= mu * o.torque[g].abs() * (1.0 - th * th) / self.smoothing;
        let friction = ShaftTorques {
            torque,
            dphi,
            domega,
        };
        torque_jacobian(&tw, &friction, c_k, c_c, out);
    }
}
