//! From a [`ModelFile`] to a checked [`Model`]: units, references, physics.
//!
//! Validation collects every problem it finds, so a user fixes a file in
//! one pass. Each problem names the file, line, column and item.
//!
//! The checks run in the order of the file format's sections, one
//! submodule each: the names of every kind first (`names`, so references
//! resolve in any order), then gravity, components, parts and their
//! markers, joints with couplers and motions, gear pairs, force elements,
//! sensors and load cases (`components`, `parts`, `joints`, `gears`,
//! `forces`, `sensors`, `cases`). Time laws are read in `laws`, the value
//! of a single key (quantity, vector, axis, rotation) in `values`, and the
//! geometry that needs no file ([`check_inertia`], [`marker_world`]) is in
//! `geometry`. Within a section items are checked in file order and each
//! item's keys in a fixed order, so the list of diagnostics is
//! reproducible.

mod cases;
mod components;
mod forces;
mod gears;
mod geometry;
mod joints;
mod laws;
mod names;
mod parts;
mod read;
mod sensors;
mod values;

pub use cases::{MAX_OUTPUT_SAMPLES, STEP_COUNT_WARNING};
pub use geometry::{check_inertia, marker_world, sym3_eigenvalues};
pub use read::{read_text_capped, MAX_TOML_BYTES};
pub use values::MAX_SI_MAGNITUDE;

use crate::diag::{Diagnostic, LoadError, Source};
use crate::model::*;
use crate::spec::*;
use crate::units::Dim;
use names::Names;
use read::read_toml;
use std::path::{Path, PathBuf};

/// Loads and validates a model file, with the component and gear files it
/// refers to.
pub fn load(path: &Path) -> Result<Model, LoadError> {
    load_with_warnings(path).map(|(m, _)| m)
}

/// [`load`], with the warnings about a valid model: things that are
/// allowed but likely mistakes, such as a step limit that makes a run
/// take billions of steps.
pub fn load_with_warnings(path: &Path) -> Result<(Model, Vec<Diagnostic>), LoadError> {
    let (file, src) = read_toml::<ModelFile>(path)?;
    let mut v = Validator::new();
    let model = v.model(&file, &src);
    let warnings = std::mem::take(&mut v.warnings);
    v.finish(model).map(|m| (m, warnings))
}

/// Loads a component file (`[component]`) on its own, e.g. for
/// `clonk modes`.
pub fn load_component(path: &Path) -> Result<Component, LoadError> {
    let (file, src) = read_toml::<ComponentFile>(path)?;
    let mut v = Validator::new();
    let c = v.component(&file.component, &src, None);
    v.finish(c)
}

/// Loads a gear file (`[gear_pair]`) on its own, e.g. for `clonk gear`.
pub fn load_gear_pair(path: &Path) -> Result<GearPair, LoadError> {
    let (file, src) = read_toml::<GearFile>(path)?;
    let mut v = Validator::new();
    let g = v.gear_data(&file.gear_pair, &src);
    let pair = GearPair {
        name: file.gear_pair.name.get_ref().clone(),
        source: path.to_path_buf(),
        pinion: None,
        wheel: None,
        data: g,
    };
    v.finish(pair)
}

/// Validates a parsed model file whose text is `src`.
pub fn validate(file: &ModelFile, src: &Source) -> Result<Model, LoadError> {
    let mut v = Validator::new();
    let model = v.model(file, src);
    v.finish(model)
}

/// The diagnostics found so far; every check appends to them and goes on.
struct Validator {
    errors: Vec<Diagnostic>,
    /// Allowed but likely mistakes; they do not make the model invalid.
    warnings: Vec<Diagnostic>,
}

/// The names of the kinds that other items refer to, each unique, collected
/// before any reference is resolved.
struct ModelNames<'a> {
    parts: Names<'a>,
    components: Names<'a>,
    joints: Names<'a>,
    gears: Names<'a>,
    forces: Names<'a>,
}

/// What the checks of a model file's items share: its text, the parsed file
/// and the names of each kind.
struct Scope<'a> {
    src: &'a Source,
    file: &'a ModelFile,
    names: ModelNames<'a>,
}

/// ``kind `name` ``, the item of a diagnostic.
fn item(kind: &str, name: &Name) -> String {
    format!("{kind} `{}`", name.get_ref())
}

/// A path written in the file `base`, resolved against that file's folder.
fn relative(base: &Path, p: &str) -> PathBuf {
    let pb = PathBuf::from(p);
    if pb.is_absolute() {
        pb
    } else {
        base.parent().unwrap_or(Path::new(".")).join(pb)
    }
}

impl Validator {
    fn new() -> Validator {
        Validator {
            errors: Vec::new(),
            warnings: Vec::new(),
        }
    }

    fn warn(
        &mut self,
        src: &Source,
        span: &std::ops::Range<usize>,
        item: String,
        msg: impl Into<String>,
    ) {
        self.warnings.push(src.at(span, item, msg));
    }

    fn err(
        &mut self,
        src: &Source,
        span: &std::ops::Range<usize>,
        item: String,
        msg: impl Into<String>,
    ) {
        self.errors.push(src.at(span, item, msg));
    }

    /// `value` if nothing was found, else every diagnostic.
    fn finish<T>(self, value: T) -> Result<T, LoadError> {
        if self.errors.is_empty() {
            Ok(value)
        } else {
            Err(LoadError::Invalid(self.errors))
        }
    }

    fn model(&mut self, f: &ModelFile, src: &Source) -> Model {
        // Names first, so that references can be resolved in any order.
        let names = self.model_names(f, src);
        let s = Scope {
            src,
            file: f,
            names,
        };
        let gravity = self
            .vec3(src, "model", "gravity", &f.model.gravity, Dim::ACCELERATION)
            .unwrap_or([0.0; 3]);
        let components = self.components(&s);
        let (parts, ground) = self.parts(&s, &components);
        let joints = self.joints(&s, &parts);
        let couplers = self.couplers(&s);
        let motions = self.motions(&s);
        let gear_pairs = self.gear_pairs(&s);
        let forces = self.forces(&s);
        let sensors = self.sensors(&s);
        let load_cases = self.load_cases(&s);
        Model {
            name: f.model.name.get_ref().clone(),
            description: f.model.description.clone(),
            source: src.path.clone(),
            gravity,
            ground,
            parts,
            components,
            joints,
            couplers,
            motions,
            gear_pairs,
            forces,
            sensors,
            load_cases,
        }
    }

    /// The names of every kind, in the file format's order; duplicates and
    /// malformed names are reported here. Couplers, motions, sensors and
    /// load cases are not referred to, so only their duplicates matter.
    fn model_names<'a>(&mut self, f: &'a ModelFile, src: &Source) -> ModelNames<'a> {
        let parts = self.names(src, "part", f.parts.iter().map(|p| &p.name));
        let components = self.names(src, "component", f.components.iter().map(|c| &c.name));
        let joints = self.names(src, "joint", f.joints.iter().map(|j| &j.name));
        self.names(src, "coupler", f.couplers.iter().map(|c| &c.name));
        self.names(src, "motion", f.motions.iter().map(|c| &c.name));
        let gears = self.names(src, "gear pair", f.gear_pairs.iter().map(|g| &g.name));
        let forces = self.names(src, "force", f.forces.iter().map(|x| &x.name));
        self.names(src, "sensor", f.sensors.iter().map(|x| &x.name));
        self.names(src, "load case", f.load_cases.iter().map(|x| &x.name));
        ModelNames {
            parts,
            components,
            joints,
            gears,
            forces,
        }
    }
}
