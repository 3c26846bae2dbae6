//! The models of `models/` with their published numbers: every model file
//! is built and checked against the table, formula or independent code its
//! numbers come from (docs/references.md).

#[path = "../support/mod.rs"]
mod support;

mod gears;
mod rig_eigen;
mod rig_table1;
mod rig_table4;
mod tubes;
