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

/// Rotation vector θ = log(R) of a rotation matrix, robust at every angle:
/// through the quaternion (Shepperd's method, so a matrix a few ulps off
/// orthogonal is fine) and `θ = 2 atan2(|v|, w) v / |v|` with the
/// small-angle limit `2 v / w`, so that angles of 1e-12 rad keep their
/// size (a trace-based `acos` gives NaN or 0 there, and differences of
/// the bushing's torque would be lost).
pub fn log_so3(r: &M3) -> V3 {
    let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*r));
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let n = v.norm();
    if n < 1e-8 {
        v * (2.0 / w)
    } else {
        v * (2.0 * n.atan2(w) / n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_so3_inverts_the_exponential() {
        // Reference: exp(θ̂) built by the quaternion exponential, the
        // defining property log(exp(θ)) = θ for |θ| < π.
        for theta in [
            V3::new(1e-13, -2e-13, 3e-13),
            V3::new(1e-7, 0.0, -2e-7),
            V3::new(0.3, -0.2, 0.1),
            V3::new(0.0, 3.0, 0.0),
        ] {
            let r = exp_so3(&theta).to_rotation_matrix().into_inner();
            let back = log_so3(&r);
            let err = (back - theta).norm() / theta.norm();
            assert!(err < 1e-9, "θ = {theta:?}: log gives {back:?} ({err:e})");
        }
        // A matrix a few ulps off orthogonal at the identity (trace > 3).
        let mut r = M3::identity();
        r[(0, 0)] += 4.0 * f64::EPSILON;
        assert!(log_so3(&r).iter().all(|x| x.is_finite() && x.abs() < 1e-15));
    }
}
