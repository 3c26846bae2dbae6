//! The three driveshaft tubes (models/front_tube.toml, middle_tube.toml,
//! rear_tube.toml) as a user runs them: component file → mesh → shell
//! model → clamped modes (the harmonic solver), classified.
//!
//! References:
//! - Thin-walled tube, clamped–clamped: the first torsional mode turns each
//!   section rigidly, φ = sin(πx/L), with shear wave speed √(G/ρ), so
//!   f = (1/2L)·√(G/ρ), G = E/(2(1+ν)) (G J φ'' = ρ J φ̈, the same polar
//!   J on both sides, wall thickness included). The committed MITC9 meshes
//!   lie on the exact cylinder; measured +0.016 to +0.018 % (the discrete
//!   model is stiff, as a consistent-mass, drilling-penalised shell is).
//!   Tolerance 0.05 %.
//! - Seed 001 section 4 [Gnanakumarr 2005]: torsional 2671 / 3644 / 2724 Hz.
//!   The models take the tube lengths from Table 1's masses (models/README.md),
//!   which put the thin-tube formula 1.9–2.6 % above the paper (its tubes
//!   are ~2 % longer than the masses imply for a 1.65 mm wall): tolerance
//!   3 % (issue 18's acceptance), asserted on the same side (above).

use clonk_fem::classify::ModeKind;
use clonk_fem::eigen::Want;
use clonk_fem::modal::analyse;

use crate::support::*;

#[test]
fn tube_torsion_matches_the_thin_tube_formula_and_seed_001() {
    for (name, paper_hz) in [("front", 2671.0), ("middle", 3644.0), ("rear", 2724.0)] {
        let file = repo().join(format!("models/{name}_tube.toml"));
        let comp = clonk_model::load_component(&file)
            .unwrap_or_else(|e| panic!("{name}: {:?}", e.diagnostics()));
        let sc = clonk_sim::component::shell_model(&comp).unwrap();
        let res = analyse(&sc.model, &sc.masters, &sc.clamp, Want::below_hz(4.0e3)).unwrap();
        assert!(
            res.cyclic_sectors.is_some(),
            "{name}: harmonic path expected"
        );
        let classes = res.classes.as_ref().unwrap();
        let torsion = classes
            .iter()
            .find(|c| c.class.kind == ModeKind::Torsional && c.class.m == 1)
            .unwrap_or_else(|| panic!("{name}: no m = 1 torsional mode below 4 kHz"));
        let xs: Vec<f64> = sc.model.mesh.nodes.iter().map(|p| p[0]).collect();
        let length = xs.iter().cloned().fold(f64::MIN, f64::max)
            - xs.iter().cloned().fold(f64::MAX, f64::min);
        let m = &sc.model.section.material;
        let g = m.e / (2.0 * (1.0 + m.nu));
        let formula = (g / m.rho).sqrt() / (2.0 * length);
        let f = torsion.frequency;
        let rel = f / formula - 1.0;
        eprintln!("{name}: torsion {f:.2} Hz, formula {formula:.2} Hz ({:+.4} %), paper {paper_hz} Hz ({:+.2} %)", 100.0 * rel, 100.0 * (f / paper_hz - 1.0));
        assert!(rel.abs() < 5e-4, "{name}: {f} Hz vs thin-tube {formula} Hz");
        let vs_paper = f / paper_hz - 1.0;
        assert!(
            (0.0..0.03).contains(&vs_paper),
            "{name}: {f} Hz vs seed 001 {paper_hz} Hz"
        );
    }
}
