//! # phs-python: phs from Python
//!
//! The extension module `phs._native` of the Python package `phs` (built into a wheel by
//! maturin; `python/phs/` is the package around it). It binds the facade's model language and
//! simulation, nothing of its own:
//!
//! * `model.rs`: `phs.Model` (from a file, from text, or built element by element), `set`,
//!   `check`, `simulate` (the interpreter released during the run, Ctrl-C handled);
//! * `run.rs`: `phs.Run` (the trace as numpy arrays: one column-major buffer, `columns.rs`,
//!   moved into numpy without a copy), the audit and the assertions, whose messages are
//!   `phs_solvers`'s;
//! * `ledger.rs`: `phs.Ledger` and `phs.Audit`;
//! * `system.rs`: `phs.System`, the compiled model with `J`, `R`, `G`, `Q` as arrays;
//! * `sweep.rs`: `phs.sweep`, the runner of `phs sweep`;
//! * `controller.rs`: `phs.Controller` (`Model.controller(rate)`), a part ticked as the
//!   runtime's controller;
//! * `errors.rs`: the exceptions, `ModelError` with file, line, column and help;
//! * `options.rs`, `value.rs`: keyword arguments and field values read from Python;
//! * `element_types` (here): the element registry, from which `python/phs/` generates one
//!   `add_<type>` builder method per element type.
//!
//! Its tests are the pytest suite in `phs-python/tests/`, run by `.ci/run` against the wheel.
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

mod columns;
mod controller;
mod errors;
mod ledger;
mod model;
mod options;
mod run;
mod sweep;
mod system;
mod value;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Every element type of the model-file language, from the one registry the reader builds
/// with: a list of dicts with `name`, `summary`, `fields` (each `name`, `unit`, `default`
/// (None when required), `doc`), `ports`, `inputs`, `outputs`, `states`, `example` and `description` (what `phs types NAME` prints).
#[pyfunction]
fn element_types(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for t in phs_model::types::all() {
        let d = PyDict::new(py);
        d.set_item("name", t.name)?;
        d.set_item("summary", t.summary)?;
        let fields = PyList::empty(py);
        for f in t.fields {
            let fd = PyDict::new(py);
            fd.set_item("name", f.name)?;
            fd.set_item("unit", f.unit)?;
            fd.set_item("default", f.default)?;
            fd.set_item("doc", f.doc_text())?;
            fields.append(fd)?;
        }
        d.set_item("fields", fields)?;
        d.set_item("ports", t.ports.to_vec())?;
        d.set_item("inputs", t.inputs.to_vec())?;
        d.set_item("outputs", t.outputs.to_vec())?;
        d.set_item("states", t.states.to_vec())?;
        d.set_item("example", t.example)?;
        d.set_item("description", phs_model::types::describe(t))?;
        list.append(d)?;
    }
    Ok(list)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<model::PyModel>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<system::System>()?;
    m.add_class::<run::Run>()?;
    m.add_class::<ledger::PyLedger>()?;
    m.add_class::<ledger::PyAudit>()?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(element_types, m)?)?;
    m.add("AUDIT_TOLERANCE", phs_solvers::AUDIT_TOLERANCE)?;
    m.add("PhsError", py.get_type::<errors::PhsError>())?;
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add("AuditError", py.get_type::<errors::AuditError>())?;
    m.add("Interrupted", py.get_type::<errors::Interrupted>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
