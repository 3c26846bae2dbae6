//! SO(3) helpers: hat map, exponential, tangent operator.
//!
//! Rigid-body orientations are unit quaternions updated on the group,
//! `R ← R exp(ψ̂)` with ψ in the body frame, never by adding increments
//! to parameters; so a body spinning at any rate keeps an exactly
//! orthonormal attitude and no parameterisation singularity appears.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// 3-vector.
pub type V3 = Vector3<f64>;
/// 3 × 3 matrix.
pub type M3 = Matrix3<f64>;
/// Unit quaternion (orientation).
pub type Quat = UnitQuaternion<f64>;

/// Hat map: `skew(a) b = a × b`.
#[inline]
pub fn skew(a: &V3) -> M3 {
    M3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Exponential map of so(3) as a unit quaternion (exact for any angle).
#[inline]
pub fn exp_so3(psi: &V3) -> Quat {
    UnitQuaternion::from_scaled_axis(*psi)
}

/// Tangent operator `T(ψ)` of SO(3): `exp(ψ + δ) = exp(ψ) exp(T(ψ) δ) + O(δ²)`,
/// `T(ψ) = I − (1 − cos φ)/φ² ψ̂ + (φ − sin φ)/φ³ ψ̂²`, φ = |ψ|.
pub fn tangent_operator(psi: &V3) -> M3 {
    let phi = psi.norm();
    let s = skew(psi);
    let (a, b) = if phi < 1e-4 {
        let p2 = phi * phi;
        (0.5 - p2 / 24.0, 1.0 / 6.0 - p2 / 120.0)
    } else {
        (
            (1.0 - phi.cos()) / (phi * phi),
            (phi - phi.sin()) / (phi * phi * phi),
        )
    };
    M3::identity() - s * a + s * s * b
}
