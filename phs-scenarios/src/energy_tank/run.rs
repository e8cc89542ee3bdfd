//! One run of a scenario: build, compile, simulate, derive the paper trace.

use phs_core::{BondGraph, Phs, PhsError, compile};
use phs_solvers::{SimulationOptions, SimulationResult, Trace, simulate};

use super::closed_loop::reference_loop;
use super::error::RunError;
use super::{ClosedLoop, LoopNames, RunOptions, Summary, paper_trace};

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

/// The closed loop: the plant mass and the controller part (for the experiments, the graph of
/// [`crate::experiments::closed_loop`]).
pub fn closed_loop(opts: &RunOptions) -> Result<BondGraph, PhsError> {
    build_closed_loop(opts).map(|c| c.graph)
}

/// [`closed_loop`] with the names of its quantities.
pub fn build_closed_loop(opts: &RunOptions) -> Result<ClosedLoop, PhsError> {
    if opts.scenario.is_experiment() { crate::experiments::closed_loop(opts) } else { reference_loop(opts) }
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
