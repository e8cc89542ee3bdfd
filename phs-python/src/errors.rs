//! The Python exceptions: a model file's mistake as `phs.ModelError` with its file, line,
//! column and help; a run that failed as `phs.SimulationError` carrying what it computed; a
//! failed energy assertion as `phs.AuditError`, an `AssertionError` with the Rust assertion's
//! message, so that pytest reports it as a failed `assert`.

use phs_model::Model;
use phs_solvers::SolverError;
use pyo3::exceptions::{PyAssertionError, PyException, PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(phs, PhsError, PyException, "The base of phs's own errors (a model's mistake, a failed run).");
pyo3::create_exception!(
    phs,
    ModelError,
    PhsError,
    "A mistake in a model: `file`, `line` and `column` (1-based) say where (None for a model built in \
     code, and line and column None for a mistake about the file as a whole, such as a missing file), `message` what, `help` what to do (or None), `source_line` the line itself."
);
pyo3::create_exception!(
    phs,
    SimulationError,
    PhsError,
    "A run that stopped before its end (or could not start); `run` holds what it computed (None when it \
     never started)."
);
pyo3::create_exception!(
    phs,
    AuditError,
    PyAssertionError,
    "An energy assertion that failed (`assert_passive`, `assert_power_balance`, …): the message is the Rust \
     assertion's, `audit` the verdict."
);
pyo3::create_exception!(
    phs,
    Interrupted,
    PyKeyboardInterrupt,
    "Ctrl-C during a run or a sweep: `run` (or `rows`) holds what was computed before it."
);

/// A model diagnostic as a `ModelError` whose text is the diagnostic as the command prints it.
/// A model built in code has no file: its error has `file`, `line` and `column` None, and its
/// message names the element.
pub(crate) fn model_error(py: Python<'_>, d: &phs_model::Diagnostic) -> PyErr {
    let built = d.file == "<rust>" && d.source_line.is_empty();
    // about the file as a whole (missing, a directory, not UTF-8): no line to point at
    let placed = !built && d.width > 0;
    let text = if built {
        let help = d.help.as_deref().map_or(String::new(), |h| format!("\n  = help: {h}"));
        format!("error: {} (in a model built in code){help}", d.message)
    } else {
        d.to_string()
    };
    let err = ModelError::new_err(text);
    let value = err.value(py);
    let set = |name: &str, v: Bound<'_, PyAny>| value.setattr(name, v);
    let attrs = (|| -> PyResult<()> {
        set("file", (!built).then(|| d.file.clone()).into_pyobject(py)?)?;
        set("line", placed.then_some(d.line).into_pyobject(py)?)?;
        set("column", placed.then_some(d.column).into_pyobject(py)?)?;
        set("message", d.message.clone().into_pyobject(py)?.into_any())?;
        set("help", d.help.clone().into_pyobject(py)?)?;
        set("source_line", d.source_line.clone().into_pyobject(py)?.into_any())?;
        Ok(())
    })();
    match attrs {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// An exception of type `T` with `message` and the attribute `name` set to `value`.
pub(crate) fn with_attribute<T: pyo3::PyTypeInfo>(
    py: Python<'_>,
    message: String,
    name: &str,
    value: Py<PyAny>,
) -> PyErr {
    let err = PyErr::new::<T, _>(message);
    match err.value(py).setattr(name, value) {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// A run that could not start: a column the trace does not have is the caller's mistake (a
/// `ValueError` with the nearest column), as is an option the run refuses; a model's mistake
/// found at set-up (a block rate, an inconsistent start) is a `ModelError` at its place; the
/// rest a `SimulationError` whose `run` is None.
pub(crate) fn setup_error(py: Python<'_>, model: &Model, dt: f64, e: SolverError) -> PyErr {
    match &e {
        SolverError::UnknownColumn { name, columns } => {
            let hint = phs_model::did_you_mean(name, columns.iter().map(String::as_str));
            PyValueError::new_err(format!(
                "columns: no column '{name}' in the trace{hint}; columns: {}",
                columns.join(", ")
            ))
        }
        SolverError::InvalidOption { .. } | SolverError::TraceTooLarge { .. } => PyValueError::new_err(e.to_string()),
        _ => match model.locate_solver_error(&e, dt) {
            Some(d) => model_error(py, &d),
            None => with_attribute::<SimulationError>(py, e.to_string(), "run", py.None()),
        },
    }
}
