//! Helpers shared by the integration tests.
#![allow(
    dead_code,
    reason = "each test binary uses its own subset of the shared set-up"
)]

/// Relative difference |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Asserts |a − b| ≤ tol · |b| with a message naming the quantity.
pub fn assert_rel(name: &str, a: f64, b: f64, tol: f64) {
    let r = rel(a, b);
    assert!(
        r <= tol,
        "{name}: got {a}, reference {b}, relative error {r:e} > {tol:e}"
    );
}

/// Central finite difference of a vector function f: R → R^m at x with
/// step h: (f(x + h) − f(x − h)) / 2h. Truncation error h²/6 · f‴.
pub fn central_difference<const M: usize>(f: impl Fn(f64) -> [f64; M], x: f64, h: f64) -> [f64; M] {
    let a = f(x + h);
    let b = f(x - h);
    let mut d = [0.0; M];
    for i in 0..M {
        d[i] = (a[i] - b[i]) / (2.0 * h);
    }
    d
}
