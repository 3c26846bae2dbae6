//! Analytic least-squares cases: a scale that the data cannot fix, a bound
//! that is active at the optimum, and straight-line regression whose
//! estimates and standard errors have closed forms.

use clonk_diagnose::lsq::{solve, Bound, LmOptions, Parameter, Problem};

/// y = a·b·x: only the product is determined. J_p = x [b, a], so the free
/// direction is (δa, δb) ∝ (a, −b), i.e. δa/a = −δb/b (analytic). The
/// product must be fitted (exact data y = 6x, so a·b = 6), the direction
/// named with relative components (+1, −1), and both uncertainties
/// infinite.
#[test]
fn product_scale_is_reported_not_identifiable() {
    let x: Vec<f64> = (1..=10).map(f64::from).collect();
    let y: Vec<f64> = x.iter().map(|v| 6.0 * v + 0.01 * (v * 1.7).sin()).collect();
    let problem = Problem::new(
        vec![Parameter::positive("a", 1.0), Parameter::positive("b", 1.5)],
        |p: &[f64]| Ok(x.iter().zip(&y).map(|(x, y)| p[0] * p[1] * x - y).collect()),
    );
    let rep = solve(&problem, &LmOptions::default()).unwrap();
    println!("{rep}");
    // Least-squares product: Σxy/Σx² (closed form for y ≈ c x).
    let c =
        x.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>() / x.iter().map(|a| a * a).sum::<f64>();
    let prod = rep.values[0] * rep.values[1];
    assert!((prod - c).abs() < 1e-9 * c, "product {prod} vs {c}");
    assert_eq!(rep.free_directions.len(), 1);
    let comps = &rep.free_directions[0].components;
    assert_eq!(comps.len(), 2);
    assert!(
        (comps[0].1 - 1.0).abs() < 1e-6 && (comps[1].1 + 1.0).abs() < 1e-6,
        "{comps:?}"
    );
    assert!(rep.std_errors.iter().all(|s| s.is_infinite()));
}

/// (p − 1.5)² on the interval (0, 1): the constrained minimum is the bound
/// p = 1 (analytic). The logistic transform approaches it from inside and
/// the report flags the parameter as at its bound.
#[test]
fn active_bound_is_approached_from_inside_and_flagged() {
    let problem = Problem::new(
        vec![Parameter::interval("p", 0.3, 0.0, 1.0)],
        |p: &[f64]| Ok(vec![p[0] - 1.5, 0.5 * (p[0] - 1.5)]),
    );
    let rep = solve(&problem, &LmOptions::default()).unwrap();
    assert!(rep.values[0] <= 1.0 && rep.values[0] > 1.0 - 1e-6, "{rep}");
    assert!(rep.at_bound[0], "{rep}");
    assert!(rep.identifiable() && rep.std_errors[0].is_nan(), "{rep}");
    assert_eq!(problem.params[0].bound, Bound::Interval(0.0, 1.0));
}

/// Straight line y = c0 + c1 x: least squares has the closed form
/// c1 = Sxy/Sxx, c0 = ȳ − c1 x̄, se(c1) = σ/√Sxx, se(c0) = σ √(1/n + x̄²/Sxx),
/// σ² = SSR/(n − 2) (any regression text, e.g. Draper & Smith 1998 §1.4),
/// and corr(c0, c1) = −x̄ / √(Sxx/n + x̄²). Tolerance 1e-9 relative: the
/// central-difference Jacobian of a linear model is exact to rounding.
#[test]
fn straight_line_matches_closed_form() {
    let x: Vec<f64> = (0..12).map(|i| 0.5 * f64::from(i)).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|v| 2.0 - 0.7 * v + 0.05 * (3.1 * v).cos())
        .collect();
    let n = x.len() as f64;
    let xm = x.iter().sum::<f64>() / n;
    let ym = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|a| (a - xm).powi(2)).sum();
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - xm) * (b - ym)).sum();
    let c1 = sxy / sxx;
    let c0 = ym - c1 * xm;
    let ssr: f64 = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (b - c0 - c1 * a).powi(2))
        .sum();
    let sigma = (ssr / (n - 2.0)).sqrt();
    let se1 = sigma / sxx.sqrt();
    let se0 = sigma * (1.0 / n + xm * xm / sxx).sqrt();
    let corr = -xm / (sxx / n + xm * xm).sqrt();
    let problem = Problem::new(
        vec![Parameter::free("c0", 0.0), Parameter::free("c1", 1.0)],
        |p: &[f64]| Ok(x.iter().zip(&y).map(|(a, b)| p[0] + p[1] * a - b).collect()),
    );
    let rep = solve(&problem, &LmOptions::default()).unwrap();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(
        rel(rep.values[0], c0) < 1e-9 && rel(rep.values[1], c1) < 1e-9,
        "{rep}"
    );
    assert!(
        rel(rep.std_errors[0], se0) < 1e-9 && rel(rep.std_errors[1], se1) < 1e-9,
        "{rep}"
    );
    assert!(rel(rep.correlation[0][1], corr) < 1e-9);
    assert!(rel(rep.residual_std, sigma) < 1e-9);
    assert!(rep.residual_norm_final < rep.residual_norm_initial);
}

/// A model that fails (returns Err) in part of the parameter space only
/// rejects those trial steps: here the model refuses k > 2 while the
/// unconstrained optimum is k = 3, so the fit ends at or below 2 without
/// an error, and a failure at the start is an error naming the parameters.
#[test]
fn model_failures_reject_steps_and_fail_at_start() {
    let problem = Problem::new(vec![Parameter::free("k", 1.0)], |p: &[f64]| {
        if p[0] > 2.0 {
            Err(format!("k = {} beyond the model's range", p[0]))
        } else {
            Ok(vec![p[0] - 3.0])
        }
    });
    let rep = solve(&problem, &LmOptions::default()).unwrap();
    assert!(rep.values[0] <= 2.0 && rep.values[0] > 1.9, "{rep}");
    let bad = Problem::new(vec![Parameter::free("k", 5.0)], |p: &[f64]| {
        if p[0] > 2.0 {
            Err("out of range".to_string())
        } else {
            Ok(vec![p[0]])
        }
    });
    let e = solve(&bad, &LmOptions::default()).unwrap_err().to_string();
    assert!(e.contains("k = 5e0") && e.contains("out of range"), "{e}");
}

/// Command-line parameter syntax: bounds parsed, the initial value checked
/// against them, faults named.
#[test]
fn parameter_syntax() {
    let p = Parameter::parse("k34=1.5e8:positive").unwrap();
    assert_eq!(
        (p.name.as_str(), p.initial, p.bound),
        ("k34", 1.5e8, Bound::Positive)
    );
    assert_eq!(
        Parameter::parse("zeta=0.03:0..1").unwrap().bound,
        Bound::Interval(0.0, 1.0)
    );
    assert_eq!(Parameter::parse("x=-2").unwrap().bound, Bound::Free);
    assert_eq!(
        Parameter::parse("mu=0.1:>0.01").unwrap().bound,
        Bound::Lower(0.01)
    );
    let e = Parameter::parse("zeta=1.5:0..1").unwrap_err().to_string();
    assert!(
        e.contains("zeta") && e.contains("strictly inside (0, 1)"),
        "{e}"
    );
    let e = Parameter::parse("k=abc").unwrap_err().to_string();
    assert!(e.contains("value \"abc\" is not a finite number"), "{e}");
    assert!(Parameter::parse("k=1:sideways").is_err());
}
