//! Python values as the model language's field values: numbers, strings (a parameter, an
//! expression, a name), booleans, dicts (a profile, a part's `params`) and lists.

use std::collections::BTreeMap;

use phs_model::Value;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};

use crate::options::short_repr;

/// How deep lists and dicts may nest in a field (a matrix is two levels, a list of joint
/// records three): deeper, or a list that holds itself, is refused before the recursion could
/// overflow the interpreter's stack.
const MAX_DEPTH: usize = 32;

/// The field `field` of element `element` as a [`Value`]; anything else is a `TypeError` that
/// names both.
pub(crate) fn to_value(element: &str, field: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    value_at(element, field, v, 0)
}

fn value_at(element: &str, field: &str, v: &Bound<'_, PyAny>, depth: usize) -> PyResult<Value> {
    if depth > MAX_DEPTH {
        // the field as written (a dict's keys were appended on the way down)
        let field = field.split('.').next().unwrap_or(field);
        return Err(PyValueError::new_err(format!(
            "element '{element}', field '{field}': lists and dicts nested more than {MAX_DEPTH} deep (or one that \
             holds itself)"
        )));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    // numpy's booleans convert to a float as readily: they are booleans here too
    if crate::options::is_numpy_bool(v) && !v.hasattr("__len__")? {
        return Ok(Value::Bool(v.is_truthy()?));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Value::Number(x));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(Value::Text(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = BTreeMap::new();
        for (k, item) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("element '{element}', field '{field}': the keys of a table are strings"))
            })?;
            let value = value_at(element, &format!("{field}.{key}"), &item, depth + 1)?;
            table.insert(key, value);
        }
        return Ok(Value::Table(table));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .map(|item| value_at(element, field, item, depth + 1))
            .collect::<PyResult<_>>()
            .map(Value::Array);
    }
    Err(PyTypeError::new_err(format!(
        "element '{element}', field '{field}' = {}: a field is a number, a string (a parameter or an expression), \
         a bool, a dict (a profile, a part's params) or a list",
        short_repr(v)
    )))
}
