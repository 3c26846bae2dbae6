//! Bad input, table-driven (issue 20): every case is a model file or a
//! command line that must end with exit code 2 and a message naming the
//! file and the item (and the line, where the problem is in a file), and
//! must leave an existing output in `--out` as it was.

#[path = "../support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};
use support::{clonk, repo, run, scratch};

/// A small valid model: a flywheel on a torsion spring, one sensor, a
/// 0.1 s load case. The cases below edit it.
const BASE: &str = r#"[model]
name = "probe"

[[part]]
name = "ground"
ground = true

[[part]]
name = "fly"
mass = "1 kg"
inertia = [0.01, 0.01, 0.01]

[[joint]]
name = "pivot"
kind = "revolute"
i = "fly"
j = "ground"
axis = [0, 0, 1]

[[force]]
name = "spring"
kind = "rotational_spring_damper"
joint = "pivot"
stiffness = "1000 N m/rad"
damping = "0.1 N m s/rad"

[[sensor]]
name = "angle"
quantity = "angle"
joint = "pivot"

[[load_case]]
name = "run"
duration = "0.1 s"
speed = [{ joint = "pivot", value = "1 rad/s" }]
output_rate = "1 kHz"
"#;

/// A second wheel on its own bearing, for gear pairs and couplers.
const WHEEL: &str = r#"
[[part]]
name = "wheel"
mass = "2 kg"
inertia = [0.02, 0.02, 0.02]

[[joint]]
name = "wheel_bearing"
kind = "revolute"
i = "wheel"
j = "ground"
axis = [0, 0, 1]
"#;

/// A slider on a rail, for a coupler between a translation and a rotation.
const SLIDER: &str = r#"
[[part]]
name = "slide"
mass = "1 kg"
inertia = [0.01, 0.01, 0.01]

[[joint]]
name = "rail"
kind = "translational"
i = "slide"
j = "ground"
axis = [1, 0, 0]
"#;

/// One bad model: how it differs from [`BASE`], and what the diagnostic
/// must say.
struct ModelCase {
    name: &'static str,
    /// `(old, new)` replacements in [`BASE`], in order.
    replace: &'static [(&'static str, &'static str)],
    /// Appended to the model.
    append: &'static str,
    /// The diagnostic must point at the line of this text.
    at: &'static str,
    /// The item it must name.
    item: &'static str,
    /// Further texts the message must contain.
    says: &'static [&'static str],
}

const MODEL_CASES: &[ModelCase] = &[
    // 1. Unbounded allocation, refused with the estimate and the limit.
    ModelCase {
        name: "output_rate_1e12",
        replace: &[(r#"output_rate = "1 kHz""#, r#"output_rate = "1e12 Hz""#)],
        append: "",
        at: r#"output_rate = "1e12 Hz""#,
        item: "load case `run`",
        says: &["2.000e11 values", "more than the limit of 2e8"],
    },
    ModelCase {
        name: "duration_1e6",
        replace: &[
            (r#"duration = "0.1 s""#, r#"duration = "1e6 s""#),
            ("output_rate = \"1 kHz\"\n", ""),
        ],
        append: "",
        at: r#"duration = "1e6 s""#,
        item: "load case `run`",
        says: &["2.000e9 values", "1000 Hz (the default)", "limit of 2e8"],
    },
    ModelCase {
        name: "component_file_dev_zero",
        replace: &[],
        append: "\n[[component]]\nname = \"tube\"\nfile = \"/dev/zero\"\n",
        at: r#"file = "/dev/zero""#,
        item: "component `tube`",
        says: &[
            "cannot load component file",
            "/dev/zero",
            "not a regular file",
        ],
    },
    ModelCase {
        name: "component_mesh_dev_urandom",
        replace: &[],
        append: "\n[[component]]\nname = \"tube\"\nmesh = \"/dev/urandom\"\nmodes = { count = 4 }\n",
        at: r#"mesh = "/dev/urandom""#,
        item: "component `tube`",
        says: &["`mesh` file /dev/urandom is not a regular file"],
    },
    ModelCase {
        name: "component_superelement_dev_zero",
        replace: &[],
        append: "\n[[component]]\nname = \"tube\"\nsuperelement = \"/dev/zero\"\nmodes = { count = 4 }\n",
        at: r#"superelement = "/dev/zero""#,
        item: "component `tube`",
        says: &["`superelement` file /dev/zero is not a regular file"],
    },
    ModelCase {
        name: "gear_file_dev_zero",
        replace: &[],
        append: concat!(
            "\n[[part]]\nname = \"wheel\"\nmass = \"2 kg\"\ninertia = [0.02, 0.02, 0.02]\n",
            "\n[[gear_pair]]\nname = \"mesh\"\nfile = \"/dev/zero\"\npinion = \"fly\"\nwheel = \"wheel\"\n"
        ),
        at: r#"file = "/dev/zero""#,
        item: "gear pair `mesh`",
        says: &["cannot load gear file", "/dev/zero", "not a regular file"],
    },
    ModelCase {
        name: "component_file_is_directory",
        replace: &[],
        append: "\n[[component]]\nname = \"tube\"\nfile = \"/\"\n",
        at: r#"file = "/""#,
        item: "component `tube`",
        says: &["cannot load component file", "is a directory"],
    },
    // 2. Step count.
    ModelCase {
        name: "max_step_zero",
        replace: &[],
        append: "integrator = { max_step = 0 }\n",
        at: "integrator = { max_step = 0 }",
        item: "load case `run`",
        says: &["`integrator.max_step` must be positive, got 0 s"],
    },
    ModelCase {
        name: "fixed_step_negative",
        replace: &[],
        append: "integrator = { mode = \"fixed\", step = \"-1 ms\" }\n",
        at: "integrator = { mode",
        item: "load case `run`",
        says: &["`integrator.step` must be positive"],
    },
    // 3. What simulate (or the solver) rejects, check rejects first.
    ModelCase {
        name: "stiffness_1e308",
        replace: &[(r#"stiffness = "1000 N m/rad""#, r#"stiffness = "1e308 N m/rad""#)],
        append: "",
        at: r#"stiffness = "1e308 N m/rad""#,
        item: "force `spring`",
        says: &["`stiffness` = 1e308", "beyond the limit of ±1e30"],
    },
    ModelCase {
        name: "inertia_1e31",
        replace: &[(
            "inertia = [0.01, 0.01, 0.01]",
            "inertia = [1e31, 0.01, 0.01]",
        )],
        append: "",
        at: "inertia = [1e31, 0.01, 0.01]",
        item: "part `fly`",
        says: &["`inertia[0]` = 1e31", "beyond the limit"],
    },
    ModelCase {
        name: "damping_inf",
        replace: &[(r#"damping = "0.1 N m s/rad""#, "damping = inf")],
        append: "",
        at: "damping = inf",
        item: "force `spring`",
        says: &["`damping` is not a finite number"],
    },
    ModelCase {
        name: "gear_radius_zero",
        replace: &[],
        append: concat!(
            "\n[[part]]\nname = \"wheel\"\nmass = \"2 kg\"\ninertia = [0.02, 0.02, 0.02]\n",
            "\n[[gear_pair]]\nname = \"mesh\"\npinion = \"fly\"\nwheel = \"wheel\"\n",
            "radii = [\"0 m\", \"0.1 m\"]\nstiffness = \"1e8 N/m\"\nbacklash = \"0.1 mm\"\n"
        ),
        at: r#"radii = ["0 m", "0.1 m"]"#,
        item: "gear pair `mesh`",
        says: &["`radii` must both be positive"],
    },
    ModelCase {
        name: "output_rate_zero",
        replace: &[(r#"output_rate = "1 kHz""#, r#"output_rate = "0 Hz""#)],
        append: "",
        at: r#"output_rate = "0 Hz""#,
        item: "load case `run`",
        says: &["output_rate must be positive"],
    },
    // 4. Messages that mislead.
    ModelCase {
        name: "stiffness6_nan",
        replace: &[],
        append: concat!(
            "\n[[force]]\nname = \"mount\"\nkind = \"bushing\"\ni = \"fly\"\nj = \"ground\"\n",
            "stiffness6 = [nan, 1e6, 1e6, 1e3, 1e3, 1e3]\n"
        ),
        at: "stiffness6 = [nan",
        item: "force `mount`",
        says: &["`stiffness6[0]` is not a finite number"],
    },
    ModelCase {
        name: "stiffness6_minus_inf",
        replace: &[],
        append: concat!(
            "\n[[force]]\nname = \"mount\"\nkind = \"bushing\"\ni = \"fly\"\nj = \"ground\"\n",
            "stiffness6 = [1e6, 1e6, 1e6, -inf, 1e3, 1e3]\n"
        ),
        at: "stiffness6 = [1e6",
        item: "force `mount`",
        says: &["`stiffness6[3]` is not a finite number"],
    },
    // 5. A coupler between a translation and a rotation.
    ModelCase {
        name: "coupler_translational_revolute",
        replace: &[],
        append: concat!(
            "\n[[part]]\nname = \"slide\"\nmass = \"1 kg\"\ninertia = [0.01, 0.01, 0.01]\n",
            "\n[[joint]]\nname = \"rail\"\nkind = \"translational\"\ni = \"slide\"\nj = \"ground\"\naxis = [1, 0, 0]\n",
            "\n[[coupler]]\nname = \"rack\"\njoints = [\"rail\", \"pivot\"]\nratio = 0.05\n"
        ),
        at: r#"name = "rack""#,
        item: "coupler `rack`",
        says: &[
            "joint `rail` is translational and joint `pivot` is revolute",
            "pitch radius",
        ],
    },
    // 6. Names valid everywhere they go.
    ModelCase {
        name: "sensor_name_with_slash",
        replace: &[(r#"name = "angle""#, r#"name = "drive/shaft""#)],
        append: "",
        at: r#"name = "drive/shaft""#,
        item: "sensor `drive/shaft`",
        says: &["may not contain `/`", "HDF5 paths"],
    },
    ModelCase {
        name: "part_name_with_backslash",
        replace: &[
            (r#"name = "fly""#, r#"name = "fly\\wheel""#),
            (r#"i = "fly""#, r#"i = "fly\\wheel""#),
        ],
        append: "",
        at: r#"name = "fly\\wheel""#,
        item: "part `fly\\wheel`",
        says: &["may not contain `\\`"],
    },
];

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let i = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` is not in the model"));
    text[..i].matches('\n').count() + 1
}

/// The model of a case, written into `dir`.
fn write_case(dir: &Path, c: &ModelCase) -> (PathBuf, String) {
    let mut text = BASE.to_string();
    for (old, new) in c.replace {
        assert!(text.contains(old), "{}: `{old}` not in the base", c.name);
        text = text.replace(old, new);
    }
    text.push_str(c.append);
    let path = dir.join("model.toml");
    std::fs::write(&path, &text).unwrap();
    (path, text)
}

/// An output directory holding the results of an earlier run.
fn earlier_output(dir: &Path) -> PathBuf {
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("run.h5"), b"earlier results").unwrap();
    out
}

/// The earlier results are there, unchanged, and nothing was added.
fn assert_untouched(out: &Path, what: &str) {
    let names: Vec<String> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["run.h5"], "{what}: files in --out changed");
    assert_eq!(
        std::fs::read(out.join("run.h5")).unwrap(),
        b"earlier results",
        "{what}: run.h5 was rewritten"
    );
}

#[test]
fn base_model_is_valid() {
    // The cases below fail because of their edit, not because of the base.
    let dir = scratch("bad_input_base");
    let path = dir.join("model.toml");
    std::fs::write(&path, BASE).unwrap();
    let (code, out, err) = run(clonk().arg("check").arg(&path));
    assert_eq!(code, 0, "{out}\n{err}");
    for extra in [WHEEL, SLIDER] {
        std::fs::write(&path, format!("{BASE}{extra}")).unwrap();
        let (code, out, err) = run(clonk().arg("check").arg(&path));
        assert_eq!(code, 0, "{out}\n{err}");
    }
}

#[test]
fn bad_models_are_refused_by_check_and_simulate() {
    let mut failures = Vec::new();
    for c in MODEL_CASES {
        let dir = scratch(&format!("bad_input_{}", c.name));
        let (path, text) = write_case(&dir, c);
        let line = line_of(&text, c.at);
        let located = format!("{}:{line}:", path.display());
        let out = earlier_output(&dir);
        for cmd in ["check", "simulate"] {
            let mut command = clonk();
            command.arg(cmd).arg(&path);
            if cmd == "simulate" {
                command.args(["--case", "run", "--out"]).arg(&out);
            }
            let (code, stdout, stderr) = run(&mut command);
            let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
            let first = errors.first().copied().unwrap_or("");
            let mut wrong = Vec::new();
            if code != 2 {
                wrong.push(format!("exit code {code}, not 2"));
            }
            if !first.contains(&located) {
                wrong.push(format!("the first error does not point at `{located}`"));
            }
            if !first.contains(c.item) {
                wrong.push(format!("the first error does not name `{}`", c.item));
            }
            for s in c.says {
                if !first.contains(s) {
                    wrong.push(format!("the first error does not say `{s}`"));
                }
            }
            // One problem, one message: not the same error twice.
            if errors.len() != 1 {
                wrong.push(format!("{} errors, not 1", errors.len()));
            }
            if !wrong.is_empty() {
                failures.push(format!(
                    "{} ({cmd}): {}\n--- stdout\n{stdout}--- stderr\n{stderr}",
                    c.name,
                    wrong.join("; ")
                ));
            }
            assert_untouched(&out, c.name);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A command-line case: arguments (`{dir}` is the scratch directory,
/// holding [`BASE`] as `model.toml`; `{repo}` the repository),
/// what stderr must contain, and the file that already exists there and
/// must stay as it was.
struct CliCase {
    name: &'static str,
    args: &'static [&'static str],
    says: &'static [&'static str],
    existing: &'static str,
}

const CLI_CASES: &[CliCase] = &[
    CliCase {
        name: "sweep_grid_1e12",
        args: &[
            "sweep",
            "{dir}/model.toml",
            "--case",
            "run",
            "--over",
            "force.spring.stiffness=100:2000:1000000",
            "--over",
            "force.spring.damping=0:1:1000000",
            "--metric",
            "peak:angle",
            "--out",
            "{dir}/sweep.h5",
        ],
        says: &["1e12 cells", "1 case × 1000000 × 1000000", "limit of 1e6"],
        existing: "sweep.h5",
    },
    CliCase {
        name: "sweep_axis_1e12",
        args: &[
            "sweep",
            "{dir}/model.toml",
            "--case",
            "run",
            "--over",
            "force.spring.stiffness=100:2000:1000000000000",
            "--metric",
            "peak:angle",
            "--out",
            "{dir}/sweep.h5",
        ],
        says: &[
            "--over force.spring.stiffness=100:2000:1000000000000",
            "1e12 values on one axis",
            "limit of 1e6",
        ],
        existing: "sweep.h5",
    },
    CliCase {
        name: "mesh_tube_1e10_nodes",
        args: &[
            "mesh",
            "tube",
            "--radius",
            "38mm",
            "--length",
            "500mm",
            "--around",
            "100000",
            "--along",
            "100000",
            "--out",
            "{dir}/tube.msh",
        ],
        says: &[
            "tube.msh",
            "--around 100000 --along 100000",
            "1.000e10 nodes",
            "limit of 1e7",
        ],
        existing: "tube.msh",
    },
    CliCase {
        name: "spectra_segment_1",
        args: &[
            "spectra",
            "{dir}/model.toml",
            "--segment",
            "1",
            "--out",
            "{dir}/spectra",
        ],
        says: &["--segment 1", "at least 2 samples"],
        existing: "spectra/spectra.h5",
    },
    CliCase {
        name: "fit_out_below_a_file",
        args: &[
            "fit",
            "{repo}/models/clunk_rig_case1.toml",
            "--case",
            "modal",
            "--targets",
            "{repo}/models/targets/rig_table3.toml",
            "--param",
            "force.driveshaft.stiffness=25305.84:1000..100000",
            "--out",
            "{dir}/model.toml/updated.toml",
        ],
        says: &[
            "model.toml",
            "cannot use as the output directory (it is a file)",
        ],
        existing: "model.toml",
    },
];

#[test]
fn bad_command_lines_are_refused_before_any_work() {
    let mut failures = Vec::new();
    for c in CLI_CASES {
        let dir = scratch(&format!("bad_input_{}", c.name));
        std::fs::write(dir.join("model.toml"), BASE).unwrap();
        let existing = dir.join(c.existing);
        std::fs::create_dir_all(existing.parent().unwrap()).unwrap();
        std::fs::write(&existing, b"earlier results").unwrap();
        let d = dir.display().to_string();
        let r = repo().display().to_string();
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| a.replace("{dir}", &d).replace("{repo}", &r))
            .collect();
        let started = std::time::Instant::now();
        let (code, stdout, stderr) = run(clonk().args(&args));
        let mut wrong = Vec::new();
        if code != 2 {
            wrong.push(format!("exit code {code}, not 2"));
        }
        for s in c.says {
            if !stderr.contains(s) {
                wrong.push(format!("stderr does not say `{s}`"));
            }
        }
        // Refused from the arguments, not after trying.
        if started.elapsed().as_secs_f64() > 20.0 {
            wrong.push(format!("took {:?}", started.elapsed()));
        }
        if std::fs::read(&existing).unwrap() != b"earlier results" {
            wrong.push(format!("{} was rewritten", c.existing));
        }
        if !wrong.is_empty() {
            failures.push(format!(
                "{}: {}\n--- stdout\n{stdout}--- stderr\n{stderr}",
                c.name,
                wrong.join("; ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_tiny_step_limit_is_a_warning_with_the_step_count() {
    // Allowed (a user may mean it), but check says what it costs.
    let dir = scratch("bad_input_tiny_step");
    let text = BASE.replace(r#"duration = "0.1 s""#, r#"duration = "2 s""#)
        + "integrator = { max_step = \"1 ns\" }\n";
    let path = dir.join("model.toml");
    std::fs::write(&path, &text).unwrap();
    let (code, stdout, stderr) = run(clonk().arg("check").arg(&path));
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let line = line_of(&text, "integrator = {");
    let warning = stderr
        .lines()
        .find(|l| l.starts_with("warning:"))
        .unwrap_or_else(|| panic!("no warning:\n{stderr}"));
    assert!(
        warning.contains(&format!("{}:{line}:", path.display()))
            && warning.contains("load case `run`")
            && warning.contains("at least 2.000e9 steps"),
        "{warning}"
    );
}

#[test]
fn a_byte_order_mark_is_read_as_utf8() {
    // Editors on Windows write one; the file is otherwise valid.
    let dir = scratch("bad_input_bom");
    let path = dir.join("model.toml");
    std::fs::write(&path, format!("\u{feff}{BASE}")).unwrap();
    let (code, stdout, stderr) = run(clonk().arg("check").arg(&path));
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    // And lines are still counted right after it.
    let bad = BASE.replace(r#"name = "angle""#, r#"name = "drive/shaft""#);
    std::fs::write(&path, format!("\u{feff}{bad}")).unwrap();
    let (code, _, stderr) = run(clonk().arg("check").arg(&path));
    assert_eq!(code, 2, "{stderr}");
    let line = line_of(&bad, r#"name = "drive/shaft""#);
    assert!(
        stderr.contains(&format!("model.toml:{line}:")),
        "line {line}: {stderr}"
    );
}

#[test]
fn a_model_file_that_is_a_device_is_refused() {
    let (code, _, stderr) = run(clonk().args(["check", "/dev/zero"]));
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("/dev/zero: cannot read: is not a regular file"),
        "{stderr}"
    );
}

#[test]
fn a_corrupt_superelement_is_an_error_in_check() {
    let dir = scratch("bad_input_corrupt_se");
    std::fs::write(dir.join("tube.se.h5"), b"not an HDF5 file at all").unwrap();
    let text = format!(
        "{BASE}\n[[component]]\nname = \"tube\"\nsuperelement = \"tube.se.h5\"\nmodes = {{ count = 4 }}\n\n[[part]]\nname = \"shaft\"\ncomponent = \"tube\"\nmass = \"1 kg\"\ninertia = [0.01, 0.01, 0.01]\n"
    );
    let path = dir.join("model.toml");
    std::fs::write(&path, &text).unwrap();
    let (code, stdout, stderr) = run(clonk().arg("check").arg(&path));
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    let error = stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("no error:\n{stdout}\n{stderr}"));
    assert!(
        error.contains("tube.se.h5") && error.contains("component `tube`"),
        "{error}"
    );
    assert!(!stdout.contains("note: "), "{stdout}");
}
