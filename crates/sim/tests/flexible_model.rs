//! A flexible part through the files: a coarse tube superelement reduced in
//! the test and written as `.se.h5` (clonk_cms::io), a model TOML that
//! names it (`superelement = "tube.se.h5"`), `clonk_model::load`,
//! `build`, `run::eigen`-style linearisation and `run::run_until`.
//!
//! Tube: r = 38.62 mm, L = 0.589 m, wall 1.65 mm, steel, 16 × 6 quads
//! (clonk_fem::mesh::tube), RBE2 end rings; the Craig–Bampton basis of
//! every fixed-interface mode below 6 kHz (37 elastic modes).
//!
//! References:
//! 1. Tube clamped at `end_a` by a fixed joint to the ground: its lowest
//!    torsional frequency is the shell model's own clamped–free torsion
//!    (clonk_fem::modal::analyse with `end_a` clamped, classified
//!    torsional), computed here from the same mesh. Tolerance 0.5 %: the
//!    Craig–Bampton truncation is the only difference (measured +0.06 %;
//!    +0.38 % with the basis cut at 3 kHz, 17 modes).
//! 2. A rigid hub (polar inertia J_h = 10 J_t, J_t the tube's from the
//!    superelement) on a revolute joint to the ground, the tube fixed to it
//!    at `end_a`, `end_b` free: uniform-shaft torsion with a disc at one end
//!    and a free end has `tan(kL) = −(J_h/J_t) kL`, ω = c k. With the wave
//!    speed c of the shell model (c = 4 L f_cf from reference 1, so the
//!    mesh's dispersion cancels to O((kh)²) differences between kL = π/2
//!    and 1.64, ~0.03 %), the hub mode must match within 0.5 %.
//! 3. A 20 ms transient of the hub model under a torque ramp runs through
//!    `run::run_until` without failure; the axial angular momentum of hub
//!    and tube equals the torque impulse ∫T dt (no other axial moment acts:
//!    the revolute's reaction has no axial component), 1e-3 relative (the
//!    integrator's accuracy at the step used; measured 3e-14), and the tip
//!    node has no lateral velocity (axisymmetry).

use std::path::{Path, PathBuf};

use clonk_cms::{add_ring_interface, reduce, ModeSelection, ReduceOptions};
use clonk_fem::classify::ModeKind;
use clonk_fem::eigen::Want;
use clonk_fem::{Material, ShellModel, ShellSection};
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{Dae, DaePoint, FlexBodyId};
use clonk_sim::build::Simulation;

const L: f64 = 0.589;

struct Tube {
    model: ShellModel,
    masters: Vec<(String, usize)>,
    /// Polar inertia of the tube (kg m²), from the superelement.
    j_t: f64,
    mass: f64,
    /// Kept modes.
    nq: usize,
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clonk-flex-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Reduces the coarse tube and writes `dir/tube.se.h5`.
fn tube_superelement(dir: &Path) -> Tube {
    let mut mesh =
        clonk_fem::mesh::tube::generate(&clonk_fem::mesh::tube::TubeSpec::new(0.03862, L, 16, 6))
            .unwrap();
    let a = add_ring_interface(&mut mesh, "end_a").unwrap();
    let b = add_ring_interface(&mut mesh, "end_b").unwrap();
    let steel = Material {
        e: 210e9,
        nu: 0.3,
        rho: 7850.0,
    };
    let model = ShellModel::new(mesh, ShellSection::new(steel, 1.65e-3));
    let masters = vec![("end_a".to_string(), a), ("end_b".to_string(), b)];
    // Every fixed-interface mode below 6 kHz (a cut at 3 kHz leaves a
    // 0.38 % truncation error in the clamped–free torsion).
    let opts = ReduceOptions::new("tube", masters.clone(), ModeSelection::MaxFrequency(6000.0));
    let (se, _) = reduce(&model, &opts).unwrap();
    clonk_cms::io::write(&se, &dir.join("tube.se.h5")).unwrap();
    Tube {
        model,
        masters,
        j_t: se.invariants.principal_inertia()[0],
        mass: se.invariants.mass,
        nq: se.modes(),
    }
}

fn model_text(mass: f64, j_t: f64, nq: usize, hub: Option<f64>, superelement: &str) -> String {
    let mut s = format!(
        r#"[model]
name = "hub_tube"
gravity = [0, 0, 0]

[[part]]
name = "ground"
ground = true

[[part]]
name = "tube"
mass = "{m} kg"
inertia = ["{jt} kg m^2", "0.0313 kg m^2", "0.0313 kg m^2"]
position = [0, 0, 0]
cm = [0.2945, 0, 0]
component = "tube"
[[part.marker]]
name = "end_a"
at = [0, 0, 0]
interface = "end_a"
[[part.marker]]
name = "end_b"
at = [{L}, 0, 0]
interface = "end_b"

[[component]]
name = "tube"
superelement = "{superelement}"
modes = {{ count = {nq} }}
damping = 0.005
[[component.interface]]
name = "end_a"
nodes = "end_a"
[[component.interface]]
name = "end_b"
nodes = "end_b"

[[sensor]]
name = "tip_velocity"
quantity = "velocity"
at = "tube.end_b"
direction = [0, 0, 1]
"#,
        m = mass,
        jt = j_t,
    );
    match hub {
        None => s.push_str(
            r#"
[[joint]]
name = "clamp"
kind = "fixed"
i = "tube.end_a"
j = "ground"
at = [0, 0, 0]

[[load_case]]
name = "modal"
duration = "0.01 s"
"#,
        ),
        Some(jh) => s.push_str(&format!(
            r#"
[[part]]
name = "hub"
mass = "3 kg"
inertia = ["{jh} kg m^2", "0.02 kg m^2", "0.02 kg m^2"]
position = [-0.05, 0, 0]

[[joint]]
name = "hub_bearing"
kind = "revolute"
i = "hub"
j = "ground"
at = [-0.05, 0, 0]
axis = [1, 0, 0]

[[joint]]
name = "hub_tube"
kind = "fixed"
i = "tube.end_a"
j = "hub"
at = [0, 0, 0]

[[force]]
name = "drive"
kind = "torque"
i = "hub"
axis = [1, 0, 0]
law = {{ kind = "ramp", from = "0 N m", value = "20 N m", t0 = "0 s", t1 = "5 ms" }}

[[sensor]]
name = "hub_speed"
quantity = "angular_velocity"
joint = "hub_bearing"

[[load_case]]
name = "spin"
duration = "20 ms"
output_rate = "5 kHz"
integrator = {{ rho_inf = 0.8, max_step = "0.02 ms", tolerance = 1e-6 }}
"#
        )),
    }
    s
}

/// Torsional natural frequencies (Hz) of the built system at its initial
/// state: modes whose `end_b` node turns about the tube axis with no other
/// motion of the node.
fn torsional_hz(built: &mut Simulation) -> Vec<f64> {
    let b = FlexBodyId(0);
    let tip = built
        .system
        .flex_node_marker(b, "end_b", Quat::identity())
        .unwrap();
    let init = built.initial_state().unwrap();
    let n = built.system.sizes();
    let z = vec![0.0; n.n_v];
    let lin = clonk_mbd::linear::linearize(
        &built.system,
        &DaePoint {
            t: 0.0,
            q: &init.q,
            v: &init.v,
            vdot: &z,
            lambda: &init.lambda,
        },
    )
    .unwrap();
    let mut out = Vec::new();
    for m in &lin.modes {
        if m.im <= 1.0 {
            continue;
        }
        let re: Vec<f64> = m.shape.iter().map(|s| s.0).collect();
        let im: Vec<f64> = m.shape.iter().map(|s| s.1).collect();
        let (sr, si) = (
            built.system.marker_state(tip, &init.q, &re),
            built.system.marker_state(tip, &init.q, &im),
        );
        let wx = sr.omega.x.hypot(si.omega.x);
        let w = (sr.omega.norm_squared() + si.omega.norm_squared()).sqrt();
        let v = (sr.vel.norm_squared() + si.vel.norm_squared()).sqrt();
        if wx > 0.999 * w && v < 1e-3 * w * L && w > 0.0 {
            out.push(m.omega_n / std::f64::consts::TAU);
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

fn clamped_free_fem_hz(tube: &Tube) -> f64 {
    let r = clonk_fem::modal::analyse(
        &tube.model,
        &tube.masters,
        &["end_a".to_string()],
        Want::below_hz(2500.0),
    )
    .unwrap();
    let classes = r.classes.unwrap();
    classes
        .iter()
        .find(|c| c.class.kind == ModeKind::Torsional)
        .expect("a torsional mode below 2.5 kHz")
        .frequency
}

#[test]
fn flexible_tube_from_model_file_clamped_and_on_a_hub() {
    let dir = temp_dir("model");
    let tube = tube_superelement(&dir);
    let f_cf = clamped_free_fem_hz(&tube);

    // 1. Clamped at end_a.
    let path = dir.join("clamped.toml");
    std::fs::write(
        &path,
        model_text(tube.mass, tube.j_t, tube.nq, None, "tube.se.h5"),
    )
    .unwrap();
    let model = clonk_model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut built = clonk_sim::build(&model, "modal").unwrap();
    assert_eq!(built.flexible.len(), 1);
    assert_eq!(built.flexible[0].modes, tube.nq);
    assert_eq!(built.system.sizes().n_v, 6 + tube.nq);
    let ft = torsional_hz(&mut built);
    let e1 = ft[0] / f_cf - 1.0;
    eprintln!(
        "clamped tube: torsion {:.2} Hz (mbd, {} modes) vs {f_cf:.2} Hz (shell model), {:+.3} %; c/(4L) = {:.1} Hz",
        ft[0],
        tube.nq,
        100.0 * e1,
        (210e9 / 2.6 / 7850.0f64).sqrt() / (4.0 * L)
    );
    assert!(e1.abs() < 5e-3, "clamped–free torsion off by {e1:e}");

    // 2. On a hub of 10 J_t.
    let ratio = 10.0;
    let path = dir.join("hub.toml");
    std::fs::write(
        &path,
        model_text(
            tube.mass,
            tube.j_t,
            tube.nq,
            Some(ratio * tube.j_t),
            "tube.se.h5",
        ),
    )
    .unwrap();
    let model = clonk_model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut built = clonk_sim::build(&model, "spin").unwrap();
    let fh = torsional_hz(&mut built);
    // tan x = −ratio x on (π/2, π), by bisection.
    let (mut lo, mut hi) = (std::f64::consts::FRAC_PI_2 + 1e-12, std::f64::consts::PI);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid.tan() + ratio * mid < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let x = 0.5 * (lo + hi);
    let c = 4.0 * L * f_cf;
    let f_ref = c * x / (std::f64::consts::TAU * L);
    let e2 = fh[0] / f_ref - 1.0;
    eprintln!(
        "hub + tube: torsion {:.2} Hz vs {f_ref:.2} Hz (kL = {x:.5}, c = {c:.1} m/s), {:+.3} %",
        fh[0],
        100.0 * e2
    );
    assert!(e2.abs() < 5e-3, "hub–tube torsion off by {e2:e}");

    // 3. A 20 ms transient.
    let mut built = clonk_sim::build(&model, "spin").unwrap();
    let init = built.initial_state().unwrap();
    let out = clonk_sim::run::run_until(&mut built, &init, 0.02, &mut |_| {}).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    let s = out.stats;
    let (q, v) = {
        // Replay the final state: the run's last sample is at t = 20 ms.
        let mut gen =
            clonk_mbd::GenAlpha::new(&built.system, 0.0, &init.q, &init.v, built.integrator)
                .unwrap();
        gen.run(&mut built.system, 0.02, |_| {}).unwrap();
        (gen.state().q.to_vec(), gen.state().v.to_vec())
    };
    let hx = built.system.angular_momentum(&q, &v).dot(&V3::x());
    // ∫T dt of the ramp to 20 N m over 5 ms, then held to 20 ms.
    let impulse = 20.0 * (0.02 - 0.0025);
    let e3 = hx / impulse - 1.0;
    let hub_speed = out.channel(&built, "hub_speed").unwrap();
    let tip = out.channel(&built, "tip_velocity").unwrap();
    eprintln!(
        "transient 20 ms: {} steps, {} Newton iterations, {:.2} s wall; H_x = {hx:.6} vs {impulse:.6} N m s ({e3:+.2e}); hub speed {:.3} rad/s, |tip v_z| max {:.2e} m/s",
        s.steps,
        s.newton_iterations,
        out.wall_time,
        hub_speed.last().unwrap(),
        tip.iter().fold(0.0f64, |a, x| a.max(x.abs()))
    );
    assert!(
        e3.abs() < 1e-3,
        "angular momentum {hx} vs impulse {impulse}"
    );
    // An axial torque on an axisymmetric tube moves its tip node along the
    // axis of rotation only (symmetry; round-off level).
    assert!(tip.iter().all(|x| x.abs() < 1e-9), "lateral tip motion");
    std::fs::remove_dir_all(&dir).ok();
}

/// A missing superelement file: the error names the model file and line of
/// the `[[component]]` entry, the component, the missing file and what
/// makes it.
#[test]
fn missing_superelement_file_is_a_clear_error() {
    let dir = temp_dir("missing");
    let path = dir.join("clamped.toml");
    let text = model_text(1.0, 2.0e-3, 12, None, "nowhere.se.h5");
    let line = text
        .lines()
        .position(|l| l == "[[component]]")
        .map(|k| k + 2)
        .unwrap();
    std::fs::write(&path, text).unwrap();
    let model = clonk_model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let e = clonk_sim::build(&model, "modal").unwrap_err().to_string();
    eprintln!("{e}");
    assert!(e.starts_with(&format!("{}:{line}:", path.display())), "{e}");
    assert!(
        e.contains("component `tube`") && e.contains("nowhere.se.h5"),
        "{e}"
    );
    assert!(
        e.contains("does not exist") && e.contains("clonk reduce"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
