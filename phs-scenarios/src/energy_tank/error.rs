//! What can go wrong in a run of a scenario (a file of its own, below both the reference loop
//! and the experiments, which return it).

use std::fmt;

use phs_core::PhsError;
use phs_solvers::{MissingColumn, SimulationFailure};

/// What can go wrong.
#[derive(Debug)]
pub enum RunError {
    /// The model did not build or compile.
    Model(PhsError),
    /// The simulation failed (with the partial result).
    Simulation(Box<SimulationFailure>),
    /// A column the paper trace is made from is not in the simulation's trace.
    MissingColumn(MissingColumn),
    /// The ledger has no entry for a part, input or dissipator the metrics read.
    MissingLedgerEntry {
        /// The entry's name.
        name: String,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Model(e) => write!(f, "model: {e}"),
            RunError::Simulation(e) => write!(f, "simulation: {e}"),
            RunError::MissingColumn(e) => write!(f, "trace: {e}"),
            RunError::MissingLedgerEntry { name } => write!(f, "ledger: no entry for '{name}'"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<MissingColumn> for RunError {
    fn from(e: MissingColumn) -> Self {
        RunError::MissingColumn(e)
    }
}

impl From<PhsError> for RunError {
    fn from(e: PhsError) -> Self {
        RunError::Model(e)
    }
}
