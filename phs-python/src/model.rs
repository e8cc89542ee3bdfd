//! `phs.Model`: a model read from a file or a string, or built element by element; its
//! parameters set by name; compiled (`check`) and simulated (`simulate`).

use std::path::PathBuf;

use phs_cli::Stop;
use phs_model::Model;
use phs_solvers::{Columns, Simulation, SolverError};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::columns::ColumnSink;
use crate::errors::{Interrupted, SimulationError, model_error, setup_error, with_attribute};
use crate::options::{Keywords, run_options};
use crate::run::Run;
use crate::system::System;
use crate::value::to_value;

/// A model: what a model file describes (elements, bonds, links, parts, parameters,
/// `[simulation]`), read from a file or a string, or built element by element.
#[pyclass(name = "Model", module = "phs._native")]
#[derive(Debug, Clone)]
pub(crate) struct PyModel {
    pub(crate) model: Model,
}

#[pymethods]
impl PyModel {
    /// An empty model called `name`, to be built with `element`, `bond`, `link`,
    /// `parameter` and `subsystem` (or the `add_<type>` methods).
    #[new]
    #[pyo3(signature = (name = "model"))]
    fn new(name: &str) -> Self {
        Self { model: Model::new(name) }
    }

    /// Reads a model file (and the part files it includes); a mistake raises `ModelError` with
    /// its file, line and column.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Model::from_file(&path).map(|model| Self { model }).map_err(|d| model_error(py, &d))
    }

    /// Parses model text; `file` names it in messages and anchors relative part paths.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_str(py: Python<'_>, text: &str, file: &str) -> PyResult<Self> {
        Model::from_toml(text, file).map(|model| Self { model }).map_err(|d| model_error(py, &d))
    }

    /// The model's name (None when the file gives none).
    #[getter]
    fn name(&self) -> Option<String> {
        self.model.name.clone()
    }

    /// The model's own parameters and their values (a copy: change them with `set`).
    #[getter]
    fn parameters(&self) -> std::collections::BTreeMap<String, f64> {
        self.model.parameters.clone()
    }

    /// Sets a parameter (`k`), a part's (`ctrl.k_co`) or an element's numeric field
    /// (`spring.stiffness`), as `phs … --set NAME=VALUE` does; returns the model. A value
    /// outside the parameter's `min`/`max` raises here; the file's requirements between
    /// parameters (`[[require]]`) are checked when the model is built (`simulate`, `check`,
    /// `controller`), so related values can be set in either order.
    fn set<'py>(slf: Bound<'py, Self>, name: &str, value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Self>> {
        let v: f64 = crate::options::number(value).ok_or_else(|| {
            PyTypeError::new_err(format!(
                "set({name:?}, {}): the value must be a number",
                crate::options::short_repr(value)
            ))
        })?;
        slf.borrow_mut().model.set(name, v).map_err(|e| PyValueError::new_err(format!("set({name:?}, {v:?}): {e}")))?;
        Ok(slf)
    }

    /// Adds a parameter with its value (or gives one the model has a new value, within its
    /// declared `min`/`max`); returns the model.
    fn parameter<'py>(slf: Bound<'py, Self>, name: &str, value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Self>> {
        let value = crate::options::number(value).ok_or_else(|| {
            PyTypeError::new_err(format!(
                "parameter({name:?}, {}): the value must be a number",
                crate::options::short_repr(value)
            ))
        })?;
        if !value.is_finite() {
            return Err(PyValueError::new_err(format!("parameter({name:?}, {value:?}): not a finite number")));
        }
        if let Some(why) = slf.borrow().model.parameter_info.get(name).and_then(|i| i.violation(value)) {
            return Err(PyValueError::new_err(format!(
                "parameter({name:?}, {value:?}): {why} (its declaration's bounds)"
            )));
        }
        slf.borrow_mut().model.parameters.insert(name.to_owned(), value);
        Ok(slf)
    }

    /// Adds a requirement between parameters (as a file's `[[require]]`): `condition`, an
    /// expression of the parameters that must be true (`"H0 > epsilon"`), checked when the
    /// model is built; `message` says why. Returns the model.
    #[pyo3(signature = (condition, message = None))]
    fn require<'py>(slf: Bound<'py, Self>, condition: &str, message: Option<String>) -> Bound<'py, Self> {
        slf.borrow_mut().model.requirements.push(phs_model::Requirement::new(condition, message));
        slf
    }

    /// The requirements between parameters, as `(condition, message)` pairs (message None
    /// when it has none).
    #[getter]
    fn requirements(&self) -> Vec<(String, Option<String>)> {
        self.model.requirements.iter().map(|r| (r.condition.clone(), r.message.clone())).collect()
    }

    /// Adds an element of type `type` (`phs.types()` lists them) with its fields as keywords
    /// (`mass=1.0`, `H="0.5*k*q^2"`, `value={"kind": "step", "time": 0.0, "after": 1.0}`);
    /// the fields are checked against the type's declaration when the model is compiled.
    #[pyo3(signature = (name, r#type, **fields))]
    fn element<'py>(
        slf: Bound<'py, Self>,
        name: &str,
        r#type: &str,
        fields: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, Self>> {
        let mut values = Vec::new();
        if let Some(f) = fields {
            for (k, v) in f.iter() {
                let key: String = k.extract()?;
                let value = to_value(name, &key, &v)?;
                values.push((key, value));
            }
        }
        let pairs: Vec<(&str, phs_model::Value)> = values.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        Ok(build(slf, |m| m.element(name, r#type, &pairs)))
    }

    /// Adds a power bond from `source` to `target` (`"elem"` or `"elem.port"`); returns the model.
    fn bond<'py>(slf: Bound<'py, Self>, source: &str, target: &str) -> Bound<'py, Self> {
        build(slf, |m| m.bond(source, target))
    }

    /// Adds a signal link (`"v.flow"` → `"law.v"`); returns the model.
    fn link<'py>(slf: Bound<'py, Self>, source: &str, target: &str) -> Bound<'py, Self> {
        build(slf, |m| m.link(source, target))
    }

    /// Adds a part definition, used by `element(name, "subsystem", of=name)`; returns the model.
    fn subsystem<'py>(slf: Bound<'py, Self>, name: &str, part: &Bound<'py, PyModel>) -> PyResult<Bound<'py, Self>> {
        if part.is(&slf) {
            return Err(PyValueError::new_err(format!(
                "subsystem({name:?}, …): a model cannot be a part of itself (give it a copy: a new Model, or \
                 Model.from_str(model.to_toml()))"
            )));
        }
        let part = part.borrow().model.clone();
        Ok(build(slf, |m| m.subsystem(name, part)))
    }

    /// The model as model-file text (reads back to an equal model).
    fn to_toml(&self) -> String {
        self.model.to_toml()
    }

    /// Compiles the model: the system `ẋ = (J − R)∇H + G u` with its states, inputs, trace
    /// columns and matrices at the initial state; a mistake raises `ModelError`.
    fn check(&self, py: Python<'_>) -> PyResult<System> {
        let sys = self.model.compile().map_err(|d| model_error(py, &d))?;
        System::new(sys)
    }

    /// Simulates the model with its `[simulation]` settings, or these keywords over them:
    /// `t_end`, `dt`, `integrator`, `mode`, `rate`, `max_iterations`, `decimation` (record every
    /// n-th step), `columns` (the trace
    /// columns to keep; all by default) and `watch_ports` (a set of inputs whose passivity
    /// `Run.audit(ports=…)` may check). Returns a `Run`; a failed run raises `SimulationError`
    /// whose `run` holds what was computed, Ctrl-C raises `Interrupted` with the same.
    #[pyo3(signature = (**options))]
    fn simulate(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Run> {
        let mut kw = Keywords::new(options);
        let opts = run_options(py, &self.model, &mut kw)?;
        let columns: Option<Vec<String>> = kw.get("columns", "a list of column names")?;
        let watch: Option<Vec<String>> = kw.get("watch_ports", "a list of input names")?;
        kw.finish("simulate")?;
        if let Some(c) = &columns {
            for (i, name) in c.iter().enumerate() {
                if let Some(first) = c.iter().take(i).position(|n| n == name) {
                    return Err(PyValueError::new_err(format!(
                        "columns: {name:?} is given twice (at {first} and {i})"
                    )));
                }
            }
        }
        let columns = columns.or_else(|| self.model.simulation.as_ref().and_then(|s| s.columns.clone()));
        let sys =
            self.model.compile_with_columns(columns.as_deref().unwrap_or_default()).map_err(|d| model_error(py, &d))?;
        self.model.block_clock(&sys, &opts).map_err(|d| model_error(py, &d))?;
        let selection = match &columns {
            Some(c) => Columns::Only(c.clone()),
            None => Columns::All,
        };
        let setup = |e: SolverError| setup_error(py, &self.model, opts.dt, e);
        let sink = ColumnSink::for_run(&sys, &selection, &opts).map_err(setup)?;
        let mut sim =
            Simulation::with_sink(&sys, &sys.initial_state(), opts, &selection, sink).map_err(|(e, _)| setup(e))?;
        if let Some(w) = &watch {
            let names: Vec<&str> = w.iter().map(String::as_str).collect();
            sim.watch_ports(&names).map_err(|e| PyValueError::new_err(format!("watch_ports: {e}")))?;
        }
        let (result, stop) = drive(py, sim);
        let run = Run::new(py, result, stop.as_ref().map(ToString::to_string))?;
        match stop {
            None => Ok(run),
            Some(stop) => {
                let message = format!(
                    "{stop}\nthe run stopped at t = {} s after {} steps; `run` holds the {} rows up to there",
                    run.final_time, run.steps, run.rows
                );
                let run = Py::new(py, run)?.into_any();
                Err(match stop {
                    Stop::Interrupted => with_attribute::<Interrupted>(py, message, "run", run),
                    Stop::Failed(_) => with_attribute::<SimulationError>(py, message, "run", run),
                })
            }
        }
    }

    /// The model as a part running as a controller at `rate` Hz (`phs.Controller`): its power
    /// ports and signal inputs are the inputs `tick` takes, the ports' efforts and its signal
    /// outputs the commands it returns. `law_rate`: the rate the energy-tank parts sample their
    /// law at (their `law_rate` parameter), the model's own when set, else the tick's;
    /// `integrator`: the step's method (the part's `[simulation]` one by default);
    /// `max_iterations`: Newton's cap per solve (50 by default, at most 1000).
    #[pyo3(signature = (rate, *, law_rate = None, integrator = None, max_iterations = None))]
    fn controller(
        &self,
        py: Python<'_>,
        rate: &Bound<'_, PyAny>,
        law_rate: Option<&Bound<'_, PyAny>>,
        integrator: Option<&str>,
        max_iterations: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<crate::controller::PyController> {
        let rate = crate::controller::hertz("rate", rate)?;
        let law_rate = law_rate.map(|r| crate::controller::hertz("law_rate", r)).transpose()?;
        crate::controller::controller(py, &self.model, rate, law_rate, integrator, max_iterations)
    }

    fn __repr__(&self) -> String {
        format!(
            "phs.Model({}: {} elements, {} bonds, {} parameters)",
            self.model.name.as_deref().map_or("unnamed".to_owned(), |n| format!("{n:?}")),
            self.model.elements.len(),
            self.model.bonds.len(),
            self.model.parameters.len()
        )
    }
}

/// One step of building: the model's builder method `f` applied in place; returns the model,
/// so that the Python calls chain.
fn build<'py>(slf: Bound<'py, PyModel>, f: impl FnOnce(Model) -> Model) -> Bound<'py, PyModel> {
    {
        let mut this = slf.borrow_mut();
        this.model = f(std::mem::take(&mut this.model));
    }
    slf
}

/// How often a run looks for Ctrl-C: Python's signal handlers run only while it holds the
/// interpreter, so the run takes it back this often (a few microseconds each time).
pub(crate) const SIGNAL_CHECK: std::time::Duration = std::time::Duration::from_millis(50);

/// Runs `sim` to its end without holding the interpreter, taking it back every
/// [`SIGNAL_CHECK`] to run Python's signal handlers; returns what was computed and why it
/// stopped early, if it did.
fn drive(
    py: Python<'_>,
    mut sim: Simulation<'_, ColumnSink>,
) -> (phs_solvers::SimulationResult<ColumnSink>, Option<Stop>) {
    let stop = py.detach(|| {
        let mut last = std::time::Instant::now();
        let mut k = 0u32;
        while !sim.is_finished() {
            if let Err(e) = sim.step() {
                return Some(Stop::Failed(e));
            }
            k = k.wrapping_add(1);
            if k.is_multiple_of(256) && last.elapsed() >= SIGNAL_CHECK {
                last = std::time::Instant::now();
                if Python::attach(|py| py.check_signals()).is_err() {
                    return Some(Stop::Interrupted);
                }
            }
        }
        None
    });
    match stop {
        Some(s) => (sim.finish(), Some(s)),
        None => match sim.try_finish() {
            Ok(r) => (r, None),
            Err(f) => (f.partial, Some(Stop::Failed(f.error))),
        },
    }
}
