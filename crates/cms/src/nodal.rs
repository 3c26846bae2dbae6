//! Nodal fields of the shell model: six numbers per node, `ux uy uz`
//! (translation) then `rx ry rz` (rotation), in the component frame.
//! The rigid-body motions and the node-by-node cross product `e_a × v`
//! that the inertia invariants are built from (Shabana 2005, §5.5).

use faer::{Mat, MatRef};
use nalgebra::Vector3;

/// Component `component` (0..6, [`crate::COMPONENTS`]) of the motion of a
/// node at `x` under unit rigid-body motion `motion`: 0..3 a translation
/// along `e_motion`, 3..6 a rotation about `e_(motion−3)` through the frame
/// origin (`u = e_a × x`, `θ = e_a`).
#[inline]
pub(crate) fn rigid_motion_component(x: &Vector3<f64>, component: usize, motion: usize) -> f64 {
    if motion < 3 || component >= 3 {
        f64::from(u8::from(component == motion))
    } else {
        Vector3::ith(motion - 3, 1.0).cross(x)[component]
    }
}

/// Writes the six rigid-body motions of the node at `x` into rows
/// `row0..row0 + 6`, columns `0..6` of `dst` (see
/// [`rigid_motion_component`]).
pub(crate) fn write_rigid_motions(dst: &mut Mat<f64>, row0: usize, x: &Vector3<f64>) {
    for motion in 0..6 {
        for component in 0..6 {
            dst[(row0 + component, motion)] = rigid_motion_component(x, component, motion);
        }
    }
}

/// `v ↦ e_a × v` node by node on translations and rotations of full
/// (6 per node) field columns: column j of `src` goes to column
/// `dst_col0 + j` of `dst`.
pub(crate) fn cross_field(a: usize, src: MatRef<'_, f64>, dst: &mut Mat<f64>, dst_col0: usize) {
    let nn = src.nrows() / 6;
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    for j in 0..src.ncols() {
        for p in 0..nn {
            for off in [0, 3] {
                let base = 6 * p + off;
                // e_a × v = (…): component b gets −v_c, component c gets v_b
                dst[(base + a, dst_col0 + j)] = 0.0;
                dst[(base + b, dst_col0 + j)] = -src[(base + c, j)];
                dst[(base + c, dst_col0 + j)] = src[(base + b, j)];
            }
        }
    }
}
