//! Output nodes of a component file (`[[component.output]]`): a point
//! (`at`, the nearest wall node), a node set with a point (its nearest
//! node), and the errors for an ambiguous or unknown set.
//!
//! Mesh: the committed coarse front tube `meshes/front_tube_coarse.msh`
//! (clonk_fem::mesh::tube: mean radius R = 38.62 mm, L = 589 mm, 32 × 49
//! 9-node quads, 64 nodes on each of 99 rings at x = i·L/98, angles 2πj/64
//! from +y; written by `clonk mesh tube --order 2`). References are the
//! tube's geometry itself:
//! 1. a point on the wall at a node position (ring 48, next to mid-span,
//!    +y) gives that node, at distance 0 (to 1e-12 m: the file's
//!    coordinates are printed with 16 significant digits);
//! 2. a point on the axis at that ring is equidistant from the whole ring:
//!    the distance is R to 1e-9 m, and the node is on that ring (x to
//!    1e-9 m);
//! 3. the ring `end_b` with a point at (L, 0, R) gives the ring node on +z:
//!    (L, 0, R) to 1e-9 m.

use std::path::{Path, PathBuf};

use clonk_sim::component::shell_model;

const R: f64 = 0.03862;
const L: f64 = 0.589;
/// Ring 48 of the 99 rings (0..=98) along the coarse mesh (m).
const X48: f64 = L * (48.0 / 98.0);

fn component_file(tag: &str, outputs: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("clonk-outputs-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/front_tube_coarse.msh");
    let text = format!(
        r#"[component]
name = "tube"
mesh = "{}"
thickness = "1.65 mm"
material = {{ E = "210 GPa", nu = 0.3, rho = "7850 kg/m^3" }}
modes = {{ count = 20 }}

[[component.interface]]
name = "end_a"
nodes = "end_a"

[[component.interface]]
name = "end_b"
nodes = "end_b"
{outputs}
"#,
        mesh.display()
    );
    let p = dir.join("tube.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn output_nodes_by_point_and_by_set() {
    let p = component_file(
        "ok",
        &r#"
[[component.output]]
name = "wall"
at = ["{X}", "38.62 mm", "0 mm"]

[[component.output]]
name = "axis"
at = ["{X}", "0 mm", "0 mm"]

[[component.output]]
name = "top_b"
nodes = "end_b"
at = ["589 mm", "0 mm", "38.62 mm"]
"#
        .replace("{X}", &format!("{X48:.15} m")),
    );
    let c = clonk_model::load_component(&p).unwrap();
    let sc = shell_model(&c).unwrap();
    assert_eq!(sc.outputs.len(), 3);
    let node = |k: usize| sc.model.mesh.nodes[sc.outputs[k].1];

    // 1. a wall node.
    let (_, _, d) = &sc.outputs[0];
    assert!(*d < 1e-12, "wall point: distance {d}");
    assert!(dist(node(0), [X48, R, 0.0]) < 1e-12, "{:?}", node(0));

    // 2. the axis point: R from every node of the mid-span ring.
    let (_, _, d) = &sc.outputs[1];
    assert!((d - R).abs() < 1e-9, "axis point: distance {d}, R = {R}");
    assert!((node(1)[0] - X48).abs() < 1e-9, "x = {}", node(1)[0]);

    // 3. the ring end_b, nearest to +z.
    assert!(dist(node(2), [L, 0.0, R]) < 1e-9, "{:?}", node(2));
    let ring = &sc.model.mesh.group("end_b").unwrap().nodes;
    assert!(ring.contains(&sc.outputs[2].1));
}

#[test]
fn ambiguous_or_unknown_output_sets_are_refused() {
    let p = component_file(
        "ring",
        r#"
[[component.output]]
name = "ring"
nodes = "end_b"
"#,
    );
    let c = clonk_model::load_component(&p).unwrap();
    let e = shell_model(&c).unwrap_err().to_string();
    assert!(e.contains("output `ring`") && e.contains("add `at`"), "{e}");
    assert!(e.contains("tube.toml"), "names the file: {e}");

    let p = component_file(
        "unknown",
        r#"
[[component.output]]
name = "mid"
nodes = "middle_ring"
"#,
    );
    let c = clonk_model::load_component(&p).unwrap();
    let e = shell_model(&c).unwrap_err().to_string();
    assert!(
        e.contains("no node set `middle_ring`") && e.contains("end_a"),
        "{e}"
    );

    let p = component_file(
        "empty",
        r#"
[[component.output]]
name = "mid"
"#,
    );
    let e = match clonk_model::load_component(&p) {
        Ok(_) => panic!("an output with neither `nodes` nor `at` was accepted"),
        Err(e) => e
            .diagnostics()
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join("\n"),
    };
    assert!(e.contains("needs `nodes`") && e.contains(":"), "{e}");
}
