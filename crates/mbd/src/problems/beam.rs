//! Euler–Bernoulli beams as modal flexible bodies: the canonical
//! flexible problems of tests and benches (the spin-up beam of Kane, Ryan &
//! Banerjee, a spinning driveshaft tube), with modes and invariants built
//! analytically by Gauss–Legendre quadrature.

use crate::flexible::{GeometricStiffness, InertialLoad, MassPoint, ModalBodyData, ModalNode};

/// 5-point Gauss–Legendre rule on [−1, 1] (Abramowitz & Stegun, Table 25.4).
pub const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// Quadrature points (x, weight) on [a, b] with `segments` panels.
pub fn quadrature(a: f64, b: f64, segments: usize) -> Vec<(f64, f64)> {
    let h = (b - a) / segments as f64;
    let mut out = Vec::new();
    for s in 0..segments {
        let c = a + (s as f64 + 0.5) * h;
        for (xi, w) in GL5 {
            out.push((c + 0.5 * h * xi, 0.5 * h * w));
        }
    }
    out
}

/// Euler–Bernoulli beam mode (value, slope) for eigenvalue β on [0, L]:
/// cantilever `cosh βx − cos βx − σ (sinh βx − sin βx)`,
/// σ = (cosh βL + cos βL)/(sinh βL + sin βL); free–free
/// `cosh βx + cos βx − σ (sinh βx + sin βx)`, σ = (cosh βL − cos βL)/(sinh βL − sin βL)
/// (Blevins, *Formulas for Natural Frequency and Mode Shape*, Table 8-1).
pub fn beam_mode(beta: f64, l: f64, x: f64, free: bool) -> (f64, f64) {
    let (bl, bx) = (beta * l, beta * x);
    if free {
        let s = (bl.cosh() - bl.cos()) / (bl.sinh() - bl.sin());
        (
            bx.cosh() + bx.cos() - s * (bx.sinh() + bx.sin()),
            beta * (bx.sinh() - bx.sin() - s * (bx.cosh() + bx.cos())),
        )
    } else {
        let s = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
        (
            bx.cosh() - bx.cos() - s * (bx.sinh() - bx.sin()),
            beta * (bx.sinh() + bx.sin() - s * (bx.cosh() - bx.cos())),
        )
    }
}

/// Roots β_k L of cos βL cosh βL = −1 (cantilever) and = +1 (free–free),
/// Blevins Table 8-1.
pub const CANTILEVER: [f64; 6] = [
    1.875_104_068_711_961,
    4.694_091_132_974_175,
    7.854_757_438_237_613,
    10.995_540_734_875_47,
    14.137_168_391_046_47,
    17.278_759_532_088_24,
];
pub const FREE_FREE: [f64; 3] = [
    4.730_040_744_862_704,
    7.853_204_624_095_838,
    10.995_607_838_001_67,
];

/// A beam along body x on [x0, x0 + L] of mass per length ρA and bending
/// stiffness EI, with bending modes `betas` in the planes listed in
/// `planes` (1 = y, 2 = z), mass-normalised. The cross-section mass sits on
/// four points at radius `r` around the axis (so the axial inertia is
/// ρA r² per length); nodes at both ends. `kg_spin_zz`: add the geometric
/// stiffness of unit Ωz² (centrifugal tension ρA (L² − x²)/2 of a beam
/// whose root is on the spin axis).
#[allow(clippy::too_many_arguments)]
pub fn beam_data(
    name: &str,
    x0: f64,
    l: f64,
    rho_a: f64,
    ei: f64,
    r: f64,
    betas: &[f64],
    planes: &[usize],
    free: bool,
    kg_spin_zz: bool,
) -> ModalBodyData {
    let quad = quadrature(0.0, l, 40);
    // Modal mass of each unnormalised mode, ∫ρA φ² dx.
    let norm: Vec<f64> = betas
        .iter()
        .map(|&b| {
            quad.iter()
                .map(|&(x, w)| w * rho_a * beam_mode(b / l, l, x, free).0.powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let modes: Vec<(usize, usize)> = planes
        .iter()
        .flat_map(|&p| (0..betas.len()).map(move |k| (p, k)))
        .collect();
    let n = modes.len();
    let shape_at = |x: f64| -> Vec<[f64; 6]> {
        modes
            .iter()
            .map(|&(p, k)| {
                let (phi, dphi) = beam_mode(betas[k] / l, l, x, free);
                let (phi, dphi) = (phi / norm[k], dphi / norm[k]);
                let mut s = [0.0; 6];
                s[p] = phi;
                // Small rotation of the section: about z for bending in y, about −y for bending in z.
                if p == 1 {
                    s[5] = dphi;
                } else {
                    s[4] = -dphi;
                }
                s
            })
            .collect()
    };
    let mut points = Vec::new();
    for &(x, w) in &quad {
        let sh = shape_at(x);
        for (dy, dz) in [(r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)] {
            points.push(MassPoint {
                mass: 0.25 * w * rho_a,
                position: [x0 + x, dy, dz],
                shape: sh.iter().map(|s| [s[0], s[1], s[2]]).collect(),
            });
        }
    }
    let omega2: Vec<f64> = modes
        .iter()
        .map(|&(_, k)| (betas[k] / l).powi(4) * ei / rho_a)
        .collect();
    let nodes = vec![
        ModalNode {
            name: "root".into(),
            position: [x0, 0.0, 0.0],
            shape: shape_at(0.0),
        },
        ModalNode {
            name: "tip".into(),
            position: [x0 + l, 0.0, 0.0],
            shape: shape_at(l),
        },
    ];
    let mut data = ModalBodyData::from_mass_points(name, &points, omega2, vec![0.0; n], nodes);
    if kg_spin_zz {
        // K_g,kl = ∫ N(x) φ_k' φ_l' dx with N = ρA (L² − x²)/2 (hub radius 0).
        let mut m = vec![0.0; n * n];
        for &(x, w) in &quad {
            let sh = shape_at(x);
            let tension = rho_a * (l * l - x * x) / 2.0;
            for a in 0..n {
                for b in 0..n {
                    // Slopes: φ_y' = s[5], φ_z' = −s[4]; only same-plane pairs couple.
                    let sa = if modes[a].0 == 1 { sh[a][5] } else { -sh[a][4] };
                    let sb = if modes[b].0 == 1 { sh[b][5] } else { -sh[b][4] };
                    if modes[a].0 == modes[b].0 {
                        m[a * n + b] += w * tension * sa * sb;
                    }
                }
            }
        }
        data.geometric_stiffness.push(GeometricStiffness {
            load: InertialLoad::SpinZZ,
            matrix: m,
        });
    }
    data
}

/// The spinning tube of the flexible benchmarks: steel, mean radius
/// 37.8 mm, wall 1.65 mm, L = 0.6 m (ρA = 3.076 kg/m, EI = 5.88e4 N m²),
/// frame at mid-length, free–free bending modes `betas` in both transverse
/// planes, nodes "root" and "tip" at the ends.
pub fn driveshaft_tube(betas: &[f64]) -> ModalBodyData {
    beam_data(
        "tube",
        -0.3,
        0.6,
        3.076,
        5.88e4,
        0.0378,
        betas,
        &[1, 2],
        true,
        false,
    )
}
