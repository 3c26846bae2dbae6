//! The clonk model description.
//!
//! A model file (TOML) describes parts, markers, joints, couplers,
//! flexible components, gear pairs, force elements, sensors and load cases
//! (see `DESIGN.md` of the workspace). This crate reads it ([`spec`]),
//! converts every quantity to SI ([`units`]), checks it and reports every
//! problem with file, line, column and item ([`validate`]), and hands the
//! solver crates a checked [`Model`] ([`model`]). It is the only crate that
//! knows the model file format.
//!
//! ```
//! let (si, dim) = clonk_model::units::parse_quantity("1.65 mm").unwrap();
//! assert_eq!(dim, clonk_model::units::Dim::LENGTH);
//! assert!((si - 1.65e-3).abs() < 1e-18);
//! ```

pub mod diag;
pub mod edit;
pub mod gruebler;
pub mod model;
pub mod params;
pub mod quantity;
pub mod spec;
pub mod units;
pub mod validate;

pub use diag::{Diagnostic, LoadError};
pub use gruebler::Bookkeeping;
pub use model::Model;
pub use validate::{load, load_component, load_gear_pair, load_with_warnings};
