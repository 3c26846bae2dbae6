//! Constraints on markers: the joint library, prescribed motion and the
//! revolute coupler.
//!
//! A constraint sees only the poses of its markers. It returns its
//! equations Φ, their explicit time derivative Φ_t and, per equation and
//! marker, the gradient with respect to the marker displacement
//! `(δp, δφ)` (world axes). The system maps these through the marker
//! Jacobians onto the velocity coordinates.

use crate::law::TimeLaw;
use crate::marker::{MarkerId, Pose};
use crate::rotation::V3;

/// Most equations one constraint may have.
pub const MAX_EQ: usize = 6;
/// Most markers one constraint may act on.
pub const MAX_MARKERS: usize = 4;

/// Gradient of one equation with respect to one marker's displacement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerGradient {
    /// ∂Φ/∂δp (world).
    pub dp: V3,
    /// ∂Φ/∂δφ (world).
    pub dphi: V3,
}

impl Default for MarkerGradient {
    fn default() -> Self {
        Self {
            dp: V3::zeros(),
            dphi: V3::zeros(),
        }
    }
}

/// Output of [`Constraint::evaluate`].
#[derive(Debug, Clone, Copy, Default)]
pub struct ConstraintEval {
    /// Equation values.
    pub phi: [f64; MAX_EQ],
    /// Explicit time derivatives.
    pub phi_t: [f64; MAX_EQ],
    /// `grad[k][m]`: gradient of equation k w.r.t. marker m.
    pub grad: [[MarkerGradient; MAX_MARKERS]; MAX_EQ],
}

/// An algebraic constraint on up to [`MAX_MARKERS`] markers.
pub trait Constraint: Send + Sync + core::fmt::Debug {
    /// Unique name (used in reports and errors).
    fn name(&self) -> &str;
    /// The markers it acts on.
    fn markers(&self) -> &[MarkerId];
    /// Number of equations (≤ [`MAX_EQ`]).
    fn n_eq(&self) -> usize;
    /// Short name of equation `k`, e.g. `"translation y"`.
    fn equation_label(&self, k: usize) -> &'static str;
    /// Φ, Φ_t and gradients at time `t` for the marker poses `poses`
    /// (ordered as [`Constraint::markers`]).
    fn evaluate(&self, t: f64, poses: &[Pose], out: &mut ConstraintEval);
    /// Called after every accepted step with the current poses (to follow
    /// revolutions of unwrapped angles).
    fn accept(&mut self, poses: &[Pose]) {
        let _ = poses;
    }
}

/// One scalar equation between markers i and j, in closed form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    /// `a_i · (p_j − p_i) = 0` with `a_i` axis `k` of marker i: the origins
    /// coincide along that axis.
    Offset(usize),
    /// `a_i · b_j = 0`, axis `a` of marker i perpendicular to axis `b` of
    /// marker j.
    Perpendicular(usize, usize),
}

impl Primitive {
    fn label(self) -> &'static str {
        match self {
            Primitive::Offset(0) => "translation x",
            Primitive::Offset(1) => "translation y",
            Primitive::Offset(_) => "translation z",
            Primitive::Perpendicular(a, b) => match (a, b) {
                (0, 2) => "rotation about y (x_i ⊥ z_j)",
                (1, 2) => "rotation about x (y_i ⊥ z_j)",
                (0, 1) => "rotation about z (x_i ⊥ y_j)",
                _ => "rotation (axis pair)",
            },
        }
    }

    fn eval(self, pi: &Pose, pj: &Pose) -> (f64, [MarkerGradient; 2]) {
        match self {
            Primitive::Offset(k) => {
                let a = pi.axis(k);
                let d = pj.p - pi.p;
                (
                    a.dot(&d),
                    [
                        MarkerGradient {
                            dp: -a,
                            dphi: a.cross(&d),
                        },
                        MarkerGradient {
                            dp: a,
                            dphi: V3::zeros(),
                        },
                    ],
                )
            }
            Primitive::Perpendicular(ka, kb) => {
                let a = pi.axis(ka);
                let b = pj.axis(kb);
                let axb = a.cross(&b);
                (
                    a.dot(&b),
                    [
                        MarkerGradient {
                            dp: V3::zeros(),
                            dphi: axb,
                        },
                        MarkerGradient {
                            dp: V3::zeros(),
                            dphi: -axb,
                        },
                    ],
                )
            }
        }
    }
}

/// Kinds of the joint library, each a fixed set of [`Primitive`]s between
/// marker i and marker j (which coincide in the assembled position; the
/// joint axis is the z axis of the markers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum JointKind {
    /// All six relative motions locked.
    Fixed,
    /// Rotation about z free.
    Revolute,
    /// Translation along z free.
    Translational,
    /// Rotation about and translation along z free.
    Cylindrical,
    /// All rotations free.
    Spherical,
    /// Hooke joint: the cross has arms along x of marker i and y of marker
    /// j; both shaft axes are the markers' z axes.
    Universal,
    /// Motion in the x–y plane of marker i and rotation about its z free.
    Planar,
}

impl JointKind {
    /// The primitives of this kind.
    pub fn primitives(self) -> &'static [Primitive] {
        use Primitive::*;
        match self {
            JointKind::Fixed => &[
                Offset(0),
                Offset(1),
                Offset(2),
                Perpendicular(0, 2),
                Perpendicular(1, 2),
                Perpendicular(0, 1),
            ],
            JointKind::Revolute => &[
                Offset(0),
                Offset(1),
                Offset(2),
                Perpendicular(0, 2),
                Perpendicular(1, 2),
            ],
            JointKind::Translational => &[
                Offset(0),
                Offset(1),
                Perpendicular(0, 2),
                Perpendicular(1, 2),
                Perpendicular(0, 1),
            ],
            JointKind::Cylindrical => &[
                Offset(0),
                Offset(1),
                Perpendicular(0, 2),
                Perpendicular(1, 2),
            ],
            JointKind::Spherical => &[Offset(0), Offset(1), Offset(2)],
            JointKind::Universal => &[Offset(0), Offset(1), Offset(2), Perpendicular(0, 1)],
            JointKind::Planar => &[Offset(2), Perpendicular(0, 2), Perpendicular(1, 2)],
        }
    }
}

/// A joint of the library between two markers.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    name: String,
    kind: JointKind,
    markers: [MarkerId; 2],
}

impl Joint {
    /// A joint of `kind` from marker `i` to marker `j`.
    #[must_use]
    pub fn new(name: impl Into<String>, kind: JointKind, i: MarkerId, j: MarkerId) -> Self {
        Self {
            name: name.into(),
            kind,
            markers: [i, j],
        }
    }
    /// Its kind.
    pub fn kind(&self) -> JointKind {
        self.kind
    }
}

impl Constraint for Joint {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn n_eq(&self) -> usize {
        self.kind.primitives().len()
    }
    fn equation_label(&self, k: usize) -> &'static str {
        self.kind.primitives()[k].label()
    }
    fn evaluate(&self, _t: f64, poses: &[Pose], out: &mut ConstraintEval) {
        for (k, prim) in self.kind.primitives().iter().enumerate() {
            let (phi, g) = prim.eval(&poses[0], &poses[1]);
            out.phi[k] = phi;
            out.phi_t[k] = 0.0;
            out.grad[k][0] = g[0];
            out.grad[k][1] = g[1];
        }
    }
}

/// Angle of marker j's x axis about marker i's z axis,
/// `θ = atan2(x_j·y_i, x_j·x_i)`, with its gradient (i, j).
fn relative_angle(pi: &Pose, pj: &Pose) -> (f64, [MarkerGradient; 2]) {
    let (xi, yi, xj) = (pi.axis(0), pi.axis(1), pj.axis(0));
    let s = xj.dot(&yi);
    let c = xj.dot(&xi);
    // δs = δφ_j·(x_j × y_i) + δφ_i·(y_i × x_j), likewise δc.
    let ds_j = xj.cross(&yi);
    let dc_j = xj.cross(&xi);
    let n = s * s + c * c;
    let gj = (ds_j * c - dc_j * s) / n;
    (
        s.atan2(c),
        [
            MarkerGradient {
                dp: V3::zeros(),
                dphi: -gj,
            },
            MarkerGradient {
                dp: V3::zeros(),
                dphi: gj,
            },
        ],
    )
}

/// Prescribed rotation: the angle of marker j about marker i's z axis
/// follows `law(t)`. Written `x_j · (cos θ_p y_i − sin θ_p x_i) = 0`, i.e.
/// `sin(θ − θ_p) = 0`, smooth at any number of revolutions. Use it with a
/// revolute (or cylindrical) joint on the same markers.
#[derive(Debug)]
pub struct PrescribedRotation {
    name: String,
    markers: [MarkerId; 2],
    law: Box<dyn TimeLaw>,
}

impl PrescribedRotation {
    /// Marker j turns relative to marker i by `law(t)` \[rad\].
    #[must_use]
    pub fn new(name: impl Into<String>, i: MarkerId, j: MarkerId, law: Box<dyn TimeLaw>) -> Self {
        Self {
            name: name.into(),
            markers: [i, j],
            law,
        }
    }
}

impl Constraint for PrescribedRotation {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn n_eq(&self) -> usize {
        1
    }
    fn equation_label(&self, _k: usize) -> &'static str {
        "prescribed rotation about z"
    }
    fn evaluate(&self, t: f64, poses: &[Pose], out: &mut ConstraintEval) {
        let (pi, pj) = (&poses[0], &poses[1]);
        let th = self.law.value(t);
        let (xi, yi, xj) = (pi.axis(0), pi.axis(1), pj.axis(0));
        let c = yi * th.cos() - xi * th.sin();
        out.phi[0] = xj.dot(&c);
        out.phi_t[0] = -xj.dot(&(yi * th.sin() + xi * th.cos())) * self.law.rate(t);
        out.grad[0][0] = MarkerGradient {
            dp: V3::zeros(),
            dphi: c.cross(&xj),
        };
        out.grad[0][1] = MarkerGradient {
            dp: V3::zeros(),
            dphi: xj.cross(&c),
        };
    }
}

/// Couples two revolute joints: `θ_b − ratio · θ_a = offset`, with each θ
/// the unwrapped angle of the joint's marker j about its marker i's z axis.
/// Markers: `[a_i, a_j, b_i, b_j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupler {
    name: String,
    markers: [MarkerId; 4],
    ratio: f64,
    offset: f64,
    reference: [f64; 2],
}

impl Coupler {
    /// Couples joint a (markers `a`) to joint b (markers `b`) with
    /// `θ_b = ratio θ_a + offset`. The unwrapping references start at the
    /// given current angles `theta_a`, `theta_b`.
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        a: [MarkerId; 2],
        b: [MarkerId; 2],
        ratio: f64,
        offset: f64,
    ) -> Self {
        Self {
            name: name.into(),
            markers: [a[0], a[1], b[0], b[1]],
            ratio,
            offset,
            reference: [0.0; 2],
        }
    }

    /// Sets the unwrapping references (current angles of joints a and b).
    pub fn set_reference(&mut self, theta_a: f64, theta_b: f64) {
        self.reference = [theta_a, theta_b];
    }

    /// The representative of `wrapped` (mod 2π) nearest to `reference`.
    fn unwrapped(reference: f64, wrapped: f64) -> f64 {
        let two_pi = 2.0 * core::f64::consts::PI;
        let d = (wrapped - reference).rem_euclid(two_pi);
        reference
            + if d > core::f64::consts::PI {
                d - two_pi
            } else {
                d
            }
    }

    /// Unwrapped angles of joints a and b.
    pub fn angles(&self, poses: &[Pose]) -> [f64; 2] {
        let (ta, _) = relative_angle(&poses[0], &poses[1]);
        let (tb, _) = relative_angle(&poses[2], &poses[3]);
        [
            Self::unwrapped(self.reference[0], ta),
            Self::unwrapped(self.reference[1], tb),
        ]
    }
}

impl Constraint for Coupler {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn n_eq(&self) -> usize {
        1
    }
    fn equation_label(&self, _k: usize) -> &'static str {
        "coupled rotation"
    }
    fn evaluate(&self, _t: f64, poses: &[Pose], out: &mut ConstraintEval) {
        let (_, ga) = relative_angle(&poses[0], &poses[1]);
        let (_, gb) = relative_angle(&poses[2], &poses[3]);
        let [ta, tb] = self.angles(poses);
        out.phi[0] = tb - self.ratio * ta - self.offset;
        out.phi_t[0] = 0.0;
        out.grad[0][0] = MarkerGradient {
            dp: V3::zeros(),
            dphi: -ga[0].dphi * self.ratio,
        };
        out.grad[0][1] = MarkerGradient {
            dp: V3::zeros(),
            dphi: -ga[1].dphi * self.ratio,
        };
        out.grad[0][2] = gb[0];
        out.grad[0][3] = gb[1];
    }
    fn accept(&mut self, poses: &[Pose]) {
        self.reference = self.angles(poses);
    }
}
