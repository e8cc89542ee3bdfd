//! `phs.System`: a compiled model, `ẋ = (J − R)∇H + G u, y = Gᵀ∇H`, with its names, its
//! matrices at the initial state as numpy arrays, and its energy.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use phs_core::Phs;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// A compiled model.
#[pyclass(name = "System", module = "phs._native", frozen)]
pub(crate) struct System {
    sys: Phs,
    matrices: phs_core::PhsMatrices,
}

impl System {
    pub(crate) fn new(sys: Phs) -> PyResult<Self> {
        let matrices = sys.matrices_at_initial().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(Self { sys, matrices })
    }
}

/// A sparse matrix as a dense 2-D numpy array.
fn dense<'py>(py: Python<'py>, m: &phs_core::SparseMatrix) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (r, c) = (m.nrows(), m.ncols());
    let flat: Vec<f64> = m.to_rows().into_iter().flatten().collect();
    PyArray1::from_vec(py, flat).reshape([r, c])
}

#[pymethods]
impl System {
    /// The state names, in the order of `x` (`mass.p`, `spring.q`).
    #[getter]
    fn states(&self) -> Vec<String> {
        self.sys.state_names()
    }
    /// The inputs `u` (`force.e`), in the order of G's columns.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.sys.inputs().iter().map(|i| i.name.to_string()).collect()
    }
    /// The outputs `y` conjugate to the inputs (`force.f`).
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.sys.inputs().iter().map(|i| i.output.to_string()).collect()
    }
    /// The trace columns a run records (`t`, the states, energies, signals, …).
    #[getter]
    fn columns(&self) -> Vec<String> {
        phs_solvers::trace_columns(&self.sys)
    }
    /// Each trace column with what it is, as `phs check` lists them.
    #[getter]
    fn column_definitions(&self) -> Vec<(String, String)> {
        phs_solvers::trace_column_definitions(&self.sys)
    }
    /// The initial state.
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.sys.initial_state())
    }
    /// `H(x0)` (J).
    #[getter]
    #[allow(non_snake_case)]
    fn H0(&self) -> f64 {
        self.sys.hamiltonian(&self.sys.initial_state())
    }
    /// `J` at the initial state (skew-symmetric), states × states.
    #[getter]
    #[allow(non_snake_case)]
    fn J<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        dense(py, &self.matrices.interconnection)
    }
    /// `R` at the initial state (symmetric, positive semi-definite), states × states.
    #[getter]
    #[allow(non_snake_case)]
    fn R<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        dense(py, &self.matrices.dissipation)
    }
    /// `G` at the initial state, states × inputs.
    #[getter]
    #[allow(non_snake_case)]
    fn G<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        dense(py, &self.matrices.input)
    }
    /// `Q` with `H = ½ xᵀ Q x` when every storage is a linear one-port (a diagonal matrix);
    /// None otherwise (use `gradient`).
    #[getter]
    #[allow(non_snake_case)]
    fn Q<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let Some(k) = self.sys.quadratic_diagonal() else { return Ok(None) };
        let n = k.len();
        let mut flat = vec![0.0; n * n];
        for (row, &ki) in flat.chunks_mut(n.max(1)).zip(k).enumerate().map(|(i, (r, k))| (r.get_mut(i), k)) {
            if let Some(d) = row {
                *d = ki;
            }
        }
        PyArray1::from_vec(py, flat).reshape([n, n]).map(Some)
    }
    /// `H(x)` (J).
    fn hamiltonian(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let x = crate::options::numbers_arg("x", x)?;
        self.check_len(&x)?;
        Ok(self.sys.hamiltonian(&x))
    }
    /// `∇H(x)`.
    fn gradient<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = crate::options::numbers_arg("x", x)?;
        self.check_len(&x)?;
        Ok(PyArray1::from_vec(py, self.sys.gradient(&x)))
    }
    /// What `phs check` prints about the structure.
    fn __str__(&self) -> String {
        self.sys.describe()
    }
    fn __repr__(&self) -> String {
        format!(
            "phs.System({} states, {} inputs, {} signals)",
            self.sys.n_states(),
            self.sys.n_inputs(),
            self.sys.n_signals()
        )
    }
}

impl System {
    fn check_len(&self, x: &[f64]) -> PyResult<()> {
        if x.len() == self.sys.n_states() {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!(
                "x has {} values; the system has {} states ({})",
                x.len(),
                self.sys.n_states(),
                self.sys.state_names().join(", ")
            )))
        }
    }
}
