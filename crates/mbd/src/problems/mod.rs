//! Canonical problems shared by tests, benches and examples.

pub mod andrews;

pub use andrews::Andrews;
