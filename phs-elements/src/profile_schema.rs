//! The profile schema: every kind of [`Profile`] with its fields, units and defaults, declared
//! once in [`PROFILE_KINDS`].
//!
//! [`Profile::from_fields`] builds a profile from any reader of a table through it; model files
//! (`value = { kind = "ramp", slope = 2.0 }`, whose numbers may be parameter names) and serde
//! ([`Profile`]'s `Deserialize`) both read profiles with it, so a field's default or a kind's
//! name cannot differ between them, and `phs types` lists the kinds from the same table.

use std::collections::BTreeMap;
use std::fmt;

use crate::profile::Profile;

/// What a profile field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldShape {
    /// A number.
    Number,
    /// A table of `[t, u]` points.
    Points,
}

/// A field of a profile kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileField {
    /// The key.
    pub name: &'static str,
    /// Its unit (empty: the profile's own).
    pub unit: &'static str,
    /// The value when it is left out; `None`: required.
    pub default: Option<f64>,
    /// What it holds.
    pub shape: FieldShape,
}

/// A kind of profile: `kind = "…"` and its fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileKind {
    /// `kind = "…"` (snake case, as serde writes it).
    pub name: &'static str,
    /// Its fields, in the order of the [`Profile`] variant.
    pub fields: &'static [ProfileField],
}

impl ProfileKind {
    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&'static ProfileField> {
        self.fields.iter().find(|f| f.name == name)
    }
    /// The names of its fields.
    pub fn field_names(&self) -> Vec<&'static str> {
        self.fields.iter().map(|f| f.name).collect()
    }
}

/// One kind as text: `{ kind = "ramp", start = 0 [s], slope, initial = 0 }` (fields without a
/// value are required).
impl fmt::Display for ProfileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{{ kind = \"{}\"", self.name)?;
        for field in self.fields {
            write!(f, ", {}", field.name)?;
            match (field.shape, field.default) {
                (FieldShape::Points, _) => f.write_str(" = [[t, u], …]")?,
                (FieldShape::Number, Some(d)) => write!(f, " = {d}")?,
                (FieldShape::Number, None) => {}
            }
            if !field.unit.is_empty() {
                write!(f, " [{}]", field.unit)?;
            }
        }
        f.write_str(" }")
    }
}

const fn req(name: &'static str, unit: &'static str) -> ProfileField {
    ProfileField { name, unit, default: None, shape: FieldShape::Number }
}

const fn opt(name: &'static str, unit: &'static str, default: f64) -> ProfileField {
    ProfileField { name, unit, default: Some(default), shape: FieldShape::Number }
}

/// Every profile kind, in the order of [`Profile`]'s variants.
pub const PROFILE_KINDS: &[ProfileKind] = &[
    ProfileKind { name: "constant", fields: &[req("value", "")] },
    ProfileKind { name: "step", fields: &[opt("time", "s", 0.0), opt("before", "", 0.0), req("after", "")] },
    ProfileKind { name: "ramp", fields: &[opt("start", "s", 0.0), req("slope", ""), opt("initial", "", 0.0)] },
    ProfileKind {
        name: "sine",
        fields: &[req("amplitude", ""), req("frequency", "Hz"), opt("phase", "rad", 0.0), opt("offset", "", 0.0)],
    },
    ProfileKind {
        name: "minimum_jerk",
        fields: &[opt("start", "s", 0.0), req("duration", "s"), opt("from", "", 0.0), req("to", "")],
    },
    ProfileKind { name: "half_sine", fields: &[opt("start", "s", 0.0), req("duration", "s"), req("amplitude", "")] },
    ProfileKind {
        name: "piecewise_linear",
        fields: &[ProfileField { name: "points", unit: "", default: None, shape: FieldShape::Points }],
    },
];

/// The kind called `name`.
pub fn profile_kind(name: &str) -> Option<&'static ProfileKind> {
    PROFILE_KINDS.iter().find(|k| k.name == name)
}

/// The names of the kinds.
pub fn profile_kind_names() -> Vec<&'static str> {
    PROFILE_KINDS.iter().map(|k| k.name).collect()
}

/// A table a profile is read from: a model file's inline table, a serde map.
pub trait ProfileTable {
    /// The reader's own error (a located diagnostic, a serde error).
    type Error;
    /// The keys present besides `kind`.
    fn keys(&self) -> Vec<String>;
    /// The number under `field`, `None` when absent.
    fn number(&mut self, field: &'static str) -> Result<Option<f64>, Self::Error>;
    /// The `[t, u]` points under `field`, `None` when absent.
    fn points(&mut self, field: &'static str) -> Result<Option<Vec<(f64, f64)>>, Self::Error>;
}

/// Why a table is not a profile of the schema.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileSchemaError<E> {
    /// `kind` names no kind of [`PROFILE_KINDS`].
    UnknownKind {
        /// What was written.
        kind: String,
    },
    /// A key the kind does not have.
    UnknownField {
        /// The kind.
        kind: &'static ProfileKind,
        /// The key.
        field: String,
    },
    /// A required field left out.
    Missing {
        /// The kind.
        kind: &'static ProfileKind,
        /// The field.
        field: &'static ProfileField,
    },
    /// The table's reader refused a value.
    Value(E),
}

impl<E: fmt::Display> fmt::Display for ProfileSchemaError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProfileSchemaError::UnknownKind { kind } => {
                write!(f, "unknown profile kind '{kind}' (kinds: {})", profile_kind_names().join(", "))
            }
            ProfileSchemaError::UnknownField { kind, field } => write!(
                f,
                "unknown field `{field}` in the {} profile (allowed: kind, {})",
                kind.name,
                kind.field_names().join(", ")
            ),
            ProfileSchemaError::Missing { kind, field } => {
                write!(f, "the {} profile needs `{}`", kind.name, field.name)
            }
            ProfileSchemaError::Value(e) => write!(f, "{e}"),
        }
    }
}

impl<E: fmt::Debug + fmt::Display> std::error::Error for ProfileSchemaError<E> {}

impl Profile {
    /// The profile of kind `kind` read from `table` through [`PROFILE_KINDS`]: unknown keys are
    /// refused (the first in `table.keys()` order), left-out fields take their default, a
    /// required one left out is [`ProfileSchemaError::Missing`]. Values are not range-checked
    /// here (that is [`phs_core::TimeFunction::validate`]).
    pub fn from_fields<T: ProfileTable>(kind: &str, table: &mut T) -> Result<Profile, ProfileSchemaError<T::Error>> {
        let decl = profile_kind(kind).ok_or_else(|| ProfileSchemaError::UnknownKind { kind: kind.to_owned() })?;
        if let Some(extra) = table.keys().into_iter().find(|k| decl.field(k).is_none()) {
            return Err(ProfileSchemaError::UnknownField { kind: decl, field: extra });
        }
        let mut numbers = BTreeMap::new();
        let mut points = Vec::new();
        for field in decl.fields {
            let missing = || ProfileSchemaError::Missing { kind: decl, field };
            match field.shape {
                FieldShape::Number => {
                    let v = table.number(field.name).map_err(ProfileSchemaError::Value)?;
                    numbers.insert(field.name, v.or(field.default).ok_or_else(missing)?);
                }
                FieldShape::Points => {
                    points = table.points(field.name).map_err(ProfileSchemaError::Value)?.ok_or_else(missing)?;
                }
            }
        }
        // every name below is a field of its kind in PROFILE_KINDS (the tests build each kind)
        let n = |name: &str| numbers.get(name).copied().unwrap_or(f64::NAN);
        Ok(match decl.name {
            "constant" => Profile::Constant { value: n("value") },
            "step" => Profile::Step { time: n("time"), before: n("before"), after: n("after") },
            "ramp" => Profile::Ramp { start: n("start"), slope: n("slope"), initial: n("initial") },
            "sine" => Profile::Sine {
                amplitude: n("amplitude"),
                frequency: n("frequency"),
                phase: n("phase"),
                offset: n("offset"),
            },
            "minimum_jerk" => {
                Profile::MinimumJerk { start: n("start"), duration: n("duration"), from: n("from"), to: n("to") }
            }
            "half_sine" => Profile::HalfSine { start: n("start"), duration: n("duration"), amplitude: n("amplitude") },
            _ => Profile::PiecewiseLinear { points },
        })
    }

    /// Its kind in [`PROFILE_KINDS`].
    pub fn kind(&self) -> &'static ProfileKind {
        let i = match self {
            Profile::Constant { .. } => 0,
            Profile::Step { .. } => 1,
            Profile::Ramp { .. } => 2,
            Profile::Sine { .. } => 3,
            Profile::MinimumJerk { .. } => 4,
            Profile::HalfSine { .. } => 5,
            Profile::PiecewiseLinear { .. } => 6,
        };
        &PROFILE_KINDS[i]
    }
}

/// A value of a serde map read as a profile field.
#[derive(serde::Deserialize)]
#[serde(untagged)]
enum RawField {
    Number(f64),
    Text(String),
    Points(Vec<(f64, f64)>),
}

/// A serde map as a [`ProfileTable`].
struct SerdeTable(BTreeMap<String, RawField>);

impl ProfileTable for SerdeTable {
    type Error = String;
    fn keys(&self) -> Vec<String> {
        self.0.keys().filter(|k| *k != "kind").cloned().collect()
    }
    fn number(&mut self, field: &'static str) -> Result<Option<f64>, String> {
        match self.0.get(field) {
            None => Ok(None),
            Some(RawField::Number(x)) => Ok(Some(*x)),
            Some(_) => Err(format!("`{field}` must be a number")),
        }
    }
    fn points(&mut self, field: &'static str) -> Result<Option<Vec<(f64, f64)>>, String> {
        match self.0.remove(field) {
            None => Ok(None),
            Some(RawField::Points(p)) => Ok(Some(p)),
            Some(_) => Err(format!("`{field}` must be [[t, u], …]")),
        }
    }
}

/// Through [`Profile::from_fields`]: the same kinds, fields and defaults as model files.
impl<'de> serde::Deserialize<'de> for Profile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let map = BTreeMap::<String, RawField>::deserialize(d)?;
        let kind = match map.get("kind") {
            Some(RawField::Text(k)) => k.clone(),
            _ => return Err(D::Error::custom("a profile needs kind = \"…\"")),
        };
        Profile::from_fields(&kind, &mut SerdeTable(map)).map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field given, as 1, 2, 3, … (points: one pair).
    struct Full;
    impl ProfileTable for Full {
        type Error = ();
        fn keys(&self) -> Vec<String> {
            vec![]
        }
        fn number(&mut self, field: &'static str) -> Result<Option<f64>, ()> {
            Ok(Some(field.len() as f64))
        }
        fn points(&mut self, _: &'static str) -> Result<Option<Vec<(f64, f64)>>, ()> {
            Ok(Some(vec![(0.0, 1.0)]))
        }
    }

    /// The declaration is the enum: each kind builds the variant serde names after it, with
    /// exactly the declared fields, each at the value it was given.
    #[test]
    fn the_schema_declares_every_variant_and_field() {
        for decl in PROFILE_KINDS {
            let p = Profile::from_fields(decl.name, &mut Full).unwrap();
            assert_eq!(p.kind(), decl);
            let serde_json::Value::Object(m) = serde_json::to_value(&p).unwrap() else { panic!("{p:?}") };
            assert_eq!(m["kind"], decl.name);
            let mut keys: Vec<&str> = m.keys().map(String::as_str).filter(|k| *k != "kind").collect();
            let mut declared = decl.field_names();
            keys.sort_unstable();
            declared.sort_unstable();
            assert_eq!(keys, declared, "{}", decl.name);
            for f in decl.fields.iter().filter(|f| f.shape == FieldShape::Number) {
                assert_eq!(m[f.name], f.name.len() as f64, "{}.{}", decl.name, f.name);
            }
        }
    }

    #[test]
    fn serde_reads_through_the_schema() {
        let p: Profile = serde_json::from_str(r#"{"kind": "ramp", "slope": 2}"#).unwrap();
        assert_eq!(p, Profile::Ramp { start: 0.0, slope: 2.0, initial: 0.0 });
        let p: Profile = serde_json::from_str(r#"{"kind": "piecewise_linear", "points": [[0, 1], [2, 3]]}"#).unwrap();
        assert_eq!(p, Profile::PiecewiseLinear { points: vec![(0.0, 1.0), (2.0, 3.0)] });
        for p in [Profile::half_sine(0.1, 0.2, -3.0), Profile::sine(1.0, 2.0), Profile::step(1.0, 2.0)] {
            assert_eq!(serde_json::from_value::<Profile>(serde_json::to_value(&p).unwrap()).unwrap(), p);
        }
        let e = |s: &str| serde_json::from_str::<Profile>(s).unwrap_err().to_string();
        assert!(e(r#"{"kind": "stpe", "after": 1}"#).contains("unknown profile kind 'stpe' (kinds: constant, step"));
        assert!(e(r#"{"kind": "sine", "amplitude": 1, "frequency": 1, "phaze": 0}"#).contains("unknown field `phaze`"));
        assert!(e(r#"{"kind": "ramp"}"#).contains("the ramp profile needs `slope`"));
        assert!(e(r#"{"after": 1}"#).contains("needs kind"));
    }

    #[test]
    fn kinds_print_as_tables() {
        let text: Vec<String> = PROFILE_KINDS.iter().map(ToString::to_string).collect();
        assert_eq!(text[2], "{ kind = \"ramp\", start = 0 [s], slope, initial = 0 }");
        assert_eq!(text[6], "{ kind = \"piecewise_linear\", points = [[t, u], …] }");
    }
}
