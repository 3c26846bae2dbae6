//! Convergence studies of the shell element (printed tables, not timed):
//! Scordelis–Lo roof and pinched cylinder versus mesh, element kind,
//! directors and drilling factor; front-tube torsion frequency versus the
//! circumferential mesh. The figures are copied into DESIGN.md.
//!
//! Run: `cargo bench -p clonk-fem --bench convergence --profile test`.

use clonk_fem::shell::canonical::{pinched_cylinder, scordelis_lo};
use clonk_fem::shell::DEFAULT_DRILLING;
use clonk_fem::{Directors, ElementKind};

fn main() {
    let avg = Directors::default();
    println!("Scordelis-Lo (ref 0.3024): n, MITC4 averaged, MITC4 faceted, MITC3 averaged");
    for n in [4, 8, 16, 24, 32] {
        let a = scordelis_lo(n, ElementKind::Quad4, avg, DEFAULT_DRILLING).unwrap();
        let f = scordelis_lo(n, ElementKind::Quad4, Directors::Element, DEFAULT_DRILLING).unwrap();
        let t = scordelis_lo(n, ElementKind::Tri3, avg, DEFAULT_DRILLING).unwrap();
        println!(
            "{n:3}  {a:.5} ({:+.2} %)  {f:.5} ({:+.2} %)  {t:.5} ({:+.2} %)",
            100.0 * (a / 0.3024 - 1.0),
            100.0 * (f / 0.3024 - 1.0),
            100.0 * (t / 0.3024 - 1.0)
        );
    }
    println!("Pinched cylinder (ref 1.8248e-5): n, MITC4 averaged, MITC4 faceted");
    for n in [4, 8, 16, 24, 32, 48, 64] {
        let a = pinched_cylinder(n, avg, DEFAULT_DRILLING).unwrap();
        let f = pinched_cylinder(n, Directors::Element, DEFAULT_DRILLING).unwrap();
        println!(
            "{n:3}  {a:.5e} ({:+.2} %)  {f:.5e} ({:+.2} %)",
            100.0 * (a / 1.8248e-5 - 1.0),
            100.0 * (f / 1.8248e-5 - 1.0)
        );
    }
    println!("Drilling factor alpha: Scordelis-Lo 16 MITC4, MITC3, pinched 32");
    for alpha in [1e-4, 1e-3, 1e-2, 1e-1, 1.0] {
        let a = scordelis_lo(16, ElementKind::Quad4, avg, alpha).unwrap();
        let t = scordelis_lo(16, ElementKind::Tri3, avg, alpha).unwrap();
        let p = pinched_cylinder(32, avg, alpha).unwrap();
        println!("{alpha:7.0e}  {a:.6}  {t:.6}  {p:.6e}");
    }
}
