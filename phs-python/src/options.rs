//! Keyword arguments of `simulate` and `sweep`: the model's `[simulation]` with the keywords'
//! overrides, checked by the one validation the library uses
//! ([`SimulationOptions::schedule`]). An unknown keyword is an error that lists the known ones
//! (with a spelling suggestion), never silently ignored; a bad value names its keyword.

use phs_model::Model;
use phs_solvers::{Method, SignalMode, SimulationOptions, SolverError};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::model_error;

/// A keyword dictionary being read: each key is taken once, and what is left is an error.
pub(crate) struct Keywords<'py> {
    dict: Option<Bound<'py, PyDict>>,
    taken: Vec<&'static str>,
}

impl<'py> Keywords<'py> {
    pub(crate) fn new(dict: Option<&Bound<'py, PyDict>>) -> Self {
        Self { dict: dict.cloned(), taken: Vec::new() }
    }

    /// The value of `key` (None when absent or None), converted to `T`; a value of the wrong
    /// type names the keyword.
    pub(crate) fn get<T: for<'a> FromPyObject<'a, 'py>>(
        &mut self,
        key: &'static str,
        what: &str,
    ) -> PyResult<Option<T>> {
        self.taken.push(key);
        let Some(d) = &self.dict else { return Ok(None) };
        match d.get_item(key)? {
            None => Ok(None),
            Some(v) if v.is_none() => Ok(None),
            // no keyword is a bool, and a bool (Python's or numpy's) converts to 1 or 0 as
            // readily as an int: `t_end=True` would run for a second
            Some(v) if v.is_instance_of::<pyo3::types::PyBool>() || is_numpy_bool(&v) => {
                Err(PyTypeError::new_err(format!("{key}={}: must be {what}, not a bool", short_repr(&v))))
            }
            // an int too large for its type is a value out of range, not a wrong type
            Some(v) if v.is_instance_of::<pyo3::types::PyInt>() && v.extract::<T>().is_err() => {
                Err(PyValueError::new_err(format!("{key}={}: out of range (must be {what})", short_repr(&v))))
            }
            Some(v) => v
                .extract::<T>()
                .map(Some)
                .map_err(|_| PyTypeError::new_err(format!("{key}={}: must be {what}", short_repr(&v)))),
        }
    }

    /// An error for the first keyword that was not taken, with the known ones.
    pub(crate) fn finish(self, function: &str) -> PyResult<()> {
        let Some(d) = &self.dict else { return Ok(()) };
        for key in d.keys() {
            let key: String = key.extract()?;
            if !self.taken.contains(&key.as_str()) {
                let hint = phs_model::did_you_mean(&key, self.taken.iter().copied());
                return Err(PyTypeError::new_err(format!(
                    "{function}() got an unexpected keyword argument '{key}'{hint}; its keywords: {}",
                    self.taken.join(", ")
                )));
            }
        }
        Ok(())
    }
}

/// A whole-number keyword that must be at least 1 (`decimation`, `max_iterations`, `jobs` ≥ 0
/// aside): a smaller one is a `ValueError` naming it.
pub(crate) fn at_least_one(key: &str, n: i64) -> PyResult<usize> {
    usize::try_from(n)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| PyValueError::new_err(format!("{key}={n}: must be at least 1")))
}

/// A number from Python (a measurement, a rate, a parameter's value): a float or an int, not a
/// bool (which Python counts as an int), nor numpy's (`numpy.bool_`, `numpy.bool`), which
/// converts to a float as readily.
pub(crate) fn number(v: &Bound<'_, PyAny>) -> Option<f64> {
    if v.is_instance_of::<pyo3::types::PyBool>() || is_numpy_bool(v) { None } else { v.extract().ok() }
}

/// A numpy boolean scalar, or an array of them (its `dtype.kind` is `'b'`).
pub(crate) fn is_numpy_bool(v: &Bound<'_, PyAny>) -> bool {
    let scalar = v.get_type().name().is_ok_and(|n| n.to_str().is_ok_and(|n| n == "bool_" || n == "bool"));
    scalar
        || v.getattr("dtype")
            .and_then(|d| d.getattr("kind"))
            .is_ok_and(|k| k.extract::<String>().is_ok_and(|k| k == "b"))
}

/// A list of names given as `key=…` (`ports=["force.e"]`); `None` for None. A string alone is
/// refused: it is a sequence of letters, not of names.
pub(crate) fn names_arg(key: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<String>>> {
    let Some(v) = v.filter(|v| !v.is_none()) else { return Ok(None) };
    if v.is_instance_of::<pyo3::types::PyString>() {
        let r = short_repr(v);
        return Err(PyTypeError::new_err(format!("{key}={r}: a list of names, not a string ({key}=[{r}])")));
    }
    v.extract().map(Some).map_err(|_| PyTypeError::new_err(format!("{key}={}: must be a list of names", short_repr(v))))
}

/// Numbers given as `key` (a state `x`): a list, a tuple or an array of numbers, none a bool.
pub(crate) fn numbers_arg(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    numbers(v)
        .ok_or_else(|| PyTypeError::new_err(format!("{key}={}: must be a list (or array) of numbers", short_repr(v))))
}

/// A list or tuple of numbers item by item ([`number`]: a bool is not one), or an array as
/// floats unless it holds booleans; `None` for anything else (a string).
pub(crate) fn numbers(v: &Bound<'_, PyAny>) -> Option<Vec<f64>> {
    if v.is_instance_of::<pyo3::types::PyString>() || is_numpy_bool(v) {
        return None;
    }
    if v.is_instance_of::<pyo3::types::PyList>() || v.is_instance_of::<pyo3::types::PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract().ok()?;
        return items.iter().map(number).collect();
    }
    v.extract().ok()
}

/// A number given as `key` (a tolerance): not a bool, not a string; `what` says what it must be.
pub(crate) fn real_arg(key: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    number(v).ok_or_else(|| PyTypeError::new_err(format!("{key}={}: must be {what}", short_repr(v))))
}

/// A whole number given as `key` (`jobs`): an int, not a bool or a float.
pub(crate) fn whole_arg(key: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<i64> {
    if v.is_instance_of::<pyo3::types::PyBool>() || !v.is_instance_of::<pyo3::types::PyInt>() {
        return Err(PyTypeError::new_err(format!("{key}={}: must be {what}", short_repr(v))));
    }
    v.extract().map_err(|_| PyValueError::new_err(format!("{key}={}: out of range (must be {what})", short_repr(v))))
}

/// `repr(v)`, at most 60 characters.
pub(crate) fn short_repr(v: &Bound<'_, PyAny>) -> String {
    let r = v.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    if r.chars().count() > 60 { format!("{}…", r.chars().take(60).collect::<String>()) } else { r }
}

/// The run's options: the model's `[simulation]` (defaults where it has none) with the
/// keywords `t_end`, `dt`, `integrator`, `mode`, `rate`, `max_iterations` and `decimation` (record
/// every n-th step) over it.
pub(crate) fn run_options(py: Python<'_>, model: &Model, kw: &mut Keywords<'_>) -> PyResult<SimulationOptions> {
    let mut o = model.simulation_options().map_err(|d| model_error(py, &d))?;
    let t_end: Option<f64> = kw.get("t_end", "a number of seconds")?;
    let dt: Option<f64> = kw.get("dt", "a number of seconds")?;
    let integrator: Option<String> = kw.get("integrator", "an integrator's name")?;
    let mode: Option<String> = kw.get("mode", "'continuous' or 'sampled'")?;
    let rate: Option<f64> = kw.get("rate", "a number of hertz")?;
    let max_iterations = kw
        .get::<i64>("max_iterations", "a whole number ≥ 1")?
        .map(|n| at_least_one("max_iterations", n))
        .transpose()?;
    let decimation =
        kw.get::<i64>("decimation", "a whole number ≥ 1")?.map(|n| at_least_one("decimation", n)).transpose()?;
    if let Some(t) = t_end {
        o.t_end = t;
    }
    if let Some(dt) = dt {
        o.dt = dt;
    }
    if let Some(name) = integrator {
        o.method = name.parse::<Method>().map_err(|e| {
            let hint = phs_model::did_you_mean(&name, Method::ALL.iter().map(|m| m.name()));
            PyValueError::new_err(format!("integrator={name:?}: {e}{hint}"))
        })?;
    }
    if let Some(n) = max_iterations {
        o.max_iterations = n;
    }
    if let Some(n) = decimation {
        o.decimation = n;
    }
    let mode = mode
        .map(|m| m.parse::<SignalMode>().map_err(|e| PyValueError::new_err(format!("mode={m:?}: {e}"))))
        .transpose()?;
    o.mode = o
        .mode
        .overridden(mode, rate)
        .map_err(|r| PyValueError::new_err(format!("rate={r:?}: applies to mode='sampled', not 'continuous'")))?;
    if let Err(e) = o.schedule() {
        let SolverError::InvalidOption { option, value, reason } = &e else {
            return Err(PyValueError::new_err(e.to_string()));
        };
        let given = match option.as_str() {
            "dt" => dt.map(|v| ("dt", v)),
            "t_end" => t_end.map(|v| ("t_end", v)),
            "rate" => rate.map(|v| ("rate", v)),
            _ => None,
        };
        return Err(match given {
            Some((k, v)) => PyValueError::new_err(format!("{k}={v:?}: {reason}")),
            None if t_end.is_some() || dt.is_some() => {
                PyValueError::new_err(format!("with {option} = {value}: {reason} (t_end={t_end:?}, dt={dt:?})"))
            }
            None => match model.simulation_diag(option, &format!("{option} = {value}: {reason}")) {
                Some(d) => model_error(py, &d),
                None => PyValueError::new_err(format!("{option} = {value}: {reason}")),
            },
        });
    }
    Ok(o)
}
