//! The value of one key: a quantity in SI, a vector, a unit axis, a
//! rotation. A value that cannot be read is reported and gives `None`.

use super::geometry::{axis_angle, matmul};
use super::Validator;
use crate::diag::Source;
use crate::model::{Mat3, IDENTITY};
use crate::quantity::{Quantity, Vector};
use crate::spec::{AngleText, AxisAngle, RotationSpec};
use crate::units::Dim;

/// The largest magnitude of a value in SI units. Stiffnesses, dampings,
/// inertias and the like are multiplied together (and by step sizes) in
/// the solvers: a value near `f64::MAX` overflows there and fails far from
/// its cause ("SVD failed"). No physical driveline quantity comes near
/// 1e30 in SI, so larger values are refused where they are written.
pub const MAX_SI_MAGNITUDE: f64 = 1e30;

/// Why `x` is not a usable value of `key`, if it is not.
pub(super) fn unusable(key: &str, x: f64) -> Option<String> {
    if !x.is_finite() {
        Some(format!("`{key}` is not a finite number (got {x})"))
    } else if x.abs() > MAX_SI_MAGNITUDE {
        Some(format!(
            "`{key}` = {x:e} in SI units is beyond the limit of ±{MAX_SI_MAGNITUDE:e}: products of such values overflow in the solver"
        ))
    } else {
        None
    }
}

impl Validator {
    /// The SI value of a quantity of dimension `dim`, which must be finite
    /// and within ±[`MAX_SI_MAGNITUDE`].
    pub(super) fn quantity(
        &mut self,
        src: &Source,
        owner: &str,
        key: &str,
        q: &Quantity,
        dim: Dim,
    ) -> Option<f64> {
        match q.get(dim) {
            Ok(v) => match unusable(key, v) {
                None => Some(v),
                Some(why) => {
                    self.err(src, &q.span, owner.to_string(), why);
                    None
                }
            },
            Err(e) => {
                self.err(src, &q.span, owner.to_string(), format!("`{key}`: {e}"));
                None
            }
        }
    }

    /// [`Self::quantity`] of an optional key.
    pub(super) fn opt_quantity(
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

    /// `len` SI components of dimension `dim`, all finite.
    pub(super) fn vector(
        &mut self,
        src: &Source,
        owner: &str,
        key: &str,
        v: &Vector,
        dim: Dim,
        len: usize,
    ) -> Option<Vec<f64>> {
        match v.get(dim, len) {
            Ok(x) => match x
                .iter()
                .enumerate()
                .find_map(|(i, &c)| unusable(&format!("{key}[{i}]"), c))
            {
                None => Some(x),
                Some(why) => {
                    self.err(src, &v.span, owner.to_string(), why);
                    None
                }
            },
            Err(e) => {
                self.err(src, &v.span, owner.to_string(), format!("`{key}`: {e}"));
                None
            }
        }
    }

    /// An optional 3-vector.
    pub(super) fn vec3(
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
    pub(super) fn axis(
        &mut self,
        src: &Source,
        owner: &str,
        key: &str,
        v: &Vector,
    ) -> Option<[f64; 3]> {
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

    /// The rotation matrix of one axis–angle pair or of a sequence of them
    /// (applied in order); identity when absent.
    pub(super) fn rotation(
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
}
