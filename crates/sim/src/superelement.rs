//! A Craig–Bampton superelement (`clonk_cms::Superelement`) as the modal
//! data of a floating-frame body (`clonk_mbd::ModalBodyData`).
//!
//! The two crates describe the same volume integrals in two notations.
//! `clonk_cms` gives Shabana's invariants (see [`clonk_cms::Invariants`])
//! as bilinear forms `aᵀ M b` of the shell's consistent mass matrix;
//! `clonk_mbd` wants the plain moments `S0 = ∫ρx`, `I0 = ∫ρ x xᵀ`,
//! `S1_k = ∫ρφ_k`, `Q_k = ∫ρ x φ_kᵀ`, `W_kl = ∫ρ φ_k φ_lᵀ`. With `ã b = a × b`:
//!
//! ```text
//! I7 = ∫x̃ᵀx̃ = tr(I0) 1 − I0                  ⇒ I0   = ½ tr(I7) 1 − I7
//! I8_k = ∫x̃ φ̃_k = ∫φ_k xᵀ − (x·φ_k) 1           ⇒ sym Q_k = sym I8_k − ½ tr(I8_k) 1
//! I4_k = ∫x × φ_k = axial(Q_k)                 ⇒ skew Q_k = −½ (I4_k)~
//! I9_jk = ∫φ̃_jᵀ φ̃_k = (φ_j·φ_k) 1 − φ_k φ_jᵀ    ⇒ W_kj = ½ tr(I9_jk) 1 − I9_jk
//! ```
//!
//! Why the skew part of `Q` comes from I4, not from I8: the shell's mass
//! matrix carries rotary inertia (ρt³/12 on the nodal rotations, isotropic,
//! clonk_fem `add_mass_point`), and the position field of a rigid rotation
//! has rotations `e_a` that no point-mass continuum has. I8's symmetric part
//! and its trace are purely translational, so they are exact moments; its
//! skew part holds a rotary term that is not `−½ (∫x × φ)~`. The skew part
//! of `Q` enters the multibody equations only as `c_k = axial(Q_k)`, the
//! coupling of modal and frame angular momentum, which the full mass
//! matrix gives as I4 (zero to round-off for modes orthogonal to the rigid
//! motions). Taking it from I4 keeps the linearised body the
//! superelement's: free-floating frequencies equal its ω.
//!
//! `W` from I9 is exact for the isotropic node blocks of that mass matrix
//! (`m_pq 1` on translations, `r_pq 1` on rotations): then the trace
//! identity holds for the rotary part as well, so `tr W_kl = I6_kl` (the
//! modal mass, the identity) and `axial(W_kl) = I5` (the Coriolis
//! coupling); [`modal_body_data`] checks both and reports a mismatch.
//!
//! Nodes: every interface node and every output node becomes a
//! [`ModalNode`] (translations and rotations per unit modal coordinate), so
//! a marker can sit on either.

use clonk_cms::Superelement;
use clonk_mbd::{ModalBodyData, ModalNode};

/// Why a superelement cannot be turned into modal body data.
#[derive(Debug, thiserror::Error)]
pub enum SuperelementError {
    /// The file was reduced without the second-order invariant I9.
    #[error("superelement `{name}` has no second-order invariant I9 (it was reduced with `second_order_invariants = false`); the floating-frame body needs ∫ρ φ_k φ_lᵀ — reduce it again with the default options")]
    NoI9 { name: String },
    /// An array has the wrong length.
    #[error(
        "superelement `{name}`: {what} has {got} numbers, expected {expected} for {modes} modes"
    )]
    Size {
        name: String,
        what: &'static str,
        got: usize,
        expected: usize,
        modes: usize,
    },
    /// The invariants disagree with each other beyond round-off.
    #[error("superelement `{name}`: {what} differs from {reference} by {deviation:.3e} (relative); the invariants are not those of one mass matrix")]
    Inconsistent {
        name: String,
        what: &'static str,
        reference: &'static str,
        deviation: f64,
    },
}

type M3 = [[f64; 3]; 3];

fn block(flat: &[f64], ncols: usize, r0: usize, c0: usize) -> M3 {
    let mut b = [[0.0; 3]; 3];
    for (a, row) in b.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = flat[(r0 + a) * ncols + c0 + c];
        }
    }
    b
}

fn trace(m: &M3) -> f64 {
    m[0][0] + m[1][1] + m[2][2]
}

/// `½ tr(a) 1 − a`: inverts `tr(X) 1 − X` for 3 × 3 matrices.
fn half_trace_minus(a: &M3) -> M3 {
    let h = 0.5 * trace(a);
    let mut o = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            o[r][c] = if r == c { h } else { 0.0 } - a[r][c];
        }
    }
    o
}

/// `axial(P) = (P₁₂ − P₂₁, P₂₀ − P₀₂, P₀₁ − P₁₀)`: `∫ a × b` for `P = ∫ a bᵀ`
/// (the convention of `clonk_mbd::flexible`).
fn axial(p: &M3) -> [f64; 3] {
    [p[1][2] - p[2][1], p[2][0] - p[0][2], p[0][1] - p[1][0]]
}

/// The modal body data of `se` for a body called `name`.
///
/// The body frame is the superelement's (mesh) frame. The modal damping
/// ratios are the superelement's; no geometric stiffness is carried (the
/// superelement file has none).
pub fn modal_body_data(se: &Superelement, name: &str) -> Result<ModalBodyData, SuperelementError> {
    let inv = &se.invariants;
    let n = se.modes();
    let size = |what, got: usize, expected: usize| {
        if got == expected {
            Ok(())
        } else {
            Err(SuperelementError::Size {
                name: se.name.clone(),
                what,
                got,
                expected,
                modes: n,
            })
        }
    };
    if inv.i9.is_empty() {
        return Err(SuperelementError::NoI9 {
            name: se.name.clone(),
        });
    }
    size("damping", se.damping.len(), n)?;
    size("I3", inv.i3.len(), 3 * n)?;
    size("I4", inv.i4.len(), 3 * n)?;
    size("I5", inv.i5.len(), 3 * n * n)?;
    size("I6", inv.i6.len(), n * n)?;
    size("I8", inv.i8.len(), 9 * n)?;
    size("I9", inv.i9.len(), 9 * n * n)?;
    for node in se.interfaces.iter().chain(&se.outputs) {
        size("node shapes", node.shapes.len(), 6 * n)?;
    }
    let i0 = half_trace_minus(&inv.inertia);
    let s1: Vec<[f64; 3]> = (0..n)
        .map(|k| [inv.i3[k], inv.i3[n + k], inv.i3[2 * n + k]])
        .collect();
    let q: Vec<M3> = (0..n)
        .map(|k| {
            let i8 = block(&inv.i8, 3, 3 * k, 0);
            let h = 0.5 * trace(&i8);
            let c = [inv.i4[k], inv.i4[n + k], inv.i4[2 * n + k]];
            // −½ c̃, whose axial vector is c.
            let sk = [
                [0.0, 0.5 * c[2], -0.5 * c[1]],
                [-0.5 * c[2], 0.0, 0.5 * c[0]],
                [0.5 * c[1], -0.5 * c[0], 0.0],
            ];
            let mut out = [[0.0; 3]; 3];
            for a in 0..3 {
                for b in 0..3 {
                    let sym = 0.5 * (i8[a][b] + i8[b][a]) - if a == b { h } else { 0.0 };
                    out[a][b] = sym + sk[a][b];
                }
            }
            out
        })
        .collect();
    let n3 = 3 * n;
    let mut w = vec![[[0.0; 3]; 3]; n * n];
    // Largest modal mass and Coriolis mismatches, relative to the modal mass.
    let (mut dev6, mut dev5) = (0.0f64, 0.0f64);
    let mscale = (0..n).map(|k| inv.i6[k * n + k].abs()).fold(0.0, f64::max);
    for j in 0..n {
        for k in 0..n {
            let i9 = block(&inv.i9, n3, 3 * j, 3 * k);
            let wkj = half_trace_minus(&i9);
            dev6 = dev6.max((trace(&wkj) - inv.i6[k * n + j]).abs());
            // axial(W_kj) = ∫ φ_k × φ_j = I5 row (3k + a), column j.
            let ax = axial(&wkj);
            for (a, x) in ax.iter().enumerate() {
                dev5 = dev5.max((x - inv.i5[(3 * k + a) * n + j]).abs());
            }
            w[k * n + j] = wkj;
        }
    }
    let tol = 1e-9;
    if mscale > 0.0 && dev6 > tol * mscale {
        return Err(SuperelementError::Inconsistent {
            name: se.name.clone(),
            what: "tr W (from I9)",
            reference: "the modal mass I6",
            deviation: dev6 / mscale,
        });
    }
    if mscale > 0.0 && dev5 > tol * mscale {
        return Err(SuperelementError::Inconsistent {
            name: se.name.clone(),
            what: "axial W (from I9)",
            reference: "I5",
            deviation: dev5 / mscale,
        });
    }
    let nodes = se
        .interfaces
        .iter()
        .chain(&se.outputs)
        .map(|s| ModalNode {
            name: s.name.clone(),
            position: s.position,
            shape: (0..n)
                .map(|k| {
                    let mut c = [0.0; 6];
                    for (i, v) in c.iter_mut().enumerate() {
                        *v = s.shape(i, k);
                    }
                    c
                })
                .collect(),
        })
        .collect();
    Ok(ModalBodyData {
        name: name.to_string(),
        mass: inv.mass,
        s0: inv.first_moment,
        i0,
        s1,
        q,
        w,
        omega2: se.omega2.clone(),
        damping_ratio: se.damping.clone(),
        geometric_stiffness: Vec::new(),
        nodes,
    })
}
