//! Joints (`[[joint]]`), couplers that tie two joint coordinates
//! (`[[coupler]]`) and prescribed joint motions (`[[motion]]`).

use super::geometry::marker_world;
use super::{item, Scope, Validator};
use crate::model::{Coupler, Joint, MarkerRef, Motion, Part};
use crate::quantity::Vector;
use crate::spec::{JointKind, JointSpec, Name};
use crate::units::Dim;

/// A reference that could not be resolved: the ground frame, so that the
/// model stays well formed while its diagnostics are reported.
const NO_MARKER: MarkerRef = MarkerRef {
    part: 0,
    marker: None,
};

impl Validator {
    /// The joints in file order; `parts` (already checked) place a joint
    /// without `at` at its `i` marker.
    pub(super) fn joints(&mut self, s: &Scope, parts: &[Part]) -> Vec<Joint> {
        s.file
            .joints
            .iter()
            .map(|jt| self.joint(s, jt, parts))
            .collect()
    }

    fn joint(&mut self, s: &Scope, jt: &JointSpec, parts: &[Part]) -> Joint {
        let src = s.src;
        let it = item("joint", &jt.name);
        let kind = *jt.kind.get_ref();
        let i = self.marker_ref(s, &it, "`i`", &jt.i);
        let j = self.marker_ref(s, &it, "`j`", &jt.j);
        if let (Some(a), Some(b)) = (i, j) {
            if a.part == b.part {
                self.err(
                    src,
                    &jt.j.span(),
                    it.clone(),
                    format!(
                        "joins part `{}` to itself",
                        s.file.parts[a.part].name.get_ref()
                    ),
                );
            }
        }
        let axis_needed = kind
            .needs_axis()
            .then(|| format!("a {} joint needs an `axis`", kind.as_str()));
        let axis = self.joint_axis(s, &it, jt, "axis", &jt.axis, axis_needed);
        let axis_j_needed = (kind == JointKind::Universal)
            .then(|| "a universal joint needs `axis_j`, the cross axis on `j`".to_string());
        let axis_j = self.joint_axis(s, &it, jt, "axis_j", &jt.axis_j, axis_j_needed);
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
            None => i.map(|m| marker_world(parts, m)).unwrap_or([0.0; 3]),
        };
        Joint {
            name: jt.name.get_ref().clone(),
            kind,
            i: i.unwrap_or(NO_MARKER),
            j: j.unwrap_or(NO_MARKER),
            at,
            axis,
            axis_j,
        }
    }

    /// The unit direction `key` of a joint; `needed` is the diagnostic
    /// when it is missing but the joint's kind requires it.
    fn joint_axis(
        &mut self,
        s: &Scope,
        it: &str,
        jt: &JointSpec,
        key: &str,
        v: &Option<Vector>,
        needed: Option<String>,
    ) -> Option<[f64; 3]> {
        match v {
            Some(v) => self.axis(s.src, it, key, v),
            None => {
                if let Some(msg) = needed {
                    self.err(s.src, &jt.name.span(), it.to_string(), msg);
                }
                None
            }
        }
    }

    /// A joint with one coordinate (revolute, translational, cylindrical),
    /// as couplers, motions and initial speeds need.
    pub(super) fn single_joint(
        &mut self,
        s: &Scope,
        owner: &str,
        role: &str,
        r: &Name,
    ) -> Option<usize> {
        let ji = self.resolve(s.src, &s.names.joints, owner, role, r)?;
        let k = *s.file.joints[ji].kind.get_ref();
        if !k.single_coordinate() {
            self.err(s.src, &r.span(), owner.to_string(), format!("{role} `{}` is a {} joint; only revolute, translational and cylindrical joints have one coordinate to tie", r.get_ref(), k.as_str()));
            return None;
        }
        Some(ji)
    }

    /// The couplers that are complete (two single-coordinate joints and a
    /// non-zero ratio); the others are reported.
    pub(super) fn couplers(&mut self, s: &Scope) -> Vec<Coupler> {
        let mut couplers = Vec::new();
        for c in &s.file.couplers {
            let it = item("coupler", &c.name);
            if c.joints.len() != 2 {
                self.err(
                    s.src,
                    &c.name.span(),
                    it.clone(),
                    format!("a coupler ties two joints, {} given", c.joints.len()),
                );
                continue;
            }
            let a = self.single_joint(s, &it, "joint", &c.joints[0]);
            let b = self.single_joint(s, &it, "joint", &c.joints[1]);
            let r = self.quantity(s.src, &it, "ratio", &c.ratio, Dim::NONE);
            if let Some(r) = r {
                if r == 0.0 {
                    self.err(s.src, &c.ratio.span, it.clone(), "ratio must not be zero");
                }
            }
            if let (Some(a), Some(b)) = (a, b) {
                let (ka, kb) = (
                    *s.file.joints[a].kind.get_ref(),
                    *s.file.joints[b].kind.get_ref(),
                );
                let sliding = |k| k == JointKind::Translational;
                if sliding(ka) != sliding(kb) {
                    let (t, o, ko) = if sliding(ka) {
                        (&c.joints[0], &c.joints[1], kb)
                    } else {
                        (&c.joints[1], &c.joints[0], ka)
                    };
                    self.err(
                        s.src,
                        &c.name.span(),
                        it.clone(),
                        format!(
                            "ties a translation to a rotation: joint `{}` is translational and joint `{}` is {}; a coupler's ratio is dimensionless, so it ties two rotations or two translations (a rack and pinion needs a pitch radius, which the model format does not have)",
                            t.get_ref(),
                            o.get_ref(),
                            ko.as_str()
                        ),
                    );
                    continue;
                }
            }
            if let (Some(a), Some(b), Some(r)) = (a, b, r) {
                if a == b {
                    self.err(
                        s.src,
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
        couplers
    }

    /// The motions whose joint and law are valid; a translational joint's
    /// law is a length, any other an angle.
    pub(super) fn motions(&mut self, s: &Scope) -> Vec<Motion> {
        let mut motions = Vec::new();
        for m in &s.file.motions {
            let it = item("motion", &m.name);
            let ji = self.single_joint(s, &it, "joint", &m.joint);
            let dim = ji
                .map(|j| {
                    if *s.file.joints[j].kind.get_ref() == JointKind::Translational {
                        Dim::LENGTH
                    } else {
                        Dim::ANGLE
                    }
                })
                .unwrap_or(Dim::ANGLE);
            let law = self.law(s.src, &it, &m.law, dim);
            if let (Some(joint), Some(law)) = (ji, law) {
                motions.push(Motion {
                    name: m.name.get_ref().clone(),
                    joint,
                    law,
                });
            }
        }
        motions
    }
}
