//! Shell element kernels: MITC4 (4-node quadrilateral), MITC9 (9-node
//! quadrilateral) and MITC3 (3-node triangle), all in the degenerated-continuum form of Dvorkin & Bathe with
//! six degrees of freedom per node (`ux uy uz rx ry rz`, global axes).
//!
//! Kinematics, with `z ∈ [-1, 1]` through the thickness and `a = t/2`:
//!
//! ```text
//! x(r, s, z) = Σ_k h_k (x_k + z a V_k)
//! u(r, s, z) = Σ_k h_k (u_k + z a θ_k × V_k)
//! ```
//!
//! `V_k` is the unit director at node k. The covariant strains
//! `e_rr, e_ss, 2e_rs` come straight from the displacement field; the
//! transverse shear strains `2e_rz, 2e_sz` are replaced by the assumed
//! (tied) fields of MITC4 / MITC3, which removes shear locking. The strains
//! are transformed to a local Cartesian frame at each integration point and
//! combined with a plane-stress law (σ_zz = 0) with shear correction 5/6.
//!
//! A global rotation θ_k has a component along the director (drilling) that
//! the shell kinematics does not see. It is tied to the in-plane rotation of
//! the membrane field, `ω = ½ n·(a^α × ∂u/∂ξ_α)`, by a penalty
//! `γ ∫ (θ·n − ω)² dA` with `γ = α_drill G t` (see [`ShellSection`]). The
//! penalty vanishes for every rigid-body motion of any (also warped)
//! element, so the six zero-energy modes are kept.
//!
//! Mass is consistent: `ρ t ∫ h_i h_j dA` on translations and
//! `ρ t³/12 ∫ h_i h_j dA` on all three rotations (the drilling part of the
//! rotary inertia is fictitious; it keeps M positive definite).

pub mod canonical;
pub mod mitc3;
pub mod mitc4;
pub mod mitc9;

use nalgebra::{Matrix3, Vector3};

use crate::error::FemError;
use crate::{ElementKind, Material};

/// Default drilling penalty factor α in `γ = α G t`.
///
/// Chosen so that (i) the fictitious stiffness changes membrane-dominated
/// results by far less than the discretisation error (measured in
/// `DESIGN.md`: Scordelis–Lo, pinched cylinder and the tube torsion mode
/// move by less than 0.01 % between α = 1e-4 and α = 1e-2), and (ii) the
/// drilling oscillation that carries only the fictitious rotary inertia
/// ρt³/12, at `f ≈ (1/2π) sqrt(12 α G / (ρ t²))`, stays far above the
/// 12 kHz band of the tubes: 107 kHz for steel at t = 1.65 mm.
pub const DEFAULT_DRILLING: f64 = 1e-2;

/// Transverse shear correction factor (Reissner–Mindlin, uniform section).
pub const SHEAR_CORRECTION: f64 = 5.0 / 6.0;

/// Material and thickness of a shell element, plus the drilling factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellSection {
    pub material: Material,
    /// Wall thickness (m).
    pub thickness: f64,
    /// Drilling penalty factor α (dimensionless), `γ = α G t`.
    pub drilling: f64,
}

impl ShellSection {
    /// A section with the default drilling factor.
    pub fn new(material: Material, thickness: f64) -> Self {
        Self {
            material,
            thickness,
            drilling: DEFAULT_DRILLING,
        }
    }

    /// Checks the physical ranges; `property` names the section in errors.
    pub fn validate(&self, property: u32) -> Result<(), FemError> {
        let m = &self.material;
        let bad = |reason: String| FemError::InvalidSection { property, reason };
        if !(m.e.is_finite() && m.e > 0.0) {
            return Err(bad(format!("Young's modulus {} Pa is not positive", m.e)));
        }
        if !(m.nu > -1.0 && m.nu < 0.5) {
            return Err(bad(format!(
                "Poisson's ratio {} is outside (-1, 0.5)",
                m.nu
            )));
        }
        if !(m.rho.is_finite() && m.rho >= 0.0) {
            return Err(bad(format!("density {} kg/m^3 is negative", m.rho)));
        }
        if !(self.thickness.is_finite() && self.thickness > 0.0) {
            return Err(bad(format!(
                "thickness {} m is not positive",
                self.thickness
            )));
        }
        if !(self.drilling.is_finite() && self.drilling > 0.0) {
            return Err(bad(format!(
                "drilling factor {} is not positive",
                self.drilling
            )));
        }
        Ok(())
    }
}

/// Most nodes of one element (MITC9).
pub const MAX_NODES: usize = 9;

/// Geometry of one element: node coordinates and unit directors (only the
/// first `n` entries are used: 4 for MITC4, 9 for MITC9, 3 for MITC3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementGeometry {
    pub x: [Vector3<f64>; MAX_NODES],
    pub director: [Vector3<f64>; MAX_NODES],
}

impl ElementGeometry {
    /// Geometry with every director equal to the flat-element normal
    /// `(x_2 − x_0) × (x_3 − x_1)` (quad) or `(x_1 − x_0) × (x_2 − x_0)` (tri).
    pub fn flat(x: &[[f64; 3]], n: usize) -> Self {
        let mut g = Self {
            x: [Vector3::zeros(); MAX_NODES],
            director: [Vector3::zeros(); MAX_NODES],
        };
        for (gx, p) in g.x.iter_mut().zip(&x[..n]) {
            *gx = Vector3::from(*p);
        }
        let normal = element_normal(&g.x, n);
        for d in g.director.iter_mut().take(n) {
            *d = normal;
        }
        g
    }

    /// Unit normal of the interpolated mid-surface `a_r × a_s` at each of
    /// the first `n` nodes. For the 9-node element this is the normal of the
    /// curved (biquadratic) surface; for the linear elements it is the
    /// flat-element normal at every node. Zero vectors where degenerate.
    pub fn node_normals(&self, n: usize) -> [Vector3<f64>; MAX_NODES] {
        let mut out = [Vector3::zeros(); MAX_NODES];
        if n != 9 {
            let normal = element_normal(&self.x, n);
            for o in out.iter_mut().take(n) {
                *o = normal;
            }
            return out;
        }
        for (k, o) in out.iter_mut().enumerate().take(n) {
            let (r, s) = mitc9::NODE_RS[k];
            let g = base_vectors(self, &Shape::quad9(r, s), 0.0, 0.0);
            let c = g[0].cross(&g[1]);
            let l = c.norm();
            if l > 0.0 {
                *o = c * (1.0 / l);
            }
        }
        out
    }
}

/// Unit normal of the element's mean plane (zero vector if degenerate):
/// from the corner diagonals of a quadrilateral (4 or 9 nodes; the corners
/// come first), from two edges of a triangle.
pub fn element_normal(x: &[Vector3<f64>; MAX_NODES], n: usize) -> Vector3<f64> {
    let c = if n == 4 || n == 9 {
        (x[2] - x[0]).cross(&(x[3] - x[1]))
    } else {
        (x[1] - x[0]).cross(&(x[2] - x[0]))
    };
    let l = c.norm();
    if l > 0.0 {
        c * (1.0 / l)
    } else {
        Vector3::zeros()
    }
}

/// Shape functions of one point: values and derivatives in (r, s).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Shape {
    pub n: usize,
    pub h: [f64; MAX_NODES],
    pub hr: [f64; MAX_NODES],
    pub hs: [f64; MAX_NODES],
}

impl Shape {
    pub fn quad(r: f64, s: f64) -> Self {
        const RN: [f64; 4] = [-1.0, 1.0, 1.0, -1.0];
        const SN: [f64; 4] = [-1.0, -1.0, 1.0, 1.0];
        let mut sh = Shape {
            n: 4,
            ..Default::default()
        };
        for k in 0..4 {
            sh.h[k] = 0.25 * (1.0 + r * RN[k]) * (1.0 + s * SN[k]);
            sh.hr[k] = 0.25 * RN[k] * (1.0 + s * SN[k]);
            sh.hs[k] = 0.25 * SN[k] * (1.0 + r * RN[k]);
        }
        sh
    }

    /// Biquadratic Lagrange functions, nodes in Gmsh order
    /// ([`mitc9::NODE_RS`]): corners, edge midpoints 01, 12, 23, 30, centre.
    pub fn quad9(r: f64, s: f64) -> Self {
        // 1-D quadratics on {−1, 0, 1} and their derivatives.
        let l = |t: f64| [0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0)];
        let dl = |t: f64| [t - 0.5, -2.0 * t, t + 0.5];
        let (lr, ls, dr, ds) = (l(r), l(s), dl(r), dl(s));
        let mut sh = Shape {
            n: 9,
            ..Default::default()
        };
        for (k, &(rk, sk)) in mitc9::NODE_RS.iter().enumerate() {
            let (i, j) = ((rk + 1.0) as usize, (sk + 1.0) as usize);
            sh.h[k] = lr[i] * ls[j];
            sh.hr[k] = dr[i] * ls[j];
            sh.hs[k] = lr[i] * ds[j];
        }
        sh
    }

    pub fn tri(r: f64, s: f64) -> Self {
        let mut sh = Shape {
            n: 3,
            ..Default::default()
        };
        sh.h[..3].copy_from_slice(&[1.0 - r - s, r, s]);
        sh.hr[..3].copy_from_slice(&[-1.0, 1.0, 0.0]);
        sh.hs[..3].copy_from_slice(&[-1.0, 0.0, 1.0]);
        sh
    }
}

/// Covariant strain rows `[e_rr, e_ss, 2e_rs, 2e_rz, 2e_sz]` at one point,
/// each a linear form over the element's `D` DOFs (6 per node), plus the
/// covariant base vectors there.
pub(crate) struct CovariantPoint<const D: usize> {
    pub rows: [[f64; D]; 5],
    pub g: [Vector3<f64>; 3],
}

/// Base vectors `g_r, g_s, g_z` at (shape, z).
pub(crate) fn base_vectors(geo: &ElementGeometry, sh: &Shape, a: f64, z: f64) -> [Vector3<f64>; 3] {
    let mut g = [Vector3::zeros(); 3];
    let za = z * a;
    for k in 0..sh.n {
        let xk = geo.x[k] + geo.director[k] * za;
        g[0] += xk * sh.hr[k];
        g[1] += xk * sh.hs[k];
        g[2] += geo.director[k] * (sh.h[k] * a);
    }
    g
}

/// Covariant strain rows at (shape, z). Uses `g·(θ × V) = θ·(V × g)`.
pub(crate) fn covariant_point<const D: usize>(
    geo: &ElementGeometry,
    sh: &Shape,
    a: f64,
    z: f64,
) -> CovariantPoint<D> {
    debug_assert_eq!(D, 6 * sh.n);
    let g = base_vectors(geo, sh, a, z);
    let mut rows = [[0.0; D]; 5];
    for k in 0..sh.n {
        let v = geo.director[k];
        let (h, hr, hs) = (sh.h[k], sh.hr[k], sh.hs[k]);
        // u_,r = Σ hr (u + z a θ×V); u_,s likewise; u_,z = Σ h a θ×V.
        // g·(θ×V) = θ·(V×g).
        let vg = [v.cross(&g[0]), v.cross(&g[1]), v.cross(&g[2])];
        let t = 6 * k;
        for i in 0..3 {
            // e_rr = g_r·u_,r
            rows[0][t + i] = hr * g[0][i];
            rows[0][t + 3 + i] = z * a * hr * vg[0][i];
            // e_ss = g_s·u_,s
            rows[1][t + i] = hs * g[1][i];
            rows[1][t + 3 + i] = z * a * hs * vg[1][i];
            // 2e_rs = g_r·u_,s + g_s·u_,r
            rows[2][t + i] = hs * g[0][i] + hr * g[1][i];
            rows[2][t + 3 + i] = z * a * (hs * vg[0][i] + hr * vg[1][i]);
            // 2e_rz = g_r·u_,z + g_z·u_,r
            rows[3][t + i] = hr * g[2][i];
            rows[3][t + 3 + i] = a * h * vg[0][i] + z * a * hr * vg[2][i];
            // 2e_sz = g_s·u_,z + g_z·u_,s
            rows[4][t + i] = hs * g[2][i];
            rows[4][t + 3 + i] = a * h * vg[1][i] + z * a * hs * vg[2][i];
        }
    }
    CovariantPoint { rows, g }
}

/// Adds `w · Bᵀ D B` to `k` for one integration point, where `cov` holds the
/// (assumed) covariant strain rows and `g` the base vectors there.
pub(crate) fn add_material_point<const D: usize>(
    k: &mut [f64],
    cov: &[[f64; D]; 5],
    g: &[Vector3<f64>; 3],
    section: &ShellSection,
    w: f64,
) -> Result<(), FemError> {
    let det = g[0].dot(&g[1].cross(&g[2]));
    if det.is_nan() || det <= 0.0 {
        return Err(FemError::DegenerateGeometry {
            reason: format!("Jacobian determinant {det:e} is not positive"),
        });
    }
    // Contravariant base vectors g^i (rows of J^-1).
    let inv = 1.0 / det;
    let gc = [
        g[1].cross(&g[2]) * inv,
        g[2].cross(&g[0]) * inv,
        g[0].cross(&g[1]) * inv,
    ];
    // Local Cartesian frame: e3 along the director g_z, e1 along g_r.
    let e3 = unit(g[2]);
    let e1 = unit(g[0] - e3 * g[0].dot(&e3));
    let e2 = e3.cross(&e1);
    let e = [e1, e2, e3];
    let c = Matrix3::from_fn(|i, a| gc[i].dot(&e[a])); // c(i, a) = g^i · e_a
                                                       // Local engineering strains [ε11, ε22, γ12, γ13, γ23] = Q · E.
    const PAIRS: [(usize, usize); 5] = [(0, 0), (1, 1), (0, 1), (0, 2), (1, 2)];
    let mut q = [[0.0; 5]; 5];
    for (row, &(p, r)) in PAIRS.iter().enumerate() {
        let f = if p == r { 1.0 } else { 2.0 };
        q[row][0] = f * c[(0, p)] * c[(0, r)];
        q[row][1] = f * c[(1, p)] * c[(1, r)];
        q[row][2] = f * 0.5 * (c[(0, p)] * c[(1, r)] + c[(1, p)] * c[(0, r)]);
        q[row][3] = f * 0.5 * (c[(0, p)] * c[(2, r)] + c[(2, p)] * c[(0, r)]);
        q[row][4] = f * 0.5 * (c[(1, p)] * c[(2, r)] + c[(2, p)] * c[(1, r)]);
    }
    let ndof = D;
    let mut b = [[0.0; D]; 5];
    for row in 0..5 {
        for (col, qv) in q[row].iter().enumerate() {
            if *qv != 0.0 {
                for j in 0..ndof {
                    b[row][j] += qv * cov[col][j];
                }
            }
        }
    }
    let m = &section.material;
    let ep = m.e / (1.0 - m.nu * m.nu);
    let gm = m.shear_modulus();
    let ks = SHEAR_CORRECTION * gm;
    let wd = w * det;
    // D·B (plane stress, transverse shear with correction).
    let mut db = [[0.0; D]; 5];
    for j in 0..ndof {
        db[0][j] = wd * ep * (b[0][j] + m.nu * b[1][j]);
        db[1][j] = wd * ep * (m.nu * b[0][j] + b[1][j]);
        db[2][j] = wd * gm * b[2][j];
        db[3][j] = wd * ks * b[3][j];
        db[4][j] = wd * ks * b[4][j];
    }
    // Upper triangle only (j ≥ i); the element routine mirrors it once at
    // the end (`mirror_upper`).
    for i in 0..ndof {
        let row = &mut k[i * ndof + i..(i + 1) * ndof];
        for a in 0..5 {
            let bi = b[a][i];
            if bi != 0.0 {
                for (kij, dbj) in row.iter_mut().zip(&db[a][i..ndof]) {
                    *kij += bi * dbj;
                }
            }
        }
    }
    Ok(())
}

/// Adds the drilling penalty `w γ d dᵀ |a_r × a_s|` at one mid-surface
/// point, `d = θ·n − ½ n·(a^α × u_,α)`.
pub(crate) fn add_drilling_point(
    k: &mut [f64],
    geo: &ElementGeometry,
    sh: &Shape,
    gamma: f64,
    w: f64,
) -> Result<(), FemError> {
    let ndof = 6 * sh.n;
    let g = base_vectors(geo, sh, 0.0, 0.0);
    let an = g[0].cross(&g[1]);
    let area = an.norm();
    if area.is_nan() || area <= 0.0 {
        return Err(FemError::DegenerateGeometry {
            reason: "zero mid-surface area element".into(),
        });
    }
    let n = an * (1.0 / area);
    let a1 = g[1].cross(&n) * (1.0 / area);
    let a2 = n.cross(&g[0]) * (1.0 / area);
    // ω = ½ [u_,r·(n×a¹) + u_,s·(n×a²)]
    let c1 = n.cross(&a1);
    let c2 = n.cross(&a2);
    let mut d = [0.0; 6 * MAX_NODES];
    for kn in 0..sh.n {
        for i in 0..3 {
            d[6 * kn + i] = -0.5 * (sh.hr[kn] * c1[i] + sh.hs[kn] * c2[i]);
            d[6 * kn + 3 + i] = sh.h[kn] * n[i];
        }
    }
    let f = w * gamma * area;
    // Upper triangle only, like `add_material_point`.
    for i in 0..ndof {
        let di = f * d[i];
        if di != 0.0 {
            for j in i..ndof {
                k[i * ndof + j] += di * d[j];
            }
        }
    }
    Ok(())
}

/// Adds the consistent mass of one mid-surface point: `w ρ t h_i h_j dA` on
/// translations and `w ρ t³/12 h_i h_j dA` on rotations.
pub(crate) fn add_mass_point(
    m: &mut [f64],
    geo: &ElementGeometry,
    sh: &Shape,
    section: &ShellSection,
    w: f64,
) -> Result<(), FemError> {
    let ndof = 6 * sh.n;
    let g = base_vectors(geo, sh, 0.0, 0.0);
    let area = g[0].cross(&g[1]).norm();
    if area.is_nan() || area <= 0.0 {
        return Err(FemError::DegenerateGeometry {
            reason: "zero mid-surface area element".into(),
        });
    }
    let t = section.thickness;
    let mt = w * area * section.material.rho * t;
    let mr = mt * t * t / 12.0;
    for i in 0..sh.n {
        for j in 0..sh.n {
            let hij = sh.h[i] * sh.h[j];
            for c in 0..3 {
                m[(6 * i + c) * ndof + 6 * j + c] += mt * hij;
                m[(6 * i + 3 + c) * ndof + 6 * j + 3 + c] += mr * hij;
            }
        }
    }
    Ok(())
}

/// Adds the consistent nodal loads `∫ h_k q dA` of a uniform surface
/// traction `q` (N/m²) to the translational entries of `f` (length 6·n,
/// n = 4 for [`ElementKind::Quad4`], 9 for [`ElementKind::Quad9`], 3 for
/// [`ElementKind::Tri3`]).
pub fn surface_load_into(
    kind: ElementKind,
    geo: &ElementGeometry,
    q: Vector3<f64>,
    f: &mut [f64],
) -> Result<(), FemError> {
    let points = plane_rule(kind);
    let n = points[0].0.n;
    if f.len() != 6 * n {
        return Err(FemError::BufferSize {
            expected: 6 * n,
            found: f.len(),
        });
    }
    for (sh, w) in &points {
        let g = base_vectors(geo, sh, 0.0, 0.0);
        let da = w * g[0].cross(&g[1]).norm();
        for k in 0..n {
            for c in 0..3 {
                f[6 * k + c] += sh.h[k] * q[c] * da;
            }
        }
    }
    Ok(())
}

/// The in-plane integration rule of each element kind, (shape, weight):
/// 2×2 Gauss (MITC4), 3×3 Gauss (MITC9), the degree-2 triangle rule
/// (MITC3). Mass, drilling and surface loads use it as it is.
pub(crate) fn plane_rule(kind: ElementKind) -> Vec<(Shape, f64)> {
    match kind {
        ElementKind::Quad4 => [-GAUSS_1, GAUSS_1]
            .iter()
            .flat_map(|&r| [-GAUSS_1, GAUSS_1].map(|s| (Shape::quad(r, s), 1.0)))
            .collect(),
        ElementKind::Quad9 => mitc9::GAUSS3
            .iter()
            .flat_map(|&(r, wr)| mitc9::GAUSS3.map(|(s, ws)| (Shape::quad9(r, s), wr * ws)))
            .collect(),
        ElementKind::Tri3 => mitc3::TRI3
            .iter()
            .map(|&(r, s, w)| (Shape::tri(r, s), w))
            .collect(),
    }
}

/// Adds the drilling penalty over the in-plane rule of `kind` and mirrors
/// the accumulated upper triangle: the common end of every stiffness
/// routine.
pub(crate) fn finish_stiffness(
    kind: ElementKind,
    k: &mut [f64],
    geo: &ElementGeometry,
    section: &ShellSection,
) -> Result<(), FemError> {
    let gamma = section.drilling * section.material.shear_modulus() * section.thickness;
    for (sh, w) in plane_rule(kind) {
        add_drilling_point(k, geo, &sh, gamma, w)?;
    }
    mirror_upper(k, 6 * kind.node_count());
    Ok(())
}

/// The consistent mass of `kind` over its in-plane rule into `m`
/// (overwritten).
pub(crate) fn mass_of(
    kind: ElementKind,
    geo: &ElementGeometry,
    section: &ShellSection,
    m: &mut [f64],
) -> Result<(), FemError> {
    check_buffer(m, 6 * kind.node_count())?;
    m.fill(0.0);
    for (sh, w) in plane_rule(kind) {
        add_mass_point(m, geo, &sh, section, w)?;
    }
    Ok(())
}

/// Gauss abscissa of the 2-point rule, 1/√3.
pub(crate) const GAUSS_1: f64 = 0.577_350_269_189_625_8;

pub(crate) fn check_buffer(buf: &[f64], ndof: usize) -> Result<(), FemError> {
    if buf.len() != ndof * ndof {
        return Err(FemError::BufferSize {
            expected: ndof * ndof,
            found: buf.len(),
        });
    }
    Ok(())
}

/// Copies the upper triangle of `k` (accumulated by `add_material_point`
/// and `add_drilling_point`) into the lower one: K is exactly symmetric,
/// and each Bᵀ D B product is formed once per entry pair.
pub(crate) fn mirror_upper(k: &mut [f64], ndof: usize) {
    for i in 0..ndof {
        for j in i + 1..ndof {
            k[j * ndof + i] = k[i * ndof + j];
        }
    }
}

/// `a / |a|` as `a · (1 / |a|)`: one division, and the rounding the
/// element kernels were verified with (nalgebra's `normalize` divides each
/// component, which rounds differently in the last bit).
#[inline]
pub(crate) fn unit(a: Vector3<f64>) -> Vector3<f64> {
    a * (1.0 / a.norm())
}
