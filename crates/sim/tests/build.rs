//! The builder on small models with closed-form answers, and its errors.
//!
//! References:
//! - a torsional spring between two bodies on bearings (the form of seed
//!   000 eq. 2, k12 between θ1 and θ2), one body also held to ground by
//!   k2: the two undamped natural frequencies of J θ̈ + K θ = 0,
//!   K = [[k, −k], [−k, k + k2]], J = diag(J1, J2), in closed form
//!   ω² = (b ∓ √(b² − 4 det K / (J1 J2)))/2, b = k/J1 + (k + k2)/J2
//!   (tolerance 1e-6 relative: the linearisation uses central differences
//!   with step 1e-6 on an exactly linear model);
//! - flexible components are refused with an error that names the part
//!   (the builder does not map superelements yet).

use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn two_inertia_chain_frequencies_are_closed_form() {
    let dir = std::env::temp_dir().join(format!("clonk_build_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("two.toml");
    std::fs::write(
        &p,
        r#"
[model]
name = "two"
[[part]]
name = "ground"
ground = true
[[part]]
name = "a"
mass = "1 kg"
inertia = ["0.1 kg m^2", "0.1 kg m^2", "0.2 kg m^2"]
[[part]]
name = "b"
mass = "1 kg"
inertia = ["0.3 kg m^2", "0.3 kg m^2", "0.5 kg m^2"]
position = [1, 0, 0]
[[joint]]
name = "ja"
kind = "revolute"
i = "a"
j = "ground"
axis = [0, 0, 1]
[[joint]]
name = "jb"
kind = "revolute"
i = "b"
j = "ground"
at = [1, 0, 0]
axis = [0, 0, 1]
[[force]]
name = "k"
kind = "rotational_spring_damper"
i = "a"
j = "b"
axis = [0, 0, 1]
stiffness = "1000 N m/rad"
[[force]]
name = "k2"
kind = "rotational_spring_damper"
joint = "jb"
stiffness = "3000 N m/rad"
[[sensor]]
name = "twist"
quantity = "torque"
force = "k"
[[load_case]]
name = "free"
duration = "0.1 s"
"#,
    )
    .unwrap();
    let m = clonk_model::load(&p).unwrap();
    let b = clonk_sim::build(&m, "free").unwrap();
    let init = b.initial_state().unwrap();
    let modes = clonk_sim::run::eigen(&b, &init).unwrap();
    let (j1, j2, k, k2) = (0.2f64, 0.5f64, 1000.0f64, 3000.0f64);
    let bb = k / j1 + (k + k2) / j2;
    let det = (k * (k + k2) - k * k) / (j1 * j2);
    let w1 = ((bb - (bb * bb - 4.0 * det).sqrt()) / 2.0).sqrt() / (2.0 * std::f64::consts::PI);
    let w2 = ((bb + (bb * bb - 4.0 * det).sqrt()) / 2.0).sqrt() / (2.0 * std::f64::consts::PI);
    assert_eq!(modes.coordinates, vec!["ja", "jb"]);
    assert_eq!(modes.modes.len(), 2);
    assert!(
        (modes.modes[0].frequency / w1 - 1.0).abs() < 1e-6,
        "{}",
        modes.modes[0].frequency
    );
    assert!(
        (modes.modes[1].frequency / w2 - 1.0).abs() < 1e-6,
        "{}",
        modes.modes[1].frequency
    );
    // The spring torque sensor reads k (θa − θb): zero at rest.
    let mut v = [1.0];
    let n = b.system.n_bodies();
    b.read_sensors_into(0.0, &init.q, &init.v, &vec![0.0; 6 * n], &mut v);
    assert_eq!(v[0], 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

/// The driveline's tubes need their superelement files (`clonk reduce`,
/// not committed). Without them the build stops at the first tube with the
/// model file and line of its `[[component]]` entry and the command that
/// makes the file; with them (made locally) the three tubes are built with
/// seed 001 Table 3's mode counts.
#[test]
fn driveline_tubes_need_their_superelement_files() {
    let path = repo().join("models/three_piece_driveline.toml");
    let m = clonk_model::load(&path).unwrap();
    let have = ["front", "middle", "rear"]
        .iter()
        .all(|t| repo().join(format!("meshes/{t}_tube.se.h5")).exists());
    match clonk_sim::build(&m, "tip_in") {
        Ok(b) => {
            assert!(have, "built without the superelement files");
            let modes: Vec<usize> = b.flexible.iter().map(|f| f.modes).collect();
            assert_eq!(modes, vec![91, 60, 85]);
        }
        Err(e) => {
            let e = e.to_string();
            let text = std::fs::read_to_string(&path).unwrap();
            let line = text
                .lines()
                .position(|l| l == "name = \"front_tube\"")
                .map(|k| k + 1)
                .unwrap();
            let line = text
                .lines()
                .enumerate()
                .skip(line)
                .find(|(_, l)| *l == "name = \"front_tube\"");
            assert!(!have || !e.contains("does not exist"), "{e}");
            assert!(
                e.contains(&format!(
                    "three_piece_driveline.toml:{}:",
                    line.unwrap().0 + 1
                )),
                "{e}"
            );
            assert!(e.contains("component `front_tube`"), "{e}");
            assert!(
                e.contains("clonk reduce")
                    && e.contains("models/front_tube.toml --out")
                    && e.contains("meshes/front_tube.se.h5"),
                "{e}"
            );
        }
    }
}

#[test]
fn unknown_case_lists_the_cases() {
    let m = clonk_model::load(&repo().join("models/clunk_rig_case1.toml")).unwrap();
    let e = clonk_sim::build(&m, "run99").unwrap_err().to_string();
    assert!(e.contains("run99") && e.contains("run4"), "{e}");
}
