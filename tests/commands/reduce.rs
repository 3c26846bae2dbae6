//! `clonk mesh tube` then `clonk reduce` end to end.
//!
//! Reference: the mass of a thin tube, m = 2π R t L ρ, lowered by the
//! faceting of 24 flat facets around (perimeter ratio sin(π/24)/(π/24) =
//! 0.99715, −0.29 %); tolerance 0.5 %. The file must read back through
//! clonk_cms::io with the mass the command printed, and bad input must
//! exit with status 2 naming the file.

use crate::support::*;

#[test]
fn tube_mesh_then_reduce_writes_a_superelement() {
    let dir = scratch("reduce");
    let (r, l, t, rho) = (38.62e-3, 0.589, 1.65e-3, 7850.0);
    let msh = dir.join("tube.msh");
    let (code, out, err) = run(clonk()
        .args([
            "mesh", "tube", "--radius", "38.62mm", "--length", "589 mm", "--around", "24",
            "--along", "20", "--out",
        ])
        .arg(&msh));
    assert_eq!(code, 0, "{out}{err}");
    let comp = dir.join("tube.toml");
    std::fs::write(
        &comp,
        r#"[component]
name = "tube"
mesh = "tube.msh"
thickness = "1.65 mm"
material = { E = "210 GPa", nu = 0.3, rho = "7850 kg/m^3" }
modes = { fmax = "4 kHz" }
damping = 0.005

[[component.interface]]
name = "end_a"
nodes = "end_a"

[[component.interface]]
name = "end_b"
nodes = "end_b"
"#,
    )
    .unwrap();
    let se_path = dir.join("tube.se.h5");
    let (code, out, err) = run(clonk().arg("reduce").arg(&comp).arg("--out").arg(&se_path));
    assert_eq!(code, 0, "{out}{err}");
    eprintln!("{out}");
    assert!(out.contains("modes kept") && out.contains("mass"), "{out}");
    let se = clonk_cms::io::read(&se_path).unwrap();
    let m_ref = std::f64::consts::TAU * r * t * l * rho;
    let e = se.invariants.mass / m_ref - 1.0;
    assert!(
        e.abs() < 0.005,
        "mass {} vs {m_ref} ({:.3} %)",
        se.invariants.mass,
        100.0 * e
    );
    assert!(
        out.contains(&format!("{:.6} kg", se.invariants.mass)),
        "{out}"
    );
    assert_eq!(se.interfaces.len(), 2);
    assert!(se.modes() > 6);
    assert!(se.damping.iter().all(|&z| z == 0.005));

    // bad input: a missing component file
    let (code, out, err) = run(clonk()
        .arg("reduce")
        .arg(dir.join("missing.toml"))
        .arg("--out")
        .arg(&se_path));
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("missing.toml"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
