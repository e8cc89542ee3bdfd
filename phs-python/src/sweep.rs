//! `phs.sweep`: every combination of some parameters' values, run on all cores by the runner
//! `phs sweep` uses, one summary row per run, returned as columns of numpy arrays.

use std::sync::atomic::{AtomicBool, Ordering};

use numpy::PyArray1;
use phs_cli::sweep::{Grid, MAX_RUNS, Metric, RunRow, Sweep};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{Interrupted, with_attribute};
use crate::model::PyModel;
use crate::options::{Keywords, run_options, short_repr};

/// The grids of a `grid={"name": values}` dict, in its order (the last varies fastest).
fn grids(grid: &Bound<'_, PyDict>) -> PyResult<Vec<Grid>> {
    let mut out = Vec::new();
    for (k, v) in grid.iter() {
        let name: String = k.extract().map_err(|_| PyTypeError::new_err("grid: the keys are parameter names"))?;
        let not_numbers = || {
            PyTypeError::new_err(format!("grid[{name:?}] = {}: must be a list (or array) of numbers", short_repr(&v)))
        };
        let values = crate::options::numbers(&v).ok_or_else(not_numbers)?;
        if values.is_empty() {
            return Err(PyValueError::new_err(format!("grid[{name:?}]: no values")));
        }
        if let Some(bad) = values.iter().find(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("grid[{name:?}]: {bad} is not finite")));
        }
        if values.len() > MAX_RUNS {
            return Err(PyValueError::new_err(format!("grid[{name:?}]: more than {MAX_RUNS} values")));
        }
        out.push(Grid { name, values });
    }
    Ok(out)
}

/// The rows as columns: `index`, the parameters, `status`, the figures, `balanced`, `passive`
/// and the metrics (`max(ctrl.law.E_tot)`).
fn columns<'py>(py: Python<'py>, sweep: &Sweep, rows: &[RunRow]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let ints = |f: &dyn Fn(&RunRow) -> i64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    let floats = |f: &dyn Fn(&RunRow) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    let bools = |f: &dyn Fn(&RunRow) -> bool| PyArray1::from_vec(py, rows.iter().map(f).collect());
    d.set_item("index", ints(&|r| r.index as i64))?;
    for (k, g) in sweep.grids.iter().enumerate() {
        d.set_item(&g.name, floats(&|r| r.values.get(k).copied().unwrap_or(f64::NAN)))?;
    }
    d.set_item("status", rows.iter().map(|r| r.status.clone()).collect::<Vec<_>>())?;
    for (k, name) in phs_cli::sweep::FIGURES.iter().enumerate() {
        if *name == "steps" {
            d.set_item(name, ints(&|r| r.figures.get(k).copied().unwrap_or(f64::NAN) as i64))?;
        } else {
            d.set_item(name, floats(&|r| r.figures.get(k).copied().unwrap_or(f64::NAN)))?;
        }
    }
    d.set_item("balanced", bools(&|r| r.balanced))?;
    d.set_item("passive", bools(&|r| r.passive))?;
    for (k, m) in sweep.metrics.iter().enumerate() {
        d.set_item(m.header(), floats(&|r| r.metrics.get(k).copied().unwrap_or(f64::NAN)))?;
    }
    Ok(d)
}

/// Runs `model` at every combination of `grid`'s values (a dict: parameter name → values, the
/// last varying fastest) on `jobs` threads (0: every core), with the run keywords of
/// `Model.simulate` (`t_end`, `dt`, …). Returns a dict of columns, one row per run: `index`,
/// each parameter, `status` (`ok` or what failed), `final_time`, `steps`, the energies,
/// `max_rel_residual`, `balanced`, `passive` and each metric of `metrics`, `"COLUMN:HOW"` with
/// `HOW` one of `max`, `min`, `maxabs`, `final`, `mean` (`"ctrl.law.E_tot:max"` gives the
/// column `max(ctrl.law.E_tot)`). The interpreter is released while it
/// runs; Ctrl-C stops it and raises `Interrupted`, whose `rows` holds the rows done.
#[pyfunction]
#[pyo3(signature = (model, grid, metrics = None, jobs = None, **options))]
pub(crate) fn sweep<'py>(
    py: Python<'py>,
    model: &PyModel,
    grid: &Bound<'py, PyDict>,
    metrics: Option<&Bound<'py, PyAny>>,
    jobs: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let jobs = match jobs {
        Some(j) if !j.is_none() => {
            crate::options::whole_arg("jobs", j, "a whole number of threads ≥ 0 (0: every core)")?
        }
        _ => 0,
    };
    let jobs = usize::try_from(jobs)
        .map_err(|_| PyValueError::new_err(format!("jobs={jobs}: must be ≥ 0 (0: every core)")))?;
    let metrics: Option<Vec<String>> = match metrics {
        None => None,
        Some(m) if m.is_none() => None,
        // one metric given as a string, not a list of its characters
        Some(m) if m.is_instance_of::<pyo3::types::PyString>() => Some(vec![m.extract()?]),
        Some(m) => Some(m.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "metrics={}: must be a list of 'column:how' strings (how: max, min, maxabs, final, mean)",
                short_repr(m)
            ))
        })?),
    };
    let mut kw = Keywords::new(options);
    let options = run_options(py, &model.model, &mut kw)?;
    kw.finish("sweep")?;
    let metrics = metrics
        .unwrap_or_default()
        .iter()
        .map(|m| Metric::parse(m).map_err(|e| PyValueError::new_err(format!("metrics: {e}"))))
        .collect::<PyResult<Vec<_>>>()?;
    let sweep = Sweep { model: model.model.clone(), grids: grids(grid)?, metrics, options };
    let check = |e: String| PyValueError::new_err(e.replace("--grid ", "grid ").replace("--metric ", "metrics: "));
    sweep.check().map_err(check)?;
    let total = sweep.total().map_err(check)?;
    let interrupt = AtomicBool::new(false);
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::channel();
            let (sweep, interrupt) = (&sweep, &interrupt);
            scope.spawn(move || {
                let rows = sweep.run_until(0..total, jobs, interrupt, &|_| {}, &mut |_| Ok(()));
                let _ = tx.send(rows);
            });
            loop {
                match rx.recv_timeout(crate::model::SIGNAL_CHECK) {
                    Ok(rows) => return Some(rows),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if Python::attach(|py| py.check_signals()).is_err() {
                            interrupt.store(true, Ordering::Relaxed);
                        }
                    }
                    // the runner panicked: a bug, reported as such below
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => return None,
                }
            }
        })
    });
    let rows = match result {
        Some(Ok(rows)) => rows,
        Some(Err(e)) => return Err(PyRuntimeError::new_err(e)),
        None => return Err(PyRuntimeError::new_err("the sweep's runner stopped without its rows (a bug in phs)")),
    };
    let table = columns(py, &sweep, &rows)?;
    if interrupt.load(Ordering::Relaxed) {
        let done = rows.iter().filter(|r| r.status == "ok").count();
        let message =
            format!("sweep interrupted (Ctrl-C): {done} of {total} runs finished; `rows` holds the rows done");
        return Err(with_attribute::<Interrupted>(py, message, "rows", table.into_any().unbind()));
    }
    Ok(table)
}
