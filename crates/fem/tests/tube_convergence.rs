//! Mesh convergence of the front driveshaft tube (seed 001: R = 38.62 mm,
//! L = 589 mm, t = 1.65 mm, steel; clamped–clamped by RBE2 masters as in
//! sec. 3.1), on the committed meshes coarse (64 around × 6 mm), standard
//! (96 × 4 mm) and fine (128 × 3 mm), element size ratios h_c/h_s = 3/2 and
//! h_s/h_f = 4/3.
//!
//! Reference: Richardson extrapolation (Richardson 1911; Roache,
//! *Verification and Validation in Computational Science and Engineering*,
//! 1998, ch. 5): with f_h = f∞ + a h^p, f∞ ≈ f_f + (f_f − f_s)/(r^p − 1),
//! r = h_s/h_f. The order p = 2 expected of MITC4 frequencies is not
//! assumed but measured from the three meshes (observed order, bisection on
//! (f_c − f_s)/(f_s − f_f) = r_sf^p (r_cs^p − 1)/(r_sf^p − 1)) and asserted
//! to lie in [1.5, 2.5], so the extrapolation is in its asymptotic range.
//!
//! Claim tested (issue 3): the standard mesh is converged to 0.5 % — here
//! against both the fine mesh and the extrapolated value — for the modes
//! below 2.15 kHz (n = 2 m = 1, 2; bending m = 1; n = 3 m = 1, the worst
//! kind: the error grows with n). The full check to 12 kHz takes minutes
//! and lives in `examples/convergence.rs` (figures in DESIGN.md).

#[path = "support/tube_modes.rs"]
mod tube_modes;

use tube_modes::{clamped_modes, kind_name, match_three, observed_order, richardson};

#[test]
fn front_tube_standard_mesh_converged_below_2150_hz() {
    let fmax = 2150.0;
    let c = clamped_modes("front_tube_coarse", fmax).unwrap();
    let s = clamped_modes("front_tube", fmax).unwrap();
    let f = clamped_modes("front_tube_fine", fmax).unwrap();
    eprintln!(
        "DOF {} / {} / {}; solve (mesh read to classified modes) {:.1} / {:.1} / {:.1} s",
        c.dof, s.dof, f.dof, c.total_s, s.total_s, f.total_s
    );
    assert_eq!(c.modes.len(), s.modes.len(), "mode count coarse/standard");
    assert_eq!(f.modes.len(), s.modes.len(), "mode count fine/standard");
    assert!(s.modes.len() >= 8, "expected ≥ 8 modes below {fmax} Hz");
    let (matched, missing) = match_three(&c.modes, &s.modes, &f.modes);
    assert!(missing.is_empty(), "unmatched modes: {missing:?}");
    assert!(
        matched.iter().any(|x| x.key.0 == 4 && x.key.1 == 3),
        "no n = 3 mode in the set"
    );
    for x in &matched {
        let rich = richardson(x.standard, x.fine, 4.0 / 3.0, 2.0);
        let p = observed_order(x.coarse, x.standard, x.fine, 1.5, 4.0 / 3.0);
        let e_fine = x.standard / x.fine - 1.0;
        let e_rich = x.standard / rich - 1.0;
        eprintln!(
            "{:>9} n={} m={}: {:.2} / {:.2} / {:.2} Hz, Richardson {rich:.2} Hz, standard {:+.3} % vs fine, {:+.3} % vs Richardson, p = {p:?}",
            kind_name(x.key.0), x.key.1, x.key.2, x.coarse, x.standard, x.fine,
            100.0 * e_fine, 100.0 * e_rich
        );
        let p = p.expect("non-monotone convergence");
        assert!((1.5..=2.5).contains(&p), "observed order {p}");
        assert!(e_fine.abs() < 0.005, "vs fine {:+.3} %", 100.0 * e_fine);
        assert!(
            e_rich.abs() < 0.005,
            "vs Richardson {:+.3} %",
            100.0 * e_rich
        );
    }
}
