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

/// Eigenvalues of a symmetric 3×3 matrix, ascending (trigonometric closed
/// form; Smith 1961).
pub fn sym3_eigenvalues(a: &Mat3) -> [f64; 3] {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    if p1 == 0.0 {
        let mut d = [a[0][0], a[1][1], a[2][2]];
        d.sort_by(|x, y| x.total_cmp(y));
        return d;
    }
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let mut b = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            b[r][c] = (a[r][c] - if r == c { q } else { 0.0 }) / p;
        }
    }
    let detb = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    let r = (detb / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e1 = q + 2.0 * p * phi.cos();
    let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e2 = 3.0 * q - e1 - e3;
    let mut d = [e1, e2, e3];
    d.sort_by(|x, y| x.total_cmp(y));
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
