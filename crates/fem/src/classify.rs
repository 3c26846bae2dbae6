//! Names the modes of a cylindrical shell by their circumferential
//! wavenumber n and axial half-wave count m.
//!
//! In a cylindrical frame about the given axis each node's translation is
//! split into radial u_r, tangential u_θ and axial u_x parts. Nodes are
//! grouped into rings of equal axial coordinate; on each ring the complex
//! Fourier coefficients Cₙ = ∫ u e^{−inθ} dθ (trapezoid weights, so uneven
//! spacing is allowed) are taken for n = 0 … ⌊ring size / 2⌋. The dominant
//! harmonic is the n with the largest Σ_rings Σ_components |Cₙ|²
//! (amplitude-normalised). Kind: n = 0 torsional, axial or radial
//! (breathing n = 0) by the dominant component; n = 1 bending; n ≥ 2 shell
//! (breathing). m: the dominant component's ring coefficients are turned
//! into a real axial profile (common phase φ = ½ arg Σ Cⱼ²) and fitted by
//! correlation against sin(kπs/L) and cos(kπs/L), k ≤ rings; m is the best k
//! (number of half-waves along the tube, for either end condition).

use faer::MatRef;
use nalgebra::Vector3;

/// Errors of the classification.
#[derive(Debug, thiserror::Error)]
pub enum ClassifyError {
    #[error("mode shape has {got} entries, expected 6 per node = {want}")]
    ShapeLength { got: usize, want: usize },
    #[error("cylinder axis {0:?} has zero length")]
    Axis([f64; 3]),
    #[error("only {0} rings of at least 3 nodes found about the axis: not a tube mesh")]
    NoRings(usize),
    #[error("{shapes} mode shapes but {freqs} frequencies")]
    Count { shapes: usize, freqs: usize },
}

/// The cylinder's axis: a point on it and its direction (any length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub origin: Vector3<f64>,
    pub axis: Vector3<f64>,
}

impl Cylinder {
    /// Fit a cylinder axis to the nodes: the centroid and the direction of
    /// largest spread (the tube axis of a tube longer than its diameter).
    /// Returns `None` for fewer than three nodes.
    pub fn fit(nodes: &[[f64; 3]]) -> Option<Cylinder> {
        if nodes.len() < 3 {
            return None;
        }
        let n = nodes.len() as f64;
        let mut c = [0.0; 3];
        for p in nodes {
            for (ci, pi) in c.iter_mut().zip(p) {
                *ci += pi / n;
            }
        }
        let cov = faer::Mat::<f64>::from_fn(3, 3, |i, j| {
            nodes
                .iter()
                .map(|p| (p[i] - c[i]) * (p[j] - c[j]))
                .sum::<f64>()
                / n
        });
        let eig = cov.self_adjoint_eigen(faer::Side::Lower).ok()?;
        // Eigenvalues ascending: the last vector is the largest spread.
        let v = eig.U().col(2);
        Some(Cylinder {
            origin: Vector3::from(c),
            axis: Vector3::new(v[0], v[1], v[2]),
        })
    }
}

/// What a mode is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeKind {
    /// n = 0, tangential motion.
    Torsional,
    /// n = 0, axial motion.
    Axial,
    /// n = 0, radial motion (breathing n = 0).
    Radial,
    /// n = 1.
    Bending,
    /// n ≥ 2 (breathing / shell modes that radiate clonk).
    Shell,
}

/// Displacement component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    Radial,
    Tangential,
    Axial,
}

/// The classification of one mode shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeClass {
    pub kind: ModeKind,
    /// Circumferential wavenumber.
    pub n: usize,
    /// Axial half-waves.
    pub m: usize,
    /// Share of the dominant harmonic in the total harmonic content (0–1).
    pub purity: f64,
    /// Correlation of the axial profile with the fitted sine/cosine (0–1).
    pub fit: f64,
    /// Component that carries the dominant harmonic.
    pub component: Component,
}

/// A classified mode in a list, with its degenerate partner if any.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassifiedMode {
    pub index: usize,
    /// Hz.
    pub frequency: f64,
    pub class: ModeClass,
    /// Index of the other member of a degenerate pair (same kind, n, m,
    /// frequency within the tolerance).
    pub partner: Option<usize>,
}

/// A cylinder's frame: origin, unit axis and two unit vectors across it
/// (e1 × e2 = a), so that θ = atan2(ρ·e2, ρ·e1) is measured about a.
pub(crate) struct Frame {
    pub(crate) o: Vector3<f64>,
    pub(crate) a: Vector3<f64>,
    pub(crate) e1: Vector3<f64>,
    pub(crate) e2: Vector3<f64>,
}

impl Frame {
    pub(crate) fn new(c: &Cylinder) -> Result<Self, ClassifyError> {
        let l = c.axis.norm();
        if l == 0.0 || !l.is_finite() {
            return Err(ClassifyError::Axis(c.axis.into()));
        }
        let a = c.axis / l;
        let trial = if a[0].abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = a.cross(&trial).normalize();
        let e2 = a.cross(&e1);
        Ok(Self {
            o: c.origin,
            a,
            e1,
            e2,
        })
    }
}

/// One ring: axial coordinate and (node, θ, trapezoid weight) by θ.
type Ring = (f64, Vec<(usize, f64, f64)>);

/// Ring geometry shared by all modes of one mesh.
struct Rings {
    /// Per ring: axial coordinate and (node, θ, trapezoid weight) sorted by θ.
    rings: Vec<Ring>,
    /// Per node: (e_r, e_θ).
    basis: Vec<(Vector3<f64>, Vector3<f64>)>,
    frame: Frame,
}

impl Rings {
    fn new(nodes: &[[f64; 3]], cyl: &Cylinder) -> Result<Self, ClassifyError> {
        let frame = Frame::new(cyl)?;
        let mut pts = Vec::with_capacity(nodes.len());
        let mut basis = vec![(Vector3::zeros(), Vector3::zeros()); nodes.len()];
        let mut radii = Vec::new();
        for (i, p) in nodes.iter().enumerate() {
            let d = Vector3::from(*p) - frame.o;
            let s = d.dot(&frame.a);
            let rho = d - frame.a * s;
            let r = rho.norm();
            let theta = rho.dot(&frame.e2).atan2(rho.dot(&frame.e1));
            if r > 0.0 {
                let er = rho / r;
                basis[i] = (er, frame.a.cross(&er));
            }
            radii.push(r);
            pts.push((s, r, theta, i));
        }
        let mut sorted = radii.clone();
        sorted.sort_by(f64::total_cmp);
        let rmed = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
        let smin = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let smax = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        let tol = 1e-6 * (smax - smin).max(rmed);
        pts.retain(|p| p.1 > 0.5 * rmed);
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut rings: Vec<Ring> = Vec::new();
        let mut start = 0;
        while start < pts.len() {
            let mut end = start + 1;
            while end < pts.len() && pts[end].0 - pts[start].0 <= tol {
                end += 1;
            }
            if end - start >= 3 {
                let mut ring: Vec<(usize, f64, f64)> =
                    pts[start..end].iter().map(|p| (p.3, p.2, 0.0)).collect();
                ring.sort_by(|a, b| a.1.total_cmp(&b.1));
                let k = ring.len();
                let two_pi = 2.0 * std::f64::consts::PI;
                for q in 0..k {
                    let prev = ring[(q + k - 1) % k].1 - if q == 0 { two_pi } else { 0.0 };
                    let next = ring[(q + 1) % k].1 + if q + 1 == k { two_pi } else { 0.0 };
                    ring[q].2 = 0.5 * (next - prev);
                }
                let s = pts[start..end].iter().map(|p| p.0).sum::<f64>() / (end - start) as f64;
                rings.push((s, ring));
            }
            start = end;
        }
        if rings.len() < 2 {
            return Err(ClassifyError::NoRings(rings.len()));
        }
        Ok(Self {
            rings,
            basis,
            frame,
        })
    }

    fn max_harmonic(&self) -> usize {
        self.rings.iter().map(|r| r.1.len() / 2).min().unwrap_or(0)
    }

    fn classify(&self, shape: &[f64]) -> Result<ModeClass, ClassifyError> {
        let nn = self.basis.len();
        if shape.len() != 6 * nn {
            return Err(ClassifyError::ShapeLength {
                got: shape.len(),
                want: 6 * nn,
            });
        }
        let nmax = self.max_harmonic();
        let nr = self.rings.len();
        // coef[ring][n][component] = (re, im), amplitude-normalised.
        let mut coef = vec![vec![[(0.0, 0.0); 3]; nmax + 1]; nr];
        for (ri, (_, ring)) in self.rings.iter().enumerate() {
            for &(node, theta, w) in ring {
                let u = Vector3::new(shape[6 * node], shape[6 * node + 1], shape[6 * node + 2]);
                let (er, et) = self.basis[node];
                let comp = [u.dot(&er), u.dot(&et), u.dot(&self.frame.a)];
                // cos nθ, sin nθ by the angle-addition recurrence (one
                // sin_cos per node instead of one per harmonic).
                let (s1, c1) = theta.sin_cos();
                let (mut sn, mut cs) = (0.0f64, 1.0f64);
                for (n, c) in coef[ri].iter_mut().enumerate() {
                    let norm = if n == 0 { 0.5 } else { 1.0 } / std::f64::consts::PI;
                    for k in 0..3 {
                        c[k].0 += norm * w * comp[k] * cs;
                        c[k].1 -= norm * w * comp[k] * sn;
                    }
                    (sn, cs) = (sn * c1 + cs * s1, cs * c1 - sn * s1);
                }
            }
        }
        let power = |n: usize, k: usize| -> f64 {
            coef.iter()
                .map(|c| c[n][k].0 * c[n][k].0 + c[n][k].1 * c[n][k].1)
                .sum()
        };
        let mut best = (0, 0.0);
        let mut total = 0.0;
        for n in 0..=nmax {
            let p: f64 = (0..3).map(|k| power(n, k)).sum();
            total += p;
            if p > best.1 {
                best = (n, p);
            }
        }
        let n = best.0;
        let comp_power = [power(n, 0), power(n, 1), power(n, 2)];
        let k = (0..3)
            .max_by(|&a, &b| comp_power[a].total_cmp(&comp_power[b]))
            .unwrap_or(0);
        let component = [Component::Radial, Component::Tangential, Component::Axial][k];
        let kind = match (n, component) {
            (0, Component::Tangential) => ModeKind::Torsional,
            (0, Component::Axial) => ModeKind::Axial,
            (0, Component::Radial) => ModeKind::Radial,
            (1, _) => ModeKind::Bending,
            _ => ModeKind::Shell,
        };
        // Real axial profile with a common phase.
        let (mut sr, mut si) = (0.0, 0.0);
        for c in &coef {
            let (a, b) = c[n][k];
            sr += a * a - b * b;
            si += 2.0 * a * b;
        }
        let phi = 0.5 * si.atan2(sr);
        let (sp, cp) = phi.sin_cos();
        let profile: Vec<f64> = coef
            .iter()
            .map(|c| c[n][k].0 * cp + c[n][k].1 * sp)
            .collect();
        let s0 = self.rings[0].0;
        let len = self.rings[nr - 1].0 - s0;
        let pn = profile.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut fit = (0, 0.0);
        for m in 0..nr {
            for family in 0..2 {
                if family == 0 && m == 0 {
                    continue;
                }
                let f: Vec<f64> = self
                    .rings
                    .iter()
                    .map(|r| {
                        let t = m as f64 * std::f64::consts::PI * (r.0 - s0) / len;
                        if family == 0 {
                            t.sin()
                        } else {
                            t.cos()
                        }
                    })
                    .collect();
                let fnorm = f.iter().map(|v| v * v).sum::<f64>().sqrt();
                if fnorm < 1e-9 {
                    continue;
                }
                let c = profile
                    .iter()
                    .zip(&f)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    .abs()
                    / (pn * fnorm).max(f64::MIN_POSITIVE);
                if c > fit.1 + 1e-9 {
                    fit = (m, c);
                }
            }
        }
        Ok(ModeClass {
            kind,
            n,
            m: fit.0,
            purity: if total > 0.0 { best.1 / total } else { 0.0 },
            fit: fit.1,
            component,
        })
    }
}

/// Classify one mode shape (6 DOF per node, `ux uy uz rx ry rz`) on the
/// mesh `nodes` about the cylinder `cyl`. Nodes well inside the tube
/// (radius below half the median, e.g. RBE2 masters) are ignored.
pub fn classify(
    nodes: &[[f64; 3]],
    cyl: &Cylinder,
    shape: &[f64],
) -> Result<ModeClass, ClassifyError> {
    Rings::new(nodes, cyl)?.classify(shape)
}

/// Classify every column of `shapes` (frequencies in Hz, ascending) and
/// pair degenerate modes: same kind, n ≥ 1 and m, frequencies within
/// `rel_tol` relative.
pub fn classify_all(
    nodes: &[[f64; 3]],
    cyl: &Cylinder,
    frequencies: &[f64],
    shapes: MatRef<'_, f64>,
    rel_tol: f64,
) -> Result<Vec<ClassifiedMode>, ClassifyError> {
    if shapes.ncols() != frequencies.len() {
        return Err(ClassifyError::Count {
            shapes: shapes.ncols(),
            freqs: frequencies.len(),
        });
    }
    use rayon::prelude::*;
    let rings = Rings::new(nodes, cyl)?;
    // Modes are independent: classified in parallel, collected in order.
    let mut out = frequencies
        .par_iter()
        .enumerate()
        .map(|(j, &f)| {
            let col: Vec<f64> = shapes.col(j).iter().copied().collect();
            Ok(ClassifiedMode {
                index: j,
                frequency: f,
                class: rings.classify(&col)?,
                partner: None,
            })
        })
        .collect::<Result<Vec<_>, ClassifyError>>()?;
    for i in 0..out.len() {
        if out[i].partner.is_some() || out[i].class.n == 0 {
            continue;
        }
        for j in i + 1..out.len() {
            let (a, b) = (out[i], out[j]);
            if b.partner.is_none()
                && a.class.kind == b.class.kind
                && a.class.n == b.class.n
                && a.class.m == b.class.m
                && (a.frequency - b.frequency).abs()
                    <= rel_tol * a.frequency.abs().max(b.frequency.abs())
            {
                out[i].partner = Some(j);
                out[j].partner = Some(i);
                break;
            }
        }
    }
    Ok(out)
}
