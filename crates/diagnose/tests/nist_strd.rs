//! NIST Statistical Reference Datasets, nonlinear regression
//! (NIST ITL, "StRD Nonlinear Least Squares Regression", 1998–2003,
//! itl.nist.gov/div898/strd/nls): data, both starting points, certified
//! values and certified standard deviations, all to 11 significant digits
//! (the datasets are public facts, embedded here).
//!
//! Accuracy is measured as the log relative error LRE = −log10 |x − c|/|c|
//! (McCullough 1999, "Assessing the reliability of statistical software",
//! Am. Stat. 53(2)), capped at the 11 certified digits. The floors asserted
//! below are the digits this solver reaches (measured, printed with
//! `--nocapture`), less about one digit of margin for another platform's
//! libm; the standard deviations come from a finite-difference Jacobian
//! unless the test says "analytic".

use clonk_diagnose::lsq::{solve, LmOptions, Parameter, Problem};
use nalgebra::DMatrix;

struct Dataset {
    name: &'static str,
    x: &'static [f64],
    y: &'static [f64],
    model: fn(&[f64], f64) -> f64,
    start1: &'static [f64],
    start2: &'static [f64],
    certified: &'static [f64],
    certified_sd: &'static [f64],
    certified_rss: f64,
}

// Misra1a (lower difficulty): y = b1 (1 − exp(−b2 x)), 14 observations.
const MISRA1A: Dataset = Dataset {
    name: "Misra1a",
    x: &[
        77.6, 114.9, 141.1, 190.8, 239.9, 289.0, 332.8, 378.4, 434.8, 477.3, 536.8, 593.1, 689.1,
        760.0,
    ],
    y: &[
        10.07, 14.73, 17.94, 23.93, 29.61, 35.18, 40.02, 44.82, 50.76, 55.05, 61.01, 66.40, 75.47,
        81.78,
    ],
    model: |b, x| b[0] * (1.0 - (-b[1] * x).exp()),
    start1: &[500.0, 1e-4],
    start2: &[250.0, 5e-4],
    certified: &[2.3894212918E+02, 5.5015643181E-04],
    certified_sd: &[2.7070075241E+00, 7.2668688436E-06],
    certified_rss: 1.2455138894E-01,
};

// BoxBOD (higher difficulty): y = b1 (1 − exp(−b2 x)), 6 observations.
const BOXBOD: Dataset = Dataset {
    name: "BoxBOD",
    x: &[1.0, 2.0, 3.0, 5.0, 7.0, 10.0],
    y: &[109.0, 149.0, 149.0, 191.0, 213.0, 224.0],
    model: |b, x| b[0] * (1.0 - (-b[1] * x).exp()),
    start1: &[1.0, 1.0],
    start2: &[100.0, 0.75],
    certified: &[2.1380940889E+02, 5.4723748542E-01],
    certified_sd: &[1.2354515176E+01, 1.0455993237E-01],
    certified_rss: 1.1680088766E+03,
};

// MGH09 (higher difficulty, Kowalik & Osborne): y = b1 (x² + x b2)/(x² + x b3 + b4).
const MGH09: Dataset = Dataset {
    name: "MGH09",
    x: &[
        4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1, 0.0833, 0.0714, 0.0625,
    ],
    y: &[
        0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246,
    ],
    model: |b, x| b[0] * (x * x + x * b[1]) / (x * x + x * b[2] + b[3]),
    start1: &[25.0, 39.0, 41.5, 39.0],
    start2: &[0.25, 0.39, 0.415, 0.39],
    certified: &[
        1.9280693458E-01,
        1.9128232873E-01,
        1.2305650693E-01,
        1.3606233068E-01,
    ],
    certified_sd: &[
        1.1435312227E-02,
        1.9633220911E-01,
        8.0842031232E-02,
        9.0025542308E-02,
    ],
    certified_rss: 3.0750560385E-04,
};

fn thurber(b: &[f64], x: f64) -> f64 {
    (b[0] + b[1] * x + b[2] * x * x + b[3] * x * x * x)
        / (1.0 + b[4] * x + b[5] * x * x + b[6] * x * x * x)
}

// Thurber (higher difficulty): rational cubic/cubic, 37 observations.
const THURBER: Dataset = Dataset {
    name: "Thurber",
    x: &[
        -3.067, -2.981, -2.921, -2.912, -2.840, -2.797, -2.702, -2.699, -2.633, -2.481, -2.363,
        -2.322, -1.501, -1.460, -1.274, -1.212, -1.100, -1.046, -0.915, -0.714, -0.566, -0.545,
        -0.400, -0.309, -0.109, -0.103, 0.010, 0.119, 0.377, 0.790, 0.963, 1.006, 1.115, 1.572,
        1.841, 2.047, 2.200,
    ],
    y: &[
        80.574, 84.248, 87.264, 87.195, 89.076, 89.608, 89.868, 90.101, 92.405, 95.854, 100.696,
        101.060, 401.672, 390.724, 567.534, 635.316, 733.054, 759.087, 894.206, 990.785, 1090.109,
        1080.914, 1122.643, 1178.351, 1260.531, 1273.514, 1288.339, 1327.543, 1353.863, 1414.509,
        1425.208, 1421.384, 1442.962, 1464.350, 1468.705, 1447.894, 1457.628,
    ],
    model: thurber,
    start1: &[1000.0, 1000.0, 400.0, 40.0, 0.7, 0.3, 0.03],
    start2: &[1300.0, 1500.0, 500.0, 75.0, 1.0, 0.4, 0.05],
    certified: &[
        1.2881396800E+03,
        1.4910792535E+03,
        5.8323836877E+02,
        7.5416644291E+01,
        9.6629502864E-01,
        3.9797285797E-01,
        4.9727297349E-02,
    ],
    certified_sd: &[
        4.6647963344E+00,
        3.9571156086E+01,
        2.8698696102E+01,
        5.5675370270E+00,
        3.1333340687E-02,
        1.4984928198E-02,
        6.5842344623E-03,
    ],
    certified_rss: 5.6427082397E+03,
};

fn lre(x: f64, c: f64) -> f64 {
    if x == c {
        return 11.0;
    }
    (-((x - c).abs() / c.abs()).log10()).min(11.0)
}

struct Digits {
    values: f64,
    sds: f64,
    rss: f64,
}

fn fit(d: &Dataset, start: &[f64], analytic: bool) -> clonk_diagnose::lsq::FitReport {
    fit_with(d, start, analytic, LmOptions::precise())
}

fn fit_with(
    d: &Dataset,
    start: &[f64],
    analytic: bool,
    options: LmOptions,
) -> clonk_diagnose::lsq::FitReport {
    let params: Vec<Parameter> = start
        .iter()
        .enumerate()
        .map(|(i, &s)| Parameter::free(&format!("b{}", i + 1), s))
        .collect();
    let resid = |b: &[f64]| -> Result<Vec<f64>, String> {
        Ok(d.x
            .iter()
            .zip(d.y)
            .map(|(&x, &y)| y - (d.model)(b, x))
            .collect())
    };
    let mut problem = Problem::new(params, resid);
    if analytic {
        // Complex-step-free analytic Jacobian for the exponential models:
        // r = y − b1(1 − e^{−b2 x}), ∂r/∂b1 = −(1 − e), ∂r/∂b2 = −b1 x e.
        let x = d.x;
        problem = problem.with_jacobian(move |b: &[f64]| {
            Ok(DMatrix::from_fn(x.len(), 2, |i, j| {
                let e = (-b[1] * x[i]).exp();
                if j == 0 {
                    -(1.0 - e)
                } else {
                    -b[0] * x[i] * e
                }
            }))
        });
    }
    solve(&problem, &options).expect("fit runs")
}

fn run(d: &Dataset, start: &[f64], analytic: bool) -> Digits {
    let rep = fit(d, start, analytic);
    let v = rep
        .values
        .iter()
        .zip(d.certified)
        .map(|(&x, &c)| lre(x, c))
        .fold(11.0, f64::min);
    let s = rep
        .std_errors
        .iter()
        .zip(d.certified_sd)
        .map(|(&x, &c)| lre(x, c))
        .fold(11.0, f64::min);
    let r = lre(rep.sum_of_squares, d.certified_rss);
    println!(
        "{:<8} start {:?}: LRE values {v:.1}, sd {s:.1}, rss {r:.1}; {} iterations, {} evaluations, {:?}{}",
        d.name,
        start,
        rep.iterations,
        rep.evaluations,
        rep.termination,
        if analytic { " (analytic J)" } else { "" }
    );
    assert!(rep.identifiable(), "{}: {rep}", d.name);
    assert!(rep.termination.converged(), "{}: {rep}", d.name);
    Digits {
        values: v,
        sds: s,
        rss: r,
    }
}

fn check(d: &Dataset, start: &[f64], analytic: bool, values: f64, sds: f64) {
    let g = run(d, start, analytic);
    assert!(
        g.values >= values && g.sds >= sds && g.rss >= values,
        "{}: {} digits in values (need {values}), {} in sds (need {sds}), {} in rss",
        d.name,
        g.values,
        g.sds,
        g.rss
    );
}

#[test]
fn misra1a_both_starts() {
    check(&MISRA1A, MISRA1A.start1, false, 10.0, 9.0);
    check(&MISRA1A, MISRA1A.start2, false, 10.0, 9.0);
}

#[test]
fn misra1a_analytic_jacobian() {
    check(&MISRA1A, MISRA1A.start1, true, 10.0, 10.0);
}

#[test]
fn boxbod_start2() {
    check(&BOXBOD, BOXBOD.start2, false, 9.0, 8.0);
    check(&BOXBOD, BOXBOD.start2, true, 9.0, 9.0);
}

/// BoxBOD from start 1 (b1 = b2 = 1): the first steps drive b2 onto the
/// plateau b2 → ∞ where the model is the constant b1 and ∂r/∂b2 = 0 (a
/// known trap of this start). The solver does not reach the certified
/// minimum from here; what it must do is say so: the report names b2 as
/// not identifiable at the point where it stopped, instead of printing a
/// finite uncertainty.
#[test]
fn boxbod_start1_is_reported_not_identifiable() {
    let rep = fit(&BOXBOD, BOXBOD.start1, false);
    println!("{rep}");
    let fails = lre(rep.values[0], BOXBOD.certified[0]) < 1.0;
    if fails {
        assert!(!rep.identifiable());
        assert!(rep.free_directions[0]
            .components
            .iter()
            .any(|(n, c)| n == "b2" && c.abs() > 0.5));
        assert!(rep.std_errors[1].is_infinite());
    }
}

#[test]
fn mgh09_both_starts() {
    check(&MGH09, MGH09.start1, false, 8.5, 8.5);
    check(&MGH09, MGH09.start2, false, 8.5, 8.5);
}

#[test]
fn thurber_both_starts() {
    check(&THURBER, THURBER.start1, false, 9.0, 8.0);
    check(&THURBER, THURBER.start2, false, 9.0, 8.0);
}

/// Forward differences during the iterations (p instead of 2p model runs
/// per Jacobian; the final uncertainty analysis stays central). The √ε
/// step's O(h) error moves the Gauss–Newton fixed point: measured 7.1
/// digits in the values and 6.4 in the standard deviations on Thurber
/// start 2 (central: 9.5 and 8.7), with 377 evaluations instead of 691 —
/// enough for a model whose own noise is far above 1e-7.
#[test]
fn thurber_forward_differences() {
    let opts = LmOptions {
        difference: clonk_diagnose::lsq::Difference::Forward,
        ..LmOptions::precise()
    };
    let rep = fit_with(&THURBER, THURBER.start2, false, opts);
    let v = rep
        .values
        .iter()
        .zip(THURBER.certified)
        .map(|(&x, &c)| lre(x, c))
        .fold(11.0, f64::min);
    let s = rep
        .std_errors
        .iter()
        .zip(THURBER.certified_sd)
        .map(|(&x, &c)| lre(x, c))
        .fold(11.0, f64::min);
    println!(
        "Thurber forward: LRE values {v:.1}, sd {s:.1}, {} evaluations",
        rep.evaluations
    );
    assert!(v >= 6.5 && s >= 6.0, "{rep}");
}

/// Multi-start: BoxBOD from both NIST starts in parallel; start 1 ends on
/// the plateau (large SSR), start 2 at the certified minimum, which is
/// returned (values to 9 digits, as from start 2 alone).
#[test]
fn boxbod_multistart_recovers_from_start1() {
    use clonk_diagnose::lsq::solve_multistart;
    let d = &BOXBOD;
    let params = vec![Parameter::free("b1", 1.0), Parameter::free("b2", 1.0)];
    let problem = Problem::new(params, |b: &[f64]| -> Result<Vec<f64>, String> {
        Ok(d.x
            .iter()
            .zip(d.y)
            .map(|(&x, &y)| y - (d.model)(b, x))
            .collect())
    });
    let ms = solve_multistart(
        &problem,
        &[d.start1.to_vec(), d.start2.to_vec()],
        &LmOptions::precise(),
    )
    .unwrap();
    assert_eq!(ms.best_start, 1);
    // Plateau SSR Σ(y − ȳ)² = 9771 vs the certified 1168.
    assert!(ms.sums_of_squares[0] > 5.0 * ms.sums_of_squares[1]);
    for (x, c) in ms.best.values.iter().zip(d.certified) {
        assert!(lre(*x, *c) >= 9.0, "{}", ms.best);
    }
}
