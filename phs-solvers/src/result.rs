//! What a run returns: the result (rows, ledger, final state, statistics) and, for a run that
//! failed, the error with everything computed before it; the JSON summary of a result.

use crate::error::SolverError;
use crate::ledger::Ledger;
use crate::options::{Schedule, SimulationOptions};
use crate::output::Sink;
use crate::stepper::Statistics;
use crate::trace::Trace;

/// What a finished (or failed) run produced. Its `Debug` output abbreviates the final state
/// (the trace and the ledger abbreviate themselves).
#[derive(Clone, PartialEq)]
pub struct SimulationResult<S = Trace> {
    /// Where the recorded rows went: an in-memory [`Trace`] by default, or the sink given to
    /// [`Simulation::with_sink`](crate::Simulation::with_sink).
    pub trace: S,
    /// The energy ledger.
    pub ledger: Ledger,
    /// The last state reached.
    pub final_state: Vec<f64>,
    /// Its time (s).
    pub final_time: f64,
    /// Counters.
    pub stats: Statistics,
    /// The options used.
    pub options: SimulationOptions,
    /// The steps planned.
    pub schedule: Option<Schedule>,
}

impl<S: std::fmt::Debug> std::fmt::Debug for SimulationResult<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimulationResult")
            .field("trace", &self.trace)
            .field("ledger", &self.ledger)
            .field("final_state", &crate::debug::Abbrev(&self.final_state))
            .field("final_time", &self.final_time)
            .field("stats", &self.stats)
            .field("options", &self.options)
            .field("schedule", &self.schedule)
            .finish()
    }
}

/// A failed run: the error and everything computed before it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationFailure<S = Trace> {
    /// What went wrong, with time and step.
    pub error: SolverError,
    /// The rows and ledger up to the failure.
    pub partial: SimulationResult<S>,
}

impl<S: Sink> std::fmt::Display for SimulationFailure<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({} rows recorded)", self.error, self.partial.trace.rows())
    }
}

impl<S: Sink + std::fmt::Debug> std::error::Error for SimulationFailure<S> {}

impl<S> SimulationResult<S> {
    /// A JSON summary: options, schedule, statistics, energies, the audit at
    /// [`AUDIT_TOLERANCE`](crate::AUDIT_TOLERANCE). Zeros are written without a sign.
    pub fn summary_json(&self) -> serde_json::Value {
        let audit = self.ledger.audit(crate::AUDIT_TOLERANCE);
        let mut v = serde_json::json!({
            "integrator": self.options.method.name(),
            "options": self.options,
            "schedule": self.schedule,
            "final_time": self.final_time,
            "stats": self.stats,
            "initial_energy": self.ledger.initial_energy,
            "final_energy": self.ledger.final_energy(),
            "supplied": self.ledger.total_supplied(),
            "dissipated": self.ledger.total_dissipated(),
            "max_abs_residual": audit.max_abs_residual,
            "max_rel_residual": audit.max_rel_residual,
            "tolerance": audit.tolerance,
            "balanced": audit.balanced,
            "passive": audit.passive,
            "findings": audit.findings,
            "ledger": self.ledger,
        });
        unsigned_zeros(&mut v);
        v
    }
}

/// Replaces every `-0.0` in a JSON value by `0.0`: a sign on zero means nothing to a reader.
pub fn unsigned_zeros(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) if n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()) => {
            *v = serde_json::Value::from(0.0);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(unsigned_zeros),
        serde_json::Value::Object(o) => o.values_mut().for_each(unsigned_zeros),
        _ => {}
    }
}
