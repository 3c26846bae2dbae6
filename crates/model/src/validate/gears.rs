//! Gear pairs (`[[gear_pair]]` in the model or `[gear_pair]` in a gear
//! file): the two parts, and the mesh from tooth data (ISO 6336) or from
//! radii and a stiffness.

use super::{item, read_toml, relative, Scope, Validator};
use crate::diag::Source;
use crate::model::{GearData, GearPair};
use crate::quantity::Vector;
use crate::spec::{GearFile, GearPairSpec, Name};
use crate::units::Dim;
use std::path::PathBuf;

impl Validator {
    /// The model's gear pairs, in file order.
    pub(super) fn gear_pairs(&mut self, s: &Scope) -> Vec<GearPair> {
        s.file
            .gear_pairs
            .iter()
            .map(|g| self.gear_pair(s, g))
            .collect()
    }

    fn gear_pair(&mut self, s: &Scope, g: &GearPairSpec) -> GearPair {
        let it = item("gear pair", &g.name);
        let pinion = self.gear_part(s, &it, g, &g.pinion, "`pinion`");
        let wheel = self.gear_part(s, &it, g, &g.wheel, "`wheel`");
        if pinion.is_some() && pinion == wheel {
            self.err(
                s.src,
                &g.wheel.as_ref().unwrap().span(),
                it.clone(),
                "pinion and wheel are the same part",
            );
        }
        let (data, source) = match &g.file {
            Some(file) => self.gear_file(s.src, &it, file.get_ref(), &file.span()),
            None => (self.gear_data(g, s.src), s.src.path.clone()),
        };
        GearPair {
            name: g.name.get_ref().clone(),
            source,
            pinion,
            wheel,
            data,
        }
    }

    /// The part of the pinion or of the wheel (`role`), which must be given.
    fn gear_part(
        &mut self,
        s: &Scope,
        it: &str,
        g: &GearPairSpec,
        part: &Option<Name>,
        role: &str,
    ) -> Option<usize> {
        match part {
            Some(p) => self.resolve(s.src, &s.names.parts, it, role, p),
            None => {
                self.err(
                    s.src,
                    &g.name.span(),
                    it.to_string(),
                    format!("{role} (a part) is missing"),
                );
                None
            }
        }
    }

    /// The mesh data of a gear file named by the model; a file that cannot
    /// be loaded is one diagnostic (its first problem) at the `file` key.
    fn gear_file(
        &mut self,
        src: &Source,
        it: &str,
        file: &str,
        span: &std::ops::Range<usize>,
    ) -> (GearData, PathBuf) {
        let path = relative(&src.path, file);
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
                    span,
                    it.to_string(),
                    format!("cannot load gear file: {first}"),
                );
                (GearData::default(), path)
            }
        }
    }

    /// The mesh data of one gear pair whose text is `src`.
    pub(super) fn gear_data(&mut self, g: &GearPairSpec, src: &Source) -> GearData {
        let it = item("gear pair", &g.name);
        let mut d = GearData {
            time_varying: true,
            ..Default::default()
        };
        self.gear_values(src, &it, g, &mut d);
        self.gear_backlash(src, &it, g, &mut d);
        self.gear_ranges(src, &it, g, &mut d);
        self.gear_mesh_model(src, &it, g, &mut d);
        d
    }

    /// Every key's value, read without defaults.
    fn gear_values(&mut self, src: &Source, it: &str, g: &GearPairSpec, d: &mut GearData) {
        if let Some(t) = &g.teeth {
            let z = t.get_ref();
            if z.len() != 2 || z.iter().any(|&n| n < 5) {
                self.err(
                    src,
                    &t.span(),
                    it.to_string(),
                    format!("`teeth` must be two tooth counts of at least 5, got {z:?}"),
                );
            } else {
                d.teeth = Some([z[0] as u32, z[1] as u32]);
            }
        }
        let length = Dim::LENGTH;
        d.normal_module = self.opt_quantity(src, it, "normal_module", &g.normal_module, length);
        d.pressure_angle =
            self.opt_quantity(src, it, "pressure_angle", &g.pressure_angle, Dim::ANGLE);
        d.helix_angle = self.opt_quantity(src, it, "helix_angle", &g.helix_angle, Dim::ANGLE);
        d.profile_shift = self.pair(src, it, "profile_shift", &g.profile_shift, Dim::NONE);
        d.face_width = self.opt_quantity(src, it, "face_width", &g.face_width, length);
        d.centre_distance =
            self.opt_quantity(src, it, "centre_distance", &g.centre_distance, length);
        d.tip_diameter = self.pair(src, it, "tip_diameter", &g.tip_diameter, length);
        d.dedendum = self.opt_quantity(src, it, "dedendum", &g.dedendum, Dim::NONE);
        d.web_ratio = self.opt_quantity(src, it, "web_ratio", &g.web_ratio, Dim::NONE);
        d.rim_ratio = self.opt_quantity(src, it, "rim_ratio", &g.rim_ratio, Dim::NONE);
        d.radii = self.pair(src, it, "radii", &g.radii, length);
        d.stiffness = self.opt_quantity(src, it, "stiffness", &g.stiffness, Dim::STIFFNESS);
        d.mesh_damping = self.opt_quantity(src, it, "mesh_damping", &g.mesh_damping, Dim::NONE);
        d.restitution = self.opt_quantity(src, it, "restitution", &g.restitution, Dim::NONE);
    }

    /// A value per gear (pinion, wheel).
    fn pair(
        &mut self,
        src: &Source,
        it: &str,
        key: &str,
        v: &Option<Vector>,
        dim: Dim,
    ) -> Option<[f64; 2]> {
        v.as_ref()
            .and_then(|v| self.vector(src, it, key, v, dim, 2))
            .map(|v| [v[0], v[1]])
    }

    /// `backlash`: required (0 for none), not negative.
    fn gear_backlash(&mut self, src: &Source, it: &str, g: &GearPairSpec, d: &mut GearData) {
        match &g.backlash {
            Some(q) => {
                if let Some(b) = self.quantity(src, it, "backlash", q, Dim::LENGTH) {
                    if b < 0.0 {
                        self.err(
                            src,
                            &q.span,
                            it.to_string(),
                            format!("backlash must not be negative, got {b} m"),
                        );
                    }
                    d.backlash = b;
                }
            }
            None => self.err(
                src,
                &g.name.span(),
                it.to_string(),
                "`backlash` is missing (total normal backlash, e.g. \"75 um\"; 0 for none)",
            ),
        }
    }

    /// Positive module and face width, a restitution in [0, 1], and the
    /// mesh stiffness model (`iso6336`, time-varying, or `constant`).
    fn gear_ranges(&mut self, src: &Source, it: &str, g: &GearPairSpec, d: &mut GearData) {
        for (key, v) in [
            ("normal_module", d.normal_module),
            ("face_width", d.face_width),
        ] {
            if matches!(v, Some(x) if x <= 0.0) {
                self.err(
                    src,
                    &g.name.span(),
                    it.to_string(),
                    format!("`{key}` must be positive"),
                );
            }
        }
        if let (Some(r), Some(v)) = (d.radii, &g.radii) {
            if r.iter().any(|&x| x <= 0.0) {
                self.err(
                    src,
                    &v.span,
                    it.to_string(),
                    format!(
                        "`radii` must both be positive (pinion, wheel), got {} m and {} m; the mesh ratio and the line of action need them",
                        r[0], r[1]
                    ),
                );
            }
        }
        if let (Some(k), Some(q)) = (d.stiffness, &g.stiffness) {
            if k < 0.0 {
                self.err(
                    src,
                    &q.span,
                    it.to_string(),
                    format!("`stiffness` must not be negative, got {k} N/m"),
                );
            }
        }
        if let Some(r) = d.restitution {
            if !(0.0..=1.0).contains(&r) {
                self.err(
                    src,
                    &g.restitution.as_ref().unwrap().span,
                    it.to_string(),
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
                    it.to_string(),
                    format!("`mesh_stiffness` is `iso6336` or `constant`, not `{other}`"),
                ),
            }
        }
    }

    /// Which mesh the data describe: by radii (with a stiffness) or from
    /// tooth data, and then with the whole basic geometry; only a mesh from
    /// tooth data can vary in time.
    fn gear_mesh_model(&mut self, src: &Source, it: &str, g: &GearPairSpec, d: &mut GearData) {
        let has_teeth = d.teeth.is_some() && d.normal_module.is_some();
        if d.radii.is_none() && !has_teeth && g.teeth.is_none() {
            self.err(
                src,
                &g.name.span(),
                it.to_string(),
                "give tooth data (`teeth`, `normal_module`, …) or `radii` with `stiffness`",
            );
        }
        if d.radii.is_some() && d.stiffness.is_none() && !has_teeth {
            self.err(
                src,
                &g.name.span(),
                it.to_string(),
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
                        it.to_string(),
                        format!("`{key}` is missing, which an ISO 6336 mesh from tooth data needs"),
                    );
                }
            }
        }
        if !has_teeth {
            d.time_varying = false;
        }
    }
}
