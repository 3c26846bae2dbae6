//! clonk: flexible multibody dynamics with component mode synthesis, for
//! driveline NVH — the *clunk* and *clonk* of gear teeth crossing their
//! backlash after a torque reversal.
//!
//! This crate is the user-facing library: it re-exports the crates of the
//! workspace, one per idea, in the order of the data flow.
//!
//! | module | crate | what it holds |
//! |---|---|---|
//! | [`fem`] | `clonk-fem` | shell finite elements, Gmsh and NASTRAN meshes, sparse and cyclic eigen solvers, mode classification |
//! | [`cms`] | `clonk-cms` | Craig–Bampton superelements and their floating-frame invariants |
//! | [`mbd`] | `clonk-mbd` | rigid and flexible bodies, markers, joints, force elements, the index-3 generalized-α integrator |
//! | [`gear`] | `clonk-gear` | ISO 6336 mesh stiffness, backlash and tooth impact as a force element |
//! | [`model`] | `clonk-model` | the model description: TOML files, units, validation, bookkeeping |
//! | [`sim`] | `clonk-sim` | a model made runnable: assembly, initial states, transients, linearised modes, run files |
//! | [`signal`] | `clonk-signal` | recordings, spectra, wavelets, order analysis, plots |
//! | [`diagnose`] | `clonk-diagnose` | fitting, sweeps, impact maps, mismatch diagnosis |
//! | [`h5`] | `clonk-h5` | the HDF5 files clonk writes and reads |
//!
//! ```no_run
//! // The seed-000 rig: build the modal case and linearise it.
//! let model = clonk::model::load("models/clunk_rig_case1.toml".as_ref()).unwrap();
//! let sim = clonk::sim::build(&model, "modal").unwrap();
//! let init = sim.initial_state().unwrap();
//! let modes = clonk::sim::run::eigen(&sim, &init).unwrap();
//! println!("shuffle mode: {:.3} Hz", modes.modes[0].frequency);
//! ```

pub use clonk_cms as cms;
pub use clonk_diagnose as diagnose;
pub use clonk_fem as fem;
pub use clonk_gear as gear;
pub use clonk_h5 as h5;
pub use clonk_mbd as mbd;
pub use clonk_model as model;
pub use clonk_signal as signal;
pub use clonk_sim as sim;
