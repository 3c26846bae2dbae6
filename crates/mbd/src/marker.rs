//! Markers: frames attached to something that moves. Joints and force
//! elements act on markers only, so one joint serves any marker provider
//! (a rigid-body frame here; a flexible-body interface node later).

use crate::rotation::{Quat, M3, V3};

/// Index of a marker in its [`System`](crate::System).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct MarkerId(pub usize);

/// Position and orientation of a frame in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin, world frame \[m\].
    pub p: V3,
    /// Rotation local → world; its columns are the frame axes in world.
    pub r: M3,
}

impl Pose {
    /// Identity pose.
    pub fn identity() -> Self {
        Self {
            p: V3::zeros(),
            r: M3::identity(),
        }
    }
    /// A pose from origin and orientation.
    pub fn new(p: V3, q: Quat) -> Self {
        Self {
            p,
            r: q.to_rotation_matrix().into_inner(),
        }
    }
    /// Axis `k` (0 = x, 1 = y, 2 = z) in world.
    #[inline]
    pub fn axis(&self, k: usize) -> V3 {
        self.r.column(k).into_owned()
    }
}

/// Pose and velocity of a marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerState {
    /// Pose.
    pub pose: Pose,
    /// Origin velocity, world \[m/s\].
    pub vel: V3,
    /// Angular velocity, world \[rad/s\].
    pub omega: V3,
}

/// One column of a marker Jacobian: the velocity coordinate it belongs to,
/// and the marker's linear and angular velocity (world) per unit of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianColumn {
    /// Index into the system velocity vector.
    pub dof: usize,
    /// ∂(marker origin velocity)/∂v_dof, world.
    pub lin: V3,
    /// ∂(marker angular velocity)/∂v_dof, world.
    pub ang: V3,
}

/// Anything that can supply a marker's pose, velocity and Jacobian from the
/// system state. Small displacements of the marker are written
/// `(δp, δφ)` in world axes, with `R ← exp(δφ̂) R`; the Jacobian maps
/// tangent-space velocities onto marker twists, and (as tangent
/// perturbations) configuration changes onto `(δp, δφ)`.
pub trait MarkerKinematics: Send + Sync + core::fmt::Debug {
    /// Pose from the configuration.
    fn pose(&self, q: &[f64]) -> Pose;
    /// Pose and velocity.
    fn state(&self, q: &[f64], v: &[f64]) -> MarkerState;
    /// Number of Jacobian columns (0 for a fixed frame).
    fn n_columns(&self) -> usize;
    /// Jacobian column `k < n_columns()`.
    fn column(&self, q: &[f64], k: usize) -> JacobianColumn;
    /// The pose and all `n_columns()` Jacobian columns (into `cols`) at
    /// once; a marker overrides it to share the work of its columns (the
    /// body rotation, the deformation field). The state at velocity `v` is
    /// `J v` of these columns.
    fn pose_and_columns(&self, q: &[f64], cols: &mut [JacobianColumn]) -> Pose {
        for (k, c) in cols.iter_mut().enumerate() {
            *c = self.column(q, k);
        }
        self.pose(q)
    }
    /// Rigid body whose configuration this marker depends on, if any (used
    /// to perturb configurations locally).
    fn body(&self) -> Option<usize>;
}

/// A frame fixed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundMarker {
    /// Its pose.
    pub pose: Pose,
}

impl MarkerKinematics for GroundMarker {
    fn pose(&self, _q: &[f64]) -> Pose {
        self.pose
    }
    fn state(&self, _q: &[f64], _v: &[f64]) -> MarkerState {
        MarkerState {
            pose: self.pose,
            vel: V3::zeros(),
            omega: V3::zeros(),
        }
    }
    fn n_columns(&self) -> usize {
        0
    }
    fn column(&self, _q: &[f64], _k: usize) -> JacobianColumn {
        JacobianColumn {
            dof: 0,
            lin: V3::zeros(),
            ang: V3::zeros(),
        }
    }
    fn body(&self) -> Option<usize> {
        None
    }
}

/// A frame fixed on a rigid body: `p = x + R p_local`, `R_m = R R_local`.
/// The body's configuration is `[x (3), quaternion w, i, j, k (4)]` at
/// `q_offset`, its velocity `[ẋ world (3), Ω body (3)]` at `v_offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMarker {
    /// Body index.
    pub body: usize,
    /// Offset of the body in q.
    pub q_offset: usize,
    /// Offset of the body in v.
    pub v_offset: usize,
    /// Origin in body (centre-of-mass) frame \[m\].
    pub p_local: V3,
    /// Orientation relative to the body frame.
    pub r_local: M3,
}

/// Body attitude from its quaternion slot.
#[inline]
pub fn body_rotation(q: &[f64], q_offset: usize) -> M3 {
    let o = q_offset + 3;
    let quat = nalgebra::Quaternion::new(q[o], q[o + 1], q[o + 2], q[o + 3]);
    Quat::new_unchecked(quat).to_rotation_matrix().into_inner()
}

impl MarkerKinematics for BodyMarker {
    fn pose(&self, q: &[f64]) -> Pose {
        let o = self.q_offset;
        let r = body_rotation(q, o);
        Pose {
            p: V3::new(q[o], q[o + 1], q[o + 2]) + r * self.p_local,
            r: r * self.r_local,
        }
    }
    fn state(&self, q: &[f64], v: &[f64]) -> MarkerState {
        let o = self.q_offset;
        let r = body_rotation(q, o);
        let w = self.v_offset;
        let xd = V3::new(v[w], v[w + 1], v[w + 2]);
        let om = V3::new(v[w + 3], v[w + 4], v[w + 5]);
        MarkerState {
            pose: Pose {
                p: V3::new(q[o], q[o + 1], q[o + 2]) + r * self.p_local,
                r: r * self.r_local,
            },
            vel: xd + r * om.cross(&self.p_local),
            omega: r * om,
        }
    }
    fn n_columns(&self) -> usize {
        6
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
        let mut e = V3::zeros();
        e[k - 3] = 1.0;
        JacobianColumn {
            dof: self.v_offset + k,
            lin: r * e.cross(&self.p_local),
            ang: r * e,
        }
    }
    fn pose_and_columns(&self, q: &[f64], cols: &mut [JacobianColumn]) -> Pose {
        let o = self.q_offset;
        let r = body_rotation(q, o);
        for k in 0..3 {
            let mut e = V3::zeros();
            e[k] = 1.0;
            cols[k] = JacobianColumn {
                dof: self.v_offset + k,
                lin: e,
                ang: V3::zeros(),
            };
            let a = r.column(k).into_owned();
            cols[3 + k] = JacobianColumn {
                dof: self.v_offset + 3 + k,
                lin: r * e.cross(&self.p_local),
                ang: a,
            };
        }
        Pose {
            p: V3::new(q[o], q[o + 1], q[o + 2]) + r * self.p_local,
            r: r * self.r_local,
        }
    }
    fn body(&self) -> Option<usize> {
        Some(self.body)
    }
}
