//! Python values as the model language's field values: numbers, strings (a parameter, an
//! expression, a name), booleans, dicts (a profile, a part's `params`) and lists.

use std::collections::BTreeMap;

use phs_model::Value;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};

use crate::options::short_repr;

/// The field `field` of element `element` as a [`Value`]; anything else is a `TypeError` that
/// names both.
pub(crate) fn to_value(element: &str, field: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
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
            let value = to_value(element, &format!("{field}.{key}"), &item)?;
            table.insert(key, value);
        }
        return Ok(Value::Table(table));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items.iter().map(|item| to_value(element, field, item)).collect::<PyResult<_>>().map(Value::Array);
    }
    Err(PyTypeError::new_err(format!(
        "element '{element}', field '{field}' = {}: a field is a number, a string (a parameter or an expression), \
         a bool, a dict (a profile, a part's params) or a list",
        short_repr(v)
    )))
}
