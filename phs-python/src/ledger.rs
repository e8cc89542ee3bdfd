//! `phs.Ledger` and `phs.Audit`: the energy books of a run and their verdict, as Python
//! objects with the numbers as attributes and the tables as their `str`.

use phs_solvers::{Audit, Ledger};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A value serialised by serde, as Python objects (through `json`: dicts, lists, floats).
fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The energy ledger of a run: what each storage holds, what each dissipator dissipated, what
/// each input supplied and what each transformer and gyrator routed (joules).
#[pyclass(name = "Ledger", module = "phs._native", frozen)]
pub(crate) struct PyLedger {
    ledger: Ledger,
}

impl PyLedger {
    pub(crate) fn new(ledger: Ledger) -> Self {
        Self { ledger }
    }
}

#[pymethods]
impl PyLedger {
    /// Per element, a dict: `kind` (`storage`, `dissipator`, `input`, `two-port`, `part`) and
    /// `stored` (the change of its energy), `dissipated`, `supplied` (positive into the system)
    /// and `routed` (net of the two directions); a storage also has `initial` and `final`, a
    /// two-port `through` (what it carried either way).
    #[getter]
    fn elements<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        let entry = |kind: &str, stored: f64, dissipated: f64, supplied: f64, routed: f64| -> PyResult<_> {
            let d = PyDict::new(py);
            d.set_item("kind", kind)?;
            d.set_item("stored", stored)?;
            d.set_item("dissipated", dissipated)?;
            d.set_item("supplied", supplied)?;
            d.set_item("routed", routed)?;
            Ok(d)
        };
        let l = &self.ledger;
        for s in &l.storage {
            let d = entry("storage", s.last - s.initial, 0.0, 0.0, 0.0)?;
            d.set_item("initial", s.initial)?;
            d.set_item("final", s.last)?;
            out.set_item(&s.element, d)?;
        }
        for f in &l.dissipators {
            out.set_item(&f.name, entry("dissipator", 0.0, f.energy, 0.0, 0.0)?)?;
        }
        for f in &l.inputs {
            out.set_item(&f.name, entry("input", 0.0, 0.0, f.energy, 0.0)?)?;
        }
        for m in &l.two_ports {
            let d = entry("two-port", m.net, 0.0, 0.0, m.routed)?;
            d.set_item("through", m.through)?;
            out.set_item(&m.element, d)?;
        }
        for s in &l.subsystems {
            out.set_item(&s.instance, entry("part", s.stored_change, s.dissipated, s.supplied, 0.0)?)?;
        }
        Ok(out)
    }

    /// Energy stored at the start (J).
    #[getter]
    fn initial_energy(&self) -> f64 {
        self.ledger.initial_energy
    }
    /// Energy stored at the end (J).
    #[getter]
    fn final_energy(&self) -> f64 {
        self.ledger.final_energy()
    }
    /// Energy supplied by the inputs, net (J).
    #[getter]
    fn supplied(&self) -> f64 {
        self.ledger.total_supplied()
    }
    /// Energy dissipated (J).
    #[getter]
    fn dissipated(&self) -> f64 {
        self.ledger.total_dissipated()
    }
    /// The largest `|ΔH + D − S|` of a step (J).
    #[getter]
    fn max_abs_residual(&self) -> f64 {
        self.ledger.max_abs_residual()
    }
    /// Steps booked.
    #[getter]
    fn steps(&self) -> usize {
        self.ledger.n_steps
    }
    /// The names of the inputs driven from outside (the ports of the default audit).
    #[getter]
    fn ports(&self) -> Vec<String> {
        self.ledger.inputs.iter().filter(|i| !i.internal).map(|i| i.name.clone()).collect()
    }

    /// The whole ledger as plain Python data (dicts, lists, floats), as serialised to JSON.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.ledger)
    }

    /// The per-element table the command prints.
    fn __str__(&self) -> String {
        self.ledger.table()
    }

    fn __repr__(&self) -> String {
        format!(
            "phs.Ledger({} steps: initial {:e} J, final {:e} J, supplied {:e} J, dissipated {:e} J)",
            self.ledger.n_steps,
            self.ledger.initial_energy,
            self.ledger.final_energy(),
            self.ledger.total_supplied(),
            self.ledger.total_dissipated()
        )
    }
}

/// The verdict of an energy audit: `ok` when balanced and passive; `findings` says what failed.
#[pyclass(name = "Audit", module = "phs._native", frozen)]
pub(crate) struct PyAudit {
    audit: Audit,
}

impl PyAudit {
    pub(crate) fn new(audit: Audit) -> Self {
        Self { audit }
    }
}

#[pymethods]
impl PyAudit {
    /// Balanced and passive.
    #[getter]
    fn ok(&self) -> bool {
        self.audit.ok()
    }
    /// Every step's residual within the tolerance.
    #[getter]
    fn balanced(&self) -> bool {
        self.audit.balanced
    }
    /// No energy created by the system or any element or part, and every storage bounded below.
    #[getter]
    fn passive(&self) -> bool {
        self.audit.passive
    }
    /// The largest step residual relative to the energy scale.
    #[getter]
    fn max_rel_residual(&self) -> f64 {
        self.audit.max_rel_residual
    }
    /// The largest step residual (J).
    #[getter]
    fn max_abs_residual(&self) -> f64 {
        self.audit.max_abs_residual
    }
    /// The energy scale the tolerance is relative to (J).
    #[getter]
    fn energy_scale(&self) -> f64 {
        self.audit.energy_scale
    }
    /// The relative tolerance used.
    #[getter]
    fn tolerance(&self) -> f64 {
        self.audit.tolerance
    }
    /// What failed: one dict per finding (`kind` and its numbers) with its sentence as `message`.
    #[getter]
    fn findings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for f in &self.audit.findings {
            let d = to_python(py, f)?;
            d.set_item("message", f.to_string())?;
            list.append(d)?;
        }
        Ok(list)
    }
    fn __bool__(&self) -> bool {
        self.audit.ok()
    }
    /// The ledger's table and the verdict, as `phs audit` prints them.
    fn __str__(&self) -> String {
        self.audit.to_string()
    }
    fn __repr__(&self) -> String {
        format!(
            "phs.Audit(ok={}, balanced={}, passive={}, {} findings, max_rel_residual={:e})",
            if self.audit.ok() { "True" } else { "False" },
            if self.audit.balanced { "True" } else { "False" },
            if self.audit.passive { "True" } else { "False" },
            self.audit.findings.len(),
            self.audit.max_rel_residual
        )
    }
}
