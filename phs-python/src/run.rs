//! `phs.Run`: a simulation's trace (a dict of numpy arrays), its energy ledger, a summary, and
//! the audit with the assertions of `phs_solvers` (the same verdicts, the same messages).

use phs_solvers::{AUDIT_TOLERANCE, Ledger, Method, SimulationResult};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::columns::ColumnSink;
use crate::errors::{AuditError, with_attribute};
use crate::ledger::{PyAudit, PyLedger};

/// A finished (or stopped) simulation.
#[pyclass(name = "Run", module = "phs._native", frozen)]
pub(crate) struct Run {
    trace: Py<PyDict>,
    columns: Vec<String>,
    ledger: Ledger,
    method: Method,
    dt: f64,
    final_state: Vec<f64>,
    #[pyo3(get)]
    pub(crate) final_time: f64,
    /// Steps taken.
    #[pyo3(get)]
    pub(crate) steps: usize,
    /// Rows recorded.
    #[pyo3(get)]
    pub(crate) rows: usize,
    /// What stopped the run early (None when it reached its end).
    #[pyo3(get)]
    error: Option<String>,
}

impl Run {
    pub(crate) fn new(py: Python<'_>, r: SimulationResult<ColumnSink>, error: Option<String>) -> PyResult<Self> {
        let rows = phs_solvers::Sink::rows(&r.trace);
        let columns = r.trace.names.clone();
        let trace = r.trace.into_dict(py)?.unbind();
        Ok(Self {
            trace,
            columns,
            method: r.options.method,
            dt: r.options.dt,
            // the steps booked (a failed step is not one)
            steps: r.ledger.n_steps,
            ledger: r.ledger,
            final_state: r.final_state,
            final_time: r.final_time,
            rows,
            error,
        })
    }

    fn audit_of(&self, ports: Option<&[String]>, closed: bool, tolerance: f64) -> PyResult<phs_solvers::Audit> {
        if !phs_solvers::AUDIT_TOLERANCE_RANGE.contains(&tolerance) {
            return Err(PyValueError::new_err(format!(
                "tolerance={tolerance:?}: must be a number in [1e-16, 1) (relative to the run's energy scale)"
            )));
        }
        match (ports, closed) {
            (Some(_), true) => Err(PyValueError::new_err("ports and closed=True: give one (closed means no port)")),
            (None, false) => Ok(self.ledger.audit(tolerance)),
            (None, true) => Ok(self.ledger.audit_wrt(tolerance, &[]).unwrap_or_else(|| self.ledger.audit(tolerance))),
            (Some(p), false) => {
                let names: Vec<&str> = p.iter().map(String::as_str).collect();
                let known: Vec<&str> = self.ledger.inputs.iter().map(|i| i.name.as_str()).collect();
                if let Some(bad) = names.iter().find(|n| !known.contains(n)) {
                    let hint = phs_model::did_you_mean(bad, known.iter().copied());
                    return Err(PyValueError::new_err(format!(
                        "ports: no input '{bad}'{hint}; inputs: {}",
                        if known.is_empty() { "none".to_owned() } else { known.join(", ") }
                    )));
                }
                self.ledger.audit_wrt(tolerance, &names).ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "passivity w.r.t. {names:?} was not tracked: simulate(watch_ports={names:?}) before the audit \
                         (no port and all inputs are always tracked)"
                    ))
                })
            }
        }
    }

    fn fail(&self, py: Python<'_>, message: String, audit: phs_solvers::Audit) -> PyResult<()> {
        let audit = Py::new(py, PyAudit::new(audit))?.into_any();
        Err(with_attribute::<AuditError>(py, message, "audit", audit))
    }
}

#[pymethods]
impl Run {
    /// The trace: column name → 1-D float64 numpy array (one value per recorded row), in the
    /// order of `columns`. The arrays are the run's own memory (no copy was made).
    #[getter]
    fn trace(&self, py: Python<'_>) -> Py<PyDict> {
        self.trace.clone_ref(py)
    }

    /// The trace's column names, in order (`t` first).
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.columns.clone()
    }

    /// The column `name` (`run["mass.p"]` is `run.trace["mass.p"]`), or a KeyError that names
    /// the nearest column.
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match self.trace.bind(py).get_item(name)? {
            Some(v) => Ok(v),
            None => {
                let hint = phs_model::did_you_mean(name, self.columns.iter().map(String::as_str));
                Err(pyo3::exceptions::PyKeyError::new_err(format!("no column '{name}' in the trace{hint}")))
            }
        }
    }

    /// The last state reached, in the order of `System.states`.
    #[getter]
    fn final_state<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        numpy::PyArray1::from_slice(py, &self.final_state)
    }

    /// The energy ledger: per element what it stored, dissipated, supplied or routed.
    #[getter]
    fn ledger(&self) -> PyLedger {
        PyLedger::new(self.ledger.clone())
    }

    /// The run in numbers: final time, steps, rows, method, dt, the energies and the audit's
    /// verdict at the default tolerance.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let a = self.ledger.audit(AUDIT_TOLERANCE);
        let d = PyDict::new(py);
        d.set_item("final_time", self.final_time)?;
        d.set_item("steps", self.steps)?;
        d.set_item("rows", self.rows)?;
        d.set_item("integrator", self.method.name())?;
        d.set_item("dt", self.dt)?;
        d.set_item("initial_energy", self.ledger.initial_energy)?;
        d.set_item("final_energy", self.ledger.final_energy())?;
        d.set_item("supplied", self.ledger.total_supplied())?;
        d.set_item("dissipated", self.ledger.total_dissipated())?;
        d.set_item("max_abs_residual", a.max_abs_residual)?;
        d.set_item("max_rel_residual", a.max_rel_residual)?;
        d.set_item("balanced", a.balanced)?;
        d.set_item("passive", a.passive)?;
        d.set_item("error", self.error.clone())?;
        Ok(d)
    }

    /// The energy audit: balance and passivity with respect to every input driven from
    /// outside (the default), the inputs `ports` only (watched with `simulate(watch_ports=…)`,
    /// unless they are all of them), or none (`closed=True`).
    #[pyo3(signature = (ports = None, closed = false, tolerance = None))]
    fn audit(
        &self,
        ports: Option<&Bound<'_, PyAny>>,
        closed: bool,
        tolerance: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyAudit> {
        let tolerance = match tolerance {
            Some(t) if !t.is_none() => {
                crate::options::real_arg("tolerance", t, "a number in [1e-16, 1) (relative to the run's energy scale)")?
            }
            _ => AUDIT_TOLERANCE,
        };
        let ports = crate::options::names_arg("ports", ports)?;
        self.audit_of(ports.as_deref(), closed, tolerance).map(PyAudit::new)
    }

    /// Raises `AuditError` (an `AssertionError`) unless the run is passive: with respect to
    /// every input, or to `ports` alone; the message is `phs_solvers::assert_passive`'s.
    #[pyo3(signature = (ports = None))]
    fn assert_passive(&self, py: Python<'_>, ports: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let ports = crate::options::names_arg("ports", ports)?;
        let audit = self.audit_of(ports.as_deref(), false, AUDIT_TOLERANCE)?;
        if audit.passive {
            return Ok(());
        }
        let message = match &ports {
            None => format!("passivity violated ({}):\n{audit}", self.method),
            Some(p) => format!("passivity w.r.t. {p:?} violated ({}):\n{audit}", self.method),
        };
        self.fail(py, message, audit)
    }

    /// Raises `AuditError` unless every step's residual `|ΔH + D − S|` is at most `rel_tol`
    /// times the run's energy scale (`phs_solvers::assert_power_balance`).
    fn assert_power_balance(&self, py: Python<'_>, rel_tol: &Bound<'_, PyAny>) -> PyResult<()> {
        let rel_tol = crate::options::real_arg(
            "rel_tol",
            rel_tol,
            "a number in [1e-16, 1) (relative to the run's energy scale)",
        )?;
        let audit = self.audit_of(None, false, rel_tol)?;
        if audit.balanced {
            return Ok(());
        }
        let message = format!("power balance violated ({}):\n{audit}", self.method);
        self.fail(py, message, audit)
    }

    /// Raises `AuditError` if anything was supplied from outside: passivity with respect to
    /// no port (`phs_solvers::assert_no_external_supply`).
    fn assert_no_external_supply(&self, py: Python<'_>) -> PyResult<()> {
        let audit = self.audit_of(None, true, AUDIT_TOLERANCE)?;
        if audit.passive {
            return Ok(());
        }
        let message = format!("passivity w.r.t. [] violated ({}):\n{audit}", self.method);
        self.fail(py, message, audit)
    }

    fn __repr__(&self) -> String {
        let state = match &self.error {
            None => "finished".to_owned(),
            Some(e) => format!("stopped: {}", e.lines().next().unwrap_or_default()),
        };
        format!(
            "phs.Run({} step{} of {} to t = {} s, {} rows × {} columns, {state})",
            self.steps,
            if self.steps == 1 { "" } else { "s" },
            self.method,
            self.final_time,
            self.rows,
            self.columns.len()
        )
    }
}
