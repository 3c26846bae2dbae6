//! Geometry that needs no file: the inertia check, rotations, and marker
//! positions at the reference configuration.

use crate::model::{MarkerRef, Mat3, Part};

/// Inertia tensor check: symmetric positive semi-definite principal
/// moments obeying the triangle inequality I₁ ≤ I₂ + I₃ (a rigid body's
/// mass distribution forces it).
pub fn check_inertia(i: &Mat3) -> Result<(), String> {
    let p = sym3_eigenvalues(i);
    if p.iter().any(|&x| x <= 0.0) {
        return Err(format!(
            "inertia has a principal moment that is not positive ({:.4e}, {:.4e}, {:.4e} kg m^2)",
            p[0], p[1], p[2]
        ));
    }
    // Sorted ascending: the largest must not exceed the sum of the others.
    let tol = 1e-9 * p[2];
    if p[2] > p[0] + p[1] + tol {
        return Err(format!(
            "inertia violates the triangle inequality: principal moment {:.4e} exceeds the sum of the other two ({:.4e} + {:.4e} kg m^2), which no mass distribution can have",
            p[2], p[0], p[1]
        ));
    }
    Ok(())
}

/// Eigenvalues of a symmetric 3×3 matrix (its lower triangle is read),
/// ascending: nalgebra's symmetric QR algorithm, as elsewhere in clonk. A
/// matrix with a non-finite entry gives NaN.
pub fn sym3_eigenvalues(a: &Mat3) -> [f64; 3] {
    if a.iter().flatten().any(|x| !x.is_finite()) {
        // The QR iteration would not converge on NaN.
        return [f64::NAN; 3];
    }
    let mut d: [f64; 3] = if a[1][0] == 0.0 && a[2][0] == 0.0 && a[2][1] == 0.0 {
        // Principal axes given (three inertia components): the moments
        // exactly, without the QR iteration's scaling by the largest entry.
        [a[0][0], a[1][1], a[2][2]]
    } else {
        let m = nalgebra::Matrix3::from_fn(|r, c| a[r][c]);
        nalgebra::SymmetricEigen::new(m).eigenvalues.into()
    };
    d.sort_by(f64::total_cmp);
    d
}

/// The rotation by `angle` about the unit axis `k` (Rodrigues).
pub(super) fn axis_angle(k: [f64; 3], angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let v = 1.0 - c;
    [
        [
            c + k[0] * k[0] * v,
            k[0] * k[1] * v - k[2] * s,
            k[0] * k[2] * v + k[1] * s,
        ],
        [
            k[1] * k[0] * v + k[2] * s,
            c + k[1] * k[1] * v,
            k[1] * k[2] * v - k[0] * s,
        ],
        [
            k[2] * k[0] * v - k[1] * s,
            k[2] * k[1] * v + k[0] * s,
            c + k[2] * k[2] * v,
        ],
    ]
}

pub(super) fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    m
}

/// World position of a marker (or part frame origin) at the reference
/// configuration.
pub fn marker_world(parts: &[Part], m: MarkerRef) -> [f64; 3] {
    let p = &parts[m.part];
    let local = m.marker.map(|i| p.markers[i].at).unwrap_or([0.0; 3]);
    let mut w = p.position;
    for (r, wr) in w.iter_mut().enumerate() {
        *wr += (0..3).map(|k| p.rotation[r][k] * local[k]).sum::<f64>();
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Principal moments of tensors built as R diag(p) Rᵀ, against p: the
    /// eigenvalues of a symmetric matrix are well conditioned (Weyl), so
    /// the error is a few ulps of the largest moment. So a slender rod,
    /// (1e-10, 1, 1), keeps a positive axial moment in a rotated frame
    /// and is accepted.
    #[test]
    fn eigenvalues_of_a_rotated_diagonal() {
        let r = axis_angle([0.48, 0.6, 0.64], 0.7);
        for p in [
            [1.0, 2.0, 3.0],
            [1e-4, 1.0, 1.0],
            [1e-10, 1.0, 1.0],
            [2.0, 2.0, 2.0],
        ] {
            let mut a = [[0.0; 3]; 3];
            for (x, row) in a.iter_mut().enumerate() {
                for (y, v) in row.iter_mut().enumerate() {
                    *v = (0..3).map(|q| r[x][q] * p[q] * r[y][q]).sum();
                }
            }
            let e = sym3_eigenvalues(&a);
            for (e, p) in e.iter().zip(p) {
                assert!((e - p).abs() < 1e-14 * 3.0, "{e} vs {p}");
            }
            assert!(check_inertia(&a).is_ok(), "{p:?}");
        }
    }

    /// Diagonal tensors keep their moments exactly, so the two boundaries of
    /// the check are exact there: a zero moment is refused, I₃ = I₁ + I₂
    /// (a thin plate) accepted.
    #[test]
    fn inertia_boundaries_on_diagonal_tensors() {
        let d = |a, b, c| [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]];
        assert_eq!(sym3_eigenvalues(&d(3.0, 1.0, 2.0)), [1.0, 2.0, 3.0]);
        assert!(check_inertia(&d(1.0, 1.0, 0.0)).is_err());
        assert!(check_inertia(&d(1.0, 1.0, 2.0)).is_ok());
        assert!(check_inertia(&d(1.0, 1.0, 2.001)).is_err());
        assert!(sym3_eigenvalues(&d(f64::NAN, 1.0, 1.0))[0].is_nan());
    }
}
