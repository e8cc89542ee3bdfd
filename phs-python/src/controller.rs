//! `phs.Controller`: a part run as a controller at a fixed rate (`phs_runtime::Controller`),
//! ticked from Python: a robot's loop, a plant simulated in Python, a log replayed. Made by
//! `Model.controller(rate)`; each `tick` is the runtime's own call, the one the C interface and
//! `phs replay` make.

use numpy::PyArray1;
use phs_model::Model;
use phs_runtime::{Budget, Controller, ControllerOptions, Faults, MAX_ITERATIONS, RuntimeError, sample_law_at};
use phs_solvers::Method;
use pyo3::exceptions::{PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyTuple};

use crate::errors::{model_error, setup_error};
use crate::options::{number, short_repr};

/// A part ticking at a fixed rate. The runtime's controller is not shared between threads (its
/// workspace is its own): the lock only makes the Python object safe to hand between threads,
/// and is never contended by one loop.
#[pyclass(name = "Controller", module = "phs._native", frozen)]
pub(crate) struct PyController {
    ctrl: std::sync::Mutex<Controller>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    storages: Vec<String>,
    rate: f64,
    law_rate: Option<f64>,
}

/// `model` as a controller at `rate`: its `law_rate` (the energy-tank parts') is `law_rate` when
/// given, else the model's own, else (left at 0) the tick's rate.
pub(crate) fn controller(
    py: Python<'_>,
    model: &Model,
    rate: f64,
    law_rate: Option<f64>,
    integrator: Option<&str>,
    max_iterations: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyController> {
    let mut model = model.clone();
    let value_error = |what: String| PyValueError::new_err(what);
    match law_rate {
        Some(r) => {
            model.set(phs_runtime::LAW_RATE, r).map_err(|e| value_error(format!("law_rate={r:?}: {e}")))?;
        }
        None => {
            sample_law_at(&mut model, rate).map_err(|e| value_error(format!("rate={rate:?}: {e}")))?;
        }
    }
    let law_rate = model.parameters.get(phs_runtime::LAW_RATE).copied();
    let method = integrator
        .map(|name| {
            name.parse::<Method>().map_err(|e| {
                let hint = phs_model::did_you_mean(name, Method::ALL.iter().map(|m| m.name()));
                value_error(format!("integrator={name:?}: {e}{hint}"))
            })
        })
        .transpose()?;
    let max_iterations = max_iterations.map_or(Ok(ControllerOptions::at(rate).max_iterations), cap)?;
    let opts = ControllerOptions { method, max_iterations, rate };
    let runtime_error = |e: RuntimeError| match e {
        RuntimeError::Model(d) => model_error(py, &d),
        // (a block's rate that the ticks do not divide is already a located diagnostic)
        RuntimeError::Setup(e) => setup_error(py, &model, 1.0 / rate, e),
        RuntimeError::Rate(_) => value_error(format!("rate={rate:?}: {e}")),
        e => value_error(e.to_string()),
    };
    let ctrl = Controller::from_model(&model, opts).map_err(runtime_error)?;
    let part = ctrl.part();
    let owned = |v: Vec<&str>| v.into_iter().map(str::to_owned).collect();
    Ok(PyController {
        inputs: owned(part.input_names()),
        outputs: owned(part.output_names()),
        storages: owned(part.storages()),
        ctrl: std::sync::Mutex::new(ctrl),
        rate,
        law_rate,
    })
}

/// Newton's cap from Python: a whole number 1 to [`MAX_ITERATIONS`] (not a bool), however large
/// the number given.
fn cap(n: &Bound<'_, PyAny>) -> PyResult<usize> {
    let range = |shown: String| {
        PyValueError::new_err(format!(
            "max_iterations={shown}: must be 1 to {MAX_ITERATIONS} (Newton's cap per solve: a tick's work is bounded)"
        ))
    };
    if n.is_instance_of::<PyBool>() || !n.is_instance_of::<PyInt>() {
        return Err(PyTypeError::new_err(format!("max_iterations={}: must be a whole number", short_repr(n))));
    }
    match n.extract::<i64>() {
        Ok(k) => {
            usize::try_from(k).ok().filter(|k| (1..=MAX_ITERATIONS).contains(k)).ok_or_else(|| range(k.to_string()))
        }
        Err(_) => Err(range(short_repr(n))),
    }
}

/// A rate from Python (`rate=`, `law_rate=`): a number of hertz, not a bool or a string (the
/// controller then checks that it is finite and positive).
pub(crate) fn hertz(what: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    number(v).ok_or_else(|| PyTypeError::new_err(format!("{what}={}: must be a number (Hz)", short_repr(v))))
}

/// The names of the faults set in `bits`, in the order of their bits.
fn fault_names(bits: u32) -> Vec<&'static str> {
    Faults::ALL.iter().filter(|(f, _)| bits & f.bits() == f.bits()).map(|(_, n)| *n).collect()
}

impl PyController {
    fn lock(&self) -> std::sync::MutexGuard<'_, Controller> {
        // a tick never panics; were one to, the controller's state is as the tick left it
        self.ctrl.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The measurements in the order of `inputs`: a sequence of numbers, or a dict by name
    /// (every input, no other).
    fn measurements(&self, given: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let names = || self.inputs.join(", ");
        if let Ok(d) = given.cast::<PyDict>() {
            let mut values = vec![f64::NAN; self.inputs.len()];
            for (k, v) in d.iter() {
                let key: String = k
                    .extract()
                    .map_err(|_| PyTypeError::new_err(format!("tick: a key {} is not a name", short_repr(&k))))?;
                let Some(i) = self.inputs.iter().position(|n| *n == key) else {
                    let hint = phs_model::did_you_mean(&key, self.inputs.iter().map(String::as_str));
                    return Err(PyKeyError::new_err(format!(
                        "tick: the controller has no input '{key}'{hint}; its inputs: {}",
                        names()
                    )));
                };
                let value = number(&v).ok_or_else(|| {
                    PyTypeError::new_err(format!("tick: input '{key}' = {}: must be a number", short_repr(&v)))
                })?;
                if let Some(slot) = values.get_mut(i) {
                    *slot = value;
                }
            }
            let missing: Vec<&str> =
                self.inputs.iter().filter(|n| !d.contains(n.as_str()).unwrap_or(false)).map(String::as_str).collect();
            if !missing.is_empty() {
                return Err(PyKeyError::new_err(format!("tick: no value for {}", missing.join(", "))));
            }
            return Ok(values);
        }
        if given.is_instance_of::<pyo3::types::PyString>() {
            return Err(PyTypeError::new_err(
                "tick: the inputs are numbers (a sequence or a dict by name), not a string",
            ));
        }
        let not_numbers = || {
            PyTypeError::new_err(format!(
                "tick: inputs {} must be a sequence of numbers or a dict by name ({})",
                short_repr(given),
                names()
            ))
        };
        // a list or tuple item by item (a bool is not a measurement); anything else (a numpy
        // array) as a sequence of floats
        let values: Vec<f64> = if given.is_instance_of::<PyList>() || given.is_instance_of::<PyTuple>() {
            let items: Vec<Bound<'_, PyAny>> = given.extract().map_err(|_| not_numbers())?;
            let mut values = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                let value = number(item).ok_or_else(|| {
                    let name = self.inputs.get(i).map_or_else(String::new, |n| format!(" ('{n}')"));
                    PyTypeError::new_err(format!("tick: inputs[{i}]{name} = {}: must be a number", short_repr(item)))
                })?;
                values.push(value);
            }
            values
        } else if crate::options::is_numpy_bool(given) {
            return Err(PyTypeError::new_err(format!(
                "tick: inputs {} are booleans, not measurements ({})",
                short_repr(given),
                names()
            )));
        } else {
            given.extract().map_err(|_| not_numbers())?
        };
        if values.len() != self.inputs.len() {
            return Err(PyValueError::new_err(format!(
                "tick: {} inputs given, the controller takes {}: {}",
                values.len(),
                self.inputs.len(),
                names()
            )));
        }
        Ok(values)
    }
}

/// The budget as a dict: the energies (J), the power (W), the counts, the faults by name.
fn budget_dict<'py>(py: Python<'py>, b: &Budget) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", b.time)?;
    d.set_item("stored", b.stored)?;
    d.set_item("supplied", b.supplied)?;
    d.set_item("dissipated", b.dissipated)?;
    d.set_item("last_supplied", b.last_supplied)?;
    d.set_item("last_power", b.last_power)?;
    d.set_item("last_residual", b.last_residual)?;
    d.set_item("unbooked", b.unbooked)?;
    d.set_item("ticks", b.ticks)?;
    d.set_item("last_iterations", b.last_iterations)?;
    d.set_item("faults", PyList::new(py, fault_names(b.faults))?)?;
    Ok(d)
}

#[pymethods]
impl PyController {
    /// The inputs `tick` takes, in order: each power port's flow now and its integral since
    /// the start (`plant.f`, `plant.f.integral`), then the signal inputs (`x_d`).
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }

    /// The outputs `tick` returns, in order: each port's effort to hold over the coming period
    /// (`plant.e`), then the part's signal outputs.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.outputs.clone()
    }

    /// What each output is when a fault withholds the commands, by name: its port's or
    /// `signal_output`'s `safe` field (0 unless the part file says otherwise).
    #[getter]
    fn safe_outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        // a dict in the order of `outputs`
        let d = PyDict::new(py);
        for (name, v) in self.outputs.iter().zip(self.lock().part().safe_outputs()) {
            d.set_item(name, *v)?;
        }
        Ok(d)
    }

    /// The storages whose energy `storage_energy` reads (the tank).
    #[getter]
    fn storages(&self) -> Vec<String> {
        self.storages.clone()
    }

    /// Ticks per second (Hz).
    #[getter]
    fn rate(&self) -> f64 {
        self.rate
    }

    /// The rate the part's law is sampled at (its `law_rate` parameter, Hz; 0: continuous), or
    /// None when the part has no such parameter.
    #[getter]
    fn law_rate(&self) -> Option<f64> {
        self.law_rate
    }

    /// The period of a tick (s).
    #[getter]
    fn period(&self) -> f64 {
        self.lock().period()
    }

    /// One tick: the measurements now (a sequence in the order of `inputs`, or a dict by name)
    /// → the commands, a numpy array in the order of `outputs`. A fault does not raise: the
    /// commands are then zero (but for `OVERDRAWN`) and `faults` names it, as on a robot. A
    /// wrong number of inputs, or a name the controller does not have, raises before the tick.
    fn tick<'py>(&self, py: Python<'py>, inputs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let values = self.measurements(inputs)?;
        let mut out = vec![0.0; self.outputs.len()];
        self.lock().tick(&values, &mut out);
        Ok(PyArray1::from_vec(py, out))
    }

    /// The faults of the last tick, by name (`NON_FINITE_INPUT`, `STEP_FAILED`, `LATCHED`,
    /// `NON_FINITE_OUTPUT`, `OVERDRAWN`); empty when it went well.
    #[getter]
    fn faults(&self) -> Vec<&'static str> {
        fault_names(self.lock().budget().faults)
    }

    /// The energy budget after the last tick (before the first: the part's initial energy):
    /// `time` (s), `stored`, `supplied` (into the controller through its ports since the start;
    /// negative: to the plant), `dissipated`, `last_supplied`, `last_residual`, `unbooked` (J),
    /// `last_power` (W), `ticks`, `last_iterations` and `faults`.
    #[getter]
    fn budget<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        budget_dict(py, &self.lock().budget())
    }

    /// The energy stored now in the storage `name` (one of `storages`: the tank's level, J).
    fn storage_energy(&self, name: &Bound<'_, PyAny>) -> PyResult<f64> {
        let Ok(name) = name.extract::<String>() else {
            return Err(PyTypeError::new_err(format!(
                "storage_energy: a storage's name, not {} (the controller's storages: {})",
                short_repr(name),
                self.storages.join(", ")
            )));
        };
        let name = name.as_str();
        let Some(b) = self.storages.iter().position(|s| s == name) else {
            let hint = phs_model::did_you_mean(name, self.storages.iter().map(String::as_str));
            return Err(PyKeyError::new_err(format!(
                "storage_energy: no storage '{name}'{hint}; the controller's storages: {}",
                self.storages.join(", ")
            )));
        };
        Ok(self.lock().storage_energy(b))
    }

    /// The error that latched `STEP_FAILED` (its message names the element), or None.
    #[getter]
    fn latched_error(&self) -> Option<String> {
        self.lock().latched_error().map(ToString::to_string)
    }

    /// Starts again from the part's initial state, the fault cleared.
    fn reset(&self) -> PyResult<()> {
        self.lock().reset().map_err(|e| PyValueError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "phs.Controller({} Hz: inputs {}; outputs {})",
            self.rate,
            self.inputs.join(", "),
            self.outputs.join(", ")
        )
    }
}
