//! The seed-000 rig models against seed 000 Table 3 (Gurm et al., SAE
//! 2007-01-2233): damped natural frequencies 2.20, 186, 486, 562 Hz, damping
//! ratios 3.72, 2.47, 2.48, 3.02 %, modal vector magnitudes; and the Case 2
//! mode 1 at 2.97 Hz (text below Table 3).
//!
//! Tolerances are issue 7's acceptance: frequencies within 2 %, damping
//! ratios within 10 %, mode-shape magnitudes within 0.05 (the table prints
//! two digits). The parameters were identified from these very tables
//! (examples/rig_identify.rs, an undamped 4×4 model with modal
//! damping); this test checks that the built 3-D multibody system — 4
//! bodies, 4 revolute joints, the lash mesh closed by the static torque —
//! linearised by clonk-mbd reproduces them.

use crate::support::*;

fn model(name: &str) -> clonk_model::Model {
    let p = repo().join("models").join(name);
    clonk_model::load(&p).unwrap()
}

const F: [f64; 4] = [2.20, 186.0, 486.0, 562.0];
const Z: [f64; 4] = [0.0372, 0.0247, 0.0248, 0.0302];
const PHI: [[f64; 4]; 4] = [
    [0.60, 0.58, 0.53, 0.13],
    [0.00, 0.36, 0.89, 0.27],
    [0.00, 0.94, 0.08, 0.33],
    [0.00, 0.67, 0.62, 0.41],
];

#[test]
fn case1_reproduces_table3() {
    let m = model("clunk_rig_case1.toml");
    let b = clonk_sim::build(&m, "modal").unwrap();
    let init = b.initial_state().unwrap();
    let modes = clonk_sim::run::eigen(&b, &init).unwrap();
    assert_eq!(modes.n_dof, 4);
    assert_eq!(modes.modes.len(), 4);
    for (k, md) in modes.modes.iter().enumerate() {
        println!(
            "mode {}: {:.3} Hz, zeta {:.4}, |phi| {:?}",
            k + 1,
            md.frequency,
            md.damping_ratio,
            md.magnitude
        );
        assert!((md.frequency / F[k] - 1.0).abs() < 0.02, "f{}", k + 1);
        assert!(
            (md.damping_ratio / Z[k] - 1.0).abs() < 0.10,
            "zeta{}",
            k + 1
        );
        for (c, (got, want)) in md.magnitude.iter().zip(PHI[k]).enumerate() {
            assert!((got - want).abs() < 0.05, "phi{}{}", k + 1, c + 1);
        }
    }
}

#[test]
fn case2_mode1_is_2_97_hz() {
    let m = model("clunk_rig_case2.toml");
    let b = clonk_sim::build(&m, "modal").unwrap();
    let init = b.initial_state().unwrap();
    let modes = clonk_sim::run::eigen(&b, &init).unwrap();
    println!("case 2 mode 1: {:.4} Hz", modes.modes[0].frequency);
    assert!((modes.modes[0].frequency / 2.97 - 1.0).abs() < 0.02);
}
