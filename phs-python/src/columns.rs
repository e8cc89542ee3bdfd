//! The trace kept column by column, so that each column becomes a numpy array without a copy:
//! the `Vec<f64>` a column was recorded into is handed to numpy, which owns it from then on.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A [`phs_solvers::Sink`] that appends each value to its column's vector.
#[derive(Debug, Default)]
pub(crate) struct ColumnSink {
    pub(crate) names: Vec<String>,
    pub(crate) columns: Vec<Vec<f64>>,
    rows: usize,
    reserve: usize,
}

impl phs_solvers::Sink for ColumnSink {
    fn begin(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        let reserve = self.reserve.min(phs_solvers::TRACE_RESERVE_BYTES / (8 * names.len().max(1)));
        self.columns = names.iter().map(|_| Vec::with_capacity(reserve)).collect();
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        if values.len() != self.columns.len() {
            return Err(std::io::Error::other(format!(
                "a row of {} values for {} columns",
                values.len(),
                self.columns.len()
            )));
        }
        for (c, &v) in self.columns.iter_mut().zip(values) {
            c.push(v);
        }
        self.rows += 1;
        Ok(())
    }
    fn rows(&self) -> usize {
        self.rows
    }
}

impl ColumnSink {
    /// A sink for a run of `sys` with `opts` keeping `columns`, with room for its rows (up to
    /// [`phs_solvers::TRACE_RESERVE_BYTES`] reserved, as the in-memory trace does); a trace
    /// larger than `opts.max_trace_bytes` is refused before the run, as the in-memory trace is.
    pub(crate) fn for_run(
        sys: &phs_core::Phs,
        columns: &phs_solvers::Columns,
        opts: &phs_solvers::SimulationOptions,
    ) -> Result<Self, phs_solvers::SolverError> {
        let schedule = opts.schedule()?;
        let width = match columns {
            phs_solvers::Columns::Only(c) => c.len(),
            _ => phs_solvers::trace_columns(sys).len(),
        };
        let rows = schedule.steps / opts.decimation.max(1) + 2;
        let bytes = rows as f64 * width as f64 * 8.0;
        if bytes > opts.max_trace_bytes as f64 {
            let fit = (opts.max_trace_bytes as f64 / (width.max(1) as f64 * 8.0)).max(1.0);
            return Err(phs_solvers::SolverError::TraceTooLarge {
                bytes,
                limit: opts.max_trace_bytes,
                rows,
                columns: width,
                dt: opts.dt,
                t_end: opts.t_end,
                decimation: (schedule.steps as f64 / fit).ceil().max(1.0) as u64,
            });
        }
        Ok(Self { reserve: rows, ..Self::default() })
    }

    /// A dict of column name → 1-D float64 array, in the trace's column order; the vectors move
    /// into numpy (no element is copied).
    pub(crate) fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let dict = PyDict::new(py);
        for (name, column) in self.names.into_iter().zip(self.columns) {
            dict.set_item(name, PyArray1::from_vec(py, column))?;
        }
        Ok(dict)
    }
}
