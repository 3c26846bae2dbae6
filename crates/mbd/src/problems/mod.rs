//! Canonical problems shared by tests, benches and examples.

pub mod andrews;
pub mod beam;
pub mod chain;

pub use andrews::Andrews;
pub use chain::PendulumChain;
