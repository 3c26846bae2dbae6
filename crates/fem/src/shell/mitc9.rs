//! MITC9: 9-node shell of Bucalem & Bathe (1993), "Higher-order MITC
//! general shell elements", Int. J. Numer. Meth. Engng 36, 3729–3754.
//!
//! Node order is Gmsh's (element type 10): the four corners counter-
//! clockwise about the normal, (r, s) = (−1,−1), (1,−1), (1,1), (−1,1); the
//! edge midpoints of edges 0–1, 1–2, 2–3, 3–0; the centre. Geometry and
//! displacements are biquadratic, so a tube's wall is curved within each
//! element and its directors vary along the element.
//!
//! Every covariant strain component is replaced by an assumed field,
//! interpolated from tying points where the displacement-based value is
//! accurate (a = 1/√3, b = √(3/5)):
//!
//! ```text
//! e_rr, 2e_rz:  r ∈ {−a, a} × s ∈ {−b, 0, b}   linear in r, quadratic in s
//! e_ss, 2e_sz:  r ∈ {−b, 0, b} × s ∈ {−a, a}   quadratic in r, linear in s
//! 2e_rs:        r ∈ {−a, a} × s ∈ {−a, a}      bilinear
//! ```
//!
//! The tying removes shear locking and most of the membrane locking of the
//! displacement-based 9-node element on curved shells. Integration: 3×3
//! Gauss in-plane, 2 points through the thickness; drilling penalty and
//! consistent mass on the same 3×3 rule (exact for the mass of a flat or
//! cylindrical element).

use super::{
    add_material_point, base_vectors, check_buffer, covariant_point, finish_stiffness, mass_of,
    ElementGeometry, Shape, ShellSection,
};
use crate::error::FemError;
use crate::ElementKind;

/// Degrees of freedom of one MITC9 element.
pub const NDOF: usize = 54;

/// Natural coordinates of the nine nodes, in node order.
pub const NODE_RS: [(f64, f64); 9] = [
    (-1.0, -1.0),
    (1.0, -1.0),
    (1.0, 1.0),
    (-1.0, 1.0),
    (0.0, -1.0),
    (1.0, 0.0),
    (0.0, 1.0),
    (-1.0, 0.0),
    (0.0, 0.0),
];

/// 3-point Gauss rule on [−1, 1]: (abscissa, weight).
pub(crate) const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

const GAUSS_Z: [f64; 2] = [-0.577_350_269_189_625_8, 0.577_350_269_189_625_8];

/// Tying abscissae: a = 1/√3 (linear direction), b = √(3/5) (quadratic).
const TA: f64 = 0.577_350_269_189_625_8;
const TB: f64 = 0.774_596_669_241_483_4;

/// Linear Lagrange functions on {−a, a}.
fn lin(t: f64) -> [f64; 2] {
    [0.5 * (1.0 - t / TA), 0.5 * (1.0 + t / TA)]
}

/// Quadratic Lagrange functions on {−b, 0, b}.
fn quad(t: f64) -> [f64; 3] {
    let b2 = TB * TB;
    [
        0.5 * t * (t - TB) / b2,
        1.0 - t * t / b2,
        0.5 * t * (t + TB) / b2,
    ]
}

/// The tied covariant strain rows of one thickness coordinate.
struct Tying {
    /// e_rr and 2e_rz at (±a) × (−b, 0, b): `[i][j]`, i over r, j over s.
    rr: [[[f64; NDOF]; 3]; 2],
    rz: [[[f64; NDOF]; 3]; 2],
    /// e_ss and 2e_sz at (−b, 0, b) × (±a): `[i][j]`, i over r, j over s.
    ss: [[[f64; NDOF]; 2]; 3],
    sz: [[[f64; NDOF]; 2]; 3],
    /// 2e_rs at (±a) × (±a).
    rs: [[[f64; NDOF]; 2]; 2],
}

impl Tying {
    fn new(geo: &ElementGeometry, a: f64, z: f64) -> Box<Self> {
        let mut t = Box::new(Tying {
            rr: [[[0.0; NDOF]; 3]; 2],
            rz: [[[0.0; NDOF]; 3]; 2],
            ss: [[[0.0; NDOF]; 2]; 3],
            sz: [[[0.0; NDOF]; 2]; 3],
            rs: [[[0.0; NDOF]; 2]; 2],
        });
        let lin_pts = [-TA, TA];
        let quad_pts = [-TB, 0.0, TB];
        for (i, &r) in lin_pts.iter().enumerate() {
            for (j, &s) in quad_pts.iter().enumerate() {
                let p = covariant_point::<NDOF>(geo, &Shape::quad9(r, s), a, z);
                t.rr[i][j] = p.rows[0];
                t.rz[i][j] = p.rows[3];
            }
        }
        for (i, &r) in quad_pts.iter().enumerate() {
            for (j, &s) in lin_pts.iter().enumerate() {
                let p = covariant_point::<NDOF>(geo, &Shape::quad9(r, s), a, z);
                t.ss[i][j] = p.rows[1];
                t.sz[i][j] = p.rows[4];
            }
        }
        for (i, &r) in lin_pts.iter().enumerate() {
            for (j, &s) in lin_pts.iter().enumerate() {
                let p = covariant_point::<NDOF>(geo, &Shape::quad9(r, s), a, z);
                t.rs[i][j] = p.rows[2];
            }
        }
        t
    }

    /// Writes the assumed strain rows at (r, s) into `rows`.
    // i and j number the tying points along r and s: they index the
    // Lagrange weights and the tied rows together, as in the formulas.
    #[allow(clippy::needless_range_loop)]
    fn interpolate(&self, r: f64, s: f64, rows: &mut [[f64; NDOF]; 5]) {
        let (lr, ls, qr, qs) = (lin(r), lin(s), quad(r), quad(s));
        for row in rows.iter_mut() {
            row.fill(0.0);
        }
        let axpy = |y: &mut [f64; NDOF], w: f64, x: &[f64; NDOF]| {
            for (yi, xi) in y.iter_mut().zip(x) {
                *yi += w * xi;
            }
        };
        for i in 0..2 {
            for j in 0..3 {
                let w = lr[i] * qs[j];
                axpy(&mut rows[0], w, &self.rr[i][j]);
                axpy(&mut rows[3], w, &self.rz[i][j]);
            }
        }
        for i in 0..3 {
            for j in 0..2 {
                let w = qr[i] * ls[j];
                axpy(&mut rows[1], w, &self.ss[i][j]);
                axpy(&mut rows[4], w, &self.sz[i][j]);
            }
        }
        for i in 0..2 {
            for j in 0..2 {
                axpy(&mut rows[2], lr[i] * ls[j], &self.rs[i][j]);
            }
        }
    }
}

/// Writes the 54×54 stiffness matrix (row-major, DOF order node-major
/// `ux uy uz rx ry rz`) into `k`, overwriting it.
pub fn stiffness_into(
    geo: &ElementGeometry,
    section: &ShellSection,
    k: &mut [f64],
) -> Result<(), FemError> {
    check_buffer(k, NDOF)?;
    k.fill(0.0);
    let a = 0.5 * section.thickness;
    let mut rows = [[0.0; NDOF]; 5];
    for &z in &GAUSS_Z {
        let tying = Tying::new(geo, a, z);
        for &(r, wr) in &GAUSS3 {
            for &(s, ws) in &GAUSS3 {
                // Every strain row is an assumed one: only the base vectors
                // of the point itself are needed.
                let g = base_vectors(geo, &Shape::quad9(r, s), a, z);
                tying.interpolate(r, s, &mut rows);
                add_material_point(k, &rows, &g, section, wr * ws)?;
            }
        }
    }
    finish_stiffness(ElementKind::Quad9, k, geo, section)
}

/// Writes the 54×54 consistent mass matrix into `m`, overwriting it.
pub fn mass_into(
    geo: &ElementGeometry,
    section: &ShellSection,
    m: &mut [f64],
) -> Result<(), FemError> {
    mass_of(ElementKind::Quad9, geo, section, m)
}
