//! References: seed 001 eq. (11)-(12) (k ∝ total contact-line length,
//! periodic at mesh frequency) and the geometry of the contact lines in
//! the plane of action: L̄ = ε_α b / cos β_b, the closed forms of L_min,
//! L_max in terms of n_r = frac(ε_α), n_a = frac(ε_β) (against the kinks
//! of the piecewise-linear L(u)), and a constant L for integer ε_β; mean
//! k = c_γα b (ISO 6336-1:2019 method B). Units: m, N/m.

mod common;
use clonk_gear::canonical::{iso_tr_6336_30_example_1, seed001_fourth, seed001_second};
use clonk_gear::{
    write_stiffness_csv, ContactLines, GearPairGeometry, GearReport, MeshStiffness, StiffnessCurve,
    StiffnessVariation,
};
use common::assert_rel;

fn curve(g: &GearPairGeometry) -> (MeshStiffness, StiffnessCurve) {
    let s = MeshStiffness::compute(g).unwrap();
    let c = s.curve(StiffnessVariation::ContactLines, 0.137);
    assert_eq!(c.pinion_teeth, g.teeth[0]);
    (s, c)
}

/// Exact extremes of the piecewise-linear L(u): the kinks lie at
/// u ≡ 0, ε_α, ε_β, ε_α + ε_β (mod 1); evaluate there and on a grid.
fn sampled_extremes(l: &ContactLines) -> (f64, f64) {
    let fr = |v: f64| v - v.floor();
    let mut pts: Vec<f64> = (0..2000).map(|i| i as f64 / 2000.0).collect();
    pts.extend([
        0.0,
        fr(l.eps_alpha),
        fr(l.eps_beta),
        fr(l.eps_alpha + l.eps_beta),
    ]);
    let vals: Vec<f64> = pts.iter().map(|&u| l.length(u)).collect();
    (
        vals.iter().cloned().fold(f64::INFINITY, f64::min),
        vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    )
}

#[test]
fn periodic_with_the_mesh_period() {
    // eq. (12): period 2π/z1 in pinion angle. Exact up to the rounding of
    // u = θ z1/2π (|θ| ≤ 3 rad): tolerance 1e-9 relative.
    for g in [
        seed001_fourth(),
        seed001_second(),
        iso_tr_6336_30_example_1(),
    ] {
        let (_, c) = curve(&g);
        let p = c.mesh_period();
        assert_rel(
            "period",
            p,
            std::f64::consts::TAU / f64::from(g.teeth[0]),
            1e-15,
        );
        for i in 0..200 {
            let th = -1.0 + 0.0137 * i as f64;
            let (k0, _) = c.stiffness(th);
            let (k1, _) = c.stiffness(th + p);
            let (k3, _) = c.stiffness(th - 3.0 * p);
            assert_rel("k(θ + T)", k1, k0, 1e-9);
            assert_rel("k(θ − 3T)", k3, k0, 1e-9);
        }
    }
}

#[test]
fn mean_is_c_gamma_alpha_times_b() {
    // Midpoint-rule mean of a piecewise-linear periodic function with N
    // samples is exact except in the few cells holding a kink: error
    // ≤ (kinks/N)·(ΔL/L̄) ≲ 4/20000 · 0.1 = 2e-5. Tolerance 1e-4
    // (the brief asks 1 %).
    for g in [
        seed001_fourth(),
        seed001_second(),
        iso_tr_6336_30_example_1(),
    ] {
        let (s, c) = curve(&g);
        let n = 20000;
        let samples = c.samples(n);
        let mean = samples.iter().map(|x| x.stiffness).sum::<f64>() / n as f64;
        assert_rel("mean k", mean, s.c_gamma_alpha * s.face_width, 1e-4);
        let mean_l = samples.iter().map(|x| x.line_length).sum::<f64>() / n as f64;
        let closed = s.eps_alpha * s.face_width / s.beta_b.cos();
        assert_rel("mean L", mean_l, closed, 1e-4);
    }
}

#[test]
fn constant_for_integer_overlap_ratio() {
    // ε_β = 1 exactly when b = p_x = π m_n / sin β; then L is constant
    // (closed forms of the header). Tolerance 1e-12 relative: only rounding remains.
    for g0 in [seed001_fourth(), seed001_second()] {
        for n in [1.0, 2.0] {
            let g = GearPairGeometry {
                face_width: n * std::f64::consts::PI * g0.normal_module / g0.helix_angle.sin(),
                ..g0.clone()
            };
            let (s, c) = curve(&g);
            assert_rel("eps_beta integer", s.eps_beta, n, 1e-12);
            let k = c.samples(997);
            for x in &k {
                assert_rel("constant k", x.stiffness, s.k_mean, 1e-12);
            }
        }
    }
}

#[test]
fn extremes_match_the_closed_forms() {
    // Both branches of L_min (n_a ≤ 1 − n_r and n_a > 1 − n_r) and a range
    // of ε_α, ε_β; evaluation at the kinks makes the sampled extremes exact,
    // so the tolerance is 1e-12 relative.
    let bw = 0.02;
    let cb = 0.93;
    for &ea in &[1.05, 1.334, 1.428, 1.5493, 1.8, 2.3] {
        for &eb in &[0.2, 0.5, 0.995, 1.0834, 1.097, 1.6, 2.75] {
            let px = bw / eb;
            let l = ContactLines::new(ea, eb, bw, cb, px);
            let (mn, mx) = sampled_extremes(&l);
            assert_rel(
                &format!("L_min ea={ea} eb={eb}"),
                mn,
                l.min_closed_form(),
                1e-12,
            );
            assert_rel(
                &format!("L_max ea={ea} eb={eb}"),
                mx,
                l.max_closed_form(),
                1e-12,
            );
        }
    }
    // The seed-001 sets through the report (mm).
    for g in [seed001_fourth(), seed001_second()] {
        let (s, _) = curve(&g);
        let (mn, mx) = sampled_extremes(&s.lines);
        let r = GearReport::from_stiffness(&s);
        assert_rel("report L_min", r.l_min, mn * 1e3, 1e-12);
        assert_rel("report L_max", r.l_max, mx * 1e3, 1e-12);
    }
}

#[test]
fn slope_is_the_derivative_of_length() {
    // dL/du from length_and_slope against a central difference (step 1e-7
    // in u, away from the kinks at 0, 0.423, 0.428, 0.995): L is linear
    // between kinks, so the difference is exact up to rounding,
    // 2e-16 · L / 1e-7 ≈ 3e-9 of the slope unit b/(cos β_b ε_β); tolerance 1e-6.
    let l = ContactLines::new(1.428, 0.995, 0.02, 0.93, 0.02 / 0.995);
    for &u in &[0.11, 0.3, 0.47, 0.62, 0.9] {
        let (_, dl) = l.length_and_slope(u);
        let fd = (l.length(u + 1e-7) - l.length(u - 1e-7)) / 2e-7;
        assert!(
            (dl - fd).abs() <= 1e-6 * l.full_line() / l.eps_beta,
            "u={u}: {dl} vs {fd}"
        );
    }
}

#[test]
fn csv_curve_round_trips() {
    // The CSV is the curve: each row's stiffness parses back to
    // StiffnessCurve::stiffness at its angle to the 10 printed digits
    // (tolerance 1e-9 relative); one row per sample plus the header.
    let (_, c) = curve(&seed001_fourth());
    let mut buf = Vec::new();
    write_stiffness_csv(&c, 64, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "roll_angle_rad,phase,line_length_mm,stiffness_N_per_m"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 64);
    for row in rows {
        let f: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        assert_rel("csv k", f[3], c.stiffness(f[0]).0, 1e-9);
        assert_rel("csv L", f[2], c.lines.length(c.phase_at(f[0])) * 1e3, 1e-9);
    }
}

#[test]
fn spur_pair_alternates_between_whole_pairs() {
    // A spur pair (β = 0, ε_β = 0): each tooth pair carries a line of the
    // full face width b while in contact, so L steps between ⌊ε_α⌋ b and
    // ⌈ε_α⌉ b and spends the fraction frac(ε_α) of a period at the upper
    // value (mean ε_α b). Exact: tolerance 1e-12 relative on L, sampling
    // 1/N on the fraction (N = 10000, so 2e-4).
    let g = GearPairGeometry {
        helix_angle: 0.0,
        centre_distance: None,
        ..seed001_second()
    };
    let (s, c) = curve(&g);
    assert_eq!(s.eps_beta, 0.0);
    let b = g.face_width;
    let samples = c.samples(10000);
    let hi = samples.iter().filter(|x| x.line_length > 1.5 * b).count() as f64 / 1e4;
    for x in &samples {
        let l = x.line_length;
        assert!(
            (l - b).abs() <= 1e-12 * b || (l - 2.0 * b).abs() <= 1e-12 * b,
            "spur L = {l}"
        );
    }
    assert!(
        (hi - (s.eps_alpha - 1.0)).abs() <= 2e-4,
        "{hi} vs {}",
        s.eps_alpha - 1.0
    );
    assert_rel("spur L_min", s.lines.min_closed_form(), b, 1e-12);
    assert_rel("spur L_max", s.lines.max_closed_form(), 2.0 * b, 1e-12);
}

#[test]
fn csv_write_failure_names_the_sample() {
    // Reference: the error contract of write_stiffness_csv (GearError::Io
    // carries the 1-based CSV line that failed) against the byte layout of
    // a successful write: a writer that takes 200 bytes fails on the first
    // line that does not fit completely.
    struct Short(usize);
    impl std::io::Write for Short {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            if self.0 < b.len() {
                return Err(std::io::Error::other("disk full"));
            }
            self.0 -= b.len();
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let (_, c) = curve(&seed001_second());
    let mut full = Vec::new();
    write_stiffness_csv(&c, 32, &mut full).unwrap();
    let text = String::from_utf8(full).unwrap();
    let mut used = 0;
    let mut expected = 0;
    for (n, l) in text.lines().enumerate() {
        used += l.len() + 1;
        if used > 200 {
            expected = n + 1;
            break;
        }
    }
    assert!(expected > 1);
    match write_stiffness_csv(&c, 32, Short(200)) {
        Err(clonk_gear::GearError::Io { line, .. }) => assert_eq!(line, expected),
        other => panic!("expected an Io error, got {other:?}"),
    }
}
