//! A planar pendulum chain of rigid links on revolute joints: the scaling
//! problem of the benches (one step of a 10-, 100-, 1000-body chain) and
//! of the peer comparison with Exudyn (`benches/peers/exudyn_chain.py`
//! builds the same model).
//!
//! Link k (k = 0…n−1) is a bar of length `link_length` and square section
//! `width` along world x, centre at ((k + ½) l, 0, 0) at t = 0; link 0 is
//! pinned to the ground at the origin, link k to link k − 1 at x = k l; all
//! joint axes along world z; gravity −9.81 along y; released from rest in
//! the horizontal position.

use crate::error::Result;
use crate::rotation::{Quat, V3};
use crate::system::{BodyId, RigidBody, System};
use crate::JointKind;

/// The pendulum chain's parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PendulumChain {
    /// Number of links.
    pub n: usize,
    /// Link length \[m\].
    pub link_length: f64,
    /// Side of the square cross-section \[m\].
    pub width: f64,
    /// Link mass \[kg\].
    pub link_mass: f64,
}

impl Default for PendulumChain {
    fn default() -> Self {
        Self {
            n: 10,
            link_length: 0.1,
            width: 0.01,
            link_mass: 0.1,
        }
    }
}

impl PendulumChain {
    /// A chain of `n` default links.
    #[must_use]
    pub fn with_links(n: usize) -> Self {
        Self {
            n,
            ..Self::default()
        }
    }

    /// Builds the system; returns it with the links' ids.
    pub fn build(&self) -> Result<(System, Vec<BodyId>)> {
        let (l, w, m) = (self.link_length, self.width, self.link_mass);
        let ixx = m * (w * w + w * w) / 12.0;
        let iyy = m * (l * l + w * w) / 12.0;
        let mut sys = System::new(V3::new(0.0, -9.81, 0.0));
        let mut prev = sys.ground_marker(V3::zeros(), Quat::identity());
        let mut ids = Vec::with_capacity(self.n);
        for k in 0..self.n {
            let b = sys.add_body(
                RigidBody::new(format!("link{k}"), m, [ixx, iyy, iyy])
                    .at(V3::new((k as f64 + 0.5) * l, 0.0, 0.0), Quat::identity()),
            )?;
            let left = sys.body_marker(b, V3::new(-0.5 * l, 0.0, 0.0), Quat::identity())?;
            sys.add_joint(&format!("pin{k}"), JointKind::Revolute, prev, left)?;
            prev = sys.body_marker(b, V3::new(0.5 * l, 0.0, 0.0), Quat::identity())?;
            ids.push(b);
        }
        Ok((sys, ids))
    }
}
