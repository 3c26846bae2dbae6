//! The `clonk` commands end to end: exit codes, messages, the files they
//! write and the figures they print, each against a cited reference.

#[path = "../support/mod.rs"]
mod support;

mod check;
mod fit;
mod modes_gear;
mod reduce;
mod simulate;
mod sweep;
