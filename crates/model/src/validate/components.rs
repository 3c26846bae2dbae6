//! Flexible components (`[[component]]` in the model or `[component]` in
//! a file of their own): mesh, material, mode selection, interfaces.

use super::names::Names;
use super::{item, read_toml, relative, Scope, Validator};
use crate::diag::Source;
use crate::model::{Component, Interface, Location, Material, ModeSelection, OutputNode};
use crate::spec::{ComponentFile, ComponentSpec, MaterialSpec, ModesSpec, Name};
use crate::units::Dim;
use serde_spanned::Spanned;
use std::path::PathBuf;

/// The largest mesh or superelement file a model may name (bytes).
pub const MAX_DATA_FILE_BYTES: u64 = 4 << 30;

/// No modes selected.
const NO_MODES: ModeSelection = ModeSelection {
    count: None,
    fmax: None,
};

impl Validator {
    /// The model's components, in file order.
    pub(super) fn components(&mut self, s: &Scope) -> Vec<Component> {
        s.file
            .components
            .iter()
            .map(|c| match &c.file {
                Some(file) => self.component_from_file(s, c, file.get_ref(), &file.span()),
                None => self.component(c, s.src, None),
            })
            .collect()
    }

    /// A `[[component]]` entry with `file = "…"`: the component file under
    /// the entry's name, with the entry's `modes` and `superelement`
    /// overriding the file's; declared where the entry is.
    fn component_from_file(
        &mut self,
        s: &Scope,
        c: &ComponentSpec,
        file: &str,
        file_span: &std::ops::Range<usize>,
    ) -> Component {
        let src = s.src;
        let path = relative(&src.path, file);
        let declared = Location {
            file: src.path.clone(),
            line: src.line_col(c.name.span().start).0,
        };
        match read_toml::<ComponentFile>(&path) {
            Ok((cf, csrc)) => {
                let mut comp = self.component(&cf.component, &csrc, Some(&c.name));
                // Keys given in the model override the file's.
                if let Some(m) = &c.modes {
                    comp.modes = self.modes(src, &item("component", &c.name), &c.name.span(), m);
                }
                if let Some(se) = &c.superelement {
                    comp.superelement =
                        Some(self.data_file(src, &item("component", &c.name), "superelement", se));
                }
                comp.declared = declared;
                comp
            }
            Err(e) => {
                let ds = e.diagnostics();
                let first = ds.first().map(|d| d.to_string()).unwrap_or_default();
                self.err(
                    src,
                    file_span,
                    item("component", &c.name),
                    format!("cannot load component file: {first}"),
                );
                self.errors.extend(ds.into_iter().skip(1));
                Component {
                    name: c.name.get_ref().clone(),
                    source: path,
                    mesh: None,
                    thickness: None,
                    material: None,
                    modes: NO_MODES,
                    damping: 0.0,
                    interfaces: vec![],
                    clamp: vec![],
                    outputs: vec![],
                    superelement: None,
                    declared,
                }
            }
        }
    }

    /// One component whose text is `src`, named `name_override` when the
    /// model gives it its own name.
    pub(super) fn component(
        &mut self,
        c: &ComponentSpec,
        src: &Source,
        name_override: Option<&Name>,
    ) -> Component {
        let name = name_override.unwrap_or(&c.name);
        let it = item("component", name);
        let thickness = self.opt_quantity(src, &it, "thickness", &c.thickness, Dim::LENGTH);
        if let Some(t) = thickness {
            if t <= 0.0 {
                self.err(
                    src,
                    &c.thickness.as_ref().unwrap().span,
                    it.clone(),
                    format!("thickness must be positive, got {t} m"),
                );
            }
        }
        let material = c
            .material
            .as_ref()
            .and_then(|m| self.material(src, &it, name, m));
        let modes = match &c.modes {
            None => {
                self.err(
                    src,
                    &name.span(),
                    it.clone(),
                    "`modes` is missing: give `{ count = N }` or `{ fmax = \"12 kHz\" }`",
                );
                NO_MODES
            }
            Some(m) => self.modes(src, &it, &name.span(), m),
        };
        let damping = self
            .opt_quantity(src, &it, "damping", &c.damping, Dim::NONE)
            .unwrap_or(0.0);
        if !(0.0..1.0).contains(&damping) {
            self.err(
                src,
                &c.damping.as_ref().unwrap().span,
                it.clone(),
                format!("modal damping ratio must be in [0, 1), got {damping}"),
            );
        }
        let inames = self.names(src, "interface", c.interfaces.iter().map(|i| &i.name));
        let interfaces = c
            .interfaces
            .iter()
            .map(|i| Interface {
                name: i.name.get_ref().clone(),
                nodes: i.nodes.get_ref().clone(),
                master: self.vec3(src, &it, "interface.master", &i.master, Dim::LENGTH),
            })
            .collect();
        let outputs = self.outputs(src, &it, c);
        let clamp = self.clamp(src, &it, c, &inames);
        let mesh = c.mesh.as_ref().map(|m| self.data_file(src, &it, "mesh", m));
        let superelement = c
            .superelement
            .as_ref()
            .map(|m| self.data_file(src, &it, "superelement", m));
        Component {
            name: name.get_ref().clone(),
            source: src.path.clone(),
            mesh,
            thickness,
            material,
            modes,
            damping,
            interfaces,
            clamp,
            outputs,
            superelement,
            declared: Location {
                file: src.path.clone(),
                line: src.line_col(name.span().start).0,
            },
        }
    }

    /// A mesh or superelement file named by `key`, resolved against the
    /// file that names it. It need not exist yet (`clonk reduce` makes
    /// it), but if it does it must be a regular file of at most
    /// [`MAX_DATA_FILE_BYTES`]: the readers read it whole, and `/dev/zero`
    /// never ends.
    fn data_file(&mut self, src: &Source, it: &str, key: &str, name: &Spanned<String>) -> PathBuf {
        let path = relative(&src.path, name.get_ref());
        if let Ok(meta) = std::fs::metadata(&path) {
            let why = if meta.is_dir() {
                Some("is a directory".to_string())
            } else if !meta.is_file() {
                Some("is not a regular file (a device, FIFO or socket)".to_string())
            } else if meta.len() > MAX_DATA_FILE_BYTES {
                Some(format!(
                    "is {} MiB, more than the limit of {} MiB",
                    meta.len() >> 20,
                    MAX_DATA_FILE_BYTES >> 20
                ))
            } else {
                None
            };
            if let Some(why) = why {
                self.err(
                    src,
                    &name.span(),
                    it.to_string(),
                    format!("`{key}` file {} {why}", path.display()),
                );
            }
        }
        path
    }

    /// `material = { E, nu, rho }`: all three, in range.
    fn material(
        &mut self,
        src: &Source,
        it: &str,
        name: &Name,
        m: &MaterialSpec,
    ) -> Option<Material> {
        let e =
            m.e.as_ref()
                .and_then(|q| self.quantity(src, it, "material.E", q, Dim::PRESSURE));
        let nu =
            m.nu.as_ref()
                .and_then(|q| self.quantity(src, it, "material.nu", q, Dim::NONE));
        let rho = m
            .rho
            .as_ref()
            .and_then(|q| self.quantity(src, it, "material.rho", q, Dim::DENSITY));
        if m.e.is_none() || m.nu.is_none() || m.rho.is_none() {
            self.err(
                src,
                &name.span(),
                it.to_string(),
                "material needs `E`, `nu` and `rho`",
            );
        }
        let (e, nu, rho) = (e?, nu?, rho?);
        if e <= 0.0 || rho <= 0.0 || !(-1.0 < nu && nu < 0.5) {
            self.err(src, &name.span(), it.to_string(), format!("material out of range: E = {e} Pa and rho = {rho} kg/m^3 must be positive, -1 < nu = {nu} < 0.5"));
        }
        Some(Material { e, nu, rho })
    }

    /// `modes = { count = N }` and/or `{ fmax = "…" }`.
    pub(super) fn modes(
        &mut self,
        src: &Source,
        it: &str,
        span: &std::ops::Range<usize>,
        m: &ModesSpec,
    ) -> ModeSelection {
        let mut modes = NO_MODES;
        if let Some(n) = &m.count {
            if *n.get_ref() <= 0 {
                self.err(
                    src,
                    &n.span(),
                    it.to_string(),
                    format!("modes.count must be positive, got {}", n.get_ref()),
                );
            } else {
                modes.count = Some(*n.get_ref() as usize);
            }
        }
        modes.fmax = self.opt_quantity(src, it, "modes.fmax", &m.fmax, Dim::FREQUENCY);
        if m.count.is_none() && m.fmax.is_none() {
            self.err(src, span, it.to_string(), "`modes` needs `count` or `fmax`");
        }
        modes
    }

    /// The interfaces the boundary clamps, which must be among the
    /// component's.
    fn clamp(&mut self, src: &Source, it: &str, c: &ComponentSpec, inames: &Names) -> Vec<String> {
        let mut clamp = Vec::new();
        if let Some(b) = &c.boundary {
            for cl in &b.clamp {
                if self
                    .resolve(src, inames, it, "boundary.clamp", cl)
                    .is_some()
                {
                    clamp.push(cl.get_ref().clone());
                }
            }
        }
        clamp
    }

    /// Output node sets: each by `nodes` or by a point `at`.
    fn outputs(&mut self, src: &Source, it: &str, c: &ComponentSpec) -> Vec<OutputNode> {
        let mut outputs = Vec::new();
        for o in &c.outputs {
            let at = self.vec3(src, it, "output.at", &o.at, Dim::LENGTH);
            if o.nodes.is_none() && o.at.is_none() {
                self.err(
                    src,
                    &o.name.span(),
                    it.to_string(),
                    format!(
                        "output `{}` needs `nodes` (a node set) or `at` (a point; the nearest mesh node)",
                        o.name.get_ref()
                    ),
                );
            }
            outputs.push(OutputNode {
                name: o.name.get_ref().clone(),
                nodes: o.nodes.as_ref().map(|n| n.get_ref().clone()),
                at,
            });
        }
        outputs
    }
}
