//! Identification of the seed-000 rig parameters from the paper's tables,
//! the derivation behind the numbers in `models/clunk_rig_case*.toml`.
//!
//! Seed 000 lists the symbols of its 4-DOF model (Table 2) but not their
//! values. What fixes them:
//! 1. Table 1: the added masses and T1 give the lever arm `a` of the masses
//!    (least squares of ΔT = m g a through the origin, both cases).
//! 2. The Case 1 − Case 2 static torques (101 − 55 N m) are the weight of the
//!    steel plates at the arm: m_p a = 46/g, so the plates add
//!    ΔJ1 = m_p a² to the torsion-bar inertia. With the frequency shift of
//!    mode 1 (2.20 → 2.97 Hz) this fixes the overall scale of J and K, which
//!    the frequencies and shapes alone leave free.
//! 3. Table 3 (four frequencies, four shapes of magnitudes) gives the
//!    inertia and stiffness ratios: Levenberg–Marquardt on the log
//!    parameters J1..J4, k12, k23, k_m = k34 r3², n = r4/r3, k4.
//! 4. The damping constants from the modal damping ratios of Table 3
//!    (ζ_i = φᵢᵀCφᵢ / 2ω_i φᵢᵀJφᵢ, linear in the constants; the
//!    minimum-norm solution in scaled form, 4 equations for 5 constants).
//! 5. μ_k of eq. 3 from the Table 1 friction torques over the ring torque
//!    n |T1|.
//!
//! Run: `cargo run --example rig_identify --release`.

use nalgebra::{DMatrix, DVector, Matrix4, SymmetricEigen, Vector4};

const G: f64 = 9.81;
const F_TABLE3: [f64; 4] = [2.20, 186.0, 486.0, 562.0];
const Z_TABLE3: [f64; 4] = [0.0372, 0.0247, 0.0248, 0.0302];
/// Table 3 modal vectors, [mode][coordinate], magnitudes.
const PHI_TABLE3: [[f64; 4]; 4] = [
    [0.60, 0.58, 0.53, 0.13],
    [0.00, 0.36, 0.89, 0.27],
    [0.00, 0.94, 0.08, 0.33],
    [0.00, 0.67, 0.62, 0.41],
];
const F1_CASE2: f64 = 2.97;

/// Table 1: (case, added mass kg, T1 N m, T1s N m, Tf N m).
const TABLE1: [(u8, f64, f64, f64, f64); 13] = [
    (1, 6.67, -158.8, -101.0, 66.0),
    (1, 13.3, -218.5, -101.0, 79.0),
    (1, 16.0, -241.2, -101.0, 96.0),
    (1, 20.0, -275.0, -101.0, 102.0),
    (1, 21.3, -286.2, -101.0, 110.0),
    (2, 4.0, -90.0, -55.0, 40.0),
    (2, 8.0, -125.0, -55.0, 54.0),
    (2, 12.0, -161.0, -55.0, 67.0),
    (2, 16.0, -195.5, -55.0, 80.0),
    (2, 20.0, -228.5, -55.0, 91.0),
    (2, 24.0, -262.5, -55.0, 104.0),
    (2, 28.0, -297.0, -55.0, 119.0),
    (2, 32.6, -334.5, -55.0, 127.0),
];

struct Rig {
    j: [f64; 4],
    k12: f64,
    k23: f64,
    km: f64,
    n: f64,
    k4: f64,
}

fn stiffness(r: &Rig) -> Matrix4<f64> {
    let (k12, k23, km, n, k4) = (r.k12, r.k23, r.km, r.n, r.k4);
    Matrix4::new(
        k12,
        -k12,
        0.0,
        0.0,
        -k12,
        k12 + k23,
        -k23,
        0.0,
        0.0,
        -k23,
        k23 + km,
        -km * n,
        0.0,
        0.0,
        -km * n,
        km * n * n + k4,
    )
}

/// Undamped modes: (ω sorted, shapes with unit Euclidean norm).
fn modes(r: &Rig) -> (Vector4<f64>, Matrix4<f64>) {
    let k = stiffness(r);
    let s = Vector4::from_fn(|i, _| 1.0 / r.j[i].sqrt());
    let a = Matrix4::from_fn(|i, c| s[i] * k[(i, c)] * s[c]);
    let e = SymmetricEigen::new(a);
    let mut idx: Vec<usize> = (0..4).collect();
    idx.sort_by(|&x, &y| e.eigenvalues[x].total_cmp(&e.eigenvalues[y]));
    let mut w = Vector4::zeros();
    let mut phi = Matrix4::zeros();
    for (m, &i) in idx.iter().enumerate() {
        w[m] = e.eigenvalues[i].max(0.0).sqrt();
        let mut v = Vector4::from_fn(|r, _| s[r] * e.eigenvectors[(r, i)]);
        v /= v.norm();
        phi.set_column(m, &v);
    }
    (w, phi)
}

fn rig(p: &[f64], dj: f64, case2: bool) -> Rig {
    let e: Vec<f64> = p.iter().map(|x| x.exp()).collect();
    Rig {
        j: [if case2 { e[0] - dj } else { e[0] }, e[1], e[2], e[3]],
        k12: e[4],
        k23: e[5],
        km: e[6],
        n: e[7],
        k4: e[8],
    }
}

fn residuals(p: &[f64], dj: f64) -> DVector<f64> {
    let mut out = Vec::new();
    let (w, phi) = modes(&rig(p, dj, false));
    for m in 0..4 {
        let f = w[m] / (2.0 * std::f64::consts::PI);
        out.push(10.0 * (f / F_TABLE3[m] - 1.0));
        for c in 0..4 {
            out.push(phi[(c, m)].abs() - PHI_TABLE3[m][c]);
        }
    }
    let r2 = rig(p, dj, true);
    if r2.j[0] <= 0.0 {
        out.push(1e3);
    } else {
        let (w2, _) = modes(&r2);
        out.push(10.0 * (w2[0] / (2.0 * std::f64::consts::PI) / F1_CASE2 - 1.0));
    }
    DVector::from_vec(out)
}

fn levenberg_marquardt(p: &mut [f64], dj: f64) {
    let mut lambda = 1e-3;
    let mut r = residuals(p, dj);
    for _ in 0..500 {
        let n = p.len();
        let mut jac = DMatrix::zeros(r.len(), n);
        for k in 0..n {
            let mut q = p.to_vec();
            q[k] += 1e-6;
            let rp = residuals(&q, dj);
            q[k] -= 2e-6;
            let rm = residuals(&q, dj);
            jac.set_column(k, &((rp - rm) / 2e-6));
        }
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * (1.0 + jtj[(k, k)]);
            }
            let Some(step) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let q: Vec<f64> = p.iter().zip(step.iter()).map(|(x, d)| x + d).collect();
            let rq = residuals(&q, dj);
            if rq.norm_squared() < r.norm_squared() {
                p.copy_from_slice(&q);
                r = rq;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved || g.norm() < 1e-12 {
            break;
        }
    }
}

fn main() {
    // 1. Lever arm.
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for &(_, m, t1, t1s, _) in &TABLE1 {
        let x = m * G;
        let y = t1s - t1;
        sxy += x * y;
        sxx += x * x;
    }
    let arm = sxy / sxx;
    // 2. Plates.
    let mp_a = (101.0 - 55.0) / G;
    let dj = mp_a * arm;
    println!("lever arm a = {arm:.4} m (Table 1, {} runs)", TABLE1.len());
    println!(
        "plates: m_p a = {mp_a:.4} kg m, m_p = {:.3} kg, dJ1 = {dj:.4} kg m^2",
        mp_a / arm
    );
    // 3. Fit from a start: J1 from the plates and the frequency shift.
    let ratio = (F1_CASE2 / F_TABLE3[0]).powi(2);
    let j1 = dj * ratio / (ratio - 1.0);
    let k_eff = j1 * (2.0 * std::f64::consts::PI * F_TABLE3[0]).powi(2);
    let mut p: Vec<f64> = [
        j1,
        0.02,
        0.02,
        0.1,
        3.0 * k_eff,
        3.0 * k_eff,
        1e6 * 4e-4,
        3.7,
        12.0 * k_eff,
    ]
    .iter()
    .map(|x: &f64| x.ln())
    .collect();
    // Several starts; keep the best.
    let mut best = (f64::INFINITY, p.clone());
    for s in 0..60 {
        let mut q = p.clone();
        let f = |k: usize| (((s * 7 + k * 13) % 11) as f64 - 5.0) * 0.4;
        for (k, x) in q.iter_mut().enumerate().skip(1) {
            *x += if s == 0 { 0.0 } else { f(k) };
        }
        levenberg_marquardt(&mut q, dj);
        let c = residuals(&q, dj).norm_squared();
        if c < best.0 {
            best = (c, q);
        }
    }
    p = best.1;
    let r = rig(&p, dj, false);
    let (w, phi) = modes(&r);
    println!("cost {:.3e}", best.0);
    println!(
        "J = [{:.5e}, {:.5e}, {:.5e}, {:.5e}] kg m^2 (case 2 J1 = {:.5e})",
        r.j[0],
        r.j[1],
        r.j[2],
        r.j[3],
        r.j[0] - dj
    );
    println!(
        "k12 = {:.5e}, k23 = {:.5e} N m/rad, k34 r3^2 = {:.5e} N m/rad, n = r4/r3 = {:.5}, k4 = {:.5e} N m/rad",
        r.k12, r.k23, r.km, r.n, r.k4
    );
    for m in 0..4 {
        println!(
            "mode {}: {:.3} Hz (Table 3 {}), |phi| = [{:.3}, {:.3}, {:.3}, {:.3}]",
            m + 1,
            w[m] / (2.0 * std::f64::consts::PI),
            F_TABLE3[m],
            phi[(0, m)].abs(),
            phi[(1, m)].abs(),
            phi[(2, m)].abs(),
            phi[(3, m)].abs()
        );
    }
    let (w2, _) = modes(&rig(&p, dj, true));
    println!(
        "case 2 mode 1: {:.3} Hz (paper 2.97)",
        w2[0] / (2.0 * std::f64::consts::PI)
    );
    // 4. Damping. Columns: d1, c12, c23, c4, scaled; the mesh damping c34
    //    is left out (with it the minimum-norm solution makes it slightly
    //    negative: Table 3 does not resolve it), so 4 equations, 4 unknowns.
    let e = |i: usize| Vector4::from_fn(|r, _| if r == i { 1.0 } else { 0.0 });
    let shapes = [e(0), e(0) - e(1), e(1) - e(2), e(3)];
    let wm = 2.0 * std::f64::consts::PI * 300.0;
    let scale = [r.j[0] * w[0], r.k12 / wm, r.k23 / wm, r.k4 / wm];
    let mut a = DMatrix::zeros(4, 4);
    for m in 0..4 {
        let ph = phi.column(m);
        let mm: f64 = (0..4).map(|i| r.j[i] * ph[i] * ph[i]).sum();
        for (c, s) in shapes.iter().enumerate() {
            let d = s.dot(&ph);
            a[(m, c)] = scale[c] * d * d / (2.0 * w[m] * mm);
        }
    }
    let z = DVector::from_row_slice(&Z_TABLE3);
    let svd = a.clone().svd(true, true);
    let x = svd.solve(&z, 1e-12).unwrap();
    let c: Vec<f64> = (0..4).map(|k| x[k] * scale[k]).collect();
    println!(
        "d1 = {:.5e}, c12 = {:.5e}, c23 = {:.5e}, c4 = {:.5e} (N m s/rad)",
        c[0], c[1], c[2], c[3]
    );
    let zfit = &a * &x;
    println!("modal damping ratios (approx.): {:?}", zfit.as_slice());
    // 5. Friction coefficient over the mesh torque on the ring, n |T1|.
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for &(_, _, t1, _, tf) in &TABLE1 {
        let x = r.n * t1.abs();
        sxy += x * tf;
        sxx += x * x;
    }
    println!("mu_k = {:.5} (Table 1 Tf over n|T1|)", sxy / sxx);
}
