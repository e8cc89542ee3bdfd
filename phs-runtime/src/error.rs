//! What can go wrong building a controller (a tick never returns an error: it returns
//! [`Faults`](crate::Faults)).

use std::fmt;

use phs_model::Diagnostic;
use phs_solvers::SolverError;

/// Why a part could not become a controller.
#[derive(Debug)]
pub enum RuntimeError {
    /// The part file is not a valid model (located: file, line, column).
    Model(Box<Diagnostic>),
    /// The controller's run could not be set up (a rate that is not a whole number of the
    /// blocks' periods, an inconsistent start, …).
    Setup(SolverError),
    /// A closed loop's connection names something the plant or the part does not have.
    Connection(String),
    /// The rate is not a finite positive number of hertz.
    Rate(f64),
    /// A parameter the part does not have, or a value outside its bounds.
    Parameter {
        /// The parameter.
        name: String,
        /// What is wrong.
        message: String,
    },
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RuntimeError::Model(d) => write!(f, "{d}"),
            RuntimeError::Setup(e) => write!(f, "the controller's run could not be set up: {e}"),
            RuntimeError::Connection(m) => write!(f, "{m}"),
            RuntimeError::Rate(r) => write!(f, "rate = {r:?} Hz: must be finite and > 0"),
            RuntimeError::Parameter { name, message } => write!(f, "parameter '{name}': {message}"),
        }
    }
}

impl std::error::Error for RuntimeError {}

impl From<Box<Diagnostic>> for RuntimeError {
    fn from(d: Box<Diagnostic>) -> Self {
        RuntimeError::Model(d)
    }
}

impl From<SolverError> for RuntimeError {
    fn from(e: SolverError) -> Self {
        RuntimeError::Setup(e)
    }
}
