//! Static equilibrium of the seed-000 clunk rig (models/clunk_rig_case1.toml,
//! load case `run1`) over the released torque T1a (the `from` of the
//! `added_mass_run1` law): issue 20 found T1a = −30, −60, −100, −120, −150
//! failing and −119.99, −174 converging under a fixed absolute tolerance of
//! 1e-9 N at the rounding floor of the model. With the tolerance scaled to
//! the model's forces and stiffnesses every load must converge, and the
//! solution must balance the loads.
//!
//! Reference (independent of the solver's residual): the rig is a
//! torsional chain (seed 000 fig. 7, eq. 1-5) J1-k12-J2-k23-J3-mesh-J4-k4-
//! ground, every body on a bearing about +z. At rest the friction
//! (tanh of the speed) and the dampers give nothing, so the statics of
//! eq. 1 are, with T1 = T1s + T1a on the torsion bar and T_hold on the ring:
//!   torsion bar:   T1 − k12 (θ1 − θ2) = 0
//!   upper flange:  k12 (θ1 − θ2) − k23 (θ2 − θ3) = 0
//!   ring gear:     k4 θ4 = n T1 + T_hold,   n = r4/r3
//! (the pinion passes T1 through the mesh; the mesh torque on the ring is
//! −n times that on the pinion for x34 = r3 θ3 − r4 θ4, seed 000 eq. 4).
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn variant(t1a: f64) -> PathBuf {
    let src = std::fs::read_to_string(repo().join("models/clunk_rig_case1.toml")).unwrap();
    let old = r#"from = "-57.8 N m""#;
    assert!(src.contains(old));
    let text = src.replace(old, &format!(r#"from = "{t1a} N m""#));
    let dir = std::env::temp_dir().join(format!("clonk_static_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("rig_{t1a}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// Parameters of models/clunk_rig_case1.toml.
const K12: f64 = 41994.3;
const K23: f64 = 21088.2;
const K4: f64 = 26344.9;
const R3: f64 = 0.0325607;
const R4: f64 = 0.1118;
const T1S: f64 = -101.0;
const T_HOLD: f64 = 66.0;

#[test]
fn rig_static_equilibrium_converges_and_balances_over_the_load() {
    for t1a in [-30.0, -60.0, -100.0, -119.99, -120.0, -150.0, -174.0] {
        let m = clonk_model::load(&variant(t1a)).unwrap();
        let b = clonk_sim::build(&m, "run1").unwrap();
        let init = b
            .initial_state()
            .unwrap_or_else(|e| panic!("T1a = {t1a}: {e}"));
        // Joint angles θ1..θ4 from the body rotations about z.
        let theta: Vec<f64> = (1..=4)
            .map(|p| match b.parts[p] {
                Some(clonk_sim::build::PartBody::Rigid(id)) => {
                    let r = b.system.body_rotation(id, &init.q);
                    r[(1, 0)].atan2(r[(0, 0)])
                }
                _ => unreachable!(),
            })
            .collect();
        let t1 = T1S + t1a;
        // The tolerance the solver was held to: 1e-10 of the largest applied
        // torque (T1 here) above the rounding floor 16 ε (‖K‖ ‖q‖ + F),
        // ‖K‖ the mesh stiffness 1.84e7 N/m and ‖q‖ ≈ 1.6 m (body positions).
        let f = t1.abs();
        let tol = 1e-10 * f + clonk_mbd::assembly::force_rounding_floor(1.84175e7, 1.6, f);
        // The angle extraction adds ε |θ| k ≈ 1e-12 N m; allow 4 tol.
        let bar = t1 - K12 * (theta[0] - theta[1]);
        let flange = K12 * (theta[0] - theta[1]) - K23 * (theta[1] - theta[2]);
        let ring = K4 * theta[3] - (R4 / R3 * t1 + T_HOLD);
        for (what, r, scale) in [
            ("torsion bar", bar, 1.0),
            ("upper flange", flange, 1.0),
            // the ring balance goes through the mesh (n = 3.43): its
            // residual is n times a pinion residual
            ("ring gear", ring, R4 / R3),
        ] {
            assert!(
                r.abs() <= 4.0 * scale * tol,
                "T1a = {t1a}: {what} torque balance off by {r:.3e} N m (tol {tol:.3e}); θ = {theta:?}"
            );
        }
    }
}
