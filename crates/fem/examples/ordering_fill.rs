//! Fill and cost of the sparse LDLᵀ of a tube's fixed-interface stiffness
//! (clamped by RBE2 masters) under AMD and under geometric nested
//! dissection: nnz(L), multiply–adds, time of one numeric factorisation and
//! of solves with a block of 3 columns (the Lanczos block), wall and CPU.
//!
//! Run: `cargo run --release -p clonk-fem --example ordering_fill [MESH] [LEAF...]`
//! (default front_tube, leaf sizes 8).

#[path = "../tests/support/tube_modes.rs"]
mod tube_modes;

use std::time::Instant;

use clonk_fem::ordering::{factor_fill, inverse, nested_dissection, DissectionOptions, DofPoints};
use clonk_fem::{mesh, Assembly, Reduction, ShellModel, ShellSection};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use tube_modes::{clamp_by_rbe2, mesh_path, STEEL, THICKNESS};

#[path = "common/cpu.rs"]
mod cpu;
use cpu::cpu_seconds;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("front_tube");
    let leaves: Vec<usize> = if args.len() > 2 {
        args[2..]
            .iter()
            .map(|a| a.parse())
            .collect::<Result<_, _>>()?
    } else {
        vec![8]
    };
    let mut mesh = mesh::read(&mesh_path(name))?;
    let (c, _) = clamp_by_rbe2(&mut mesh)?;
    let model = ShellModel::new(mesh, ShellSection::new(STEEL, THICKNESS));
    let asm = Assembly::new(&model)?;
    let k = asm.stiffness(&model)?;
    let red = Reduction::new(&model.mesh.nodes, &c)?;
    let kr = red.reduce_matrix(&k)?;
    let lower = lower_triangle(kr.as_ref());
    let n = lower.ncols();
    println!("{name}: {n} DOF, nnz(K lower) {}", lower.val().len());
    let points = DofPoints::of_reduction(&red, &model.mesh.nodes);

    measure("AMD", lower.as_ref(), SymmetricOrdering::Amd)?;
    for (leaf, best_axis) in leaves.into_iter().flat_map(|l| [(l, false), (l, true)]) {
        let t = Instant::now();
        let fwd = nested_dissection(
            lower.symbolic(),
            &points,
            DissectionOptions {
                leaf_nodes: leaf,
                best_axis,
            },
        )?;
        let inv = inverse(&fwd).ok_or("not a permutation")?;
        let t_ord = t.elapsed().as_secs_f64();
        measure(
            &format!("ND leaf {leaf}, best axis {best_axis} (ordering {t_ord:.3} s)"),
            lower.as_ref(),
            SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &inv, n)),
        )?;
    }
    Ok(())
}

fn measure(
    label: &str,
    a: SparseColMatRef<'_, usize, f64>,
    ord: SymmetricOrdering<'_, usize>,
) -> Result<(), Box<dyn std::error::Error>> {
    let n = a.ncols();
    let t = Instant::now();
    let chol = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        ord,
        CholeskySymbolicParams::default(),
    )
    .map_err(|e| format!("{e:?}"))?;
    let t_sym = t.elapsed().as_secs_f64();
    let fill = factor_fill(&chol);
    let (nnz, flops) = (fill.nnz, fill.multiply_adds);
    let par = Par::rayon(0);
    let mut l = vec![0.0; chol.len_val()];
    let mut mem =
        MemBuffer::new(chol.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()));
    let (w0, c0) = (Instant::now(), cpu_seconds());
    chol.factorize_numeric_ldlt(
        &mut l,
        a,
        Side::Lower,
        LdltRegularization::default(),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|e| format!("{e:?}"))?;
    let (wf, cf) = (w0.elapsed().as_secs_f64(), cpu_seconds() - c0);
    let ldlt = LdltRef::new(&chol, &l);
    let reps = 10;
    let mut x = Mat::<f64>::from_fn(n, 3, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
    let mut smem = MemBuffer::new(chol.solve_in_place_scratch::<f64>(3, par));
    let (w0, c0) = (Instant::now(), cpu_seconds());
    for _ in 0..reps {
        ldlt.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut smem));
    }
    let (ws, cs) = (w0.elapsed().as_secs_f64(), cpu_seconds() - c0);
    let per_col = |v: f64| 1e3 * v / (3 * reps) as f64;
    println!(
        "{label}: nnz(L) {nnz} ({:.2} per row), {flops:.3e} multiply-adds, symbolic {t_sym:.2} s, factor {wf:.2} s wall / {cf:.2} s CPU, solve {:.1} ms wall / {:.1} ms CPU per column",
        nnz as f64 / n as f64,
        per_col(ws),
        per_col(cs)
    );
    Ok(())
}

/// Lower triangle (with the diagonal) of a matrix stored with both.
fn lower_triangle(a: SparseColMatRef<'_, usize, f64>) -> SparseColMat<usize, f64> {
    let n = a.ncols();
    let mut col_ptr = vec![0usize];
    let mut rows = Vec::new();
    let mut vals = Vec::new();
    for j in 0..n {
        let mut col: Vec<(usize, f64)> = a
            .row_idx_of_col_raw(j)
            .iter()
            .zip(a.val_of_col(j))
            .filter(|(&i, _)| i >= j)
            .map(|(&i, &v)| (i, v))
            .collect();
        col.sort_by_key(|e| e.0);
        for (i, v) in col {
            rows.push(i);
            vals.push(v);
        }
        col_ptr.push(rows.len());
    }
    SparseColMat::new(
        SymbolicSparseColMat::new_checked(n, n, col_ptr, None, rows),
        vals,
    )
}
