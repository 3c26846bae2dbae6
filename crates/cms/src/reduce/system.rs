//! The tied system and its split: assembly with the RBE2 ties
//! eliminated, boundary and interior DOFs, the interior–boundary blocks
//! of K_r and M_r, and the check whether the interior is rotationally
//! periodic.

use clonk_fem::cyclic::Cyclic;
use clonk_fem::{Assembly, Constraints, Mesh, Reduction, ShellModel};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::Mat;

use super::ErrorContext;
use crate::error::CmsError;

/// The assembled model with the RBE2 ties eliminated (`K_r = TᵀKT`,
/// `M_r = TᵀMT`) and the full mass matrix for the invariants.
pub(super) struct TiedSystem {
    /// Full mass matrix, 6 DOFs per node.
    pub m: SparseColMat<usize, f64>,
    /// The tie elimination: reduced DOFs and `T`.
    pub red: Reduction,
    pub kr: SparseColMat<usize, f64>,
    pub mr: SparseColMat<usize, f64>,
}

impl TiedSystem {
    pub fn assemble(model: &ShellModel, err: &ErrorContext<'_>) -> Result<Self, CmsError> {
        let fem = |e| err.fem(e);
        let asm = Assembly::new(model).map_err(fem)?;
        let k = asm.stiffness(model).map_err(fem)?;
        let m = asm.mass(model).map_err(fem)?;
        let cons = Constraints::from_mesh(&model.mesh).map_err(fem)?;
        let red = Reduction::new(&model.mesh.nodes, &cons).map_err(fem)?;
        let (kr, mr) = red.reduce_pair(&k, &m).map_err(fem)?;
        Ok(Self { m, red, kr, mr })
    }
}

/// Boundary and interior DOFs of the tied system.
pub(super) struct DofPartition {
    /// Reduced index of each boundary DOF, interface order, `ux…rz`.
    pub boundary: Vec<usize>,
    /// Reduced index of each interior DOF, ascending.
    pub interior: Vec<usize>,
    /// Position in `interior` of each reduced DOF (`usize::MAX`: boundary).
    pub interior_index: Vec<usize>,
    /// Position in `boundary` of each reduced DOF (`usize::MAX`: interior).
    pub boundary_index: Vec<usize>,
}

impl DofPartition {
    /// Boundary DOFs are the six DOFs of each interface's master node,
    /// which must be free DOFs of the tied system.
    pub fn new(
        red: &Reduction,
        mesh: &Mesh,
        interfaces: &[(String, usize)],
        err: &ErrorContext<'_>,
    ) -> Result<Self, CmsError> {
        let nr = red.nreduced();
        let nb = 6 * interfaces.len();
        let mut boundary = Vec::with_capacity(nb);
        for (iname, node) in interfaces {
            for c in 0..6u8 {
                let r = red.reduced_index(*node, c).ok_or_else(|| {
                    err.node(
                        &format!("interface {iname}"),
                        format!(
                            "master node {} component {} is not a free DOF (fixed, or a slave of another tie)",
                            mesh.node_ids.get(*node).copied().unwrap_or(*node as u64),
                            crate::COMPONENTS[c as usize]
                        ),
                    )
                })?;
                boundary.push(r);
            }
        }
        let mut interior_index = vec![usize::MAX; nr];
        let mut boundary_index = vec![usize::MAX; nr];
        for (bi, &r) in boundary.iter().enumerate() {
            boundary_index[r] = bi;
        }
        let mut interior = Vec::with_capacity(nr - nb);
        for r in 0..nr {
            if boundary_index[r] == usize::MAX {
                interior_index[r] = interior.len();
                interior.push(r);
            }
        }
        Ok(Self {
            boundary,
            interior,
            interior_index,
            boundary_index,
        })
    }

    /// Number of boundary DOFs (6 per interface).
    pub fn nb(&self) -> usize {
        self.boundary.len()
    }

    /// Number of interior DOFs.
    pub fn ni(&self) -> usize {
        self.interior.len()
    }
}

/// A reduced matrix split into the sparse interior block and the dense
/// interior–boundary and boundary–boundary blocks.
pub(super) struct Blocks {
    pub ii: SparseColMat<usize, f64>,
    pub ib: Mat<f64>,
    pub bb: Mat<f64>,
}

impl Blocks {
    pub fn split(a: &SparseColMat<usize, f64>, dofs: &DofPartition) -> Self {
        let ni = dofs.ni();
        let nb = dofs.nb();
        let local = &dofs.interior_index;
        let is_b = &dofs.boundary_index;
        let cp = a.symbolic().col_ptr();
        let ri = a.symbolic().row_idx();
        let v = a.val();
        let mut col_ptr = Vec::with_capacity(ni + 1);
        col_ptr.push(0usize);
        let mut rows = Vec::with_capacity(v.len());
        let mut vals = Vec::with_capacity(v.len());
        let mut ib = Mat::<f64>::zeros(ni, nb);
        let mut bb = Mat::<f64>::zeros(nb, nb);
        for col in 0..a.ncols() {
            let cb = is_b[col];
            for p in cp[col]..cp[col + 1] {
                let row = ri[p];
                let rb = is_b[row];
                match (rb == usize::MAX, cb == usize::MAX) {
                    (true, true) => {
                        rows.push(local[row]);
                        vals.push(v[p]);
                    }
                    (true, false) => ib[(local[row], cb)] = v[p],
                    (false, false) => bb[(rb, cb)] = v[p],
                    (false, true) => {}
                }
            }
            if cb == usize::MAX {
                col_ptr.push(rows.len());
            }
        }
        let sym = SymbolicSparseColMat::new_checked(ni, ni, col_ptr, None, rows);
        Self {
            ii: SparseColMat::new(sym, vals),
            ib,
            bb,
        }
    }
}

/// The interior's rotational periodicity, when it was asked for.
pub(super) struct CyclicInterior {
    /// The cyclic description of `K_II`, `M_II` (harmonic path).
    pub cyclic: Option<Cyclic>,
    /// Why the harmonic path does not run (when it was asked for).
    pub fallback: Option<String>,
}

impl CyclicInterior {
    /// Runs [`Cyclic::detect`] on the interior blocks when `wanted` and the
    /// DOF layout allows the harmonic invariants ([`harmonic_layout`]).
    pub fn detect(
        wanted: bool,
        red: &Reduction,
        dofs: &DofPartition,
        k: &Blocks,
        m: &Blocks,
        mesh: &Mesh,
    ) -> Self {
        if !wanted {
            return Self {
                cyclic: None,
                fallback: None,
            };
        }
        let interior: Vec<clonk_fem::Dof> = dofs.interior.iter().map(|&r| red.dofs()[r]).collect();
        let found = harmonic_layout(red, &dofs.interior).and_then(|()| {
            Cyclic::detect(k.ii.as_ref(), m.ii.as_ref(), &interior, &mesh.nodes)
                .map_err(|e| e.to_string())
        });
        match found {
            Ok(c) => Self {
                cyclic: Some(c),
                fallback: None,
            },
            Err(reason) => Self {
                cyclic: None,
                fallback: Some(reason),
            },
        }
    }
}

/// Whether the DOF layout allows the harmonic invariants: every full DOF
/// is free or tied (none fixed), and every interior DOF is a plain DOF of
/// one node (its column of T a unit vector), so that a field's full-space
/// form is its interior values plus the RBE2 image of the masters.
fn harmonic_layout(red: &Reduction, idofs: &[usize]) -> Result<(), String> {
    let t = red.transformation();
    let mut covered = vec![false; red.nfull()];
    for c in 0..t.ncols() {
        for r in t.row_idx_of_col(c) {
            covered[r] = true;
        }
    }
    if let Some(d) = covered.iter().position(|&c| !c) {
        return Err(format!(
            "node {} component {} is fixed: the harmonic invariants need every DOF free or tied",
            d / 6,
            crate::COMPONENTS[d % 6]
        ));
    }
    for &r in idofs {
        let d = red.dofs()[r];
        let rows = t.row_idx_of_col_raw(r);
        let vals = t.val_of_col(r);
        if rows.len() != 1 || rows[0] != 6 * d.node + d.component as usize || vals[0] != 1.0 {
            return Err(format!(
                "interior DOF of node {} component {} drives other DOFs (a tie master off the interfaces)",
                d.node,
                crate::COMPONENTS[d.component as usize]
            ));
        }
    }
    Ok(())
}
