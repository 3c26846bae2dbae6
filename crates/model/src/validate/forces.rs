//! Force elements (`[[force]]`): applied loads, spring dampers, bushings,
//! friction and road load. Each kind reads its own keys; the keys of the
//! other kinds are ignored.

use super::{item, Scope, Validator};
use crate::diag::did_you_mean;
use crate::model::{Force, ForceKind, MarkerRef};
use crate::quantity::{Quantity, Vector};
use crate::spec::{ForceSpec, Name};
use crate::units::Dim;
use std::ops::Range;

/// The force element being read: its spec, item, and `kind` key (where a
/// missing key is reported).
struct ForceItem<'a> {
    fs: &'a ForceSpec,
    it: String,
    kind: &'a str,
    kspan: Range<usize>,
}

/// N m/rad³, the unit of a cubic torsional stiffness.
const CUBIC_TORSIONAL_STIFFNESS: Dim = Dim::new(1, 2, -2, -3);

/// The terms of a rotational spring damper (SI).
struct Torsion {
    k: f64,
    c: f64,
    preload: f64,
    lash: f64,
    cubic: f64,
}

const FORCE_KINDS: [&str; 7] = [
    "torque",
    "force",
    "rotational_spring_damper",
    "spring_damper",
    "bushing",
    "friction",
    "road_load",
];

impl Validator {
    /// The force elements that are complete, in file order.
    pub(super) fn forces(&mut self, s: &Scope) -> Vec<Force> {
        let mut forces = Vec::new();
        for fs in &s.file.forces {
            if let Some(kind) = self.force(s, fs) {
                forces.push(Force {
                    name: fs.name.get_ref().clone(),
                    kind,
                });
            }
        }
        forces
    }

    fn force(&mut self, s: &Scope, fs: &ForceSpec) -> Option<ForceKind> {
        let f = ForceItem {
            fs,
            it: item("force", &fs.name),
            kind: fs.kind.get_ref().as_str(),
            kspan: fs.kind.span(),
        };
        match f.kind {
            "torque" | "force" => self.applied_load(s, &f),
            // Between two parts about an axis, or on a joint's coordinate.
            "rotational_spring_damper"
                if fs.joint.is_none() && (fs.i.is_some() || fs.j.is_some()) =>
            {
                self.torsional_spring_damper(s, &f)
            }
            "rotational_spring_damper" => self.rotational_spring_damper(s, &f),
            "spring_damper" => self.spring_damper(s, &f),
            "bushing" => self.bushing(s, &f),
            "friction" => self.friction(s, &f),
            "road_load" => self.road_load(s, &f),
            other => {
                let hint = did_you_mean(other, FORCE_KINDS)
                    .map(|c| format!("; did you mean `{c}`?"))
                    .unwrap_or_default();
                self.err(
                    s.src,
                    &f.kspan,
                    f.it.clone(),
                    format!(
                        "unknown force kind `{other}` (one of {}){hint}",
                        FORCE_KINDS.join(", ")
                    ),
                );
                None
            }
        }
    }

    /// A marker the kind needs (`role` is `` `i` `` or `` `j` ``).
    fn force_marker(
        &mut self,
        s: &Scope,
        f: &ForceItem,
        role: &str,
        r: &Option<Name>,
    ) -> Option<MarkerRef> {
        match r {
            Some(r) => self.marker_ref(s, &f.it, role, r),
            None => {
                self.err(
                    s.src,
                    &f.kspan,
                    f.it.clone(),
                    format!("a `{}` force needs `{}`", f.kind, role.trim_matches('`')),
                );
                None
            }
        }
    }

    /// `joint`, which the kind needs and which must have one coordinate.
    fn force_joint(&mut self, s: &Scope, f: &ForceItem) -> Option<usize> {
        let Some(j) = &f.fs.joint else {
            self.err(
                s.src,
                &f.kspan,
                f.it.clone(),
                format!("a `{}` force needs `joint`", f.kind),
            );
            return None;
        };
        let ji = self.resolve(s.src, &s.names.joints, &f.it, "`joint`", j)?;
        let k = *s.file.joints[ji].kind.get_ref();
        if !k.single_coordinate() {
            self.err(
                s.src,
                &j.span(),
                f.it.clone(),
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

    /// `axis`, which the kind needs (`missing` says so when it is absent).
    fn force_axis(&mut self, s: &Scope, f: &ForceItem, missing: String) -> Option<[f64; 3]> {
        match &f.fs.axis {
            Some(a) => self.axis(s.src, &f.it, "axis", a),
            None => {
                self.err(s.src, &f.kspan, f.it.clone(), missing);
                None
            }
        }
    }

    /// An optional coefficient that must not be negative (a negative one is
    /// reported and returned).
    fn nonneg(
        &mut self,
        s: &Scope,
        f: &ForceItem,
        key: &str,
        q: &Option<Quantity>,
        d: Dim,
    ) -> Option<f64> {
        let q = q.as_ref()?;
        let x = self.quantity(s.src, &f.it, key, q, d)?;
        if x < 0.0 {
            self.err(
                s.src,
                &q.span,
                f.it.clone(),
                format!("`{key}` must not be negative, got {x}"),
            );
        }
        Some(x)
    }

    /// Stiffness, damping (both default 0), preload torque, lash (total free
    /// play, an angle) and cubic stiffness (both default 0, non-negative)
    /// of a rotational spring damper.
    fn torsion_terms(&mut self, s: &Scope, f: &ForceItem) -> Torsion {
        let fs = f.fs;
        let k = self
            .nonneg(s, f, "stiffness", &fs.stiffness, Dim::TORSIONAL_STIFFNESS)
            .unwrap_or(0.0);
        let c = self
            .nonneg(s, f, "damping", &fs.damping, Dim::TORSIONAL_DAMPING)
            .unwrap_or(0.0);
        let preload = self
            .opt_quantity(s.src, &f.it, "preload", &fs.preload, Dim::TORQUE)
            .unwrap_or(0.0);
        let lash = self
            .nonneg(s, f, "lash", &fs.lash, Dim::ANGLE)
            .unwrap_or(0.0);
        let cubic = self
            .nonneg(s, f, "cubic", &fs.cubic, CUBIC_TORSIONAL_STIFFNESS)
            .unwrap_or(0.0);
        Torsion {
            k,
            c,
            preload,
            lash,
            cubic,
        }
    }

    /// `torque` or `force`: a law along an axis at marker `i`, reacted at
    /// `j` if given.
    fn applied_load(&mut self, s: &Scope, f: &ForceItem) -> Option<ForceKind> {
        let fs = f.fs;
        let i = self.force_marker(s, f, "`i`", &fs.i);
        let j =
            fs.j.as_ref()
                .and_then(|r| self.marker_ref(s, &f.it, "`j`", r));
        let axis = self.force_axis(s, f, format!("a `{}` needs an `axis`", f.kind));
        let torque = f.kind == "torque";
        let dim = if torque { Dim::TORQUE } else { Dim::FORCE };
        let law = match &fs.law {
            Some(l) => self.law(s.src, &f.it, l, dim),
            None => {
                self.err(
                    s.src,
                    &f.kspan,
                    f.it.clone(),
                    format!("a `{}` needs a `law`", f.kind),
                );
                None
            }
        };
        let (i, axis, law) = (i?, axis?, law?);
        Some(if torque {
            ForceKind::Torque { i, j, axis, law }
        } else {
            ForceKind::Force { i, j, axis, law }
        })
    }

    /// `rotational_spring_damper` between parts `i` and `j` about `axis`.
    fn torsional_spring_damper(&mut self, s: &Scope, f: &ForceItem) -> Option<ForceKind> {
        let i = self.force_marker(s, f, "`i`", &f.fs.i);
        let j = self.force_marker(s, f, "`j`", &f.fs.j);
        let axis = self.force_axis(
            s,
            f,
            "a `rotational_spring_damper` between parts `i` and `j` needs an `axis` (or give `joint`)"
                .to_string(),
        );
        let t = self.torsion_terms(s, f);
        Some(ForceKind::TorsionalSpringDamper {
            i: i?,
            j: j?,
            axis: axis?,
            stiffness: t.k,
            damping: t.c,
            preload: t.preload,
            lash: t.lash,
            cubic: t.cubic,
        })
    }

    /// `rotational_spring_damper` on a joint's coordinate.
    fn rotational_spring_damper(&mut self, s: &Scope, f: &ForceItem) -> Option<ForceKind> {
        let joint = self.force_joint(s, f);
        let t = self.torsion_terms(s, f);
        Some(ForceKind::RotationalSpringDamper {
            joint: joint?,
            stiffness: t.k,
            damping: t.c,
            preload: t.preload,
            lash: t.lash,
            cubic: t.cubic,
        })
    }

    /// `spring_damper` along the line between markers `i` and `j`.
    fn spring_damper(&mut self, s: &Scope, f: &ForceItem) -> Option<ForceKind> {
        let fs = f.fs;
        let i = self.force_marker(s, f, "`i`", &fs.i);
        let j = self.force_marker(s, f, "`j`", &fs.j);
        let k = self
            .nonneg(s, f, "stiffness", &fs.stiffness, Dim::STIFFNESS)
            .unwrap_or(0.0);
        let c = self
            .nonneg(s, f, "damping", &fs.damping, Dim::DAMPING)
            .unwrap_or(0.0);
        let length = self.opt_quantity(s.src, &f.it, "length", &fs.length, Dim::LENGTH);
        Some(ForceKind::SpringDamper {
            i: i?,
            j: j?,
            stiffness: k,
            damping: c,
            length,
        })
    }

    /// `bushing`: six stiffnesses (required) and dampings between `i` and `j`.
    fn bushing(&mut self, s: &Scope, f: &ForceItem) -> Option<ForceKind> {
        let fs = f.fs;
        let i = self.force_marker(s, f, "`i`", &fs.i);
        let j = self.force_marker(s, f, "`j`", &fs.j);
        let k = self.six(s, f, "stiffness6", &fs.stiffness6);
        let c = self.six(s, f, "damping6", &fs.damping6).unwrap_or([0.0; 6]);
        if fs.stiffness6.is_none() {
            self.err(
                s.src,
                &f.kspan,
                f.it.clone(),
                "a `bushing` needs `stiffness6`",
            );
        }
        Some(ForceKind::Bushing {
            i: i?,
            j: j?,
            stiffness: k?,
            damping: c,
        })
    }

    /// Six non-negative bushing terms (translational ×3, rotational ×3).
    fn six(&mut self, s: &Scope, f: &ForceItem, key: &str, x: &Option<Vector>) -> Option<[f64; 6]> {
        let x = x.as_ref()?;
        // Six components of mixed dimension: bare numbers in SI.
        if x.dim.is_some() {
            self.err(s.src, &x.span, f.it.clone(), format!("`{key}` mixes translational and rotational terms: write six bare SI numbers (N/m ×3, N m/rad ×3)"));
            return None;
        }
        if x.si.len() != 6 {
            self.err(
                s.src,
                &x.span,
                f.it.clone(),
                format!("`{key}` needs 6 components, got {}", x.si.len()),
            );
            return None;
        }
        if let Some(why) =
            x.si.iter()
                .enumerate()
                .find_map(|(i, &c)| super::values::unusable(&format!("{key}[{i}]"), c))
        {
            self.err(s.src, &x.span, f.it.clone(), why);
            return None;
        }
        if let Some(i) = x.si.iter().position(|&c| c < 0.0) {
            self.err(
                s.src,
                &x.span,
                f.it.clone(),
                format!(
                    "`{key}` components must not be negative, got {key}[{i}] = {}",
                    x.si[i]
                ),
            );
        }
        Some([x.si[0], x.si[1], x.si[2], x.si[3], x.si[4], x.si[5]])
    }

    /// `friction` on a joint: a kinetic torque, or a coefficient of the
    /// load of a gear pair (`normal_from`); static ratio and smoothing.
    fn friction(&mut self, s: &Scope, f: &ForceItem) -> Option<ForceKind> {
        let (fs, src) = (f.fs, s.src);
        let joint = self.force_joint(s, f);
        let torque = self.nonneg(s, f, "torque", &fs.torque, Dim::TORQUE);
        let coefficient = self.nonneg(s, f, "coefficient", &fs.coefficient, Dim::NONE);
        let normal_from = fs
            .normal_from
            .as_ref()
            .and_then(|g| self.resolve(src, &s.names.gears, &f.it, "`normal_from`", g));
        if torque.is_none() && coefficient.is_none() {
            self.err(
                src,
                &f.kspan,
                f.it.clone(),
                "a `friction` needs `torque` (kinetic level) or `coefficient` with `normal_from`",
            );
        }
        if coefficient.is_some() && fs.normal_from.is_none() {
            self.err(
                src,
                &f.kspan,
                f.it.clone(),
                "`coefficient` needs `normal_from`, the gear pair whose load it scales",
            );
        }
        let static_ratio = self
            .opt_quantity(src, &f.it, "static_ratio", &fs.static_ratio, Dim::NONE)
            .unwrap_or(1.0);
        if static_ratio < 1.0 {
            self.err(
                src,
                &fs.static_ratio.as_ref().unwrap().span,
                f.it.clone(),
                format!(
                    "static friction cannot be below kinetic: static_ratio = {static_ratio} < 1"
                ),
            );
        }
        let stribeck_speed = self.opt_quantity(
            src,
            &f.it,
            "stribeck_speed",
            &fs.stribeck_speed,
            Dim::ANGULAR_VELOCITY,
        );
        if stribeck_speed.is_some_and(|w| w <= 0.0) {
            self.err(
                src,
                &fs.stribeck_speed.as_ref().unwrap().span,
                f.it.clone(),
                "`stribeck_speed` must be positive",
            );
        }
        let smoothing = self
            .opt_quantity(
                src,
                &f.it,
                "smoothing",
                &fs.smoothing,
                Dim::ANGULAR_VELOCITY,
            )
            .unwrap_or(1.0 / 500.0);
        if smoothing <= 0.0 {
            self.err(
                src,
                &fs.smoothing.as_ref().unwrap().span,
                f.it.clone(),
                "`smoothing` must be positive",
            );
        }
        Some(ForceKind::Friction {
            joint: joint?,
            torque,
            coefficient,
            normal_from,
            static_ratio,
            stribeck_speed,
            smoothing,
        })
    }

    /// `road_load` (rolling resistance of a vehicle mass on a wheel radius)
    /// on a joint, or on a part at marker `i` along `axis`.
    fn road_load(&mut self, s: &Scope, f: &ForceItem) -> Option<ForceKind> {
        let fs = f.fs;
        let (joint, i, axis) = if fs.joint.is_some() {
            (self.force_joint(s, f), None, None)
        } else {
            let i = self.force_marker(s, f, "`i` (or `joint`)", &fs.i);
            let axis = self.force_axis(s, f, "a `road_load` on a part needs an `axis`".to_string());
            if i.is_none() || axis.is_none() {
                return None;
            }
            (None, i, axis)
        };
        let coefficient = self.road_load_term(s, f, "coefficient", &fs.coefficient, Dim::NONE);
        let mass = self.road_load_term(s, f, "mass", &fs.mass, Dim::MASS);
        let radius = self.road_load_term(s, f, "radius", &fs.radius, Dim::LENGTH);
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

    /// A required, non-negative term of a road load.
    fn road_load_term(
        &mut self,
        s: &Scope,
        f: &ForceItem,
        key: &str,
        q: &Option<Quantity>,
        d: Dim,
    ) -> Option<f64> {
        if q.is_none() {
            self.err(
                s.src,
                &f.kspan,
                f.it.clone(),
                format!("a `road_load` needs `{key}`"),
            );
        }
        self.nonneg(s, f, key, q, d)
    }
}
