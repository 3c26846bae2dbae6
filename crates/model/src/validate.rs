//! From a [`ModelFile`] to a checked [`Model`]: units, references, physics.
//!
//! Validation collects every problem it finds, so a user fixes a file in
//! one pass. Each problem names the file, line, column and item.

use crate::diag::{did_you_mean, Diagnostic, LoadError, Source};
use crate::model::*;
use crate::quantity::{Quantity, Vector};
use crate::spec::*;
use crate::units::Dim;
use serde::de::DeserializeOwned;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Reads and parses a TOML file into `T`; a parse error points into it.
pub(crate) fn read_toml<T: DeserializeOwned>(path: &Path) -> Result<(T, Source), LoadError> {
    let text = std::fs::read_to_string(path).map_err(|e| LoadError::Io {
        file: path.to_path_buf(),
        source: e,
    })?;
    let src = Source::new(path, text);
    match toml::from_str::<T>(&src.text) {
        Ok(v) => Ok((v, src)),
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            let (line, col) = if span == (0..0) {
                (0, 0)
            } else {
                src.line_col(span.start)
            };
            Err(LoadError::Syntax(Diagnostic {
                file: path.to_path_buf(),
                line,
                col,
                item: enclosing_item(&src.text, line),
                message: e.message().trim().to_string(),
            }))
        }
    }
}

/// The item around a line, for syntax errors that serde reports without
/// one: the nearest table header above it and the `name` given in that
/// table (``part `link` ``), or the header alone.
fn enclosing_item(text: &str, line: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    if line == 0 || line > lines.len() {
        return String::new();
    }
    let mut start = 0;
    let mut header = None;
    for i in (0..line).rev() {
        let l = lines[i].trim();
        if l.starts_with('[') {
            header = Some(l.trim_matches(|c| c == '[' || c == ']').to_string());
            start = i;
            break;
        }
    }
    let Some(header) = header else {
        return String::new();
    };
    let kind = header
        .rsplit('.')
        .next()
        .unwrap_or(&header)
        .replace('_', " ");
    let end = (start + 1..lines.len())
        .find(|&i| lines[i].trim().starts_with('['))
        .unwrap_or(lines.len());
    let name = lines[start + 1..end].iter().find_map(|l| {
        let (k, v) = l.split_once('=')?;
        (k.trim() == "name").then(|| v.trim().trim_matches('"').to_string())
    });
    match name {
        Some(n) => format!("{kind} `{n}`"),
        None => format!("[{header}]"),
    }
}

/// Loads and validates a model file, with the component and gear files it
/// refers to.
pub fn load(path: &Path) -> Result<Model, LoadError> {
    let (file, src) = read_toml::<ModelFile>(path)?;
    validate(&file, &src)
}

/// Loads a component file (`[component]`) on its own, e.g. for
/// `clonk modes`.
pub fn load_component(path: &Path) -> Result<Component, LoadError> {
    let (file, src) = read_toml::<ComponentFile>(path)?;
    let mut v = Validator { errors: Vec::new() };
    let c = v.component(&file.component, &src, None);
    if v.errors.is_empty() {
        Ok(c)
    } else {
        Err(LoadError::Invalid(v.errors))
    }
}

/// Loads a gear file (`[gear_pair]`) on its own, e.g. for `clonk gear`.
pub fn load_gear_pair(path: &Path) -> Result<GearPair, LoadError> {
    let (file, src) = read_toml::<GearFile>(path)?;
    let mut v = Validator { errors: Vec::new() };
    let g = v.gear_data(&file.gear_pair, &src);
    let pair = GearPair {
        name: file.gear_pair.name.get_ref().clone(),
        source: path.to_path_buf(),
        pinion: None,
        wheel: None,
        data: g,
    };
    if v.errors.is_empty() {
        Ok(pair)
    } else {
        Err(LoadError::Invalid(v.errors))
    }
}

/// Validates a parsed model file whose text is `src`.
pub fn validate(file: &ModelFile, src: &Source) -> Result<Model, LoadError> {
    let mut v = Validator { errors: Vec::new() };
    let model = v.model(file, src);
    if v.errors.is_empty() {
        Ok(model)
    } else {
        Err(LoadError::Invalid(v.errors))
    }
}

struct Validator {
    errors: Vec<Diagnostic>,
}

fn item(kind: &str, name: &Name) -> String {
    format!("{kind} `{}`", name.get_ref())
}

fn relative(base: &Path, p: &str) -> PathBuf {
    let pb = PathBuf::from(p);
    if pb.is_absolute() {
        pb
    } else {
        base.parent().unwrap_or(Path::new(".")).join(pb)
    }
}

/// Names of one kind: unique, and looked up with a suggestion.
struct Names<'a> {
    kind: &'static str,
    index: HashMap<&'a str, usize>,
    order: Vec<&'a str>,
}

impl<'a> Names<'a> {
    fn new(kind: &'static str) -> Self {
        Names {
            kind,
            index: HashMap::new(),
            order: Vec::new(),
        }
    }
}

impl Validator {
    fn err(
        &mut self,
        src: &Source,
        span: &std::ops::Range<usize>,
        item: String,
        msg: impl Into<String>,
    ) {
        self.errors.push(src.at(span, item, msg));
    }

    fn names<'a>(
        &mut self,
        src: &Source,
        kind: &'static str,
        names: impl Iterator<Item = &'a Name>,
    ) -> Names<'a> {
        let mut n = Names::new(kind);
        for name in names {
            let s = name.get_ref().as_str();
            if s.is_empty() {
                self.err(src, &name.span(), format!("{kind} ``"), "the name is empty");
                continue;
            }
            if s.contains('.') || s.contains(char::is_whitespace) {
                self.err(
                    src,
                    &name.span(),
                    format!("{kind} `{s}`"),
                    "names may not contain `.` or spaces (`part.marker` refers to a marker)",
                );
            }
            if let Some(&first) = n.index.get(s) {
                let _ = first;
                self.err(
                    src,
                    &name.span(),
                    format!("{kind} `{s}`"),
                    format!("duplicate name: another {kind} is already called `{s}`"),
                );
                continue;
            }
            n.index.insert(s, n.order.len());
            n.order.push(s);
        }
        n
    }

    /// Looks a reference up; reports an unknown name with a suggestion.
    fn resolve(
        &mut self,
        src: &Source,
        names: &Names,
        owner: &str,
        role: &str,
        r: &Name,
    ) -> Option<usize> {
        let s = r.get_ref().as_str();
        if let Some(&i) = names.index.get(s) {
            return Some(i);
        }
        let hint = match did_you_mean(s, names.order.iter().copied()) {
            Some(c) => format!("; did you mean `{c}`?"),
            None => String::new(),
        };
        self.err(
            src,
            &r.span(),
            owner.to_string(),
            format!(
                "{role} refers to {} `{s}`, which does not exist{hint}",
                names.kind
            ),
        );
        None
    }

    fn quantity(
        &mut self,
        src: &Source,
        owner: &str,
        key: &str,
        q: &Quantity,
        dim: Dim,
    ) -> Option<f64> {
        match q.get(dim) {
            Ok(v) if v.is_finite() => Some(v),
            Ok(_) => {
                self.err(
                    src,
                    &q.span,
                    owner.to_string(),
                    format!("`{key}` is not a finite number"),
                );
                None
            }
            Err(e) => {
                self.err(src, &q.span, owner.to_string(), format!("`{key}`: {e}"));
                None
            }
        }
    }

    fn opt_quantity(
        &mut self,
        src: &Source,
        owner: &str,
        key: &str,
        q: &Option<Quantity>,
        dim: Dim,
    ) -> Option<f64> {
        q.as_ref()
            .and_then(|q| self.quantity(src, owner, key, q, dim))
    }

    fn vector(
        &mut self,
        src: &Source,
        owner: &str,
        key: &str,
        v: &Vector,
        dim: Dim,
        len: usize,
    ) -> Option<Vec<f64>> {
        match v.get(dim, len) {
            Ok(x) if x.iter().all(|c| c.is_finite()) => Some(x),
            Ok(_) => {
                self.err(
                    src,
                    &v.span,
                    owner.to_string(),
                    format!("`{key}` has a component that is not a finite number"),
                );
                None
            }
            Err(e) => {
                self.err(src, &v.span, owner.to_string(), format!("`{key}`: {e}"));
                None
            }
        }
    }

    fn vec3(
        &mut self,
        src: &Source,
        owner: &str,
        key: &str,
        v: &Option<Vector>,
        dim: Dim,
    ) -> Option<[f64; 3]> {
        let v = v.as_ref()?;
        self.vector(src, owner, key, v, dim, 3)
            .map(|x| [x[0], x[1], x[2]])
    }

    /// A unit direction from a vector; zero vectors are refused.
    fn axis(&mut self, src: &Source, owner: &str, key: &str, v: &Vector) -> Option<[f64; 3]> {
        let a = self.vector(src, owner, key, v, Dim::NONE, 3).or_else(|| {
            // A direction may also be written with a length unit.
            v.get(Dim::LENGTH, 3).ok()
        })?;
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if n < 1e-12 {
            self.err(
                src,
                &v.span,
                owner.to_string(),
                format!("`{key}` is the zero vector; an axis needs a direction"),
            );
            return None;
        }
        Some([a[0] / n, a[1] / n, a[2] / n])
    }

    fn rotation(
        &mut self,
        src: &Source,
        owner: &str,
        span: &std::ops::Range<usize>,
        r: &Option<RotationSpec>,
    ) -> Mat3 {
        let list: Vec<&AxisAngle> = match r {
            None => return IDENTITY,
            Some(RotationSpec::One(a)) => vec![a],
            Some(RotationSpec::Sequence(v)) => v.iter().collect(),
        };
        let mut m = IDENTITY;
        for a in list {
            let angle = match &a.angle {
                AngleText::Rad(x) => Some(*x),
                AngleText::Text(t) => match crate::units::parse_as(t, Dim::ANGLE) {
                    Ok(x) => Some(x),
                    Err(e) => {
                        self.err(src, span, owner.to_string(), format!("rotation angle: {e}"));
                        None
                    }
                },
            };
            let n = (a.axis[0].powi(2) + a.axis[1].powi(2) + a.axis[2].powi(2)).sqrt();
            if n < 1e-12 {
                self.err(
                    src,
                    span,
                    owner.to_string(),
                    "rotation axis is the zero vector",
                );
                continue;
            }
            if let Some(angle) = angle {
                let k = [a.axis[0] / n, a.axis[1] / n, a.axis[2] / n];
                m = matmul(&axis_angle(k, angle), &m);
            }
        }
        m
    }

    fn law(&mut self, src: &Source, owner: &str, law: &LawSpec, dim: Dim) -> Option<Law> {
        let kind = law.kind.get_ref().as_str();
        let span = law.kind.span();
        let need = |v: &mut Validator, key: &str, q: &Option<Quantity>, d: Dim| -> Option<f64> {
            match q {
                Some(q) => v.quantity(src, owner, key, q, d),
                None => {
                    v.err(
                        src,
                        &span,
                        owner.to_string(),
                        format!("a `{kind}` law needs `{key}`"),
                    );
                    None
                }
            }
        };
        let from = law
            .from
            .as_ref()
            .map(|q| self.quantity(src, owner, "from", q, dim))
            .unwrap_or(Some(0.0));
        match kind {
            "constant" => need(self, "value", &law.value, dim).map(Law::Constant),
            "ramp" => {
                let to = need(self, "value", &law.value, dim);
                let t0 = law
                    .t0
                    .as_ref()
                    .map(|q| self.quantity(src, owner, "t0", q, Dim::TIME))
                    .unwrap_or(Some(0.0));
                let t1 = need(self, "t1", &law.t1, Dim::TIME);
                let (from, to, t0, t1) = (from?, to?, t0?, t1?);
                if t1 <= t0 {
                    self.err(
                        src,
                        &span,
                        owner.to_string(),
                        format!("ramp ends (t1 = {t1} s) before it starts (t0 = {t0} s)"),
                    );
                    return None;
                }
                Some(Law::Ramp { from, to, t0, t1 })
            }
            "step" => {
                let to = need(self, "value", &law.value, dim);
                let t0 = law
                    .t0
                    .as_ref()
                    .map(|q| self.quantity(src, owner, "t0", q, Dim::TIME))
                    .unwrap_or(Some(0.0));
                Some(Law::Step {
                    from: from?,
                    to: to?,
                    t0: t0?,
                })
            }
            "release" => {
                let to = law
                    .value
                    .as_ref()
                    .map(|q| self.quantity(src, owner, "value", q, dim))
                    .unwrap_or(Some(0.0));
                let t0 = law
                    .t0
                    .as_ref()
                    .map(|q| self.quantity(src, owner, "t0", q, Dim::TIME))
                    .unwrap_or(Some(0.0));
                let tr = need(self, "t1", &law.t1, Dim::TIME);
                let (from, to, t0, tr) = (from?, to?, t0?, tr?);
                if tr <= 0.0 {
                    self.err(
                        src,
                        &span,
                        owner.to_string(),
                        "a release needs a positive transition time `t1`",
                    );
                    return None;
                }
                Some(Law::Release { from, to, t0, tr })
            }
            "harmonic" => {
                let a = need(self, "value", &law.value, dim);
                let f = need(self, "frequency", &law.frequency, Dim::FREQUENCY);
                Some(Law::Harmonic {
                    amplitude: a?,
                    frequency: f?,
                })
            }
            "table" => {
                let (Some(t), Some(y)) = (&law.times, &law.values) else {
                    self.err(
                        src,
                        &span,
                        owner.to_string(),
                        "a `table` law needs `times` and `values`",
                    );
                    return None;
                };
                let n = t.si.len();
                let times = self.vector(src, owner, "times", t, Dim::TIME, n)?;
                let values = self.vector(src, owner, "values", y, dim, n);
                let Some(values) = values else {
                    self.err(
                        src,
                        &y.span,
                        owner.to_string(),
                        format!("`values` must have as many entries as `times` ({n})"),
                    );
                    return None;
                };
                if n < 2 || times.windows(2).any(|w| w[1] <= w[0]) {
                    self.err(
                        src,
                        &t.span,
                        owner.to_string(),
                        "`times` needs at least two strictly increasing entries",
                    );
                    return None;
                }
                Some(Law::Table { times, values })
            }
            other => {
                let kinds = ["constant", "ramp", "step", "table", "release", "harmonic"];
                let hint = did_you_mean(other, kinds)
                    .map(|c| format!("; did you mean `{c}`?"))
                    .unwrap_or_default();
                self.err(
                    src,
                    &span,
                    owner.to_string(),
                    format!(
                        "unknown law kind `{other}` (one of {}){hint}",
                        kinds.join(", ")
                    ),
                );
                None
            }
        }
    }

    fn component(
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
        let material = c.material.as_ref().and_then(|m| {
            let e = m.e.as_ref().and_then(|q| self.quantity(src, &it, "material.E", q, Dim::PRESSURE));
            let nu = m.nu.as_ref().and_then(|q| self.quantity(src, &it, "material.nu", q, Dim::NONE));
            let rho = m.rho.as_ref().and_then(|q| self.quantity(src, &it, "material.rho", q, Dim::DENSITY));
            if m.e.is_none() || m.nu.is_none() || m.rho.is_none() {
                self.err(src, &name.span(), it.clone(), "material needs `E`, `nu` and `rho`");
            }
            let (e, nu, rho) = (e?, nu?, rho?);
            if e <= 0.0 || rho <= 0.0 || !(-1.0 < nu && nu < 0.5) {
                self.err(src, &name.span(), it.clone(), format!("material out of range: E = {e} Pa and rho = {rho} kg/m^3 must be positive, -1 < nu = {nu} < 0.5"));
            }
            Some(Material { e, nu, rho })
        });
        let modes = match &c.modes {
            None => {
                self.err(
                    src,
                    &name.span(),
                    it.clone(),
                    "`modes` is missing: give `{ count = N }` or `{ fmax = \"12 kHz\" }`",
                );
                ModeSelection {
                    count: None,
                    fmax: None,
                }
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
        let mut outputs = Vec::new();
        for o in &c.outputs {
            let at = self.vec3(src, &it, "output.at", &o.at, Dim::LENGTH);
            if o.nodes.is_none() && o.at.is_none() {
                self.err(
                    src,
                    &o.name.span(),
                    it.clone(),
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
        let mut clamp = Vec::new();
        if let Some(b) = &c.boundary {
            for cl in &b.clamp {
                if self
                    .resolve(src, &inames, &it, "boundary.clamp", cl)
                    .is_some()
                {
                    clamp.push(cl.get_ref().clone());
                }
            }
        }
        Component {
            name: name.get_ref().clone(),
            source: src.path.clone(),
            mesh: c.mesh.as_ref().map(|m| relative(&src.path, m.get_ref())),
            thickness,
            material,
            modes,
            damping,
            interfaces,
            clamp,
            outputs,
            superelement: c
                .superelement
                .as_ref()
                .map(|m| relative(&src.path, m.get_ref())),
            declared: Location {
                file: src.path.clone(),
                line: src.line_col(name.span().start).0,
            },
        }
    }

    fn modes(
        &mut self,
        src: &Source,
        it: &str,
        span: &std::ops::Range<usize>,
        m: &ModesSpec,
    ) -> ModeSelection {
        let mut modes = ModeSelection {
            count: None,
            fmax: None,
        };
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

    fn gear_data(&mut self, g: &GearPairSpec, src: &Source) -> GearData {
        let it = item("gear pair", &g.name);
        let mut d = GearData {
            time_varying: true,
            ..Default::default()
        };
        if let Some(t) = &g.teeth {
            let z = t.get_ref();
            if z.len() != 2 || z.iter().any(|&n| n < 5) {
                self.err(
                    src,
                    &t.span(),
                    it.clone(),
                    format!("`teeth` must be two tooth counts of at least 5, got {z:?}"),
                );
            } else {
                d.teeth = Some([z[0] as u32, z[1] as u32]);
            }
        }
        d.normal_module =
            self.opt_quantity(src, &it, "normal_module", &g.normal_module, Dim::LENGTH);
        d.pressure_angle =
            self.opt_quantity(src, &it, "pressure_angle", &g.pressure_angle, Dim::ANGLE);
        d.helix_angle = self.opt_quantity(src, &it, "helix_angle", &g.helix_angle, Dim::ANGLE);
        d.profile_shift = g
            .profile_shift
            .as_ref()
            .and_then(|v| self.vector(src, &it, "profile_shift", v, Dim::NONE, 2))
            .map(|v| [v[0], v[1]]);
        d.face_width = self.opt_quantity(src, &it, "face_width", &g.face_width, Dim::LENGTH);
        d.centre_distance =
            self.opt_quantity(src, &it, "centre_distance", &g.centre_distance, Dim::LENGTH);
        d.tip_diameter = g
            .tip_diameter
            .as_ref()
            .and_then(|v| self.vector(src, &it, "tip_diameter", v, Dim::LENGTH, 2))
            .map(|v| [v[0], v[1]]);
        d.dedendum = self.opt_quantity(src, &it, "dedendum", &g.dedendum, Dim::NONE);
        d.web_ratio = self.opt_quantity(src, &it, "web_ratio", &g.web_ratio, Dim::NONE);
        d.rim_ratio = self.opt_quantity(src, &it, "rim_ratio", &g.rim_ratio, Dim::NONE);
        d.radii = g
            .radii
            .as_ref()
            .and_then(|v| self.vector(src, &it, "radii", v, Dim::LENGTH, 2))
            .map(|v| [v[0], v[1]]);
        d.stiffness = self.opt_quantity(src, &it, "stiffness", &g.stiffness, Dim::STIFFNESS);
        d.mesh_damping = self.opt_quantity(src, &it, "mesh_damping", &g.mesh_damping, Dim::NONE);
        d.restitution = self.opt_quantity(src, &it, "restitution", &g.restitution, Dim::NONE);
        match &g.backlash {
            Some(q) => {
                if let Some(b) = self.quantity(src, &it, "backlash", q, Dim::LENGTH) {
                    if b < 0.0 {
                        self.err(
                            src,
                            &q.span,
                            it.clone(),
                            format!("backlash must not be negative, got {b} m"),
                        );
                    }
                    d.backlash = b;
                }
            }
            None => self.err(
                src,
                &g.name.span(),
                it.clone(),
                "`backlash` is missing (total normal backlash, e.g. \"75 um\"; 0 for none)",
            ),
        }
        for (key, v, pos) in [
            ("normal_module", d.normal_module, true),
            ("face_width", d.face_width, true),
        ] {
            if pos && matches!(v, Some(x) if x <= 0.0) {
                self.err(
                    src,
                    &g.name.span(),
                    it.clone(),
                    format!("`{key}` must be positive"),
                );
            }
        }
        if let Some(r) = d.restitution {
            if !(0.0..=1.0).contains(&r) {
                self.err(
                    src,
                    &g.restitution.as_ref().unwrap().span,
                    it.clone(),
                    format!("coefficient of restitution must lie in [0, 1], got {r}"),
                );
            }
        }
        if let Some(ms) = &g.mesh_stiffness {
            match ms.get_ref().as_str() {
                "iso6336" => d.time_varying = true,
                "constant" => d.time_varying = false,
                other => self.err(
                    src,
                    &ms.span(),
                    it.clone(),
                    format!("`mesh_stiffness` is `iso6336` or `constant`, not `{other}`"),
                ),
            }
        }
        let has_teeth = d.teeth.is_some() && d.normal_module.is_some();
        if d.radii.is_none() && !has_teeth && g.teeth.is_none() {
            self.err(
                src,
                &g.name.span(),
                it.clone(),
                "give tooth data (`teeth`, `normal_module`, …) or `radii` with `stiffness`",
            );
        }
        if d.radii.is_some() && d.stiffness.is_none() && !has_teeth {
            self.err(
                src,
                &g.name.span(),
                it.clone(),
                "a mesh given by `radii` needs `stiffness` (N/m along the line of action)",
            );
        }
        // A mesh from tooth data is an ISO 6336 mesh: its figures need the
        // whole basic geometry, and no physical value is defaulted.
        let tooth_data = g.teeth.is_some() || g.normal_module.is_some();
        if tooth_data && d.radii.is_none() {
            for (key, missing) in [
                ("teeth", g.teeth.is_none()),
                ("normal_module", g.normal_module.is_none()),
                ("pressure_angle", g.pressure_angle.is_none()),
                ("face_width", g.face_width.is_none()),
            ] {
                if missing {
                    self.err(
                        src,
                        &g.name.span(),
                        it.clone(),
                        format!("`{key}` is missing, which an ISO 6336 mesh from tooth data needs"),
                    );
                }
            }
        }
        if !has_teeth {
            d.time_varying = false;
        }
        d
    }

    fn marker_ref(
        &mut self,
        src: &Source,
        parts: &Names,
        specs: &[PartSpec],
        owner: &str,
        role: &str,
        r: &Name,
    ) -> Option<MarkerRef> {
        let s = r.get_ref().as_str();
        let (pname, mname) = match s.split_once('.') {
            Some((p, m)) => (p, Some(m)),
            None => (s, None),
        };
        let Some(&pi) = parts.index.get(pname) else {
            let hint = did_you_mean(pname, parts.order.iter().copied())
                .map(|c| format!("; did you mean `{c}`?"))
                .unwrap_or_default();
            self.err(
                src,
                &r.span(),
                owner.to_string(),
                format!("{role} refers to part `{pname}`, which does not exist{hint}"),
            );
            return None;
        };
        let Some(m) = mname else {
            return Some(MarkerRef {
                part: pi,
                marker: None,
            });
        };
        let markers = &specs[pi].markers;
        match markers.iter().position(|mk| mk.name.get_ref() == m) {
            Some(mi) => Some(MarkerRef {
                part: pi,
                marker: Some(mi),
            }),
            None => {
                let hint = did_you_mean(m, markers.iter().map(|mk| mk.name.get_ref().as_str()))
                    .map(|c| format!("; did you mean `{pname}.{c}`?"))
                    .unwrap_or_default();
                self.err(
                    src,
                    &r.span(),
                    owner.to_string(),
                    format!("{role} refers to marker `{m}` of part `{pname}`, which has no such marker{hint}"),
                );
                None
            }
        }
    }

    fn model(&mut self, f: &ModelFile, src: &Source) -> Model {
        // Names first, so that references can be resolved in any order.
        let parts_n = self.names(src, "part", f.parts.iter().map(|p| &p.name));
        let comps_n = self.names(src, "component", f.components.iter().map(|c| &c.name));
        let joints_n = self.names(src, "joint", f.joints.iter().map(|j| &j.name));
        let _couplers_n = self.names(src, "coupler", f.couplers.iter().map(|c| &c.name));
        let _motions_n = self.names(src, "motion", f.motions.iter().map(|c| &c.name));
        let gears_n = self.names(src, "gear pair", f.gear_pairs.iter().map(|g| &g.name));
        let forces_n = self.names(src, "force", f.forces.iter().map(|x| &x.name));
        let _sensors_n = self.names(src, "sensor", f.sensors.iter().map(|x| &x.name));
        let _cases_n = self.names(src, "load case", f.load_cases.iter().map(|x| &x.name));

        let gravity = self
            .vec3(src, "model", "gravity", &f.model.gravity, Dim::ACCELERATION)
            .unwrap_or([0.0; 3]);

        // Components (possibly from their own files).
        let mut components = Vec::new();
        for c in &f.components {
            let comp = if let Some(file) = &c.file {
                let path = relative(&src.path, file.get_ref());
                match read_toml::<ComponentFile>(&path) {
                    Ok((cf, csrc)) => {
                        let mut comp = self.component(&cf.component, &csrc, Some(&c.name));
                        // Keys given in the model override the file's.
                        if let Some(m) = &c.modes {
                            comp.modes =
                                self.modes(src, &item("component", &c.name), &c.name.span(), m);
                        }
                        if let Some(se) = &c.superelement {
                            comp.superelement = Some(relative(&src.path, se.get_ref()));
                        }
                        comp.declared = Location {
                            file: src.path.clone(),
                            line: src.line_col(c.name.span().start).0,
                        };
                        comp
                    }
                    Err(e) => {
                        let ds = e.diagnostics();
                        let first = ds.first().map(|d| d.to_string()).unwrap_or_default();
                        self.err(
                            src,
                            &file.span(),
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
                            modes: ModeSelection {
                                count: None,
                                fmax: None,
                            },
                            damping: 0.0,
                            interfaces: vec![],
                            clamp: vec![],
                            outputs: vec![],
                            superelement: None,
                            declared: Location {
                                file: src.path.clone(),
                                line: src.line_col(c.name.span().start).0,
                            },
                        }
                    }
                }
            } else {
                self.component(c, src, None)
            };
            components.push(comp);
        }

        // Parts.
        let mut parts = Vec::new();
        let mut grounds = Vec::new();
        let mut component_users: BTreeMap<usize, Vec<&Name>> = BTreeMap::new();
        for (pi, p) in f.parts.iter().enumerate() {
            let it = item("part", &p.name);
            let mut mass = 0.0;
            let mut inertia = [[0.0; 3]; 3];
            if p.ground {
                grounds.push(pi);
                if p.component.is_some() {
                    self.err(
                        src,
                        &p.name.span(),
                        it.clone(),
                        "the ground cannot be flexible",
                    );
                }
            } else {
                match &p.mass {
                    None => self.err(
                        src,
                        &p.name.span(),
                        it.clone(),
                        "`mass` is missing (a moving part needs a positive mass)",
                    ),
                    Some(q) => {
                        if let Some(m) = self.quantity(src, &it, "mass", q, Dim::MASS) {
                            if m <= 0.0 {
                                self.err(
                                    src,
                                    &q.span,
                                    it.clone(),
                                    format!("mass must be positive, got {m} kg"),
                                );
                            }
                            mass = m;
                        }
                    }
                }
                match &p.inertia {
                    None => self.err(
                        src,
                        &p.name.span(),
                        it.clone(),
                        "`inertia` is missing: [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Iyz, Izx]",
                    ),
                    Some(v) => {
                        let n = v.si.len();
                        if n != 3 && n != 6 {
                            self.err(
                                src,
                                &v.span,
                                it.clone(),
                                format!("`inertia` needs 3 or 6 components, got {n}"),
                            );
                        } else if let Some(c) = self.vector(src, &it, "inertia", v, Dim::INERTIA, n)
                        {
                            let (ixy, iyz, izx) = if n == 6 {
                                (c[3], c[4], c[5])
                            } else {
                                (0.0, 0.0, 0.0)
                            };
                            inertia = [[c[0], ixy, izx], [ixy, c[1], iyz], [izx, iyz, c[2]]];
                            if let Err(msg) = check_inertia(&inertia) {
                                self.err(src, &v.span, it.clone(), msg);
                            }
                        }
                    }
                }
            }
            let component = p.component.as_ref().and_then(|c| {
                let ci = self.resolve(src, &comps_n, &it, "`component`", c)?;
                component_users.entry(ci).or_default().push(c);
                Some(ci)
            });
            let mnames = self.names(src, "marker", p.markers.iter().map(|m| &m.name));
            drop(mnames);
            let markers = p
                .markers
                .iter()
                .map(|m| {
                    let mit = format!("marker `{}.{}`", p.name.get_ref(), m.name.get_ref());
                    if let Some(iface) = &m.interface {
                        match component {
                            Some(ci) => {
                                let comp = &components[ci];
                                let known = comp.interfaces.iter().map(|i| i.name.as_str()).chain(comp.outputs.iter().map(|o| o.name.as_str()));
                                if !known.clone().any(|n| n == iface.get_ref()) && !comp.interfaces.is_empty() {
                                    let hint = did_you_mean(iface.get_ref(), known).map(|c| format!("; did you mean `{c}`?")).unwrap_or_default();
                                    self.err(src, &iface.span(), mit.clone(), format!("`interface` refers to interface `{}` of component `{}`, which has no such interface or output set{hint}", iface.get_ref(), comp.name));
                                }
                            }
                            None => self.err(src, &iface.span(), mit.clone(), "`interface` is given, but the part is rigid (it has no `component`)"),
                        }
                    }
                    Marker {
                        name: m.name.get_ref().clone(),
                        at: self.vec3(src, &mit, "at", &m.at, Dim::LENGTH).unwrap_or([0.0; 3]),
                        rotation: self.rotation(src, &mit, &m.name.span(), &m.rotation),
                        interface: m.interface.as_ref().map(|i| i.get_ref().clone()),
                    }
                })
                .collect();
            parts.push(Part {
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
            });
        }
        for (ci, users) in &component_users {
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
        match grounds.len() {
            0 => self.errors.push(Diagnostic {
                file: src.path.clone(),
                line: 0,
                col: 0,
                item: "model".into(),
                message: "no ground part: mark one part with `ground = true`".into(),
            }),
            1 => {}
            _ => {
                for &g in &grounds[1..] {
                    self.err(
                        src,
                        &f.parts[g].name.span(),
                        item("part", &f.parts[g].name),
                        format!(
                            "a second ground part (the first is `{}`)",
                            f.parts[grounds[0]].name.get_ref()
                        ),
                    );
                }
            }
        }

        // Joints.
        let mut joints = Vec::new();
        for jt in &f.joints {
            let it = item("joint", &jt.name);
            let kind = *jt.kind.get_ref();
            let i = self.marker_ref(src, &parts_n, &f.parts, &it, "`i`", &jt.i);
            let j = self.marker_ref(src, &parts_n, &f.parts, &it, "`j`", &jt.j);
            if let (Some(a), Some(b)) = (i, j) {
                if a.part == b.part {
                    self.err(
                        src,
                        &jt.j.span(),
                        it.clone(),
                        format!("joins part `{}` to itself", f.parts[a.part].name.get_ref()),
                    );
                }
            }
            let axis = match &jt.axis {
                Some(v) => self.axis(src, &it, "axis", v),
                None => {
                    if kind.needs_axis() {
                        self.err(
                            src,
                            &jt.name.span(),
                            it.clone(),
                            format!("a {} joint needs an `axis`", kind.as_str()),
                        );
                    }
                    None
                }
            };
            let axis_j = match &jt.axis_j {
                Some(v) => self.axis(src, &it, "axis_j", v),
                None => {
                    if kind == JointKind::Universal {
                        self.err(
                            src,
                            &jt.name.span(),
                            it.clone(),
                            "a universal joint needs `axis_j`, the cross axis on `j`",
                        );
                    }
                    None
                }
            };
            if let (JointKind::Universal, Some(a), Some(b)) = (kind, axis, axis_j) {
                let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
                if d.abs() > 1e-6 {
                    self.err(
                        src,
                        &jt.axis_j.as_ref().unwrap().span,
                        it.clone(),
                        format!("the cross axes of a universal joint must be perpendicular (cos angle = {d:.3})"),
                    );
                }
            }
            let at = match self.vec3(src, &it, "at", &jt.at, Dim::LENGTH) {
                Some(a) => a,
                None => i.map(|m| marker_world(&parts, m)).unwrap_or([0.0; 3]),
            };
            joints.push(Joint {
                name: jt.name.get_ref().clone(),
                kind,
                i: i.unwrap_or(MarkerRef {
                    part: 0,
                    marker: None,
                }),
                j: j.unwrap_or(MarkerRef {
                    part: 0,
                    marker: None,
                }),
                at,
                axis,
                axis_j,
            });
        }

        // Couplers and motions.
        let single_joint = |v: &mut Validator,
                            owner: &str,
                            role: &str,
                            r: &Name|
         -> Option<usize> {
            let ji = v.resolve(src, &joints_n, owner, role, r)?;
            let k = *f.joints[ji].kind.get_ref();
            if !k.single_coordinate() {
                v.err(src, &r.span(), owner.to_string(), format!("{role} `{}` is a {} joint; only revolute, translational and cylindrical joints have one coordinate to tie", r.get_ref(), k.as_str()));
                return None;
            }
            Some(ji)
        };
        let mut couplers = Vec::new();
        for c in &f.couplers {
            let it = item("coupler", &c.name);
            if c.joints.len() != 2 {
                self.err(
                    src,
                    &c.name.span(),
                    it.clone(),
                    format!("a coupler ties two joints, {} given", c.joints.len()),
                );
                continue;
            }
            let a = single_joint(self, &it, "joint", &c.joints[0]);
            let b = single_joint(self, &it, "joint", &c.joints[1]);
            let r = self.quantity(src, &it, "ratio", &c.ratio, Dim::NONE);
            if let Some(r) = r {
                if r == 0.0 {
                    self.err(src, &c.ratio.span, it.clone(), "ratio must not be zero");
                }
            }
            if let (Some(a), Some(b), Some(r)) = (a, b, r) {
                if a == b {
                    self.err(
                        src,
                        &c.joints[1].span(),
                        it.clone(),
                        "ties a joint to itself",
                    );
                }
                couplers.push(Coupler {
                    name: c.name.get_ref().clone(),
                    joints: [a, b],
                    ratio: r,
                });
            }
        }
        let mut motions = Vec::new();
        for m in &f.motions {
            let it = item("motion", &m.name);
            let ji = single_joint(self, &it, "joint", &m.joint);
            let dim = ji
                .map(|j| {
                    if *f.joints[j].kind.get_ref() == JointKind::Translational {
                        Dim::LENGTH
                    } else {
                        Dim::ANGLE
                    }
                })
                .unwrap_or(Dim::ANGLE);
            let law = self.law(src, &it, &m.law, dim);
            if let (Some(joint), Some(law)) = (ji, law) {
                motions.push(Motion {
                    name: m.name.get_ref().clone(),
                    joint,
                    law,
                });
            }
        }

        // Gear pairs.
        let mut gear_pairs = Vec::new();
        for g in &f.gear_pairs {
            let it = item("gear pair", &g.name);
            let pinion = match &g.pinion {
                Some(p) => self.resolve(src, &parts_n, &it, "`pinion`", p),
                None => {
                    self.err(
                        src,
                        &g.name.span(),
                        it.clone(),
                        "`pinion` (a part) is missing",
                    );
                    None
                }
            };
            let wheel = match &g.wheel {
                Some(p) => self.resolve(src, &parts_n, &it, "`wheel`", p),
                None => {
                    self.err(
                        src,
                        &g.name.span(),
                        it.clone(),
                        "`wheel` (a part) is missing",
                    );
                    None
                }
            };
            if pinion.is_some() && pinion == wheel {
                self.err(
                    src,
                    &g.wheel.as_ref().unwrap().span(),
                    it.clone(),
                    "pinion and wheel are the same part",
                );
            }
            let (data, source) = if let Some(file) = &g.file {
                let path = relative(&src.path, file.get_ref());
                match read_toml::<GearFile>(&path) {
                    Ok((gf, gsrc)) => (self.gear_data(&gf.gear_pair, &gsrc), path),
                    Err(e) => {
                        let first = e
                            .diagnostics()
                            .first()
                            .map(|d| d.to_string())
                            .unwrap_or_default();
                        self.err(
                            src,
                            &file.span(),
                            it.clone(),
                            format!("cannot load gear file: {first}"),
                        );
                        (GearData::default(), path)
                    }
                }
            } else {
                (self.gear_data(g, src), src.path.clone())
            };
            gear_pairs.push(GearPair {
                name: g.name.get_ref().clone(),
                source,
                pinion,
                wheel,
                data,
            });
        }

        // Forces.
        let mut forces = Vec::new();
        for fs in &f.forces {
            if let Some(kind) =
                self.force(src, fs, &parts_n, &f.parts, &joints_n, &f.joints, &gears_n)
            {
                forces.push(Force {
                    name: fs.name.get_ref().clone(),
                    kind,
                });
            }
        }

        // Sensors.
        let mut sensors = Vec::new();
        for s in &f.sensors {
            let it = item("sensor", &s.name);
            let q = SensorQuantity::ALL
                .iter()
                .find(|(n, _)| n == s.quantity.get_ref())
                .map(|x| x.1);
            if q.is_none() {
                let names = SensorQuantity::ALL.map(|x| x.0);
                let hint = did_you_mean(s.quantity.get_ref(), names)
                    .map(|c| format!("; did you mean `{c}`?"))
                    .unwrap_or_default();
                self.err(
                    src,
                    &s.quantity.span(),
                    it.clone(),
                    format!("unknown quantity `{}`{hint}", s.quantity.get_ref()),
                );
            }
            let given = [s.at.is_some(), s.joint.is_some(), s.force.is_some()]
                .iter()
                .filter(|&&b| b)
                .count();
            if given != 1 {
                self.err(
                    src,
                    &s.name.span(),
                    it.clone(),
                    "give exactly one of `at` (part or marker), `joint` or `force`",
                );
                continue;
            }
            let target = if let Some(a) = &s.at {
                self.marker_ref(src, &parts_n, &f.parts, &it, "`at`", a)
                    .map(SensorTarget::Marker)
            } else if let Some(j) = &s.joint {
                self.resolve(src, &joints_n, &it, "`joint`", j)
                    .map(SensorTarget::Joint)
            } else {
                let r = s.force.as_ref().unwrap();
                if let Some(&g) = gears_n.index.get(r.get_ref().as_str()) {
                    Some(SensorTarget::GearPair(g))
                } else {
                    self.resolve(src, &forces_n, &it, "`force`", r)
                        .map(SensorTarget::Force)
                }
            };
            let direction = s
                .direction
                .as_ref()
                .and_then(|d| self.axis(src, &it, "direction", d));
            if let (Some(quantity), Some(target)) = (q, target) {
                sensors.push(Sensor {
                    name: s.name.get_ref().clone(),
                    quantity,
                    target,
                    direction,
                });
            }
        }

        // Load cases.
        let mut load_cases = Vec::new();
        for lc in &f.load_cases {
            let it = item("load case", &lc.name);
            let duration = self.quantity(src, &it, "duration", &lc.duration, Dim::TIME);
            if let Some(d) = duration {
                if d <= 0.0 {
                    self.err(
                        src,
                        &lc.duration.span,
                        it.clone(),
                        format!("duration must be positive, got {d} s"),
                    );
                }
            }
            let initial = match lc
                .initial
                .as_ref()
                .map(|s| (s.get_ref().as_str(), s.span()))
            {
                None | Some(("assembled", _)) => InitialState::Assembled,
                Some(("static", _)) => InitialState::Static,
                Some(("given", _)) => InitialState::Given,
                Some((other, span)) => {
                    self.err(
                        src,
                        &span,
                        it.clone(),
                        format!("`initial` is `assembled`, `static` or `given`, not `{other}`"),
                    );
                    InitialState::Assembled
                }
            };
            let active = match &lc.forces {
                None => (0..f.forces.len()).collect(),
                Some(list) => list
                    .iter()
                    .filter_map(|r| self.resolve(src, &forces_n, &it, "`forces`", r))
                    .collect(),
            };
            let mut speeds = Vec::new();
            for sp in &lc.speeds {
                if let Some(ji) = single_joint(self, &it, "speed.joint", &sp.joint) {
                    let dim = if *f.joints[ji].kind.get_ref() == JointKind::Translational {
                        Dim::VELOCITY
                    } else {
                        Dim::ANGULAR_VELOCITY
                    };
                    if let Some(v) = self.quantity(src, &it, "speed.value", &sp.value, dim) {
                        speeds.push((ji, v));
                    }
                }
            }
            let output_rate =
                self.opt_quantity(src, &it, "output_rate", &lc.output_rate, Dim::FREQUENCY);
            let mut integ = IntegratorSettings::default();
            if let Some(is) = &lc.integrator {
                if let Some(r) =
                    self.opt_quantity(src, &it, "integrator.rho_inf", &is.rho_inf, Dim::NONE)
                {
                    if !(0.0..=1.0).contains(&r) {
                        self.err(
                            src,
                            &is.rho_inf.as_ref().unwrap().span,
                            it.clone(),
                            format!("rho_inf must lie in [0, 1], got {r}"),
                        );
                    }
                    integ.rho_inf = r;
                }
                integ.step = self.opt_quantity(src, &it, "integrator.step", &is.step, Dim::TIME);
                integ.max_step =
                    self.opt_quantity(src, &it, "integrator.max_step", &is.max_step, Dim::TIME);
                if let Some(t) =
                    self.opt_quantity(src, &it, "integrator.tolerance", &is.tolerance, Dim::NONE)
                {
                    integ.tolerance = t;
                }
                if let Some(t) =
                    self.opt_quantity(src, &it, "integrator.newton_tol", &is.newton_tol, Dim::NONE)
                {
                    if !(t > 0.0 && t < 1.0) {
                        self.err(
                            src,
                            &is.newton_tol.as_ref().unwrap().span,
                            it.clone(),
                            format!("newton_tol must lie in (0, 1), got {t}"),
                        );
                    }
                    integ.newton_tol = Some(t);
                }
                if let Some(m) = &is.mode {
                    integ.mode = match m.get_ref().as_str() {
                        "fixed" => StepMode::Fixed,
                        "adaptive" => StepMode::Adaptive,
                        other => {
                            self.err(
                                src,
                                &m.span(),
                                it.clone(),
                                format!(
                                    "`integrator.mode` is `fixed` or `adaptive`, not `{other}`"
                                ),
                            );
                            StepMode::Adaptive
                        }
                    };
                }
                if integ.mode == StepMode::Fixed && integ.step.is_none() {
                    self.err(
                        src,
                        &lc.name.span(),
                        it.clone(),
                        "a fixed-step run needs `integrator.step`",
                    );
                }
            }
            load_cases.push(LoadCase {
                name: lc.name.get_ref().clone(),
                duration: duration.unwrap_or(0.0),
                initial,
                forces: active,
                speeds,
                output_rate,
                integrator: integ,
            });
        }

        Model {
            name: f.model.name.get_ref().clone(),
            description: f.model.description.clone(),
            source: src.path.clone(),
            gravity,
            ground: grounds.first().copied().unwrap_or(0),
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

    #[allow(clippy::too_many_arguments)]
    fn force(
        &mut self,
        src: &Source,
        fs: &ForceSpec,
        parts_n: &Names,
        parts: &[PartSpec],
        joints_n: &Names,
        joints: &[JointSpec],
        gears_n: &Names,
    ) -> Option<ForceKind> {
        let it = item("force", &fs.name);
        let kind = fs.kind.get_ref().as_str();
        let kspan = fs.kind.span();
        let need_marker = |v: &mut Validator, role: &str, r: &Option<Name>| -> Option<MarkerRef> {
            match r {
                Some(r) => v.marker_ref(src, parts_n, parts, &it, role, r),
                None => {
                    v.err(
                        src,
                        &kspan,
                        it.clone(),
                        format!("a `{kind}` force needs `{}`", role.trim_matches('`')),
                    );
                    None
                }
            }
        };
        let joint_of = |v: &mut Validator| -> Option<usize> {
            match &fs.joint {
                Some(j) => {
                    let ji = v.resolve(src, joints_n, &it, "`joint`", j)?;
                    let k = *joints[ji].kind.get_ref();
                    if !k.single_coordinate() {
                        v.err(
                            src,
                            &j.span(),
                            it.clone(),
                            format!(
                                "`joint` `{}` is a {} joint; this force acts on one joint coordinate",
                                j.get_ref(),
                                k.as_str()
                            ),
                        );
                        return None;
                    }
                    Some(ji)
                }
                None => {
                    v.err(
                        src,
                        &kspan,
                        it.clone(),
                        format!("a `{kind}` force needs `joint`"),
                    );
                    None
                }
            }
        };
        let nonneg = |v: &mut Validator, key: &str, q: &Option<Quantity>, d: Dim| -> Option<f64> {
            let x = q.as_ref().and_then(|q| v.quantity(src, &it, key, q, d))?;
            if x < 0.0 {
                v.err(
                    src,
                    &q.as_ref().unwrap().span,
                    it.clone(),
                    format!("`{key}` must not be negative, got {x}"),
                );
            }
            Some(x)
        };
        match kind {
            "torque" | "force" => {
                let i = need_marker(self, "`i`", &fs.i);
                let j =
                    fs.j.as_ref()
                        .and_then(|r| self.marker_ref(src, parts_n, parts, &it, "`j`", r));
                let axis = match &fs.axis {
                    Some(a) => self.axis(src, &it, "axis", a),
                    None => {
                        self.err(
                            src,
                            &kspan,
                            it.clone(),
                            format!("a `{kind}` needs an `axis`"),
                        );
                        None
                    }
                };
                let dim = if kind == "torque" {
                    Dim::TORQUE
                } else {
                    Dim::FORCE
                };
                let law = match &fs.law {
                    Some(l) => self.law(src, &it, l, dim),
                    None => {
                        self.err(src, &kspan, it.clone(), format!("a `{kind}` needs a `law`"));
                        None
                    }
                };
                let (i, axis, law) = (i?, axis?, law?);
                Some(if kind == "torque" {
                    ForceKind::Torque { i, j, axis, law }
                } else {
                    ForceKind::Force { i, j, axis, law }
                })
            }
            "rotational_spring_damper"
                if fs.joint.is_none() && (fs.i.is_some() || fs.j.is_some()) =>
            {
                let i = need_marker(self, "`i`", &fs.i);
                let j = need_marker(self, "`j`", &fs.j);
                let axis = match &fs.axis {
                    Some(a) => self.axis(src, &it, "axis", a),
                    None => {
                        self.err(
                            src,
                            &kspan,
                            it.clone(),
                            "a `rotational_spring_damper` between parts `i` and `j` needs an `axis` (or give `joint`)",
                        );
                        None
                    }
                };
                let k = nonneg(self, "stiffness", &fs.stiffness, Dim::TORSIONAL_STIFFNESS)
                    .unwrap_or(0.0);
                let c = nonneg(self, "damping", &fs.damping, Dim::TORSIONAL_DAMPING).unwrap_or(0.0);
                let preload = self
                    .opt_quantity(src, &it, "preload", &fs.preload, Dim::TORQUE)
                    .unwrap_or(0.0);
                Some(ForceKind::TorsionalSpringDamper {
                    i: i?,
                    j: j?,
                    axis: axis?,
                    stiffness: k,
                    damping: c,
                    preload,
                })
            }
            "rotational_spring_damper" => {
                let joint = joint_of(self);
                let k = nonneg(self, "stiffness", &fs.stiffness, Dim::TORSIONAL_STIFFNESS)
                    .unwrap_or(0.0);
                let c = nonneg(self, "damping", &fs.damping, Dim::TORSIONAL_DAMPING).unwrap_or(0.0);
                let preload = self
                    .opt_quantity(src, &it, "preload", &fs.preload, Dim::TORQUE)
                    .unwrap_or(0.0);
                Some(ForceKind::RotationalSpringDamper {
                    joint: joint?,
                    stiffness: k,
                    damping: c,
                    preload,
                })
            }
            "spring_damper" => {
                let i = need_marker(self, "`i`", &fs.i);
                let j = need_marker(self, "`j`", &fs.j);
                let k = nonneg(self, "stiffness", &fs.stiffness, Dim::STIFFNESS).unwrap_or(0.0);
                let c = nonneg(self, "damping", &fs.damping, Dim::DAMPING).unwrap_or(0.0);
                let length = self.opt_quantity(src, &it, "length", &fs.length, Dim::LENGTH);
                Some(ForceKind::SpringDamper {
                    i: i?,
                    j: j?,
                    stiffness: k,
                    damping: c,
                    length,
                })
            }
            "bushing" => {
                let i = need_marker(self, "`i`", &fs.i);
                let j = need_marker(self, "`j`", &fs.j);
                let six = |v: &mut Validator, key: &str, x: &Option<Vector>| -> Option<[f64; 6]> {
                    let x = x.as_ref()?;
                    // Six components of mixed dimension: bare numbers in SI.
                    if x.dim.is_some() {
                        v.err(src, &x.span, it.clone(), format!("`{key}` mixes translational and rotational terms: write six bare SI numbers (N/m ×3, N m/rad ×3)"));
                        return None;
                    }
                    if x.si.len() != 6 {
                        v.err(
                            src,
                            &x.span,
                            it.clone(),
                            format!("`{key}` needs 6 components, got {}", x.si.len()),
                        );
                        return None;
                    }
                    if x.si.iter().any(|&c| c < 0.0) {
                        v.err(
                            src,
                            &x.span,
                            it.clone(),
                            format!("`{key}` components must not be negative"),
                        );
                    }
                    Some([x.si[0], x.si[1], x.si[2], x.si[3], x.si[4], x.si[5]])
                };
                let k = six(self, "stiffness6", &fs.stiffness6);
                let c = six(self, "damping6", &fs.damping6).unwrap_or([0.0; 6]);
                if fs.stiffness6.is_none() {
                    self.err(src, &kspan, it.clone(), "a `bushing` needs `stiffness6`");
                }
                Some(ForceKind::Bushing {
                    i: i?,
                    j: j?,
                    stiffness: k?,
                    damping: c,
                })
            }
            "friction" => {
                let joint = joint_of(self);
                let torque = nonneg(self, "torque", &fs.torque, Dim::TORQUE);
                let coefficient = nonneg(self, "coefficient", &fs.coefficient, Dim::NONE);
                let normal_from = fs
                    .normal_from
                    .as_ref()
                    .and_then(|g| self.resolve(src, gears_n, &it, "`normal_from`", g));
                if torque.is_none() && coefficient.is_none() {
                    self.err(
                        src,
                        &kspan,
                        it.clone(),
                        "a `friction` needs `torque` (kinetic level) or `coefficient` with `normal_from`",
                    );
                }
                if coefficient.is_some() && fs.normal_from.is_none() {
                    self.err(
                        src,
                        &kspan,
                        it.clone(),
                        "`coefficient` needs `normal_from`, the gear pair whose load it scales",
                    );
                }
                let static_ratio = self
                    .opt_quantity(src, &it, "static_ratio", &fs.static_ratio, Dim::NONE)
                    .unwrap_or(1.0);
                if static_ratio < 1.0 {
                    self.err(
                        src,
                        &fs.static_ratio.as_ref().unwrap().span,
                        it.clone(),
                        format!("static friction cannot be below kinetic: static_ratio = {static_ratio} < 1"),
                    );
                }
                let smoothing = self
                    .opt_quantity(src, &it, "smoothing", &fs.smoothing, Dim::ANGULAR_VELOCITY)
                    .unwrap_or(1.0 / 500.0);
                if smoothing <= 0.0 {
                    self.err(
                        src,
                        &fs.smoothing.as_ref().unwrap().span,
                        it.clone(),
                        "`smoothing` must be positive",
                    );
                }
                Some(ForceKind::Friction {
                    joint: joint?,
                    torque,
                    coefficient,
                    normal_from,
                    static_ratio,
                    smoothing,
                })
            }
            "road_load" => {
                let (joint, i, axis) = if fs.joint.is_some() {
                    (joint_of(self), None, None)
                } else {
                    let i = need_marker(self, "`i` (or `joint`)", &fs.i);
                    let axis = match &fs.axis {
                        Some(a) => self.axis(src, &it, "axis", a),
                        None => {
                            self.err(
                                src,
                                &kspan,
                                it.clone(),
                                "a `road_load` on a part needs an `axis`",
                            );
                            None
                        }
                    };
                    if i.is_none() || axis.is_none() {
                        return None;
                    }
                    (None, i, axis)
                };
                let need =
                    |v: &mut Validator, key: &str, q: &Option<Quantity>, d: Dim| -> Option<f64> {
                        if q.is_none() {
                            v.err(
                                src,
                                &kspan,
                                it.clone(),
                                format!("a `road_load` needs `{key}`"),
                            );
                        }
                        nonneg(v, key, q, d)
                    };
                let coefficient = need(self, "coefficient", &fs.coefficient, Dim::NONE);
                let mass = need(self, "mass", &fs.mass, Dim::MASS);
                let radius = need(self, "radius", &fs.radius, Dim::LENGTH);
                if fs.joint.is_some() && joint.is_none() {
                    return None;
                }
                Some(ForceKind::RoadLoad {
                    joint,
                    i,
                    axis,
                    coefficient: coefficient?,
                    mass: mass?,
                    radius: radius?,
                })
            }
            other => {
                let kinds = [
                    "torque",
                    "force",
                    "rotational_spring_damper",
                    "spring_damper",
                    "bushing",
                    "friction",
                    "road_load",
                ];
                let hint = did_you_mean(other, kinds)
                    .map(|c| format!("; did you mean `{c}`?"))
                    .unwrap_or_default();
                self.err(
                    src,
                    &kspan,
                    it.clone(),
                    format!(
                        "unknown force kind `{other}` (one of {}){hint}",
                        kinds.join(", ")
                    ),
                );
                None
            }
        }
    }
}

/// Inertia tensor check: symmetric positive semi-definite principal
/// moments obeying the triangle inequality I₁ ≤ I₂ + I₃ (a rigid body's
/// mass distribution forces it).
pub fn check_inertia(i: &Mat3) -> Result<(), String> {
    let p = sym3_eigenvalues(i);
    if p.iter().any(|&x| x <= 0.0) {
        return Err(format!(
            "inertia has a principal moment that is not positive ({:.4e}, {:.4e}, {:.4e} kg m^2)",
            p[0], p[1], p[2]
        ));
    }
    // Sorted ascending: the largest must not exceed the sum of the others.
    let tol = 1e-9 * p[2];
    if p[2] > p[0] + p[1] + tol {
        return Err(format!(
            "inertia violates the triangle inequality: principal moment {:.4e} exceeds the sum of the other two ({:.4e} + {:.4e} kg m^2), which no mass distribution can have",
            p[2], p[0], p[1]
        ));
    }
    Ok(())
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending (trigonometric closed
/// form; Smith 1961).
pub fn sym3_eigenvalues(a: &Mat3) -> [f64; 3] {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    if p1 == 0.0 {
        let mut d = [a[0][0], a[1][1], a[2][2]];
        d.sort_by(|x, y| x.total_cmp(y));
        return d;
    }
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let mut b = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            b[r][c] = (a[r][c] - if r == c { q } else { 0.0 }) / p;
        }
    }
    let detb = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    let r = (detb / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e1 = q + 2.0 * p * phi.cos();
    let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e2 = 3.0 * q - e1 - e3;
    let mut d = [e1, e2, e3];
    d.sort_by(|x, y| x.total_cmp(y));
    d
}

fn axis_angle(k: [f64; 3], angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let v = 1.0 - c;
    [
        [
            c + k[0] * k[0] * v,
            k[0] * k[1] * v - k[2] * s,
            k[0] * k[2] * v + k[1] * s,
        ],
        [
            k[1] * k[0] * v + k[2] * s,
            c + k[1] * k[1] * v,
            k[1] * k[2] * v - k[0] * s,
        ],
        [
            k[2] * k[0] * v - k[1] * s,
            k[2] * k[1] * v + k[0] * s,
            c + k[2] * k[2] * v,
        ],
    ]
}

pub(crate) fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] = (0..3).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    m
}

/// World position of a marker (or part frame origin) at the reference
/// configuration.
pub fn marker_world(parts: &[Part], m: MarkerRef) -> [f64; 3] {
    let p = &parts[m.part];
    let local = m.marker.map(|i| p.markers[i].at).unwrap_or([0.0; 3]);
    let mut w = p.position;
    for (r, wr) in w.iter_mut().enumerate() {
        *wr += (0..3).map(|k| p.rotation[r][k] * local[k]).sum::<f64>();
    }
    w
}
