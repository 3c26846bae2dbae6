//! The assembled initial state carries a joint speed through gear meshes
//! (force elements, not constraints), so a driveline starts in mesh.
//!
//! Model: a pinion shaft and a wheel shaft on revolute joints about x,
//! 75 mm apart, meshing through the fourth set of models/gear_fourth.toml
//! (23/35 teeth, a_w = 75 mm); 1500 rpm on the pinion bearing; a sleeve
//! fixed to the wheel shaft (it must follow the wheel's spin through the
//! velocity projection), and a second mesh, the same set again, from the
//! wheel shaft (as a countershaft) to an output shaft on its own bearing.
//!
//! Reference: rolling without slip on the base circles, |ω_w| = ω_p z_p/z_w
//! (the base radii are in the tooth ratio for one module and pressure
//! angle), so the wheel turns at 1500·23/35 rpm and the output at
//! 1500·(23/35)² rpm; the sign is clonk_gear's mesh coordinate
//! x = R1 φ1 − R2 φ2 with φ about each bearing's own axis (crates/gear
//! src/mesh.rs), so with both bearing axes +x rolling is R1 ω1 = R2 ω2.
//! Both mesh rates ẋ vanish (10⁻⁸ of the pitch-line speed; the sweeps stop
//! at 10⁻⁹).

use clonk_model::Model;
use clonk_sim::build::InitialValues;
use clonk_sim::Simulation;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The model `text`, written to a scratch file `NAME.toml`, built for its
/// load case `run`, with its initial state.
fn assembled(name: &str, text: &str) -> (Model, Simulation, InitialValues) {
    let dir = std::env::temp_dir().join(format!("clonk_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    let m = clonk_model::load(&p).unwrap_or_else(|e| panic!("{e}"));
    let b = clonk_sim::build(&m, "run").unwrap_or_else(|e| panic!("{e}"));
    let init = b.initial_state().unwrap();
    std::fs::remove_dir_all(&dir).ok();
    (m, b, init)
}

/// Rate of the joint `name` in the initial state (rad/s).
fn rate(m: &Model, b: &Simulation, init: &InitialValues, name: &str) -> f64 {
    let j = m.joints.iter().position(|j| j.name == name).unwrap();
    b.joint_rate(j, &init.q, &init.v)
}

#[test]
fn initial_speed_crosses_gear_meshes_in_the_tooth_ratio() {
    let gear = repo().join("models/gear_fourth.toml");
    let text = r#"
[model]
name = "spin"
[[part]]
name = "ground"
ground = true
[[part]]
name = "pinion"
mass = "2 kg"
inertia = ["2e-3 kg m^2", "5e-3 kg m^2", "5e-3 kg m^2"]
[[part]]
name = "wheel"
mass = "3 kg"
inertia = ["4e-3 kg m^2", "8e-3 kg m^2", "8e-3 kg m^2"]
position = [0, 0.075, 0]
[[part]]
name = "sleeve"
mass = "1 kg"
inertia = ["1e-3 kg m^2", "2e-3 kg m^2", "2e-3 kg m^2"]
position = [0.1, 0.075, 0]
[[part]]
name = "output"
mass = "3 kg"
inertia = ["4e-3 kg m^2", "8e-3 kg m^2", "8e-3 kg m^2"]
position = [0.1, 0.15, 0]
[[joint]]
name = "pinion_bearing"
kind = "revolute"
i = "pinion"
j = "ground"
axis = [1, 0, 0]
[[joint]]
name = "wheel_bearing"
kind = "revolute"
i = "wheel"
j = "ground"
at = [0, 0.075, 0]
axis = [1, 0, 0]
[[joint]]
name = "sleeve_fix"
kind = "fixed"
i = "sleeve"
j = "wheel"
at = [0.1, 0.075, 0]
[[joint]]
name = "output_bearing"
kind = "revolute"
i = "output"
j = "ground"
at = [0.1, 0.15, 0]
axis = [1, 0, 0]
[[gear_pair]]
name = "first"
file = "GEAR"
pinion = "pinion"
wheel = "wheel"
[[gear_pair]]
name = "second"
file = "GEAR"
pinion = "wheel"
wheel = "output"
[[load_case]]
name = "run"
duration = "1 ms"
initial = "assembled"
[[load_case.speed]]
joint = "pinion_bearing"
value = "1500 rpm"
"#
    .replace("GEAR", &gear.display().to_string());
    let (m, b, init) = assembled("gear_spin", &text);
    let w = 1500.0 * std::f64::consts::PI / 30.0;
    let rate = |name: &str| rate(&m, &b, &init, name);
    let (wp, ww, wo) = (
        rate("pinion_bearing"),
        rate("wheel_bearing"),
        rate("output_bearing"),
    );
    let r = 23.0 / 35.0;
    // Pitch radius of the 23-tooth pinion, d/2 = 59.169 mm / 2
    // (models/gear_fourth.toml, tip-diameter provenance line).
    let r_pinion = 0.0295845;
    assert!((wp - w).abs() < 1e-9 * w, "pinion {wp} vs {w}");
    assert!((ww - w * r).abs() < 1e-6 * w, "wheel {ww} vs {}", w * r);
    assert!(
        (wo - w * r * r).abs() < 1e-6 * w,
        "output {wo} vs {}",
        w * r * r
    );
    for g in 0..2 {
        let o = b.gear_output(g, &init.q, &init.v);
        assert!(
            o.x_rate.abs() < 1e-8 * w * r_pinion,
            "mesh {g}: x_rate {}",
            o.x_rate
        );
    }
}

/// A shaft behind a stiff bolted-flange bushing starts at the speed of the
/// shaft in front of it, a radial-only centre-bearing bushing to ground and
/// a pure drag damper (stiffness zero) do not hold it back, and the
/// bushings start undeformed in rate.
///
/// Reference: steady rigid-body spin of the coupled pair (the bolted flange
/// is a rigid coupling at steady speed: both shafts turn at the prescribed
/// 1500 rpm, ω_b = ω_a, every bushing rate zero); the flange stiffness is
/// that of models/three_piece_driveline.toml `flange_bolts`.
#[test]
fn initial_speed_crosses_stiff_bushings() {
    let text = r#"
[model]
name = "bush"
[[part]]
name = "ground"
ground = true
[[part]]
name = "front"
mass = "2 kg"
inertia = ["2e-3 kg m^2", "5e-3 kg m^2", "5e-3 kg m^2"]
[[part]]
name = "rear"
mass = "6 kg"
inertia = ["9e-3 kg m^2", "4e-2 kg m^2", "4e-2 kg m^2"]
position = [0.3, 0, 0]
[[joint]]
name = "front_bearing"
kind = "revolute"
i = "front"
j = "ground"
axis = [1, 0, 0]
[[joint]]
name = "rear_bearing"
kind = "revolute"
i = "rear"
j = "ground"
at = [0.3, 0, 0]
axis = [1, 0, 0]
[[force]]
name = "flange"
kind = "bushing"
i = "front"
j = "rear"
stiffness6 = [1e9, 1e9, 1e9, 1e7, 1e7, 1e7]
damping6 = [1e3, 1e3, 1e3, 10, 10, 10]
[[force]]
name = "centre_bearing"
kind = "bushing"
i = "rear"
j = "ground"
stiffness6 = [2e6, 2e6, 2e6, 0, 0, 0]
damping6 = [200, 200, 200, 0, 0, 0]
[[force]]
name = "drag"
kind = "bushing"
i = "rear"
j = "ground"
stiffness6 = [0, 0, 0, 0, 0, 0]
damping6 = [0, 0, 0, 0.5, 0.5, 0.5]
[[load_case]]
name = "run"
duration = "1 ms"
initial = "assembled"
[[load_case.speed]]
joint = "front_bearing"
value = "1500 rpm"
"#;
    let (m, b, init) = assembled("bush_spin", text);
    let w = 1500.0 * std::f64::consts::PI / 30.0;
    let rate = |name: &str| rate(&m, &b, &init, name);
    let (wf, wr) = (rate("front_bearing"), rate("rear_bearing"));
    assert!((wf - w).abs() < 1e-9 * w, "front {wf} vs {w}");
    assert!((wr - w).abs() < 1e-9 * w, "rear {wr} vs {w}");
    // Every body's velocity is a pure spin about x: no translation (the
    // bushings' translational rows are undeformed in rate; the model has
    // rigid bodies only, 6 velocity coordinates each, linear first).
    let nv = init.v.len();
    for k in 0..nv / 6 {
        for c in 0..3 {
            assert!(
                init.v[6 * k + c].abs() < 1e-9 * w,
                "body {k} v[{c}] = {}",
                init.v[6 * k + c]
            );
        }
    }
}
