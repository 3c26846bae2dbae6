//! Products of the front tube's mass matrix with many columns: the CSC
//! gather (`sym_matmat_into`) against the 6 × 6 block product
//! (`SymBlock6`), and their agreement.
//!
//!     cargo run --release -p clonk-fem --example block_product [COLUMNS]

use std::time::Instant;

use clonk_fem::eigen::{sym_matmat_into, SymBlock6};
use clonk_fem::{mesh, Assembly, Material, ShellModel, ShellSection};
use faer::Mat;

fn main() {
    let b: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(91);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/front_tube.msh");
    let mesh = mesh::read(&path).unwrap();
    let steel = Material {
        e: 210e9,
        nu: 0.3,
        rho: 7850.0,
    };
    let model = ShellModel::new(mesh, ShellSection::new(steel, 1.65e-3));
    let asm = Assembly::new(&model).unwrap();
    let m = asm.mass(&model).unwrap();
    let n = m.nrows();
    println!("M: {n} rows, {} stored entries, {b} columns", m.val().len());
    let x = Mat::<f64>::from_fn(n, b, |i, j| ((i * 31 + j * 17) % 101) as f64 - 50.0);
    let mut y1 = Mat::<f64>::zeros(n, b);
    let mut y2 = Mat::<f64>::zeros(n, b);
    let t = Instant::now();
    sym_matmat_into(m.as_ref(), x.as_ref(), y1.as_mut());
    println!("CSC gather      {:.3} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let blk = SymBlock6::from_csc(m.as_ref()).unwrap();
    println!("block build     {:.3} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    blk.mul_into(x.as_ref(), y2.as_mut());
    println!("block product   {:.3} s", t.elapsed().as_secs_f64());
    let d = (&y1 - &y2).norm_max() / y1.norm_max();
    println!("max difference  {d:.1e} (relative)");
}
