//! Mesh readers, writer and tube generator.
//!
//! Reference: the fixture files themselves (tests/fixtures/*), written by
//! hand from the Gmsh MSH 4.1 / 2.2 format description in the Gmsh
//! reference manual (sec. "MSH file format") and the MSC Nastran Quick
//! Reference Guide bulk data entries GRID, CQUAD4, CTRIA3, PSHELL, MAT1,
//! RBE2, SPC1, SET1 (field layout, continuations, implicit exponents).
//! Every expected count and coordinate below is read off the fixture text
//! (quoted next to the assertion). Coordinates are compared exactly where
//! the text holds a decimal that parses to the same f64, otherwise to
//! 1e-15 m; the tube generator's radii to 1e-15 relative (a few ulps of
//! R cos θ, R sin θ). Error messages are compared as whole strings.

use std::path::{Path, PathBuf};

use clonk_fem::mesh::{self, gmsh, nastran, tube, MeshError};
use clonk_fem::{ElementKind, Mesh};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// The strip of both Gmsh fixtures: 7 nodes, quads (1 2 5 4), (2 3 6 5),
/// triangle (3 7 6); "skin" = all shells, "bottom" = lines 1-2, 2-3,
/// "tip" = point 7; node 5 at (1, 1, 0.25), node 7 at (3, 0.5, 0).
fn check_gmsh_strip(m: &Mesh) {
    assert_eq!(m.nodes.len(), 7);
    assert_eq!(m.elements.len(), 3);
    assert_eq!(m.lines.len(), 2);
    let i5 = m.node_ids.iter().position(|&id| id == 5).unwrap();
    assert_eq!(m.nodes[i5], [1.0, 1.0, 0.25]);
    let i7 = m.node_ids.iter().position(|&id| id == 7).unwrap();
    assert_eq!(m.nodes[i7], [3.0, 0.5, 0.0]);
    let ids = |e: usize, k: usize| -> Vec<u64> {
        m.elements[e].nodes[..k]
            .iter()
            .map(|&i| m.node_ids[i])
            .collect()
    };
    assert_eq!(m.elements[0].kind, ElementKind::Quad4);
    assert_eq!(ids(0, 4), vec![1, 2, 5, 4]);
    assert_eq!(ids(1, 4), vec![2, 3, 6, 5]);
    assert_eq!(m.elements[2].kind, ElementKind::Tri3);
    assert_eq!(ids(2, 3), vec![3, 7, 6]);
    assert!(m.elements.iter().all(|e| e.property == 1));
    let names: Vec<&str> = m.groups.keys().map(|s| s.as_str()).collect();
    assert_eq!(names, vec!["bottom", "skin", "tip"]);
    let gids = |g: &str| -> Vec<u64> { m.groups[g].nodes.iter().map(|&i| m.node_ids[i]).collect() };
    assert_eq!(gids("skin"), vec![1, 2, 3, 4, 5, 6, 7]);
    assert_eq!(m.groups["skin"].elements, vec![0, 1, 2]);
    assert_eq!(gids("bottom"), vec![1, 2, 3]);
    assert!(m.groups["bottom"].elements.is_empty());
    assert_eq!(gids("tip"), vec![7]);
}

#[test]
fn gmsh_41_fixture() {
    let m = mesh::read(&fixture("strip41.msh")).unwrap();
    check_gmsh_strip(&m);
}

#[test]
fn gmsh_22_fixture() {
    let m = mesh::read(&fixture("strip22.msh")).unwrap();
    check_gmsh_strip(&m);
}

/// Both NASTRAN fixtures: GRIDs 1-7 and 100; node 5 at z = "1.5-1" = 0.15
/// (small) or "0.15" (free); CQUAD4 1 (1 2 5 4), 2 (2 3 6 5), CTRIA3 3
/// (3 7 6), PID 10; PSHELL 10: MID 1, T = 1.65e-3 m; MAT1 1: E = 2.1e11 Pa,
/// NU = 0.3, RHO = 7850 kg/m³; RBE2 20: GN 100, slaves 1-7 across a
/// continuation; SPC1 1: 123456 on 1, 4; SET1 2: 1 THRU 3; SET1 3: 4 5 6 7
/// 1 2 3 and 100 on a blank continuation.
fn check_nastran_strip(m: &Mesh, extra_grids: usize) {
    assert_eq!(m.nodes.len(), 8 + extra_grids);
    let at = |id: u64| m.node_ids.iter().position(|&x| x == id).unwrap();
    assert!((m.nodes[at(5)][2] - 0.15).abs() < 1e-15);
    assert_eq!(m.nodes[at(7)], [3.0, 0.5, 0.0]);
    assert_eq!(m.nodes[at(100)], [1.5, 0.5, 0.0]);
    assert_eq!(m.elements.len(), 3);
    let ids = |e: usize, k: usize| -> Vec<u64> {
        m.elements[e].nodes[..k]
            .iter()
            .map(|&i| m.node_ids[i])
            .collect()
    };
    assert_eq!(ids(0, 4), vec![1, 2, 5, 4]);
    assert_eq!(ids(1, 4), vec![2, 3, 6, 5]);
    assert_eq!(m.elements[2].kind, ElementKind::Tri3);
    assert_eq!(ids(2, 3), vec![3, 7, 6]);
    assert!(m.elements.iter().all(|e| e.property == 10));
    let p = m.properties[&10];
    assert!((p.thickness.unwrap() - 1.65e-3).abs() < 1e-18);
    let mat = p.material.unwrap();
    assert_eq!(mat.e, 2.1e11);
    assert_eq!(mat.nu, 0.3);
    assert_eq!(mat.rho, 7850.0);
    assert_eq!(m.rbe2.len(), 1);
    assert_eq!(m.rbe2[0].id, 20);
    assert_eq!(m.node_ids[m.rbe2[0].master], 100);
    let slaves: Vec<u64> = m.rbe2[0].slaves.iter().map(|&i| m.node_ids[i]).collect();
    assert_eq!(slaves, vec![1, 2, 3, 4, 5, 6, 7]);
    assert_eq!(m.spc.len(), 1);
    assert_eq!(m.spc[0].components, vec![0, 1, 2, 3, 4, 5]);
    let spc: Vec<u64> = m.spc[0].nodes.iter().map(|&i| m.node_ids[i]).collect();
    assert_eq!(spc, vec![1, 4]);
    let gids = |g: &str| -> Vec<u64> {
        let mut v: Vec<u64> = m.groups[g].nodes.iter().map(|&i| m.node_ids[i]).collect();
        v.sort();
        v
    };
    assert_eq!(gids("set2"), vec![1, 2, 3]);
    assert_eq!(gids("set3"), vec![1, 2, 3, 4, 5, 6, 7, 100]);
    assert_eq!(gids("spc1"), vec![1, 4]);
}

#[test]
fn nastran_small_field_fixture() {
    let m = mesh::read(&fixture("strip_small.bdf")).unwrap();
    check_nastran_strip(&m, 1);
    // Large-field GRID 8: X1 = 4.0, X2 = 0.5 on the first line, X3 = 0.0 on
    // the `*` continuation.
    let i8 = m.node_ids.iter().position(|&x| x == 8).unwrap();
    assert_eq!(m.nodes[i8], [4.0, 0.5, 0.0]);
}

#[test]
fn nastran_free_field_fixture_with_include() {
    let m = mesh::read(&fixture("strip_free.bdf")).unwrap();
    check_nastran_strip(&m, 0);
}

#[test]
fn nastran_implicit_exponents() {
    // MSC QRG "Format of Bulk Data Entries": 7.0E-2 may be written 7.0-2,
    // .07, 0.7-1, 7.E-2, 7.-2 — all 0.07.
    for s in [
        "7.0E-2", "7.0-2", ".07", "0.7-1", "7.E-2", "7.-2", "7.0D-2", "70.-3",
    ] {
        let v = nastran::parse_real(s).unwrap();
        assert!((v - 0.07).abs() < 1e-17, "{s} → {v}");
    }
    assert_eq!(nastran::parse_real("-1.5+3"), Some(-1500.0));
    assert_eq!(nastran::parse_real("1.0.0"), None);
}

fn err_text<T: std::fmt::Debug>(r: Result<T, MeshError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn nastran_missing_grid_names_line_and_card() {
    let mut text = String::from("BEGIN BULK\n");
    for i in 1..=15 {
        text.push_str(&format!("GRID,{i},,{}.,0.,0.\n", i));
    }
    // Line 17: the element refers to GRID 9999.
    text.push_str("CQUAD4,12,1,1,2,9999,4\n");
    let e = err_text(nastran::parse(&text, Path::new("front.bdf")));
    assert_eq!(
        e,
        "front.bdf:17: CQUAD4 12 refers to GRID 9999, which is not defined"
    );
}

#[test]
fn nastran_bad_field_names_line_card_and_field() {
    let text = "GRID,1,,0.,0.,0.\nGRID,3,,1.,1.0.0,0.\n";
    let e = err_text(nastran::parse(text, Path::new("bad.bdf")));
    assert_eq!(e, "bad.bdf:2: GRID 3: X2 '1.0.0' is not a real number");
    // A bad field on a continuation line is reported at that line.
    let text = "GRID,1,,0.,0.,0.\nRBE2,5,1,123456,1,+\n+,x7\n";
    let e = err_text(nastran::parse(text, Path::new("bad.bdf")));
    assert_eq!(e, "bad.bdf:3: RBE2 5: GM 'x7' is not an integer");
}

#[test]
fn nastran_unsupported_card_and_undefined_material() {
    let text = "GRID,1,,0.,0.,0.\nCHEXA,1,1,1,1,1,1,1,1\n";
    let e = err_text(nastran::parse(text, Path::new("solid.bdf")));
    assert!(
        e.starts_with("solid.bdf:2: CHEXA: card is not supported"),
        "{e}"
    );
    let text = "PSHELL,4,9,1.0E-3\n";
    let e = err_text(nastran::parse(text, Path::new("p.bdf")));
    assert_eq!(
        e,
        "p.bdf:1: PSHELL 4 refers to MAT1 9, which is not defined"
    );
}

const GMSH22_HEAD: &str = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";

#[test]
fn gmsh_truncated_section() {
    // Lines: 1-3 format, 4 $Nodes, 5 count 3, 6-7 two nodes, then EOF.
    let text = format!("{GMSH22_HEAD}$Nodes\n3\n1 0 0 0\n2 1 0 0\n");
    let e = err_text(gmsh::parse(&text, Path::new("cut.msh")));
    assert_eq!(
        e,
        "cut.msh:7: section $Nodes is not closed: the file ends before $EndNodes"
    );
}

#[test]
fn gmsh_unknown_element_type() {
    // Lines 1-3 format, 4-9 nodes, 10 $Elements, 11 count, 12 a 6-node
    // triangle (type 9).
    let text = format!(
        "{GMSH22_HEAD}$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n$Elements\n1\n7 9 2 1 1 1 2 3 1 2 3\n$EndElements\n"
    );
    let e = err_text(gmsh::parse(&text, Path::new("t6.msh")));
    assert!(
        e.starts_with("t6.msh:12: $Elements element 7: element type 9 is not supported"),
        "{e}"
    );
}

#[test]
fn gmsh_missing_node_and_bad_field() {
    let text = format!(
        "{GMSH22_HEAD}$Nodes\n2\n1 0 0 0\n2 1 0 0\n$EndNodes\n$Elements\n1\n4 2 2 1 1 1 2 77\n$EndElements\n"
    );
    let e = err_text(gmsh::parse(&text, Path::new("hole.msh")));
    assert_eq!(
        e,
        "hole.msh:11: $Elements element 4 refers to node 77, which is not defined"
    );
    let text = format!("{GMSH22_HEAD}$Nodes\n2\n1 0 0 0\n2 1 zero 0\n$EndNodes\n");
    let e = err_text(gmsh::parse(&text, Path::new("field.msh")));
    assert_eq!(
        e,
        "field.msh:7: $Nodes: field 3 'zero' of the node line is not a valid number"
    );
}

#[test]
fn unknown_extension_is_refused() {
    let e = err_text(mesh::read(Path::new("part.stl")));
    assert_eq!(
        e,
        "part.stl: unknown mesh format 'stl' (expected .msh, .bdf, .nas or .dat)"
    );
}

#[test]
fn tube_generator_geometry_and_groups() {
    // R = 38.62 mm, L = 589 mm (front tube, Gnanakumarr et al. 2005, Table 1);
    // 24 around, 10 along → 24·11 nodes, 240 quads, 2 rings of 24.
    let spec = tube::TubeSpec::new(0.03862, 0.589, 24, 10);
    let m = tube::generate(&spec).unwrap();
    assert_eq!(m.nodes.len(), 24 * 11);
    assert_eq!(m.elements.len(), 240);
    assert_eq!(m.groups["wall"].elements.len(), 240);
    assert_eq!(m.groups["wall"].nodes.len(), 264);
    for x in &m.nodes {
        let r = (x[1] * x[1] + x[2] * x[2]).sqrt();
        assert!((r - 0.03862).abs() < 1e-15 * 0.03862 * 4.0, "r = {r}");
    }
    assert_eq!(m.groups["end_a"].nodes.len(), 24);
    assert!(m.groups["end_a"]
        .nodes
        .iter()
        .all(|&i| m.nodes[i][0] == 0.0));
    assert_eq!(m.groups["end_b"].nodes.len(), 24);
    assert!(m.groups["end_b"]
        .nodes
        .iter()
        .all(|&i| m.nodes[i][0] == 0.589));
    assert_eq!(m.lines.len(), 48);
    // Outward normals: (n1 − n0) × (n3 − n0) · e_r > 0 for every quad.
    for e in &m.elements {
        let p = |k: usize| m.nodes[e.nodes[k]];
        let a = [p(1)[0] - p(0)[0], p(1)[1] - p(0)[1], p(1)[2] - p(0)[2]];
        let b = [p(3)[0] - p(0)[0], p(3)[1] - p(0)[1], p(3)[2] - p(0)[2]];
        let n = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        assert!(n[1] * p(0)[1] + n[2] * p(0)[2] > 0.0);
    }
    let with_centres = tube::generate(&tube::TubeSpec {
        centre_nodes: true,
        ..spec
    })
    .unwrap();
    assert_eq!(with_centres.nodes.len(), 24 * 11 + 2);
    assert_eq!(with_centres.rbe2.len(), 2);
    assert_eq!(with_centres.rbe2[1].slaves.len(), 24);
    assert_eq!(
        with_centres.nodes[with_centres.rbe2[1].master],
        [0.589, 0.0, 0.0]
    );
    assert!(tube::generate(&tube::TubeSpec::new(0.03, 0.5, 2, 4)).is_err());
}

#[test]
fn gmsh_writer_round_trip() {
    // Write the generated tube (with centre nodes, which become point
    // groups) and read it back: identical nodes (shortest round-trip
    // decimal), elements and group node sets.
    let spec = tube::TubeSpec {
        centre_nodes: true,
        ..tube::TubeSpec::new(0.0367, 0.432, 16, 6)
    };
    let m = tube::generate(&spec).unwrap();
    let dir = std::env::temp_dir().join(format!("clonk-fem-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("tube.msh");
    gmsh::write(&path, &m).unwrap();
    let r = mesh::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(r.nodes, m.nodes);
    assert_eq!(r.node_ids, m.node_ids);
    assert_eq!(r.elements.len(), m.elements.len());
    for (a, b) in r.elements.iter().zip(&m.elements) {
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.kind, b.kind);
    }
    assert_eq!(r.lines.len(), m.lines.len());
    assert_eq!(
        r.groups.keys().collect::<Vec<_>>(),
        m.groups.keys().collect::<Vec<_>>()
    );
    for (name, g) in &m.groups {
        assert_eq!(r.groups[name].nodes, g.nodes, "group {name}");
        assert_eq!(r.groups[name].elements, g.elements, "group {name}");
    }
}

/// A 9-node tube (Gmsh types 10 and 8) written and read back: the same
/// nodes, elements in Gmsh node order, quadratic end-ring lines and groups;
/// every node on the cylinder, the mid-edge nodes halfway in angle or x.
#[test]
fn gmsh_quadratic_tube_round_trip() {
    let spec = tube::TubeSpec {
        order: 2,
        ..tube::TubeSpec::new(0.0367, 0.432, 8, 3)
    };
    let m = tube::generate(&spec).unwrap();
    assert_eq!(m.nodes.len(), 16 * 7);
    assert_eq!(m.elements.len(), 8 * 3);
    assert_eq!(m.groups["end_a"].nodes.len(), 16);
    let e = &m.elements[0];
    assert_eq!(e.kind, ElementKind::Quad9);
    let x = |k: usize| m.nodes[e.nodes[k]];
    for (mid, a, b) in [(4, 0, 1), (5, 1, 2), (6, 2, 3), (7, 3, 0)] {
        // x halfway; the angle halfway (the chord midpoint scaled to R)
        assert!((x(mid)[0] - 0.5 * (x(a)[0] + x(b)[0])).abs() < 1e-15);
        let th = |p: [f64; 3]| p[2].atan2(p[1]);
        let d = th(x(mid)) - 0.5 * (th(x(a)) + th(x(b)));
        assert!(d.abs() < 1e-12, "edge {a}-{b}: angle off by {d}");
    }
    for p in &m.nodes {
        assert!((p[1].hypot(p[2]) / 0.0367 - 1.0).abs() < 1e-15);
    }
    let dir = std::env::temp_dir().join(format!("clonk-fem-q9-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("tube9.msh");
    gmsh::write(&path, &m).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let r = mesh::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(text.contains(" 10 24\n"), "a block of 24 type-10 elements");
    assert_eq!(r.nodes, m.nodes);
    assert_eq!(r.elements.len(), m.elements.len());
    for (a, b) in r.elements.iter().zip(&m.elements) {
        assert_eq!((a.kind, a.nodes), (b.kind, b.nodes));
    }
    let ends = |l: &clonk_fem::LineElement| (l.nodes, l.mid);
    assert_eq!(
        r.lines.iter().map(ends).collect::<Vec<_>>(),
        m.lines.iter().map(ends).collect::<Vec<_>>()
    );
    for (name, g) in &m.groups {
        assert_eq!(r.groups[name].nodes, g.nodes, "group {name}");
    }
}

#[test]
fn committed_tube_meshes_match_the_data_sheet() {
    // Reference: Gnanakumarr et al. 2005, Table 1, R from Ixx and L from
    // the mass (front R = 38.62 mm, L = 589 mm;
    // middle 36.72 / 432; rear 36.80 / 574) and the densities of
    // examples/gen_meshes.rs (40 MITC9 around, 589/61 mm axial elements →
    // 61, 45, 59 along; 80 nodes per ring, 2·along + 1 rings). Every node
    // must lie on the mean radius (1e-15 relative) and within 0 ≤ x ≤ L;
    // the rings at the two ends hold 80 nodes.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes");
    for (name, r, l, along) in [
        ("front_tube", 0.03862, 0.589, 61),
        ("middle_tube", 0.03672, 0.432, 45),
        ("rear_tube", 0.03680, 0.574, 59),
    ] {
        let m = mesh::read(&root.join(format!("{name}.msh"))).unwrap();
        assert_eq!(m.nodes.len(), 80 * (2 * along + 1), "{name}");
        assert_eq!(m.elements.len(), 40 * along, "{name}");
        assert!(m.elements.iter().all(|e| e.kind == ElementKind::Quad9));
        for x in &m.nodes {
            let rr = (x[1] * x[1] + x[2] * x[2]).sqrt();
            assert!((rr - r).abs() < 4e-15 * r, "{name}: r = {rr}");
            assert!(x[0] >= 0.0 && x[0] <= l);
        }
        for (g, x) in [("end_a", 0.0), ("end_b", l)] {
            assert_eq!(m.groups[g].nodes.len(), 80);
            assert!(m.groups[g].nodes.iter().all(|&i| m.nodes[i][0] == x));
        }
        assert_eq!(m.groups["wall"].elements.len(), 40 * along);
    }
}

/// Two meshes are the same: node ids, coordinates to `tol` (absolute, m;
/// 0 = bit for bit), shell elements (kind, nodes, property, id), lines and
/// groups exactly.
fn assert_same_mesh(a: &Mesh, b: &Mesh, tol: f64, what: &str) {
    assert_eq!(a.node_ids, b.node_ids, "{what}: node ids");
    assert_eq!(a.nodes.len(), b.nodes.len(), "{what}: node count");
    for (k, (x, y)) in a.nodes.iter().zip(&b.nodes).enumerate() {
        let d = (0..3).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max);
        assert!(
            d <= tol,
            "{what}: node {} at {x:?}, reference {y:?}",
            a.node_ids[k]
        );
    }
    assert_eq!(a.elements.len(), b.elements.len(), "{what}: element count");
    for (x, y) in a.elements.iter().zip(&b.elements) {
        assert_eq!(
            (x.kind, x.nodes, x.property, x.id),
            (y.kind, y.nodes, y.property, y.id),
            "{what}: element {}",
            x.id
        );
    }
    let line = |l: &clonk_fem::LineElement| (l.nodes, l.mid, l.id);
    assert_eq!(
        a.lines.iter().map(line).collect::<Vec<_>>(),
        b.lines.iter().map(line).collect::<Vec<_>>(),
        "{what}: lines"
    );
    assert_eq!(
        a.groups.keys().collect::<Vec<_>>(),
        b.groups.keys().collect::<Vec<_>>(),
        "{what}: group names"
    );
    for (name, g) in &a.groups {
        assert_eq!(g.nodes, b.groups[name].nodes, "{what}: group {name} nodes");
        assert_eq!(
            g.elements, b.groups[name].elements,
            "{what}: group {name} elements"
        );
    }
}

/// The gmsh-written tube (tests/fixtures/make_tube_fixtures.py): 16 × 7
/// nodes, 48 quads, 96 triangles, 32 ring lines; groups wall (all shells),
/// end_a (x = 0), end_b (x = 0.2), 16 nodes each ring.
fn check_gmsh_tube(m: &Mesh) {
    assert_eq!(m.nodes.len(), 112);
    let quads = m
        .elements
        .iter()
        .filter(|e| e.kind == ElementKind::Quad4)
        .count();
    let tris = m
        .elements
        .iter()
        .filter(|e| e.kind == ElementKind::Tri3)
        .count();
    assert_eq!((quads, tris), (48, 96));
    assert_eq!(m.lines.len(), 32);
    assert_eq!(m.groups["wall"].elements.len(), 144);
    assert_eq!(m.groups["wall"].nodes.len(), 112);
    for (g, x) in [("end_a", 0.0), ("end_b", 0.2)] {
        assert_eq!(m.groups[g].nodes.len(), 16, "{g}");
        assert!(m.groups[g].nodes.iter().all(|&i| m.nodes[i][0] == x), "{g}");
    }
}

#[test]
fn gmsh_binary_reads_as_the_ascii_file() {
    // Reference: the ASCII file gmsh wrote from the same model in the same
    // run. Ids, connectivity and groups must be equal; coordinates to the
    // 16 significant digits gmsh prints in ASCII (`%.16g`: half a unit in
    // the 16th digit of values below 1 m is at most 5e-17 m; 1e-16
    // asserted, while a misread double would be off by far more).
    for v in ["41", "22"] {
        let ascii = mesh::read(&fixture(&format!("tube{v}.msh"))).unwrap();
        let binary = mesh::read(&fixture(&format!("tube{v}_bin.msh"))).unwrap();
        let bytes = std::fs::read(fixture(&format!("tube{v}_bin.msh"))).unwrap();
        assert!(
            std::str::from_utf8(&bytes).is_err() || bytes.contains(&0),
            "{v}: not binary"
        );
        check_gmsh_tube(&ascii);
        assert_same_mesh(&binary, &ascii, 1e-16, &format!("MSH {v} binary"));
    }
    // 4.1 and 2.2 ASCII of the same model: the same nodes bit for bit (the
    // same printed numbers) and node sets; gmsh numbers and orders the
    // elements differently in the two versions, so the shells are compared
    // as sets of (kind, node ids), per group too.
    let a41 = mesh::read(&fixture("tube41.msh")).unwrap();
    let a22 = mesh::read(&fixture("tube22.msh")).unwrap();
    assert_eq!(a22.node_ids, a41.node_ids);
    assert_eq!(a22.nodes, a41.nodes);
    let shells = |m: &Mesh, list: &[usize]| -> std::collections::BTreeSet<(u8, Vec<u64>)> {
        list.iter()
            .map(|&e| {
                let el = &m.elements[e];
                let n = el.kind.node_count();
                (
                    n as u8,
                    el.nodes[..n].iter().map(|&i| m.node_ids[i]).collect(),
                )
            })
            .collect()
    };
    let all = |m: &Mesh| (0..m.elements.len()).collect::<Vec<_>>();
    assert_eq!(shells(&a22, &all(&a22)), shells(&a41, &all(&a41)));
    assert_eq!(shells(&a22, &all(&a22)).len(), 144);
    for (name, g) in &a41.groups {
        assert_eq!(a22.groups[name].nodes, g.nodes, "group {name}");
        assert_eq!(
            shells(&a22, &a22.groups[name].elements),
            shells(&a41, &g.elements),
            "group {name}"
        );
    }
}

/// A mesh as Gmsh 2.2 binary in either byte order (the layout of the MSH
/// format description: int 1 after the version line, `int tag, double x y
/// z` nodes, element blocks `int type, count, ntags`, then `int tag,
/// tags…, nodes…`); each shell's property becomes its physical tag.
fn binary22(m: &Mesh, big: bool) -> Vec<u8> {
    let i = |v: i32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let d = |v: f64| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let mut b = b"$MeshFormat\n2.2 1 8\n".to_vec();
    b.extend(i(1));
    b.extend(format!("\n$EndMeshFormat\n$Nodes\n{}\n", m.nodes.len()).bytes());
    for (x, id) in m.nodes.iter().zip(&m.node_ids) {
        b.extend(i(*id as i32));
        for v in x {
            b.extend(d(*v));
        }
    }
    b.extend(format!("\n$EndNodes\n$Elements\n{}\n", m.elements.len()).bytes());
    for e in &m.elements {
        let (t, nn) = match e.kind {
            ElementKind::Quad4 => (3, 4),
            ElementKind::Tri3 => (2, 3),
            k => panic!("{k:?}"),
        };
        for v in [t, 1, 2, e.id as i32, e.property as i32, 1] {
            b.extend(i(v));
        }
        for &n in &e.nodes[..nn] {
            b.extend(i(m.node_ids[n] as i32));
        }
    }
    b.extend(b"\n$EndElements\n");
    b
}

#[test]
fn gmsh_binary_both_byte_orders() {
    // Reference: the ASCII tube; written as 2.2 binary little- and
    // big-endian by `binary22`, both must read back to its nodes and shells
    // exactly (the groups are then the physical tag "1" of the shells).
    let ascii = mesh::read(&fixture("tube22.msh")).unwrap();
    for big in [false, true] {
        let bytes = binary22(&ascii, big);
        let r = gmsh::parse_bytes(&bytes, Path::new("order.msh")).unwrap();
        assert_eq!(r.nodes, ascii.nodes, "big = {big}");
        assert_eq!(r.node_ids, ascii.node_ids);
        for (x, y) in r.elements.iter().zip(&ascii.elements) {
            assert_eq!(
                (x.kind, x.nodes, x.property, x.id),
                (y.kind, y.nodes, y.property, y.id)
            );
        }
        assert_eq!(r.elements.len(), ascii.elements.len());
        assert_eq!(r.groups["1"].nodes, ascii.groups["wall"].nodes);
    }
    // The byte-swapped integer 1 is what tells them apart: a big-endian
    // file read as little-endian would give absurd counts and tags.
    let mut bad = binary22(&ascii, true);
    bad[20..24].copy_from_slice(&[0, 0, 2, 0]);
    let e = err_text(gmsh::parse_bytes(&bad, Path::new("order.msh")));
    assert_eq!(
        e,
        "order.msh: byte 20: $MeshFormat: the byte-order integer is [00, 00, 02, 00], not 1 in either byte order"
    );
}

#[test]
fn gmsh_nastran_export_reads_as_the_msh() {
    // Reference: tube41.msh, written by gmsh from the same model in the
    // same run (make_tube_fixtures.py). Gmsh's .bdf has no SET1, PSHELL or
    // MAT1: the end rings are CBARs and the groups only property ids
    // (physical tags wall = 1, end_a = 2, end_b = 3), so group pid<n> must
    // hold the nodes of physical group n. Ids and connectivity must be
    // equal; coordinates to the precision of the fields: small field
    // prints values below 0.2 m as e.g. "-0.03862" or "0.014779", at worst
    // 5 decimals, so within 5e-6 m (1e-5 asserted, a wrong field would be
    // off by 1e-2 or more); large field prints 9 significant digits
    // ("0.133333333": within 5e-10 m below 1 m; 1e-9 asserted).
    let msh = mesh::read(&fixture("tube41.msh")).unwrap();
    for (file, tol) in [("tube_gmsh_small.bdf", 1e-5), ("tube_gmsh_large.bdf", 1e-9)] {
        let bdf = mesh::read(&fixture(file)).unwrap();
        assert_eq!(bdf.node_ids, msh.node_ids, "{file}");
        for (k, (x, y)) in bdf.nodes.iter().zip(&msh.nodes).enumerate() {
            let d = (0..3).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max);
            assert!(d <= tol, "{file}: node {}: {x:?} vs {y:?}", bdf.node_ids[k]);
        }
        assert_eq!(bdf.elements.len(), msh.elements.len(), "{file}");
        for (a, b) in bdf.elements.iter().zip(&msh.elements) {
            let n = a.kind.node_count();
            assert_eq!(
                (a.kind, &a.nodes[..n], a.property, a.id),
                (b.kind, &b.nodes[..n], b.property, b.id)
            );
        }
        let ends = |l: &clonk_fem::LineElement| (l.nodes, l.id);
        assert_eq!(
            bdf.lines.iter().map(ends).collect::<Vec<_>>(),
            msh.lines.iter().map(ends).collect::<Vec<_>>(),
            "{file}"
        );
        for (pid, name) in [(1, "wall"), (2, "end_a"), (3, "end_b")] {
            let g = &bdf.groups[&format!("pid{pid}")];
            assert_eq!(g.nodes, msh.groups[name].nodes, "{file}: pid{pid} = {name}");
            assert_eq!(g.elements, msh.groups[name].elements, "{file}: pid{pid}");
        }
        assert!(bdf.properties.is_empty() && bdf.rbe2.is_empty());
    }
}

#[test]
fn nastran_rbe3_plotel_crod_and_property_groups() {
    // A hand-written deck without BEGIN BULK: 4 grids on a square, one
    // CQUAD4 of PID 7, a CROD of PID 9 on 1-2, a PLOTEL on 3-4, an RBE2 and
    // an RBE3 (weights and components, then grids, across a free-field
    // continuation), a large-field GRID with its `*` continuation.
    let text = "\
GRID,1,,0.,0.,0.
GRID,2,,1.,0.,0.
GRID,3,,1.,1.,0.
GRID*   4                               0.0             1.0
*       0.0
GRID,5,,0.5,0.5,1.
GRID,6,,0.5,0.5,2.
CQUAD4,1,7,1,2,3,4
CROD,2,9,1,2
PLOTEL,3,3,4
RBE2,4,5,123456,1,2
RBE3,5,,6,123456,1.0,123,1,2,+
+,0.5,123,3,4
";
    let m = nastran::parse(text, Path::new("rbe3.bdf")).unwrap();
    let ids = |g: &str| -> Vec<u64> { m.groups[g].nodes.iter().map(|&i| m.node_ids[i]).collect() };
    // Each list read off the cards above.
    assert_eq!(ids("pid7"), vec![1, 2, 3, 4]);
    assert_eq!(m.groups["pid7"].elements, vec![0]);
    assert_eq!(ids("pid9"), vec![1, 2]);
    assert_eq!(ids("rbe2_4"), vec![1, 2]);
    assert_eq!(ids("rbe3_5"), vec![1, 2, 3, 4]);
    assert_eq!(m.lines.len(), 2);
    assert_eq!(m.nodes[3], [0.0, 1.0, 0.0]);
    let names: Vec<&str> = m.groups.keys().map(|s| s.as_str()).collect();
    assert_eq!(names, vec!["pid7", "pid9", "rbe2_4", "rbe3_5"]);
}

#[test]
fn missing_interface_set_names_the_groups_found() {
    // The gmsh NASTRAN export has no SET1: asking for one must list the
    // property groups the deck does have.
    let m = mesh::read(&fixture("tube_gmsh_small.bdf")).unwrap();
    let itf = clonk_fem::modal::Interface {
        name: "front".into(),
        group: "set2".into(),
        master: None,
    };
    let e = clonk_fem::modal::tie_interfaces(m, &[itf])
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "interface `front`: the mesh has no node set `set2` (it has: pid1, pid2, pid3)"
    );
}

/// Hostile and broken inputs: each must be an error (not a panic, not an
/// absurd allocation) naming the file, the line or byte and the item.
#[test]
fn bad_inputs_are_errors_not_panics() {
    let bin41 = std::fs::read(fixture("tube41_bin.msh")).unwrap();
    let bin22 = std::fs::read(fixture("tube22_bin.msh")).unwrap();
    let at = |b: &[u8], s: &str| b.windows(s.len()).position(|w| w == s.as_bytes()).unwrap();
    // Offsets in the binary 4.1 file: the $Nodes header (size_t counts)
    // follows "$Nodes\n".
    let nodes41 = at(&bin41, "$Nodes\n") + 7;
    let mut huge_blocks = bin41.clone();
    huge_blocks[nodes41..nodes41 + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    // First node tag of the first block: header 32 bytes, block header 20.
    let mut max_tag = bin41.clone();
    max_tag[nodes41 + 52..nodes41 + 60].copy_from_slice(&u64::MAX.to_le_bytes());
    let truncated41 = bin41[..nodes41 + 100].to_vec();
    // 2.2 binary: a negative node tag right after the count line.
    let nodes22 = at(&bin22, "$Nodes\n112\n") + 11;
    let mut neg22 = bin22.clone();
    neg22[nodes22..nodes22 + 4].copy_from_slice(&(-5i32).to_le_bytes());
    let huge22 = {
        let mut v = bin22[..at(&bin22, "$Nodes\n")].to_vec();
        v.extend(b"$Nodes\n99999999999999\n");
        v
    };
    let big_elems = format!("{GMSH22_HEAD}$Nodes\n1\n1 0 0 0\n$EndNodes\n$Elements\n1\n1 15 18446744073709551615 1 1\n$EndElements\n");
    let cases: Vec<(&str, Vec<u8>, String)> = vec![
        ("empty.msh", vec![], "empty.msh:1: $MeshFormat: no $MeshFormat section".into()),
        ("zero.msh", vec![0; 1 << 16], "zero.msh:1: file: expected a section header like $Nodes, found '\\0\\0".into()),
        ("zero.bdf", vec![0; 1 << 16], "zero.bdf:1: text: control byte 0x00 at column 1".into()),
        ("empty.bdf", vec![], "empty.bdf:1: GRID: the deck has no GRID cards".into()),
        ("blocks.msh", huge_blocks, format!("blocks.msh: byte {nodes41}: $Nodes: 18446744073709551615 node blocks announced, but only")),
        ("tag.msh", max_tag, format!("tag.msh: byte {}: $Nodes: node tag 18446744073709551615 is out of range", nodes41 + 52)),
        ("cut.msh", truncated41, "cut.msh: byte ".into()),
        ("neg.msh", neg22, format!("neg.msh: byte {nodes22}: $Nodes: node tag -5 is negative")),
        ("count.msh", huge22, "count.msh: byte ".into()),
        ("tags.msh", big_elems.into_bytes(), "tags.msh:10: $Elements: element 1 of type 15 with 18446744073709551615 tags needs".into()),
        ("ascii_max.msh", format!("{GMSH22_HEAD}$Nodes\n1\n18446744073709551615 0 0 0\n$EndNodes\n").into_bytes(), "ascii_max.msh:6: $Nodes: node tag 18446744073709551615 is out of range".into()),
        ("neg_ascii.msh", format!("{GMSH22_HEAD}$Nodes\n1\n-3 0 0 0\n$EndNodes\n").into_bytes(), "neg_ascii.msh:6: $Nodes: node tag '-3' is not a positive integer".into()),
        ("nan.msh", format!("{GMSH22_HEAD}$Nodes\n1\n1 nan 0 0\n$EndNodes\n").into_bytes(), "nan.msh:6: $Nodes: node 1 has a coordinate that is not a finite number".into()),
        ("latin1.msh", b"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 1 \"M\xfcller\"\n".to_vec(), "latin1.msh:6: text: byte 0xfc at column 7 is not UTF-8".into()),
        ("latin1.bdf", b"$ M\xfcller's deck\nGRID,1,,0.,0.,0.\nGRID,2,,1.\xb5,0.,0.\n".to_vec(), "latin1.bdf:3: text: byte 0xb5 at column 11 is not UTF-8".into()),
        ("thru.bdf", b"GRID,1,,0.,0.,0.\nSET1,1,1,THRU,999999999999\n".to_vec(), "thru.bdf:2: SET1 1: THRU range 1..999999999999 spans more ids than the deck has lines (2)".into()),
        ("utf8.bdf", "GRID,1,,é5,0.,0.\n".as_bytes().to_vec(), "utf8.bdf:1: GRID 1: X1 'é5' is not a real number".into()),
        ("neg.bdf", b"GRID,-4,,0.,0.,0.\n".to_vec(), "neg.bdf:1: GRID: grid id -4 must be a positive integer".into()),
        ("type.msh", format!("{GMSH22_HEAD}$Nodes\n1\n1 0 0 0\n$EndNodes\n$Elements\n1\n1 4294967299 2 1 1 1\n$EndElements\n").into_bytes(), "type.msh:10: $Elements element 1: element type 4294967299 is not supported".into()),
        ("ent.msh", b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n1 0 0 0\n1 0 0 0 1e300 5\n$EndEntities\n".to_vec(), "ent.msh:6: $Entities: entity announces 1e300 physical tags but lists fewer".into()),
    ];
    for (name, bytes, want) in &cases {
        let path = Path::new(name);
        let r = if name.ends_with(".msh") {
            gmsh::parse_bytes(bytes, path)
        } else {
            nastran::parse_bytes(bytes, path)
        };
        let e = match r {
            Ok(_) => panic!("{name}: read without an error"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.starts_with(want.as_str()),
            "{name}: got\n  {e}\nwant the start\n  {want}"
        );
    }
}
