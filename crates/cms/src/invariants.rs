//! The floating-frame inertia invariants: the public [`Invariants`], the
//! mass properties derived from them, and their evaluation from full-field
//! modes with the sparse mass matrix (the general path; the harmonic path
//! is in `harmonic::invariants`).

use clonk_fem::eigen::SymProduct;
use faer::sparse::SparseColMat;
use faer::{Mat, MatRef};
use nalgebra::{Matrix3, Vector3};

use crate::nodal::{cross_field, write_rigid_motions};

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
/// All matrices are flat, row-major, and plain `f64` so that the multibody
/// crate reads them without this crate's vocabulary. Because the elastic
/// modes are `M`-orthogonal to the rigid-body motions, I3 and I4 vanish (to
/// round-off): the modes satisfy the linearised mean-axis (Tisserand)
/// conditions, so the elastic coordinates do not move the centre of mass
/// and carry no angular momentum about it at first order.
#[derive(Clone, Debug, PartialEq)]
pub struct Invariants {
    /// I1, total mass (kg).
    pub mass: f64,
    /// I2, first moment of mass about the frame origin (kg m).
    pub first_moment: [f64; 3],
    /// I7, inertia tensor about the frame origin (kg m²), row-major.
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
    /// ([`crate::ReduceOptions::second_order_invariants`] false).
    pub i9: Vec<f64>,
}

impl Invariants {
    /// Centre of mass in the body frame (m).
    pub fn centre_of_mass(&self) -> [f64; 3] {
        (Vector3::from(self.first_moment) / self.mass).into()
    }

    /// Inertia tensor about the centre of mass (kg m²), by the parallel
    /// axis theorem `J_c = J_o − m (|c|² I − c cᵀ)`.
    pub fn inertia_about_centre(&self) -> [[f64; 3]; 3] {
        let c = Vector3::from(self.centre_of_mass());
        let j_o = Matrix3::from_fn(|a, b| self.inertia[a][b]);
        let j_c = j_o - (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * self.mass;
        std::array::from_fn(|a| std::array::from_fn(|b| j_c[(a, b)]))
    }

    /// Principal moments of inertia about the centre of mass (kg m²),
    /// ascending (nalgebra's symmetric eigenvalues of the 3 × 3 tensor).
    pub fn principal_inertia(&self) -> [f64; 3] {
        let j = self.inertia_about_centre();
        let e = Matrix3::from_fn(|a, b| j[a][b]).symmetric_eigenvalues();
        let mut p = [e[0], e[1], e[2]];
        p.sort_by(f64::total_cmp);
        p
    }
}

/// The mass, first moment and inertia tensor from the Gram `rr = Rᵀ M R`
/// of the six rigid fields (translations, then rotations about the frame
/// origin): `tᵀ M r_b = ∫ρ e_a·(e_b × x) = ε_abc S_c`, `r_aᵀ M r_b = J_ab`.
pub(crate) fn rigid_mass_properties(rr: &Mat<f64>) -> (f64, [f64; 3], [[f64; 3]; 3]) {
    let mass = (rr[(0, 0)] + rr[(1, 1)] + rr[(2, 2)]) / 3.0;
    let first_moment = [
        0.5 * (rr[(1, 5)] - rr[(2, 4)]),
        0.5 * (rr[(2, 3)] - rr[(0, 5)]),
        0.5 * (rr[(0, 4)] - rr[(1, 3)]),
    ];
    let inertia = std::array::from_fn(|a| {
        std::array::from_fn(|b| 0.5 * (rr[(3 + a, 3 + b)] + rr[(3 + b, 3 + a)]))
    });
    (mass, first_moment, inertia)
}

/// The nine invariants from the full mass matrix and the full-field
/// elastic modes `phi` (nfull × nq); I9 only with `second_order`.
pub(crate) fn from_full_field(
    m: &SparseColMat<usize, f64>,
    nodes: &[[f64; 3]],
    phi: MatRef<'_, f64>,
    second_order: bool,
) -> Invariants {
    let nfull = m.nrows();
    let nq = phi.ncols();
    let m_mul = SymProduct::new(m.as_ref());
    // Rigid fields: translations e_a, rotations about e_a (u = e_a × x, θ = e_a).
    let mut rf = Mat::<f64>::zeros(nfull, 6);
    for (p, x) in nodes.iter().enumerate() {
        write_rigid_motions(&mut rf, 6 * p, &Vector3::from(*x));
    }
    let mut mr = Mat::<f64>::zeros(nfull, 6);
    m_mul.mul_into(rf.as_ref(), mr.as_mut());
    let rr = rf.transpose() * &mr; // 6 × 6
    let (mass, first_moment, inertia) = rigid_mass_properties(&rr);
    let rp = mr.transpose() * phi; // 6 × nq
    let mut i3 = vec![0.0; 3 * nq];
    let mut i4 = vec![0.0; 3 * nq];
    for a in 0..3 {
        for j in 0..nq {
            i3[a * nq + j] = rp[(a, j)];
            i4[a * nq + j] = rp[(3 + a, j)];
        }
    }
    let mut mphi = Mat::<f64>::zeros(nfull, nq);
    m_mul.mul_into(phi.as_ref(), mphi.as_mut());
    let g6 = phi.transpose() * &mphi;
    let i6: Vec<f64> = (0..nq * nq).map(|t| g6[(t / nq, t % nq)]).collect();
    // C Φ: columns a·nq + j hold e_a × φ_j.
    let mut cphi = Mat::<f64>::zeros(nfull, 3 * nq);
    for a in 0..3 {
        cross_field(a, phi, &mut cphi, a * nq);
    }
    // I5: (3j + a, k) = (e_a × φ_j)ᵀ M φ_k
    let g5 = cphi.transpose() * &mphi; // (3nq) × nq, row a·nq + j
    let mut i5 = vec![0.0; 3 * nq * nq];
    for j in 0..nq {
        for a in 0..3 {
            for kk in 0..nq {
                i5[(3 * j + a) * nq + kk] = g5[(a * nq + j, kk)];
            }
        }
    }
    drop(mphi);
    // I8_j(a, b) = −(M r_a)ᵀ (e_b × φ_j)
    let g8 = mr.transpose() * &cphi; // 6 × 3nq
    let mut i8 = vec![0.0; 3 * nq * 3];
    for j in 0..nq {
        for a in 0..3 {
            for b in 0..3 {
                i8[(3 * j + a) * 3 + b] = -g8[(3 + a, b * nq + j)];
            }
        }
    }
    let mut i9 = Vec::new();
    if second_order {
        // I9_jk(a, b) = (e_a × φ_j)ᵀ M (e_b × φ_k)
        let mut mc = Mat::<f64>::zeros(nfull, 3 * nq);
        m_mul.mul_into(cphi.as_ref(), mc.as_mut());
        let g9 = cphi.transpose() * &mc;
        let n3 = 3 * nq;
        i9 = vec![0.0; n3 * n3];
        for j in 0..nq {
            for a in 0..3 {
                for kk in 0..nq {
                    for b in 0..3 {
                        let v =
                            0.5 * (g9[(a * nq + j, b * nq + kk)] + g9[(b * nq + kk, a * nq + j)]);
                        i9[(3 * j + a) * n3 + 3 * kk + b] = v;
                    }
                }
            }
        }
    }
    Invariants {
        mass,
        first_moment,
        inertia,
        i3,
        i4,
        i5,
        i6,
        i8,
        i9,
    }
}

/// max over the invariants of |a − b| / scale, each invariant on its own
/// scale: the largest of its largest entry and its natural size for modes
/// with `φᵀMφ = 1` (I3: √m; I4, I8: √m·ρ with ρ the radius of gyration;
/// I5, I6, I9: 1; mass, first moment, inertia: m, m·ρ, m·ρ²). I3 and I4
/// vanish for mean-axis modes, so their largest entries are round-off and
/// only the natural size is a meaningful scale.
pub(crate) fn largest_difference(a: &Invariants, b: &Invariants) -> f64 {
    let rel = |x: &[f64], y: &[f64], natural: f64| -> f64 {
        let scale = y.iter().fold(natural, |m, v| m.max(v.abs()));
        x.iter()
            .zip(y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs() / scale))
    };
    let ia: Vec<f64> = a.inertia.iter().flatten().copied().collect();
    let ib: Vec<f64> = b.inertia.iter().flatten().copied().collect();
    let m = b.mass;
    let rho = (ib.iter().fold(0.0f64, |s, v| s.max(v.abs())) / m).sqrt();
    [
        (a.mass - m).abs() / m,
        rel(&a.first_moment, &b.first_moment, m * rho),
        rel(&ia, &ib, m * rho * rho),
        rel(&a.i3, &b.i3, m.sqrt()),
        rel(&a.i4, &b.i4, m.sqrt() * rho),
        rel(&a.i5, &b.i5, 1.0),
        rel(&a.i6, &b.i6, 1.0),
        rel(&a.i8, &b.i8, m.sqrt() * rho),
        rel(&a.i9, &b.i9, 1.0),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: a diagonal tensor rotated by 30° about z keeps its
    /// eigenvalues (1, 2, 3) exactly (similarity invariance); with the
    /// first moment zero the centre is the origin, so the principal
    /// inertias are those eigenvalues, to a few ulps.
    #[test]
    fn principal_inertia_of_rotated_diagonal() {
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let d = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0));
        let j = r * d * r.transpose();
        let inv = Invariants {
            mass: 1.0,
            first_moment: [0.0; 3],
            inertia: std::array::from_fn(|a| std::array::from_fn(|b| j[(a, b)])),
            i3: Vec::new(),
            i4: Vec::new(),
            i5: Vec::new(),
            i6: Vec::new(),
            i8: Vec::new(),
            i9: Vec::new(),
        };
        let p = inv.principal_inertia();
        for (k, want) in [1.0, 2.0, 3.0].into_iter().enumerate() {
            assert!((p[k] - want).abs() < 1e-14, "{p:?}");
        }
    }
}
