#![allow(clippy::needless_range_loop)]
//! The seed-000 four-DOF rig (Gurm et al., SAE 2007-01-2233, eq. 2) fitted
//! to its Table 3 (frequencies 2.20, 186, 486, 562 Hz and mode-shape
//! magnitudes) and to the Case 2 mode-1 frequency 2.97 Hz. This exercises
//! the fit machinery on the problem of issue 7 item 3 with a self-contained
//! undamped linear model (K, J of eq. 2; the mesh enters through k34 r3²
//! and the ratio n = r4/r3 only), not the project's model builder.
//!
//! What fixes the overall scale: frequencies and shapes are invariant under
//! K → cK, J → cJ (tested: a free direction is reported). The Case 1 → 2
//! shift removes the steel plates, J1 → J1 − ΔJ1; with ΔJ1 known the scale
//! is fixed. ΔJ1 here: the static torques of Table 1 (−101 and −55 N m)
//! differ by the plates' weight at the 0.89 m lever arm
//! (driveline-data.md §2), m = 46/(9.81·0.89) = 5.27 kg, and as a point
//! mass at that arm ΔJ1 = m·0.89² = 4.17 kg m² (an assumption: the plates'
//! own extent is neglected).

use clonk_diagnose::lsq::{LmOptions, Parameter};
use clonk_diagnose::target::{fit, MeasuredMode, ModalTarget, Mode, ModeSet, Objective, Response};
use nalgebra::{DMatrix, SymmetricEigen};

const TABLE3_F: [f64; 4] = [2.20, 186.0, 486.0, 562.0];
const TABLE3_SHAPES: [[f64; 4]; 4] = [
    [0.60, 0.58, 0.53, 0.13],
    [0.00, 0.36, 0.89, 0.27],
    [0.00, 0.94, 0.08, 0.33],
    [0.00, 0.67, 0.62, 0.41],
];
const DELTA_J1: f64 = 46.0 / (9.81 * 0.89) * 0.89 * 0.89;

/// Undamped modes of eq. 2: p = [J1, J2, J3, J4, k12, k23, km = k34 r3², n = r4/r3, k4].
fn modes(p: &[f64], j1: f64) -> Result<Vec<Mode>, String> {
    let (j2, j3, j4, k12, k23, km, n, k4) = (p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8]);
    let j = [j1, j2, j3, j4];
    let mut k = DMatrix::zeros(4, 4);
    k[(0, 0)] = k12;
    k[(0, 1)] = -k12;
    k[(1, 0)] = -k12;
    k[(1, 1)] = k12 + k23;
    k[(1, 2)] = -k23;
    k[(2, 1)] = -k23;
    k[(2, 2)] = k23 + km;
    k[(2, 3)] = -km * n;
    k[(3, 2)] = -km * n;
    k[(3, 3)] = km * n * n + k4;
    let a = DMatrix::from_fn(4, 4, |r, c| k[(r, c)] / (j[r] * j[c]).sqrt());
    let e = SymmetricEigen::new(a);
    let mut out: Vec<Mode> = (0..4)
        .map(|i| {
            let lam = e.eigenvalues[i];
            Mode {
                frequency: lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
                damping_ratio: 0.0,
                shape: (0..4)
                    .map(|r| e.eigenvectors[(r, i)] / j[r].sqrt())
                    .collect(),
            }
        })
        .collect();
    out.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    Ok(out)
}

fn table3_target() -> ModalTarget {
    let modes = (0..4)
        .map(|i| MeasuredMode {
            frequency: TABLE3_F[i],
            damping_ratio: None,
            shape: Some(TABLE3_SHAPES[i].to_vec()),
        })
        .collect();
    let mut t = ModalTarget::new("table3", modes).unwrap();
    // Table 3 prints shapes to 0.01: a rounding σ of 0.01/√12 would be
    // exact; 0.01 keeps the shape residuals comparable to the 1 % frequency σ.
    t.shape_sigma = 0.01;
    // Table 3 lists the modes in ascending frequency; modes 3 and 4 are
    // close (486, 562 Hz), and MAC pairing of magnitudes lets a start with
    // their shapes swapped settle in a local minimum: pair by order.
    t.pairing = clonk_diagnose::target::Pairing::Order;
    t
}

fn start() -> Vec<Parameter> {
    // Rough physics: J1 dominant (mode 1 is the global 2.2 Hz motion), the
    // other inertias and stiffnesses sized for the 186–562 Hz modes.
    [
        ("J1", 5.0),
        ("J2", 0.01),
        ("J3", 0.05),
        ("J4", 0.1),
        ("k12", 5e4),
        ("k23", 5e4),
        ("km", 5e4),
        ("n", 4.0),
        ("k4", 2e4),
    ]
    .iter()
    .map(|&(n, v)| Parameter::positive(n, v))
    .collect()
}

/// Table 3 alone: the fit reproduces Table 3 within the acceptance bands of
/// issue 7 (frequencies 2 %, shape magnitudes 0.05), and the overall scale
/// is reported free with equal relative components on all nine parameters
/// except the dimensionless ratio n.
fn fit_table3() -> clonk_diagnose::target::FitOutcome {
    let obj = Objective::new().with(table3_target());
    let sim = |p: &[f64]| {
        Ok(Response {
            mode_sets: vec![],
            modes: modes(p, p[0])?,
            channels: vec![],
        })
    };
    fit(&obj, start(), sim, &LmOptions::default()).unwrap()
}

#[test]
fn table3_alone_leaves_the_scale_free() {
    let out = fit_table3();
    println!("{}", out.report);
    check_table3(&modes(&out.report.values, out.report.values[0]).unwrap());
    let r = &out.report;
    assert_eq!(r.free_directions.len(), 1, "{r}");
    let c = &r.free_directions[0].components;
    assert!(
        c.iter()
            .all(|(name, x)| name != "n" && (x - 1.0).abs() < 1e-3),
        "{c:?}"
    );
}

fn fit_with_case2() -> clonk_diagnose::target::FitOutcome {
    let case2 = ModalTarget::new(
        "case2 mode 1",
        vec![MeasuredMode {
            frequency: 2.97,
            damping_ratio: None,
            shape: None,
        }],
    )
    .unwrap();
    let case2 = ModalTarget {
        mode_set: Some("case2".into()),
        ..case2
    };
    let obj = Objective::new().with(table3_target()).with(case2);
    // The Case 2 modes travel as a named mode set of the same response.
    let sim = |p: &[f64]| {
        if p[0] <= DELTA_J1 {
            return Err(format!("J1 = {} not above ΔJ1 = {DELTA_J1}", p[0]));
        }
        Ok(Response {
            modes: modes(p, p[0])?,
            channels: vec![],
            mode_sets: vec![ModeSet {
                name: "case2".into(),
                modes: modes(p, p[0] - DELTA_J1)?,
            }],
        })
    };
    // Start from the Table 3 fit, moved along its free direction (all
    // inertias and stiffnesses by one factor) to J1 = 2 ΔJ1.
    let stage1 = fit_table3().report.values;
    let c = 2.0 * DELTA_J1 / stage1[0];
    let mut params = start();
    for (i, p) in params.iter_mut().enumerate() {
        p.initial = if p.name == "n" {
            stage1[i]
        } else {
            c * stage1[i]
        };
    }
    fit(&obj, params, sim, &LmOptions::default()).unwrap()
}

/// Table 3 plus the Case 2 mode 1 (2.97 Hz with J1 − ΔJ1): every parameter
/// is identifiable and Table 3 is still reproduced.
#[test]
fn case_shift_fixes_the_scale() {
    let out = fit_with_case2();
    println!("{}", out.report);
    let r = &out.report;
    assert!(r.identifiable(), "{r}");
    let v = &r.values;
    check_table3(&modes(v, v[0]).unwrap());
    let f2 = modes(v, v[0] - DELTA_J1).unwrap()[0].frequency;
    assert!((f2 - 2.97).abs() / 2.97 < 0.02, "case 2 mode 1 at {f2} Hz");
    assert!(r.std_errors.iter().all(|s| s.is_finite()));
}

fn check_table3(m: &[Mode]) {
    for x in m {
        let norm = x.shape.iter().map(|v| v * v).sum::<f64>().sqrt();
        let s: Vec<String> = x
            .shape
            .iter()
            .map(|v| format!("{:.3}", v.abs() / norm))
            .collect();
        println!("{:>10.3} Hz  {}", x.frequency, s.join(" "));
    }
    for i in 0..4 {
        let f = m[i].frequency;
        assert!(
            (f - TABLE3_F[i]).abs() / TABLE3_F[i] < 0.02,
            "mode {}: {f} Hz",
            i + 1
        );
        let norm = m[i].shape.iter().map(|x| x * x).sum::<f64>().sqrt();
        for r in 0..4 {
            let s = m[i].shape[r].abs() / norm;
            assert!(
                (s - TABLE3_SHAPES[i][r]).abs() < 0.05,
                "mode {} dof {}: {s} vs {}",
                i + 1,
                r + 1,
                TABLE3_SHAPES[i][r]
            );
        }
    }
}

/// Damping of eq. 2b (d1 at the torsion bar, c12, c23, c34 r3², c4) from
/// the Table 3 damping ratios (3.72, 2.47, 2.48, 3.02 %), with J and K from
/// the Case 1 + 2 fit. Modal damping of the undamped modes,
/// ζᵢ = φᵢᵀCφᵢ / (2ωᵢ φᵢᵀJφᵢ) (light damping, first order; e.g. Géradin &
/// Rixen, "Mechanical Vibrations", §2.5). Five constants for four ratios:
/// the ratios are reproduced within the 10 % of issue 7 and the report must
/// name the one free combination.
#[test]
fn damping_ratios_leave_one_combination_free() {
    let v = fit_with_case2().report.values;
    let m = modes(&v, v[0]).unwrap();
    let j = [v[0], v[1], v[2], v[3]];
    let n = v[7];
    let zeta_of = |c: &[f64]| -> Vec<f64> {
        let (d1, c12, c23, cm, c4) = (c[0], c[1], c[2], c[3], c[4]);
        let cmat = [
            [c12 + d1, -c12, 0.0, 0.0],
            [-c12, c12 + c23, -c23, 0.0],
            [0.0, -c23, c23 + cm, -cm * n],
            [0.0, 0.0, -cm * n, cm * n * n + c4],
        ];
        m.iter()
            .map(|x| {
                let phi = &x.shape;
                let mut ctc = 0.0;
                for a in 0..4 {
                    for b in 0..4 {
                        ctc += phi[a] * cmat[a][b] * phi[b];
                    }
                }
                let jj: f64 = (0..4).map(|a| j[a] * phi[a] * phi[a]).sum();
                ctc / (2.0 * 2.0 * std::f64::consts::PI * x.frequency * jj)
            })
            .collect()
    };
    let measured = [0.0372, 0.0247, 0.0248, 0.0302];
    let target = ModalTarget {
        damping_rel_sigma: 0.05,
        ..ModalTarget::new(
            "table3 damping",
            (0..4)
                .map(|i| MeasuredMode {
                    frequency: m[i].frequency,
                    damping_ratio: Some(measured[i]),
                    shape: None,
                })
                .collect(),
        )
        .unwrap()
    };
    let target = ModalTarget {
        pairing: clonk_diagnose::target::Pairing::Order,
        ..target
    };
    let obj = Objective::new().with(target);
    let sim = |c: &[f64]| {
        let z = zeta_of(c);
        Ok(Response {
            modes: m
                .iter()
                .zip(z)
                .map(|(x, z)| Mode {
                    damping_ratio: z,
                    ..x.clone()
                })
                .collect(),
            channels: vec![],
            mode_sets: vec![],
        })
    };
    let params = ["d1", "c12", "c23", "cm", "c4"]
        .iter()
        .map(|&name| Parameter::positive(name, 5.0))
        .collect();
    let out = fit(&obj, params, sim, &LmOptions::default()).unwrap();
    println!("{}", out.report);
    let z = zeta_of(&out.report.values);
    for i in 0..4 {
        assert!(
            (z[i] - measured[i]).abs() / measured[i] < 0.1,
            "mode {}: ζ = {}",
            i + 1,
            z[i]
        );
    }
    assert_eq!(out.report.free_directions.len(), 1, "{}", out.report);
}
