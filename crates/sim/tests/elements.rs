//! The model elements of issue 19 through the whole chain (model file →
//! validation → builder → integrator), against closed forms:
//!
//! - a rotational spring with lash, a free inertia crossing the gap: the
//!   period of the piecewise-linear oscillator;
//! - the cubic spring's static deflection under a constant torque;
//! - load-dependent friction with a static peak: the break-away torque;
//! - the sensor acquisition chain applied to the run's channels.

use std::f64::consts::PI;
use std::path::PathBuf;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("clonk_elements_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// One flywheel (Izz = 0.01 kg m²) on a revolute joint about z, with the
/// given extra entries.
fn flywheel(extra: &str) -> String {
    format!(
        r#"
[model]
name = "flywheel"
[[part]]
name = "ground"
ground = true
[[part]]
name = "fly"
mass = "1 kg"
inertia = ["0.01 kg m^2", "0.01 kg m^2", "0.01 kg m^2"]
[[joint]]
name = "pivot"
kind = "revolute"
i = "fly"
j = "ground"
axis = [0, 0, 1]
{extra}
"#
    )
}

fn run(name: &str, text: &str, case: &str) -> (clonk_sim::Simulation, clonk_sim::RunOutput) {
    let p = write(name, text);
    let m = clonk_model::load(&p).unwrap_or_else(|e| panic!("{e}"));
    let mut b = clonk_sim::build(&m, case).unwrap_or_else(|e| panic!("{e}"));
    let init = b.initial_state().unwrap_or_else(|e| panic!("{e}"));
    let out = clonk_sim::run_transient(&mut b, &init, &mut |_| {}).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    (b, out)
}

/// Upward zero crossings of `x` (linear interpolation between samples).
fn up_crossings(t: &[f64], x: &[f64]) -> Vec<f64> {
    (1..x.len())
        .filter(|&k| x[k - 1] < 0.0 && x[k] >= 0.0)
        .map(|k| t[k - 1] + (t[k] - t[k - 1]) * (-x[k - 1]) / (x[k] - x[k - 1]))
        .collect()
}

// Reference: an inertia J on a spring k with total free play b, no
// damping, started at the gap centre at speed v0. It crosses half the gap
// in (b/2)/v0, stays in contact for half an elastic period π/ω,
// ω = √(k/J) (the contact is a half sine entered and left at ±v0), crosses
// the whole gap in b/v0, contacts the other side for π/ω and returns to
// the centre in (b/2)/v0:
//     T = 4 (b/2)/v0 + 2π/ω,
// the elastic excursion beyond the gap being A = v0/ω.
// J = 0.01 kg m², k = 1000 N m/rad, b = 2°, v0 = 1 rad/s: T = 89.68 ms.
#[test]
fn lash_oscillator_period_is_closed_form() {
    let text = flywheel(
        r#"
[[force]]
name = "spring"
kind = "rotational_spring_damper"
joint = "pivot"
stiffness = "1000 N m/rad"
lash = "2 deg"
[[sensor]]
name = "angle"
quantity = "angle"
joint = "pivot"
[[load_case]]
name = "free"
duration = "0.3 s"
output_rate = "20 kHz"
integrator = { max_step = "0.05 ms" }
[[load_case.speed]]
joint = "pivot"
value = "1 rad/s"
"#,
    );
    let (b, out) = run("lash", &text, "free");
    let th = out.channel(&b, "angle").unwrap();
    let (j, k, lash, v0) = (0.01f64, 1000.0f64, 2.0f64.to_radians(), 1.0f64);
    let w = (k / j).sqrt();
    let period = 4.0 * (lash / 2.0) / v0 + 2.0 * PI / w;
    let ups = up_crossings(&out.time, th);
    assert!(ups.len() >= 3, "{ups:?}");
    for p in ups.windows(2).map(|w| w[1] - w[0]) {
        assert!(
            (p / period - 1.0).abs() < 1e-3,
            "period {p} s, closed form {period} s"
        );
    }
    let peak = th.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let want = lash / 2.0 + v0 / w;
    assert!((peak / want - 1.0).abs() < 2e-3, "peak {peak} vs {want}");
}

/// The real root of k d + k3 d³ = T (Newton from T/k, monotone).
fn cubic_root(k: f64, k3: f64, t: f64) -> f64 {
    let mut d = t / k;
    for _ in 0..50 {
        d -= (k * d + k3 * d * d * d - t) / (k + 3.0 * k3 * d * d);
    }
    d
}

// Reference: at rest under a constant torque T the spring carries T, so
// its elastic deflection d is the root of k d + k3 d³ = T (k = 1000 N m/rad,
// k3 = 1e6 N m/rad³, T = 50 N m: d = 28.0 mrad against 50 mrad linear);
// with a free play b the joint turns b/2 + d.
#[test]
fn cubic_static_deflection_is_the_root() {
    for (lash_deg, name) in [(0.0, "cubic"), (1.0, "cubic_lash")] {
        let text = flywheel(&format!(
            r#"
[[force]]
name = "spring"
kind = "rotational_spring_damper"
joint = "pivot"
stiffness = "1000 N m/rad"
cubic = "1e6 N m/rad^3"
lash = "{lash_deg} deg"
[[force]]
name = "load"
kind = "torque"
i = "fly"
axis = [0, 0, 1]
law = {{ kind = "constant", value = "50 N m" }}
[[sensor]]
name = "angle"
quantity = "angle"
joint = "pivot"
[[sensor]]
name = "torque"
quantity = "torque"
force = "spring"
[[load_case]]
name = "hold"
duration = "1 ms"
initial = "static"
"#
        ));
        let (b, out) = run(name, &text, "hold");
        let d = cubic_root(1000.0, 1e6, 50.0);
        let want = f64::to_radians(lash_deg) / 2.0 + d;
        let th = out.channel(&b, "angle").unwrap()[0].abs();
        assert!(
            (th / want - 1.0).abs() < 1e-6,
            "{name}: {th} rad vs {want} rad"
        );
        let tq = out.channel(&b, "torque").unwrap()[0].abs();
        assert!((tq / 50.0 - 1.0).abs() < 1e-6, "{name}: spring torque {tq}");
    }
}

// Reference: a pinion (r_p = 30 mm, no friction) held by T_P = 1 N m and a
// wheel (r_w = 60 mm, ρ = 2) on a bearing with friction μ_k = 0.1 of the
// mesh load, static ratio 2. While they stick the pinion's balance fixes
// the mesh torque on the wheel, ρ T_P = 2 N m, so the friction can hold up
// to μ_s ρ T_P = 2 × 0.1 × 2 = 0.4 N m (the kinetic level being 0.2 N m): the
// wheel breaks away when its torque beyond the balancing ρ T_P reaches
// static_ratio × μ_k ρ T_P. The regularised law (tanh over 0.002 rad/s,
// Stribeck decay over 0.2 rad/s) peaks at 0.3 % below it, at a creep speed
// ω* of a few ω_r, where the break-away is read (late by the inertia: near
// the peak dg/dω → 0 and the creep stops tracking the ramp; 0.7 % here,
// hence 1 % on both levels); the ramp is
// 0.2 N m/s, sampled every 1 ms. (The run starts assembled, the mesh
// undeflected: its load settles in a few damped mesh periods, ~1 ms.)
#[test]
fn load_dependent_friction_breaks_away_at_the_static_level() {
    let text = r#"
[model]
name = "breakaway"
[[part]]
name = "ground"
ground = true
[[part]]
name = "pinion"
mass = "1 kg"
inertia = ["1e-3 kg m^2", "1e-3 kg m^2", "1e-3 kg m^2"]
[[part]]
name = "wheel"
mass = "1 kg"
inertia = ["5e-3 kg m^2", "5e-3 kg m^2", "5e-3 kg m^2"]
position = [0.09, 0, 0]
[[joint]]
name = "pb"
kind = "revolute"
i = "pinion"
j = "ground"
axis = [0, 0, 1]
[[joint]]
name = "wb"
kind = "revolute"
i = "wheel"
j = "ground"
at = [0.09, 0, 0]
axis = [0, 0, 1]
[[gear_pair]]
name = "mesh"
pinion = "pinion"
wheel = "wheel"
radii = ["30 mm", "60 mm"]
stiffness = "1e7 N/m"
backlash = "0 um"
mesh_damping = 0.2
[[force]]
name = "hold"
kind = "torque"
i = "pinion"
axis = [0, 0, 1]
law = { kind = "constant", value = "1 N m" }
[[force]]
name = "drive"
kind = "torque"
i = "wheel"
axis = [0, 0, 1]
law = { kind = "ramp", from = "-2 N m", value = "-1.2 N m", t0 = "0 s", t1 = "4 s" }
[[force]]
name = "bearing"
kind = "friction"
joint = "wb"
coefficient = 0.1
normal_from = "mesh"
static_ratio = 2
stribeck_speed = "0.2 rad/s"
[[sensor]]
name = "w"
quantity = "angular_velocity"
joint = "wb"
[[load_case]]
name = "ramp"
duration = "3 s"
initial = "assembled"
output_rate = "1 kHz"
"#;
    let (b, out) = run("breakaway", text, "ramp");
    let w = out.channel(&b, "w").unwrap();
    // The regularised law g(ω) = (1 + (r − 1) exp(−(ω/ω_s)²)) tanh(ω/ω_r)
    // (times μ_k ρ T_P) peaks at ω*: creeping below ω* the wheel carries
    // the ramp quasi-statically (ΔT = μ_k ρ T_P g(ω)), past it it slides.
    let g = |x: f64| (1.0 + (-(x / 0.2f64).powi(2)).exp()) * (x / 0.002f64).tanh();
    let (w_star, g_star) = (1..20_000)
        .map(|i| i as f64 * 1e-6)
        .map(|x| (x, g(x)))
        .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    // After the start (the mesh load settles within 0.1 s, ΔT = 0.02 N m).
    let settled = out.time.iter().position(|&t| t >= 0.1).unwrap();
    assert!(w[settled].abs() < w_star, "{}", w[settled]);
    let k = settled
        + w[settled..]
            .iter()
            .position(|x| x.abs() > w_star)
            .expect("the wheel never broke away");
    let excess = 0.2 * out.time[k];
    let kinetic = 0.1 * 2.0 * 1.0;
    assert!(
        (excess / (2.0 * kinetic) - 1.0).abs() < 1e-2,
        "break-away at {excess} N m beyond the balance, static level {}",
        2.0 * kinetic
    );
    assert!(
        (excess / (kinetic * g_star) - 1.0).abs() < 1e-2,
        "break-away at {excess} N m, peak of the regularised law {}",
        kinetic * g_star
    );
    // Past it, it slides at the kinetic level: the speed runs away.
    assert!(w[w.len() - 1].abs() > 10.0, "{}", w[w.len() - 1]);
}

// Reference: the run's acquired channel is the ideal one through
// clonk_signal::acquisition::apply (the same chain in plain numbers): the
// same inertia on a linear spring, read ideally and through a 4th-order
// 500 Hz Butterworth, gain 2, offset 0.1 rad and 1 ms delay.
#[test]
fn channels_pass_through_their_acquisition_chain() {
    let text = flywheel(
        r#"
[[force]]
name = "spring"
kind = "rotational_spring_damper"
joint = "pivot"
stiffness = "1000 N m/rad"
[[sensor]]
name = "ideal"
quantity = "angle"
joint = "pivot"
[[sensor]]
name = "acquired"
quantity = "angle"
joint = "pivot"
acquisition = { filter = "butterworth", order = 4, cutoff = "500 Hz", delay = "1 ms", gain = 2, offset = "0.1 rad" }
[[load_case]]
name = "free"
duration = "0.05 s"
output_rate = "10 kHz"
[[load_case.speed]]
joint = "pivot"
value = "1 rad/s"
"#,
    );
    let (b, out) = run("acquired", &text, "free");
    let ideal = out.channel(&b, "ideal").unwrap();
    let got = out.channel(&b, "acquired").unwrap();
    let chain = clonk_signal::acquisition::Chain {
        filter: Some((4, 500.0)),
        gain: 2.0,
        offset: 0.1,
        delay: 1e-3,
    };
    let want = clonk_signal::acquisition::apply(&out.time, ideal, &chain).unwrap();
    assert_eq!(got, &want[..]);
    // Held at the first value, 2 × 0 + 0.1 rad, for the first millisecond.
    assert_eq!(got[5], 0.1);
}
