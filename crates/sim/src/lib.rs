//! `clonk_sim`: a clonk model description made runnable.
//!
//! A checked [`clonk_model::Model`] and one of its load cases become a
//! [`Simulation`] ([`build`]): the multibody system (`clonk_mbd::System`)
//! with a body per part, two markers and an mbd joint per joint, the
//! couplers, motions and force elements of the case, a
//! `clonk_gear::GearPairElement` per gear pair, a floating-frame flexible
//! body per part that carries a component ([`superelement`]), and the
//! model's sensors, readable from any state. [`Simulation::initial_state`]
//! finds the case's start (assembled, static, or steady motion at the given
//! speeds), [`run`] integrates the transient or linearises about the start,
//! and [`output`] writes the run and modes files.
//!
//! Sensors with an `acquisition` chain (Butterworth low-pass, gain, offset,
//! delay; `clonk_signal::acquisition`) give acquired channels: every
//! caller of [`run_transient`] / [`run_until`], `clonk simulate` among them,
//! sees the signal as the rig's data acquisition would record it.
//!
//! [`component`] maps a component file onto the shell model of `clonk_fem`
//! (for `clonk modes` and `clonk reduce`).
//!
//! # Conventions
//! SI units; `q`, `v`, `v̇`, `λ` as in `clonk_mbd`; model items are named,
//! never indexed, in every error.

pub mod build;
pub mod component;
pub mod output;
pub mod run;
pub mod superelement;

pub use build::{build, BuildError, InitialValues, Simulation};
pub use run::{run_transient, run_until, RunOutput};
