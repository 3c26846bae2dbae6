//! Canonical shell problems shared by tests and benches: the curved-shell
//! benchmarks of the obstacle course, parameterised by mesh size, element
//! kind, director choice and drilling factor.

use nalgebra::Vector3;

use crate::constraints::Constraints;
use crate::static_solve::solve_spd;
use crate::{
    Assembly, Directors, Element, ElementKind, FemError, Material, Mesh, Reduction, ShellModel,
    ShellSection,
};

/// Nodes per element edge minus one: 2 for the 9-node quadrilateral, 1
/// otherwise. A patch of `n` elements has `order · n + 1` nodes per row.
pub fn grid_order(kind: ElementKind) -> usize {
    if kind == ElementKind::Quad9 {
        2
    } else {
        1
    }
}

/// A cylindrical patch about the y axis: angle φ from the +z axis
/// (x = R sin φ, z = R cos φ), φ ∈ [0, phi], y ∈ [0, len]; `nphi × ny`
/// quads, or twice as many triangles. With `q = grid_order(kind)`, node
/// (i, j) of the `(q nphi + 1) × (q ny + 1)` grid has index
/// `j (q nphi + 1) + i`.
pub fn cylinder_patch(
    r: f64,
    phi: f64,
    len: f64,
    nphi: usize,
    ny: usize,
    kind: ElementKind,
) -> Mesh {
    let q = grid_order(kind);
    let (mi, mj) = (q * nphi, q * ny);
    let mut mesh = Mesh::default();
    for j in 0..=mj {
        for i in 0..=mi {
            let a = phi * i as f64 / mi as f64;
            let y = len * j as f64 / mj as f64;
            mesh.nodes.push([r * a.sin(), y, r * a.cos()]);
            mesh.node_ids.push(mesh.nodes.len() as u64);
        }
    }
    let id = |i: usize, j: usize| j * (mi + 1) + i;
    for j in 0..ny {
        for i in 0..nphi {
            // counter-clockwise about the outward normal: r along y, s along φ
            let q4 = [id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)];
            match kind {
                ElementKind::Quad4 => mesh.elements.push(Element {
                    kind,
                    nodes: crate::element_nodes(&q4),
                    property: 0,
                    id: mesh.elements.len() as u64 + 1,
                }),
                ElementKind::Quad9 => {
                    let mut nodes = [0; 9];
                    for (k, &(rr, ss)) in super::mitc9::NODE_RS.iter().enumerate() {
                        nodes[k] = id(2 * i + (1.0 + ss) as usize, 2 * j + (1.0 + rr) as usize);
                    }
                    mesh.elements.push(Element {
                        kind,
                        nodes,
                        property: 0,
                        id: mesh.elements.len() as u64 + 1,
                    });
                }
                ElementKind::Tri3 => {
                    for t in [[q4[0], q4[1], q4[2]], [q4[0], q4[2], q4[3]]] {
                        mesh.elements.push(Element {
                            kind,
                            nodes: crate::element_nodes(&t),
                            property: 0,
                            id: mesh.elements.len() as u64 + 1,
                        });
                    }
                }
            }
        }
    }
    mesh
}

/// Scordelis–Lo roof (MacNeal & Harder 1985): R = 25, L = 50, t = 0.25,
/// E = 4.32e8, ν = 0, self-weight 90 per unit area, 80° arc, diaphragm
/// ends; quarter model with `n × n` elements (`kind`, triangles split each
/// cell in two). Returns the downward displacement of the free-edge
/// midpoint (reference 0.3024).
pub fn scordelis_lo(
    n: usize,
    kind: ElementKind,
    directors: Directors,
    drilling: f64,
) -> Result<f64, FemError> {
    let (r, len, t) = (25.0, 50.0, 0.25);
    let phi = 40f64.to_radians();
    let mesh = cylinder_patch(r, phi, 0.5 * len, n, n, kind);
    let section = ShellSection::new(
        Material {
            e: 4.32e8,
            nu: 0.0,
            rho: 1.0,
        },
        t,
    );
    let mut model = ShellModel::new(mesh, section);
    model.directors = directors;
    model.section.drilling = drilling;
    let asm = Assembly::new(&model)?;
    let k = asm.stiffness(&model)?;
    let mut c = Constraints::new();
    let g = grid_order(kind) * n;
    let id = |i: usize, j: usize| j * (g + 1) + i;
    for i in 0..=g {
        // diaphragm at y = 0: ux = uz = ry = 0
        c.fix(id(i, 0), &[0, 2, 4])?;
        // symmetry y = L/2: uy = rx = rz = 0
        c.fix(id(i, g), &[1, 3, 5])?;
    }
    for j in 0..=g {
        // symmetry x = 0 (crown): ux = ry = rz = 0
        c.fix(id(0, j), &[0, 4, 5])?;
    }
    let red = Reduction::new(&model.mesh.nodes, &c)?;
    let mut f = vec![0.0; model.ndof()];
    let mut fe = [0.0; 6 * super::MAX_NODES];
    for (e, el) in model.mesh.elements.iter().enumerate() {
        let nn = el.kind.node_count();
        let fe = &mut fe[..6 * nn];
        fe.fill(0.0);
        super::surface_load_into(el.kind, asm.geometry(e), Vector3::new(0.0, 0.0, -90.0), fe)?;
        for a in 0..nn {
            for d in 0..6 {
                f[6 * el.nodes[a] + d] += fe[6 * a + d];
            }
        }
    }
    let kr = red.reduce_matrix(&k)?;
    let ur = solve_spd(&kr, &red.reduce_vector(&f)?)?;
    let u = red.expand(&ur)?;
    Ok(-u[6 * id(g, g) + 2])
}

/// Pinched cylinder with end diaphragms (Belytschko et al. 1985): R = 300,
/// L = 600, t = 3, E = 3e6, ν = 0.3, two opposite loads P = 1 at midspan;
/// octant model with `n × n` MITC4. Returns the inward displacement under
/// the load (reference 1.8248e-5).
pub fn pinched_cylinder(n: usize, directors: Directors, drilling: f64) -> Result<f64, FemError> {
    pinched_cylinder_with(n, ElementKind::Quad4, directors, drilling)
}

/// [`pinched_cylinder`] with quadrilaterals of `kind` (Quad4 or Quad9).
pub fn pinched_cylinder_with(
    n: usize,
    kind: ElementKind,
    directors: Directors,
    drilling: f64,
) -> Result<f64, FemError> {
    let (r, len, t) = (300.0, 600.0, 3.0);
    let mesh = cylinder_patch(r, std::f64::consts::FRAC_PI_2, 0.5 * len, n, n, kind);
    let section = ShellSection::new(
        Material {
            e: 3.0e6,
            nu: 0.3,
            rho: 1.0,
        },
        t,
    );
    let mut model = ShellModel::new(mesh, section);
    model.directors = directors;
    model.section.drilling = drilling;
    let asm = Assembly::new(&model)?;
    let k = asm.stiffness(&model)?;
    let mut c = Constraints::new();
    let g = grid_order(kind) * n;
    let id = |i: usize, j: usize| j * (g + 1) + i;
    for i in 0..=g {
        // symmetry y = 0 (load plane): uy = rx = rz = 0
        c.fix(id(i, 0), &[1, 3, 5])?;
        // diaphragm y = L/2: ux = uz = ry = 0
        c.fix(id(i, g), &[0, 2, 4])?;
    }
    for j in 0..=g {
        // symmetry x = 0: ux = ry = rz = 0
        c.fix(id(0, j), &[0, 4, 5])?;
        // symmetry z = 0: uz = rx = ry = 0
        c.fix(id(g, j), &[2, 3, 4])?;
    }
    let red = Reduction::new(&model.mesh.nodes, &c)?;
    let mut f = vec![0.0; model.ndof()];
    f[6 * id(0, 0) + 2] = -0.25;
    let kr = red.reduce_matrix(&k)?;
    let ur = solve_spd(&kr, &red.reduce_vector(&f)?)?;
    let u = red.expand(&ur)?;
    Ok(-u[6 * id(0, 0) + 2])
}
