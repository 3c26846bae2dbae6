//! Quantities as they appear in a model file.
//!
//! A quantity field accepts a plain number (taken as SI), a string with a
//! unit (`"1.65 mm"`), or a table `{ value = "1.65 mm", provenance = "…" }`.
//! Deserialising never fails on a bad unit: the error is kept with the
//! quantity's position in the file and reported by validation together with
//! every other problem of the file, where the expected dimension is known.

use crate::units::{parse_quantity, parse_vector, Dim, UnitError};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;
use std::ops::Range;

/// A scalar quantity read from a file: SI value, dimension as written,
/// provenance and where it stands in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// The value in SI units.
    pub si: f64,
    /// The dimension of the unit as written; `None` for a bare number.
    pub dim: Option<Dim>,
    /// The text as written, for messages and round trips.
    pub text: String,
    pub provenance: Option<String>,
    /// Byte range in the source file (empty when built in code).
    pub span: Range<usize>,
    /// A unit error found while reading; reported by validation.
    pub error: Option<UnitError>,
}

impl Quantity {
    /// A quantity built in code, in SI.
    pub fn si(value: f64) -> Quantity {
        Quantity {
            si: value,
            dim: None,
            text: value.to_string(),
            provenance: None,
            span: 0..0,
            error: None,
        }
    }

    /// The SI value if the written dimension matches `expected` (a bare
    /// number matches any dimension: it is taken as SI).
    pub fn get(&self, expected: Dim) -> Result<f64, UnitError> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        match self.dim {
            Some(d) if d != expected => Err(UnitError::WrongDimension {
                text: self.text.clone(),
                found: d.describe(),
                expected: expected.describe(),
            }),
            _ => Ok(self.si),
        }
    }
}

impl From<f64> for Quantity {
    fn from(v: f64) -> Self {
        Quantity::si(v)
    }
}

/// A 3-vector quantity: `[0, 0, 1.2]` (SI), `["0 mm", "0 mm", "1200 mm"]`,
/// `"0 0 1200 mm"`, or a table with `value` and `provenance`.
#[derive(Clone, Debug, PartialEq)]
pub struct Vector {
    pub si: Vec<f64>,
    /// One dimension for all components; `None` if all were bare numbers.
    pub dim: Option<Dim>,
    pub text: String,
    pub provenance: Option<String>,
    pub span: Range<usize>,
    pub error: Option<UnitError>,
}

impl Vector {
    pub fn si(values: &[f64]) -> Vector {
        Vector {
            si: values.to_vec(),
            dim: None,
            text: format!("{values:?}"),
            provenance: None,
            span: 0..0,
            error: None,
        }
    }

    /// The components in SI if the dimension matches and there are `len`.
    pub fn get(&self, expected: Dim, len: usize) -> Result<Vec<f64>, UnitError> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        if let Some(d) = self.dim {
            if d != expected {
                return Err(UnitError::WrongDimension {
                    text: self.text.clone(),
                    found: d.describe(),
                    expected: expected.describe(),
                });
            }
        }
        if self.si.len() != len {
            return Err(UnitError::Malformed {
                text: self.text.clone(),
                reason: format!("{} components given, {len} expected", self.si.len()),
            });
        }
        Ok(self.si.clone())
    }

    /// Like [`Vector::get`] for three components.
    pub fn get3(&self, expected: Dim) -> Result<[f64; 3], UnitError> {
        let v = self.get(expected, 3)?;
        Ok([v[0], v[1], v[2]])
    }
}

/// The value part of a quantity before the span is attached.
enum Raw {
    Scalar(Quantity),
    Vector(Vector),
}

fn scalar_from_text(text: &str) -> Quantity {
    match parse_quantity(text) {
        Ok((si, d)) => Quantity {
            si,
            dim: Some(d),
            text: text.to_string(),
            provenance: None,
            span: 0..0,
            error: None,
        },
        Err(e) => Quantity {
            si: f64::NAN,
            dim: None,
            text: text.to_string(),
            provenance: None,
            span: 0..0,
            error: Some(e),
        },
    }
}

fn vector_from_items(items: Vec<Quantity>, text: String) -> Vector {
    let mut dim = None;
    let mut error = None;
    for q in &items {
        if let Some(e) = &q.error {
            error.get_or_insert(e.clone());
        }
        match (dim, q.dim) {
            (None, Some(d)) => dim = Some(d),
            (Some(a), Some(b)) if a != b => {
                error.get_or_insert(UnitError::Malformed {
                    text: text.clone(),
                    reason: "components have different dimensions".into(),
                });
            }
            _ => {}
        }
    }
    Vector {
        si: items.iter().map(|q| q.si).collect(),
        dim,
        text,
        provenance: None,
        span: 0..0,
        error,
    }
}

struct RawVisitor {
    want_vector: bool,
}

impl<'de> Visitor<'de> for RawVisitor {
    type Value = Raw;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        if self.want_vector {
            write!(f, "a vector: an array of numbers or quantity strings, a string like \"0 0 1200 mm\", or a table with `value`")
        } else {
            write!(f, "a quantity: a number (SI), a string like \"1.65 mm\", or a table with `value` and `provenance`")
        }
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Raw, E> {
        if self.want_vector {
            return Err(E::invalid_type(de::Unexpected::Float(v), &self));
        }
        Ok(Raw::Scalar(Quantity::si(v)))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Raw, E> {
        self.visit_f64(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Raw, E> {
        self.visit_f64(v as f64)
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Raw, E> {
        if self.want_vector {
            Ok(Raw::Vector(match parse_vector(v) {
                Ok((si, d)) => Vector {
                    si,
                    dim: Some(d),
                    text: v.to_string(),
                    provenance: None,
                    span: 0..0,
                    error: None,
                },
                Err(e) => Vector {
                    si: vec![],
                    dim: None,
                    text: v.to_string(),
                    provenance: None,
                    span: 0..0,
                    error: Some(e),
                },
            }))
        } else {
            Ok(Raw::Scalar(scalar_from_text(v)))
        }
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Raw, A::Error> {
        if !self.want_vector {
            return Err(de::Error::invalid_type(de::Unexpected::Seq, &self));
        }
        let mut items = Vec::new();
        let mut texts = Vec::new();
        while let Some(item) = seq.next_element::<ScalarItem>()? {
            texts.push(item.0.text.clone());
            items.push(item.0);
        }
        Ok(Raw::Vector(vector_from_items(
            items,
            format!("[{}]", texts.join(", ")),
        )))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Raw, A::Error> {
        let mut value: Option<Raw> = None;
        let mut provenance: Option<String> = None;
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "value" => {
                    value = Some(if self.want_vector {
                        Raw::Vector(map.next_value::<VectorValue>()?.0)
                    } else {
                        Raw::Scalar(map.next_value::<ScalarItem>()?.0)
                    })
                }
                "provenance" | "source" => provenance = Some(map.next_value()?),
                other => {
                    return Err(de::Error::unknown_field(other, &["value", "provenance"]));
                }
            }
        }
        let mut v = value.ok_or_else(|| de::Error::missing_field("value"))?;
        match &mut v {
            Raw::Scalar(q) => q.provenance = provenance,
            Raw::Vector(q) => q.provenance = provenance,
        }
        Ok(v)
    }
}

/// A scalar without span (an array item or a table's value).
struct ScalarItem(Quantity);
impl<'de> Deserialize<'de> for ScalarItem {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match d.deserialize_any(RawVisitor { want_vector: false })? {
            Raw::Scalar(q) => Ok(ScalarItem(q)),
            Raw::Vector(_) => unreachable!("the scalar visitor yields scalars"),
        }
    }
}
struct VectorValue(Vector);
impl<'de> Deserialize<'de> for VectorValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match d.deserialize_any(RawVisitor { want_vector: true })? {
            Raw::Vector(v) => Ok(VectorValue(v)),
            Raw::Scalar(_) => unreachable!("the vector visitor yields vectors"),
        }
    }
}

impl<'de> Deserialize<'de> for Quantity {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let sp = serde_spanned::Spanned::<ScalarItem>::deserialize(d)?;
        let span = sp.span();
        let mut q = sp.into_inner().0;
        q.span = span;
        Ok(q)
    }
}

impl<'de> Deserialize<'de> for Vector {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let sp = serde_spanned::Spanned::<VectorValue>::deserialize(d)?;
        let span = sp.span();
        let mut v = sp.into_inner().0;
        v.span = span;
        Ok(v)
    }
}

impl Serialize for Quantity {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.si)
    }
}

impl Serialize for Vector {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.si.serialize(s)
    }
}
