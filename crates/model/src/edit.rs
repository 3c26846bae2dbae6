//! Writing values back into a model file, keeping everything else of it.
//!
//! `clonk fit` and `clonk diagnose` change a few parameters of the user's
//! model and write the result as a file the user can read, diff and run:
//! the document is edited through `toml_edit` (layout, comments, key order
//! and the other numbers stay byte for byte), the value is written in the
//! unit it had in the file, and its `provenance` says where the new number
//! came from (the old provenance is kept after it).
//!
//! Parameter paths are those of [`crate::params`]. Where each sits:
//! `part.N.mass` → `[[part]]` N `mass`; `part.N.inertia.xx` → the entry of
//! its `inertia` list (`Ixx Iyy Izz [Ixy Iyz Izx]`); `force.N.<field>` →
//! that key of `[[force]]` N (`stiffness.k` an entry of a bushing's list),
//! with the law parameters `value`, `to`, `amplitude` → `law.value`, `from`
//! → `law.from`, `frequency` → `law.frequency`; `gear_pair.N.<field>`,
//! `coupler.N.ratio`; `gravity.x|y|z` → the `[model]` gravity list.
//! The optional `lash`, `cubic` (rotational spring dampers) and
//! `stribeck_speed` (friction) are added when the file does not give them,
//! in deg, N m/rad^3 and rad/s.
//!
//! ```
//! let text = r#"
//! [[force]]
//! name = "shaft"   # the driveshaft
//! stiffness = { value = "21088.2 N m/rad", provenance = "seed 000 table 3" }
//! "#;
//! let mut doc = clonk_model::edit::ModelText::parse(text).unwrap();
//! doc.set("force.shaft.stiffness", 25_000.0, "fitted by clonk fit").unwrap();
//! let out = doc.to_string();
//! assert!(out.contains(r#"value = "25000 N m/rad""#));
//! assert!(out.contains("fitted by clonk fit; was 21088.2 N m/rad (seed 000 table 3)"));
//! assert!(out.contains("# the driveshaft"));
//! ```

use toml_edit::{DocumentMut, Item, Table, Value};

/// Why a value could not be written back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    /// The text is not TOML.
    #[error("not a TOML document: {0}")]
    Syntax(String),
    /// The path names nothing that can be written back.
    #[error("`{path}`: {reason}")]
    Path { path: String, reason: String },
}

/// One step into the document below an item.
#[derive(Debug, Clone, PartialEq)]
enum Key {
    Name(&'static str),
    Index(usize),
}

/// Where a parameter sits: the table kind (`[model]`, or `[[kind]]` with
/// `name = N`) and the keys below it.
#[derive(Debug, Clone, PartialEq)]
struct Place {
    table: &'static str,
    name: Option<String>,
    keys: Vec<Key>,
}

const INERTIA: [(&str, usize); 6] = [
    ("xx", 0),
    ("yy", 1),
    ("zz", 2),
    ("xy", 3),
    ("yz", 4),
    ("xz", 5),
];

const FORCE_FIELDS: [&str; 12] = [
    "stiffness",
    "damping",
    "preload",
    "lash",
    "cubic",
    "stribeck_speed",
    "torque",
    "coefficient",
    "static_ratio",
    "smoothing",
    "mass",
    "radius",
];

/// Optional force keys whose absence means a default that a value can be
/// written over: (key, the force kind that has it, the unit a new entry is
/// written in, SI per that unit).
const INSERTABLE: [(&str, &str, &str, f64); 3] = [
    (
        "lash",
        "rotational_spring_damper",
        "deg",
        std::f64::consts::PI / 180.0,
    ),
    ("cubic", "rotational_spring_damper", "N m/rad^3", 1.0),
    ("stribeck_speed", "friction", "rad/s", 1.0),
];

const GEAR_FIELDS: [&str; 4] = ["backlash", "stiffness", "mesh_damping", "restitution"];

fn place_of(path: &str) -> Result<Place, String> {
    let parts: Vec<&str> = path.split('.').collect();
    let field = |set: &[&'static str], f: &str| set.iter().copied().find(|k| *k == f);
    let named = |table, keys| Place {
        table,
        name: Some(parts[1].to_string()),
        keys,
    };
    match parts.as_slice() {
        ["gravity", c] => {
            let i = ["x", "y", "z"]
                .iter()
                .position(|x| x == c)
                .ok_or("gravity has x, y and z")?;
            Ok(Place {
                table: "model",
                name: None,
                keys: vec![Key::Name("gravity"), Key::Index(i)],
            })
        }
        ["part", _, "mass"] => Ok(named("part", vec![Key::Name("mass")])),
        ["part", _, "inertia", c] => {
            let i = INERTIA
                .iter()
                .find(|(n, _)| n == c)
                .map(|x| x.1)
                .ok_or("inertia has xx, yy, zz, xy, yz, xz")?;
            Ok(named("part", vec![Key::Name("inertia"), Key::Index(i)]))
        }
        ["coupler", _, "ratio"] => Ok(named("coupler", vec![Key::Name("ratio")])),
        ["gear_pair", _, f] => field(&GEAR_FIELDS, f)
            .map(|k| named("gear_pair", vec![Key::Name(k)]))
            .ok_or_else(|| {
                format!(
                    "a gear pair's written fields are {}",
                    GEAR_FIELDS.join(", ")
                )
            }),
        ["force", _, f, k] => {
            let key = field(&["stiffness", "damping"], f)
                .ok_or("only a bushing's stiffness.k and damping.k have an index")?;
            let k: usize = k.parse().map_err(|_| "the index is 0..5")?;
            Ok(named("force", vec![Key::Name(key), Key::Index(k)]))
        }
        ["force", _, f] => {
            let law = |k| named("force", vec![Key::Name("law"), Key::Name(k)]);
            match *f {
                "value" | "to" | "amplitude" => Ok(law("value")),
                "from" => Ok(law("from")),
                "frequency" => Ok(law("frequency")),
                f => field(&FORCE_FIELDS, f)
                    .map(|k| named("force", vec![Key::Name(k)]))
                    .ok_or_else(|| format!("no force field `{f}`")),
            }
        }
        _ => Err("not a parameter path (see clonk_model::params)".into()),
    }
}

/// A model file's text as an editable document.
#[derive(Debug, Clone)]
pub struct ModelText {
    doc: DocumentMut,
}

impl std::fmt::Display for ModelText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.doc)
    }
}

impl ModelText {
    /// Parses a model file's text.
    pub fn parse(text: &str) -> Result<Self, EditError> {
        text.parse::<DocumentMut>()
            .map(|doc| Self { doc })
            .map_err(|e| EditError::Syntax(e.to_string()))
    }

    /// Sets parameter `path` to `si` (SI units), written in the unit the
    /// file used for it, with `provenance` recorded beside it.
    pub fn set(&mut self, path: &str, si: f64, provenance: &str) -> Result<(), EditError> {
        let err = |reason: String| EditError::Path {
            path: path.to_string(),
            reason,
        };
        if !si.is_finite() {
            return Err(err(format!("the value {si} is not finite")));
        }
        let place = place_of(path).map_err(err)?;
        let table = self.table_mut(&place).map_err(err)?;
        if let [Key::Name(k)] = place.keys.as_slice() {
            if let Some((_, kind, unit, per)) = INSERTABLE.iter().find(|x| x.0 == *k) {
                if !table.contains_key(k) {
                    // Absent: the default (0, or the derived Stribeck speed)
                    // is replaced by a new entry in the key's usual unit.
                    if table.get("kind").and_then(Item::as_str) != Some(*kind) {
                        return Err(err(format!("`{k}` belongs to a `{kind}` force")));
                    }
                    let mut t = toml_edit::InlineTable::new();
                    t.insert("value", Value::from(format!("{} {unit}", short(si / per))));
                    t.insert(
                        "provenance",
                        Value::from(format!("{provenance}; was not given")),
                    );
                    table.insert(k, Item::Value(Value::InlineTable(t)));
                    return Ok(());
                }
            }
        }
        write_value(table, &place.keys, si, provenance).map_err(err)
    }

    /// Appends a `[[force]]` table given as TOML text (its keys, without
    /// the header) and makes it active in load case `case` when the case
    /// lists its forces. The text is checked to be one table with a unique
    /// `name`.
    pub fn add_force(&mut self, case: &str, force_toml: &str) -> Result<(), EditError> {
        let parsed: DocumentMut = force_toml
            .parse()
            .map_err(|e: toml_edit::TomlError| EditError::Syntax(e.to_string()))?;
        let table = parsed.as_table().clone();
        let name = table
            .get("name")
            .and_then(Item::as_str)
            .ok_or_else(|| EditError::Path {
                path: "force".into(),
                reason: "the new force has no `name`".into(),
            })?
            .to_string();
        let err = |reason: String| EditError::Path {
            path: format!("force.{name}"),
            reason,
        };
        // The load case first, so that a refused call leaves the document
        // as it was.
        let case_known = self
            .doc
            .get("load_case")
            .and_then(Item::as_array_of_tables)
            .is_some_and(|a| {
                a.iter()
                    .any(|t| t.get("name").and_then(Item::as_str) == Some(case))
            });
        if !case_known {
            return Err(err(format!("no [[load_case]] named `{case}`")));
        }
        let forces = self
            .doc
            .entry("force")
            .or_insert(Item::ArrayOfTables(toml_edit::ArrayOfTables::new()))
            .as_array_of_tables_mut()
            .ok_or_else(|| err("`force` is not a list of [[force]] tables".into()))?;
        if forces
            .iter()
            .any(|t| t.get("name").and_then(Item::as_str) == Some(name.as_str()))
        {
            return Err(err("a force of that name exists".into()));
        }
        forces.push(table);
        let cases = self
            .doc
            .get_mut("load_case")
            .and_then(Item::as_array_of_tables_mut)
            .ok_or_else(|| err("the file has no [[load_case]]".into()))?;
        let lc = cases
            .iter_mut()
            .find(|t| t.get("name").and_then(Item::as_str) == Some(case))
            .ok_or_else(|| err(format!("no [[load_case]] named `{case}`")))?;
        if let Some(list) = lc.get_mut("forces").and_then(Item::as_array_mut) {
            list.push(name.as_str());
        }
        Ok(())
    }

    fn table_mut(&mut self, place: &Place) -> Result<&mut Table, String> {
        let item = self
            .doc
            .get_mut(place.table)
            .ok_or_else(|| format!("the file has no `{}` table", place.table))?;
        match &place.name {
            None => item
                .as_table_mut()
                .ok_or_else(|| format!("`{}` is not a table", place.table)),
            Some(name) => item
                .as_array_of_tables_mut()
                .ok_or_else(|| {
                    format!(
                        "`{}` is not a list of [[{}]] tables",
                        place.table, place.table
                    )
                })?
                .iter_mut()
                .find(|t| t.get("name").and_then(Item::as_str) == Some(name))
                .ok_or_else(|| format!("no [[{}]] named `{name}` in the file", place.table)),
        }
    }
}

/// Writes `si` at `keys` below `table`: into the `value` of an inline
/// `{ value = …, provenance = … }` table, or turning a bare value into one.
fn write_value(table: &mut Table, keys: &[Key], si: f64, provenance: &str) -> Result<(), String> {
    let Some((Key::Name(first), rest)) = keys.split_first() else {
        return Err("no key".into());
    };
    let item = table.get_mut(first).ok_or_else(|| {
        format!("the file does not give `{first}` here (a default cannot be written back)")
    })?;
    let value = item
        .as_value_mut()
        .ok_or_else(|| format!("`{first}` is not a value"))?;
    write_into(value, first, rest, si, provenance)
}

fn write_into(
    value: &mut Value,
    key: &str,
    rest: &[Key],
    si: f64,
    provenance: &str,
) -> Result<(), String> {
    if let Value::InlineTable(t) = value {
        // `{ value = …, provenance = … }` carries the number in `value`;
        // a law table is entered by its keys.
        if let Some((Key::Name(k), more)) = rest.split_first() {
            let v = t.get_mut(k).ok_or_else(|| {
                format!("`{key}` does not give `{k}` (a default cannot be written back)")
            })?;
            return write_into(v, k, more, si, provenance);
        }
        let old_prov = t
            .get("provenance")
            .and_then(Value::as_str)
            .map(str::to_string);
        let v = t
            .get_mut("value")
            .ok_or_else(|| format!("`{key}` has no `value`"))?;
        let was = leaf_text(v, rest)?;
        set_leaf(v, rest, si)?;
        let note = match old_prov {
            Some(p) => format!("{provenance}; was {was} ({p})"),
            None => format!("{provenance}; was {was}"),
        };
        t.insert("provenance", Value::from(note));
        return Ok(());
    }
    let was = leaf_text(value, rest)?;
    set_leaf(value, rest, si)?;
    let decor = value.decor().clone();
    let mut t = toml_edit::InlineTable::new();
    t.insert("value", value.clone());
    t.insert(
        "provenance",
        Value::from(format!("{provenance}; was {was}")),
    );
    *value = Value::InlineTable(t);
    *value.decor_mut() = decor;
    Ok(())
}

/// The leaf below `value` (an array entry when `rest` is an index).
fn leaf_mut<'a>(value: &'a mut Value, rest: &[Key]) -> Result<&'a mut Value, String> {
    match rest {
        [] => Ok(value),
        [Key::Index(i)] => {
            let arr = value.as_array_mut().ok_or("expected a list")?;
            let n = arr.len();
            arr.get_mut(*i)
                .ok_or_else(|| format!("the list has {n} entries, entry {} is not given", i + 1))
        }
        _ => Err("unexpected key below a value".into()),
    }
}

fn leaf_text(value: &mut Value, rest: &[Key]) -> Result<String, String> {
    let v = leaf_mut(value, rest)?;
    Ok(match v {
        Value::String(s) => s.value().clone(),
        other => other.to_string().trim().to_string(),
    })
}

fn set_leaf(value: &mut Value, rest: &[Key], si: f64) -> Result<(), String> {
    let v = leaf_mut(value, rest)?;
    let decor = v.decor().clone();
    let new = match &*v {
        Value::Float(_) | Value::Integer(_) => Value::from(short(si)),
        Value::String(s) => {
            let old = s.value();
            let (x, unit) = crate::units::split_number(old).map_err(|e| e.to_string())?;
            if unit.is_empty() {
                Value::from(format!("{}", short(si)))
            } else {
                let (old_si, _) = crate::units::parse_quantity(old).map_err(|e| e.to_string())?;
                // SI per unit of the file's unit; 0 values give no factor.
                let factor = if x != 0.0 {
                    old_si / x
                } else {
                    crate::units::parse_quantity(&format!("1 {unit}"))
                        .map_err(|e| e.to_string())?
                        .0
                };
                Value::from(format!("{} {unit}", short(si / factor)))
            }
        }
        other => return Err(format!("cannot write a number over {other}")),
    };
    *v = new;
    *v.decor_mut() = decor;
    Ok(())
}

/// Shortest decimal that reads back within 1e-9 relative (a fitted value
/// does not carry 17 digits of meaning, and the file should stay legible).
fn short(v: f64) -> f64 {
    for digits in 6..=17 {
        let r: f64 = format!("{v:.digits$e}").parse().unwrap_or(v);
        if (r - v).abs() <= 1e-9 * v.abs() {
            return r;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPRING: &str = r#"
[[force]]
name = "shaft"
kind = "rotational_spring_damper"
joint = "j"
stiffness = "21088.2 N m/rad"

[[force]]
name = "play"
kind = "rotational_spring_damper"
joint = "j"
lash = "0.01 rad"

[[force]]
name = "bearing"
kind = "friction"
joint = "j"
torque = "2 N m"
"#;

    // Reference: an absent lash, cubic or Stribeck speed is written as a
    // new entry in deg, N m/rad^3 and rad/s (0.5° = π/360 rad reads back
    // 0.5 deg); a given one keeps its unit (0.02 rad stays rad); a key of
    // another kind is refused.
    #[test]
    fn lash_cubic_and_stribeck_speed_are_written() {
        let mut doc = ModelText::parse(SPRING).unwrap();
        doc.set("force.shaft.lash", 0.5f64.to_radians(), "fit")
            .unwrap();
        doc.set("force.shaft.cubic", 1e6, "fit").unwrap();
        doc.set("force.play.lash", 0.02, "fit").unwrap();
        doc.set("force.bearing.stribeck_speed", 0.05, "fit")
            .unwrap();
        let out = doc.to_string();
        assert!(
            out.contains(r#"lash = { value = "0.5 deg", provenance = "fit; was not given" }"#),
            "{out}"
        );
        assert!(
            out.contains(r#"cubic = { value = "1000000 N m/rad^3""#),
            "{out}"
        );
        assert!(out.contains(r#"value = "0.02 rad""#), "{out}");
        assert!(
            out.contains(r#"stribeck_speed = { value = "0.05 rad/s""#),
            "{out}"
        );
        let e = doc.set("force.bearing.lash", 0.1, "fit").unwrap_err();
        assert!(e.to_string().contains("rotational_spring_damper"), "{e}");
        // What is written reads back in SI.
        let (si, _) = crate::units::parse_quantity("0.5 deg").unwrap();
        assert!((si - 0.5f64.to_radians()).abs() < 1e-15);
        let (_, d) = crate::units::parse_quantity("1000000 N m/rad^3").unwrap();
        assert_eq!(d, crate::units::Dim::new(1, 2, -2, -3));
    }
}
