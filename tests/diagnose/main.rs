//! `clonk diagnose` on concealed effects (the small suite; the rig suite
//! is in examples/).
//!
//! The truth is not clonk: a rotor on a torsional spring-damper integrated
//! here with classical fourth-order Runge–Kutta at 10 µs, with dry friction
//! as the LuGre bristle model (Canudas de Wit, Olsson, Åström & Lischinsky,
//! "A new model for control of systems with friction", IEEE TAC 40(3),
//! 1995, eqs. 1–3) instead of the tanh-Coulomb law of clonk's candidate.
//! The records get 2 % white measurement noise (of each channel's
//! standard deviation) from a fixed generator. The tool sees the nominal
//! model file and the record only; the truth is in this file.

#[path = "../support/mod.rs"]
mod support;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use support::{clonk, repo, run, scratch};

/// The nominal model of the tests (J, k, c and the released torque).
const J: f64 = 0.05;
const K: f64 = 2000.0;
const C: f64 = 0.5;
const T_PRELOAD: f64 = 20.0;

/// What the truth holds that the nominal model may not.
#[derive(Clone, Copy)]
struct Truth {
    stiffness: f64,
    damping: f64,
    /// LuGre Coulomb level (N m); 0 = no friction.
    coulomb: f64,
    /// Added to the recorded speed (rad/s).
    speed_offset: f64,
    /// Total free play of the shaft (rad): no torque inside ±lash/2.
    lash: f64,
    /// Hardening term k3·d³ of the shaft (N m/rad³).
    cubic: f64,
}

const NOMINAL: Truth = Truth {
    stiffness: K,
    damping: C,
    coulomb: 0.0,
    speed_offset: 0.0,
    lash: 0.0,
    cubic: 0.0,
};

fn torque(t: f64) -> f64 {
    // The file's ramp: 20 N m to 0 between 50 and 60 ms.
    if t <= 0.05 {
        T_PRELOAD
    } else if t >= 0.06 {
        0.0
    } else {
        T_PRELOAD * (0.06 - t) / 0.01
    }
}

/// (θ, ω, z) of the rotor: J ω̇ = T − k θ − c ω − F,
/// F = σ0 z + σ1 ż, ż = ω − σ0 |ω| z / Tc (LuGre without Stribeck).
fn rates(tr: &Truth, t: f64, s: [f64; 3]) -> [f64; 3] {
    let (sigma0, sigma1) = (1.0e4, 10.0);
    let [th, w, z] = s;
    let (zd, f) = if tr.coulomb > 0.0 {
        let zd = w - sigma0 * w.abs() * z / tr.coulomb;
        (zd, sigma0 * z + sigma1 * zd)
    } else {
        (0.0, 0.0)
    };
    let wd = (torque(t) - shaft(tr, th, w) - f) / J;
    [w, wd, zd]
}

/// Shaft torque: a dead zone of total width `lash` (no torque, no damping
/// inside it), then k d + k3 d³ + c ω in contact.
fn shaft(tr: &Truth, th: f64, w: f64) -> f64 {
    let h = tr.lash / 2.0;
    let d = if th > h {
        th - h
    } else if th < -h {
        th + h
    } else {
        return 0.0;
    };
    tr.stiffness * d + tr.cubic * d.powi(3) + tr.damping * w
}

/// The static deflection under the preload: k d + k3 d³ = T (Newton).
fn static_angle(tr: &Truth) -> f64 {
    let mut d = T_PRELOAD / tr.stiffness;
    for _ in 0..50 {
        d -= (tr.stiffness * d + tr.cubic * d.powi(3) - T_PRELOAD)
            / (tr.stiffness + 3.0 * tr.cubic * d * d);
    }
    d + tr.lash / 2.0
}

/// The record: time, angle, speed at 2 kHz over 0.6 s, with noise.
fn record(tr: &Truth, seed: u64) -> String {
    let h = 1e-5;
    let mut s = [static_angle(tr), 0.0, 0.0];
    let mut rows: Vec<[f64; 3]> = vec![[0.0, s[0], s[1]]];
    for n in 0..60_000 {
        let t = n as f64 * h;
        let add =
            |a: [f64; 3], b: [f64; 3], f: f64| [a[0] + f * b[0], a[1] + f * b[1], a[2] + f * b[2]];
        let k1 = rates(tr, t, s);
        let k2 = rates(tr, t + h / 2.0, add(s, k1, h / 2.0));
        let k3 = rates(tr, t + h / 2.0, add(s, k2, h / 2.0));
        let k4 = rates(tr, t + h, add(s, k3, h));
        for i in 0..3 {
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if (n + 1) % 50 == 0 {
            rows.push([(n + 1) as f64 * h, s[0], s[1]]);
        }
    }
    let std = |k: usize| {
        let m = rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64;
        (rows.iter().map(|r| (r[k] - m).powi(2)).sum::<f64>() / rows.len() as f64).sqrt()
    };
    let (sa, sw) = (std(1), std(2));
    let mut g = Gauss(seed.wrapping_mul(2654435761).wrapping_add(1));
    let mut out = String::from("time,rotor_angle,rotor_speed\n");
    for r in &rows {
        let a = r[1] + 0.02 * sa * g.next();
        let w = r[2] + 0.02 * sw * g.next() + tr.speed_offset;
        let _ = writeln!(out, "{:.9},{a:.10e},{w:.10e}", r[0]);
    }
    out
}

/// Standard normal numbers by Box–Muller from a 64-bit LCG (Knuth's MMIX
/// constants).
struct Gauss(u64);

impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

fn model() -> PathBuf {
    repo().join("tests/diagnose/oscillator.toml")
}

/// Runs `clonk diagnose` on the record of `truth`: the report.
fn diagnose(name: &str, truth: &Truth, seed: u64) -> (serde_json::Value, PathBuf) {
    let dir = scratch(&format!("diagnose_{name}_{seed}"));
    let rec = dir.join("record.csv");
    std::fs::write(&rec, record(truth, seed)).unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) = run(clonk()
        .arg("diagnose")
        .arg(model())
        .args(["--case", "release", "--recording"])
        .arg(&rec)
        .arg("--out")
        .arg(&out));
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    // Whatever the verdict, the written model re-runs to the reported fit.
    let (after, resim) = (
        report["nrmse_after"].as_f64().unwrap(),
        report["nrmse_after_resimulated"].as_f64().unwrap(),
    );
    assert!(
        (resim / after - 1.0).abs() < 1e-6,
        "{name}: {resim} vs {after}"
    );
    (report, out)
}

fn verdict(r: &serde_json::Value) -> Vec<(String, String)> {
    r["verdict"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["physics"].as_str().unwrap().to_string(),
                f["location"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

fn recalibrated(r: &serde_json::Value, name: &str) -> f64 {
    r["recalibration"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["name"] == name)
        .map(|x| num(&x["value"]))
        .unwrap_or(f64::NAN)
}

#[test]
fn concealed_friction_is_named_located_and_fitted() {
    // LuGre Coulomb level 0.8 N m: in steady sliding ż → 0 and the
    // friction torque is the Coulomb level (eq. 3 of the LuGre paper with
    // g(v) = Fc), the value the tanh-Coulomb candidate must come back with.
    let truth = Truth {
        coulomb: 0.8,
        ..NOMINAL
    };
    for seed in [1, 2] {
        let (r, out) = diagnose("friction", &truth, seed);
        let v = verdict(&r);
        assert_eq!(
            v[0],
            ("coulomb_friction".to_string(), "rotor_bearing".to_string()),
            "{v:?}"
        );
        let f = &r["verdict"][0];
        let tc = num(&f["parameters"]["torque"]);
        assert!((tc / 0.8 - 1.0).abs() < 0.10, "fitted {tc} N m against 0.8");
        let (before, after) = (num(&r["nrmse_before"]), num(&r["nrmse_after"]));
        assert!(after * 5.0 < before, "held-out NRMSE {before} -> {after}");
        // The updated model re-simulates to the reported figure.
        let resim = num(&r["nrmse_after_resimulated"]);
        assert!((resim / after - 1.0).abs() < 1e-6, "{resim} vs {after}");
        let text = std::fs::read_to_string(out.join("updated_model.toml")).unwrap();
        assert!(text.contains("diagnosed_friction_rotor_bearing"));
        let html = std::fs::read_to_string(out.join("report.html")).unwrap();
        assert!(html.contains("<svg") && html.contains("coulomb_friction"));
    }
}

#[test]
fn noise_only_is_none() {
    for seed in [3, 4] {
        let (r, _) = diagnose("null", &NOMINAL, seed);
        let v = verdict(&r);
        assert_eq!(v[0].0, "none", "{v:?}");
        assert!(
            !v.iter().any(|f| f.0 != "none" && f.0 != "not_identifiable"),
            "{v:?}"
        );
    }
}

#[test]
fn a_parameter_error_is_a_recalibration_not_new_physics() {
    // Stiffness 8 % high and damping ×3 in the truth: the answer is `none`
    // with the stiffness and damping recalibrated.
    let truth = Truth {
        stiffness: 1.08 * K,
        damping: 3.0 * C,
        ..NOMINAL
    };
    let (r, _) = diagnose("decoy", &truth, 5);
    let v = verdict(&r);
    assert_eq!(v[0].0, "none", "{v:?}");
    let k = recalibrated(&r, "force.shaft.stiffness");
    let c = recalibrated(&r, "force.shaft.damping");
    assert!((k / (1.08 * K) - 1.0).abs() < 0.01, "k {k}");
    assert!((c / (3.0 * C) - 1.0).abs() < 0.10, "c {c}");
}

#[test]
fn a_speed_offset_is_the_sensor_not_the_physics() {
    // +0.05 rad/s on the recorded speed (about 10 noise levels).
    let truth = Truth {
        speed_offset: 0.05,
        ..NOMINAL
    };
    let (r, _) = diagnose("offset", &truth, 6);
    let v = verdict(&r);
    assert_eq!(
        v[0],
        ("sensor_offset".to_string(), "rotor_speed".to_string()),
        "{v:?}"
    );
    let b = num(&r["verdict"][0]["parameters"]["offset"]);
    assert!((b / 0.05 - 1.0).abs() < 0.10, "offset {b}");
}

#[test]
fn an_offset_on_top_of_a_stiffness_error_is_the_sensor_with_a_recalibration() {
    // Stiffness 8 % high and +0.05 rad/s on the recorded speed: the offset
    // is named, the stiffness recalibrated, and no physics claimed.
    let truth = Truth {
        stiffness: 1.08 * K,
        speed_offset: 0.05,
        ..NOMINAL
    };
    let (r, _) = diagnose("decoy_offset", &truth, 10);
    let v = verdict(&r);
    assert_eq!(
        v[0],
        ("sensor_offset".to_string(), "rotor_speed".to_string()),
        "{v:?}"
    );
    assert!(
        !v.iter().any(|f| f.0 == "coulomb_friction"
            || f.0 == "viscous_damping"
            || f.0 == "backlash"
            || f.0 == "cubic_stiffness"),
        "{v:?}"
    );
    let k = recalibrated(&r, "force.shaft.stiffness");
    assert!((k / (1.08 * K) - 1.0).abs() < 0.01, "k {k}");
}

#[test]
fn shaft_backlash_is_named_and_its_width_fitted() {
    // 0.3° of total free play in the shaft; the rotor swings through it
    // on every half period of the 0.57° decay after the release.
    let lash = 0.3f64.to_radians();
    let truth = Truth { lash, ..NOMINAL };
    let (r, _) = diagnose("lash", &truth, 8);
    let v = verdict(&r);
    assert_eq!(v[0], ("backlash".to_string(), "shaft".to_string()), "{v:?}");
    let b = num(&r["verdict"][0]["parameters"]["lash"]);
    assert!((b / lash - 1.0).abs() < 0.10, "lash {b} rad against {lash}");
    assert!(num(&r["nrmse_after"]) * 5.0 < num(&r["nrmse_before"]));
}

#[test]
fn a_hardening_shaft_is_cubic_stiffness() {
    // k3 = 2e6 N m/rad³: the cubic torque is 10 % of the linear one at the
    // 0.01 rad of the preload.
    let truth = Truth {
        cubic: 2.0e6,
        ..NOMINAL
    };
    let (r, _) = diagnose("cubic", &truth, 9);
    let v = verdict(&r);
    assert_eq!(
        v[0],
        ("cubic_stiffness".to_string(), "shaft".to_string()),
        "{v:?}"
    );
    let k3 = num(&r["verdict"][0]["parameters"]["cubic"]);
    assert!((k3 / 2.0e6 - 1.0).abs() < 0.10, "k3 {k3}");
}

#[test]
fn a_recording_in_the_wrong_unit_is_refused() {
    let dir = scratch("diagnose_unit");
    let rec = dir.join("record.csv");
    let text = record(&NOMINAL, 7).replacen("rotor_speed", "rotor_speed [m/s]", 1);
    std::fs::write(&rec, text).unwrap();
    let (code, _, stderr) = run(clonk()
        .arg("diagnose")
        .arg(model())
        .args(["--case", "release", "--recording"])
        .arg(&rec)
        .arg("--out")
        .arg(dir.join("out")));
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("rotor_speed") && stderr.contains("rad/s"),
        "{stderr}"
    );
    assert!(!Path::new(&dir.join("out/report.json")).exists());
}
