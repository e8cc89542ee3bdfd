//! A profile field of an element (`value = { kind = "step", after = 1.0 }`), read through the
//! one schema of [`phs_elements::profile_schema`]; its numbers may be parameter names. Every
//! error points at the field.

use phs_elements::Profile;
use phs_elements::profile_schema::{ProfileSchemaError, ProfileTable, profile_kind_names};

use super::Fields;
use crate::Value;
use crate::diag::{Diagnostic, nearest};

/// A model file's inline table as the schema's [`ProfileTable`].
struct Table<'f, 'a> {
    fields: &'f Fields<'a>,
    /// The element's key holding the profile (errors point at it).
    key: &'f str,
    table: &'f std::collections::BTreeMap<String, Value>,
}

impl ProfileTable for Table<'_, '_> {
    type Error = Diagnostic;

    fn keys(&self) -> Vec<String> {
        self.table.keys().filter(|k| *k != "kind").cloned().collect()
    }

    fn number(&mut self, field: &'static str) -> Result<Option<f64>, Diagnostic> {
        self.table.get(field).map(|v| self.fields.number_of(self.key, v)).transpose()
    }

    fn points(&mut self, field: &'static str) -> Result<Option<Vec<(f64, f64)>>, Diagnostic> {
        let f = self.fields;
        let at = f.span(self.key);
        let Some(v) = self.table.get(field) else { return Ok(None) };
        let Value::Array(pts) = v else {
            return Err(f.model.diag(&at, "a piecewise_linear profile needs points = [[t, u], …]"));
        };
        pts.iter()
            .map(|p| match p {
                Value::Array(xy) => match xy.as_slice() {
                    [t, u] => Ok((f.number_of(self.key, t)?, f.number_of(self.key, u)?)),
                    _ => Err(f.model.diag(&at, "each point is [t, u]")),
                },
                _ => Err(f.model.diag(&at, "each point is [t, u]")),
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }
}

impl Fields<'_> {
    /// The profile under `key`: a number or a parameter (a constant), or a profile table.
    pub(super) fn profile(&self, key: &str) -> Result<Profile, Diagnostic> {
        let v = self.get(key).ok_or_else(|| self.missing(key))?;
        let t = match v {
            Value::Number(_) | Value::Text(_) => return Ok(Profile::constant(self.number_of(key, v)?)),
            Value::Table(t) => t,
            _ => {
                return Err(self
                    .model
                    .diag(&self.span(key), format!("`{key}` must be a number, a parameter or a profile table")));
            }
        };
        let kinds = profile_kind_names().join(", ");
        let Some(Value::Text(kind)) = t.get("kind") else {
            return Err(self
                .model
                .diag(&self.span(key), format!("profile `{key}` of '{}' needs kind = \"…\"", self.el.name))
                .help(format!("kinds: {kinds}")));
        };
        let at = self.span(key);
        Profile::from_fields(kind, &mut Table { fields: self, key, table: t }).map_err(|e| match e {
            ProfileSchemaError::UnknownKind { kind } => {
                let d = self.model.diag(&at, format!("unknown profile kind '{kind}'"));
                match nearest(&kind, profile_kind_names()) {
                    Some(k) => d.help(format!("did you mean '{k}'? (kinds: {kinds})")),
                    None => d.help(format!("kinds: {kinds}")),
                }
            }
            ProfileSchemaError::UnknownField { kind, field } => self
                .model
                .diag(&at, format!("unknown field `{field}` in the {} profile of '{}'", kind.name, self.el.name))
                .help(format!("allowed: kind, {}", kind.field_names().join(", "))),
            ProfileSchemaError::Missing { kind, field } if field.name == "points" => {
                self.model.diag(&at, format!("a {} profile needs points = [[t, u], …]", kind.name))
            }
            ProfileSchemaError::Missing { kind, field } => self
                .model
                .diag(&at, format!("profile `{key}` ({}) of '{}' needs `{}`", kind.name, self.el.name, field.name)),
            ProfileSchemaError::Value(d) => d,
        })
    }
}
