//! Parts (`[[part]]`): mass properties, frame, flexible component, markers;
//! one ground, and each component carried by one part.

use super::geometry::check_inertia;
use super::{item, Scope, Validator};
use crate::diag::{did_you_mean, Diagnostic, Source};
use crate::model::{Component, Marker, Mat3, Part};
use crate::spec::{MarkerSpec, Name, PartSpec};
use crate::units::Dim;
use std::collections::BTreeMap;

/// The parts that name each component (by component index), to find a
/// component carried twice.
type ComponentUsers<'a> = BTreeMap<usize, Vec<&'a Name>>;

impl Validator {
    /// The parts in file order and the index of the ground part (0 if there
    /// is none, which is reported).
    pub(super) fn parts(&mut self, s: &Scope, components: &[Component]) -> (Vec<Part>, usize) {
        let mut parts = Vec::new();
        let mut grounds = Vec::new();
        let mut users = ComponentUsers::new();
        for (pi, p) in s.file.parts.iter().enumerate() {
            if p.ground {
                grounds.push(pi);
            }
            parts.push(self.part(s, p, components, &mut users));
        }
        self.components_carried_once(s.src, components, &users);
        self.one_ground(s, &grounds);
        (parts, grounds.first().copied().unwrap_or(0))
    }

    fn part<'a>(
        &mut self,
        s: &Scope,
        p: &'a PartSpec,
        components: &[Component],
        users: &mut ComponentUsers<'a>,
    ) -> Part {
        let src = s.src;
        let it = item("part", &p.name);
        let mut mass = 0.0;
        let mut inertia = [[0.0; 3]; 3];
        if p.ground {
            if p.component.is_some() {
                self.err(
                    src,
                    &p.name.span(),
                    it.clone(),
                    "the ground cannot be flexible",
                );
            }
        } else {
            mass = self.part_mass(src, &it, p);
            inertia = self.part_inertia(src, &it, p);
        }
        let component = p.component.as_ref().and_then(|c| {
            let ci = self.resolve(src, &s.names.components, &it, "`component`", c)?;
            users.entry(ci).or_default().push(c);
            Some(ci)
        });
        // Marker names are unique within the part (reported here); markers
        // are referred to through the part spec.
        self.names(src, "marker", p.markers.iter().map(|m| &m.name));
        let markers = p
            .markers
            .iter()
            .map(|m| self.marker(src, p, m, component.map(|ci| &components[ci])))
            .collect();
        Part {
            name: p.name.get_ref().clone(),
            ground: p.ground,
            mass,
            cm: self
                .vec3(src, &it, "cm", &p.cm, Dim::LENGTH)
                .unwrap_or([0.0; 3]),
            inertia,
            position: self
                .vec3(src, &it, "position", &p.position, Dim::LENGTH)
                .unwrap_or([0.0; 3]),
            rotation: self.rotation(src, &it, &p.name.span(), &p.rotation),
            component,
            markers,
            provenance: p.provenance.clone(),
        }
    }

    /// A moving part's mass: given and positive (0 where it is not).
    fn part_mass(&mut self, src: &Source, it: &str, p: &PartSpec) -> f64 {
        let Some(q) = &p.mass else {
            self.err(
                src,
                &p.name.span(),
                it.to_string(),
                "`mass` is missing (a moving part needs a positive mass)",
            );
            return 0.0;
        };
        let Some(m) = self.quantity(src, it, "mass", q, Dim::MASS) else {
            return 0.0;
        };
        if m <= 0.0 {
            self.err(
                src,
                &q.span,
                it.to_string(),
                format!("mass must be positive, got {m} kg"),
            );
        }
        m
    }

    /// A moving part's inertia tensor about its centre of mass, from three
    /// principal or six components; physically possible ([`check_inertia`]).
    fn part_inertia(&mut self, src: &Source, it: &str, p: &PartSpec) -> Mat3 {
        let Some(v) = &p.inertia else {
            self.err(
                src,
                &p.name.span(),
                it.to_string(),
                "`inertia` is missing: [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Iyz, Izx]",
            );
            return [[0.0; 3]; 3];
        };
        let n = v.si.len();
        if n != 3 && n != 6 {
            self.err(
                src,
                &v.span,
                it.to_string(),
                format!("`inertia` needs 3 or 6 components, got {n}"),
            );
            return [[0.0; 3]; 3];
        }
        let Some(c) = self.vector(src, it, "inertia", v, Dim::INERTIA, n) else {
            return [[0.0; 3]; 3];
        };
        let (ixy, iyz, izx) = if n == 6 {
            (c[3], c[4], c[5])
        } else {
            (0.0, 0.0, 0.0)
        };
        let inertia = [[c[0], ixy, izx], [ixy, c[1], iyz], [izx, iyz, c[2]]];
        if let Err(msg) = check_inertia(&inertia) {
            self.err(src, &v.span, it.to_string(), msg);
        }
        inertia
    }

    /// A marker of part `p`; `interface` only on a flexible part
    /// (`component` is its component), naming one of its interfaces or
    /// output sets.
    fn marker(
        &mut self,
        src: &Source,
        p: &PartSpec,
        m: &MarkerSpec,
        component: Option<&Component>,
    ) -> Marker {
        let mit = format!("marker `{}.{}`", p.name.get_ref(), m.name.get_ref());
        if let Some(iface) = &m.interface {
            match component {
                Some(comp) => {
                    let known = comp
                        .interfaces
                        .iter()
                        .map(|i| i.name.as_str())
                        .chain(comp.outputs.iter().map(|o| o.name.as_str()));
                    if !known.clone().any(|n| n == iface.get_ref()) && !comp.interfaces.is_empty() {
                        let hint = did_you_mean(iface.get_ref(), known)
                            .map(|c| format!("; did you mean `{c}`?"))
                            .unwrap_or_default();
                        self.err(src, &iface.span(), mit.clone(), format!("`interface` refers to interface `{}` of component `{}`, which has no such interface or output set{hint}", iface.get_ref(), comp.name));
                    }
                }
                None => self.err(
                    src,
                    &iface.span(),
                    mit.clone(),
                    "`interface` is given, but the part is rigid (it has no `component`)",
                ),
            }
        }
        Marker {
            name: m.name.get_ref().clone(),
            at: self
                .vec3(src, &mit, "at", &m.at, Dim::LENGTH)
                .unwrap_or([0.0; 3]),
            rotation: self.rotation(src, &mit, &m.name.span(), &m.rotation),
            interface: m.interface.as_ref().map(|i| i.get_ref().clone()),
        }
    }

    /// A component is the flexibility of one part only.
    fn components_carried_once(
        &mut self,
        src: &Source,
        components: &[Component],
        users: &ComponentUsers,
    ) {
        for (ci, users) in users {
            for extra in users.iter().skip(1) {
                self.err(
                    src,
                    &extra.span(),
                    format!("component `{}`", components[*ci].name),
                    format!(
                        "is carried by more than one part (also by the part naming it at line {})",
                        src.line_col(users[0].span().start).0
                    ),
                );
            }
        }
    }

    /// Exactly one part is the ground.
    fn one_ground(&mut self, s: &Scope, grounds: &[usize]) {
        let parts = &s.file.parts;
        match grounds.len() {
            0 => self.errors.push(Diagnostic {
                file: s.src.path.clone(),
                line: 0,
                col: 0,
                item: "model".into(),
                message: "no ground part: mark one part with `ground = true`".into(),
            }),
            1 => {}
            _ => {
                for &g in &grounds[1..] {
                    self.err(
                        s.src,
                        &parts[g].name.span(),
                        item("part", &parts[g].name),
                        format!(
                            "a second ground part (the first is `{}`)",
                            parts[grounds[0]].name.get_ref()
                        ),
                    );
                }
            }
        }
    }
}
