//! The trace kept column by column in one buffer, handed to numpy without a copy.
//!
//! The buffer holds `columns × capacity` values, column after column, sized before the run for
//! all the rows it plans: zeroed pages that the kernel maps only when they are written, so a
//! run that stops early holds only what it wrote. (Growing it instead would copy every column
//! into a new buffer; the row-major [`phs_solvers::Trace`] grows by `realloc`, which moves its
//! pages without copying. Measured on 10⁶ rows of 9 columns: one growth doubled the run's page
//! faults and cost 10% of the run.) A row is stored with one bounds check a value. At the end the
//! buffer becomes one 2-D numpy array (`columns × capacity`) and each column a contiguous 1-D
//! view of its first `rows` values. Every column keeps the buffer alive.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySlice};

/// A [`phs_solvers::Sink`] that stores each value in its column's part of one buffer.
#[derive(Debug, Default)]
pub(crate) struct ColumnSink {
    pub(crate) names: Vec<String>,
    data: Vec<f64>,
    /// Rows the buffer has room for, per column.
    capacity: usize,
    rows: usize,
    reserve: usize,
}

impl phs_solvers::Sink for ColumnSink {
    fn begin(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        self.capacity = self.reserve.max(1);
        self.data = vec![0.0; self.capacity * names.len()];
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        if values.len() != self.names.len() {
            return Err(std::io::Error::other(format!(
                "a row of {} values for {} columns",
                values.len(),
                self.names.len()
            )));
        }
        if self.rows >= self.capacity {
            self.grow();
        }
        for (k, &v) in values.iter().enumerate() {
            if let Some(slot) = self.data.get_mut(k * self.capacity + self.rows) {
                *slot = v;
            }
        }
        self.rows += 1;
        Ok(())
    }
    fn rows(&self) -> usize {
        self.rows
    }
}

impl ColumnSink {
    /// A sink for a run of `sys` with `opts` keeping `columns`, with room for all its rows; a
    /// trace larger than `opts.max_trace_bytes` is refused before the run, as the in-memory
    /// trace is.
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
        let rows = opts.trace_rows(&schedule, width)?;
        Ok(Self { reserve: rows, ..Self::default() })
    }

    /// Twice the room (past the rows planned: not on a run's own schedule), each column's rows
    /// moved to its place in a new buffer.
    fn grow(&mut self) {
        let capacity = 2 * self.capacity.max(1);
        let mut data = vec![0.0; capacity * self.names.len()];
        for (new, old) in data.chunks_mut(capacity).zip(self.data.chunks(self.capacity.max(1))) {
            let n = old.len().min(self.rows);
            if let (Some(to), Some(from)) = (new.get_mut(..n), old.get(..n)) {
                to.copy_from_slice(from);
            }
        }
        self.data = data;
        self.capacity = capacity;
    }

    /// A dict of column name → 1-D float64 array (a contiguous view of the buffer, which moves
    /// into numpy: no value is copied), in the trace's column order.
    pub(crate) fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let dict = PyDict::new(py);
        let width = self.names.len();
        let buffer = PyArray1::from_vec(py, self.data).reshape([width, self.capacity])?;
        let rows = PySlice::new(py, 0, self.rows as isize, 1);
        for (k, name) in self.names.into_iter().enumerate() {
            dict.set_item(name, buffer.get_item((k, &rows))?)?;
        }
        Ok(dict)
    }
}
