//! One run of a scenario: build, compile, simulate, derive the paper trace.

use std::fmt;

use phs_core::{Phs, PhsError, compile};
use phs_solvers::{MissingColumn, SimulationFailure, SimulationOptions, SimulationResult, Trace, simulate};

use super::{ClosedLoop, LoopNames, RunOptions, Summary, build_closed_loop, paper_trace};

/// A finished run.
#[derive(Debug, Clone)]
pub struct TankRun {
    /// The compiled closed loop.
    pub system: Phs,
    /// The full simulation result (trace with every model column, ledger).
    pub result: SimulationResult,
    /// The paper trace with [`COLUMNS`](super::COLUMNS).
    pub trace: Trace,
    /// The summary.
    pub summary: Summary,
    /// The names of the loop's quantities.
    pub names: LoopNames,
}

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

/// Builds, compiles and simulates a scenario, and derives the paper trace and summary.
pub fn run(opts: &RunOptions) -> Result<TankRun, RunError> {
    let ClosedLoop { graph, names } = build_closed_loop(opts)?;
    let system = compile(&graph)?;
    let x0 = system.initial_state();
    let sim = SimulationOptions { mode: opts.mode, ..SimulationOptions::new(opts.method, opts.dt, opts.t_end) };
    let result = simulate(&system, &x0, sim).map_err(RunError::Simulation)?;
    let (trace, summary) = paper_trace(opts, &names, &system, &result)?;
    Ok(TankRun { system, result, trace, summary, names })
}
