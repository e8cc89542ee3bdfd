//! Errors of the integrators and the simulation loop.

use phs_core::PhsError;
use thiserror::Error;

/// What can stop a simulation. Each runtime variant carries the time and step where it
/// happened; [`crate::SimulationFailure`] adds the trace computed up to there.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SolverError {
    /// Newton's method did not converge within the iteration limit.
    #[error(
        "Newton did not converge at t = {time} s (step {step}): residual {residual:e} after {iterations} iterations \
         (try a smaller dt, or check the model near this state)"
    )]
    NewtonFailed {
        /// Time at the start of the failed step (s).
        time: f64,
        /// Index of the failed step.
        step: usize,
        /// Scaled residual norm reached.
        residual: f64,
        /// Iterations taken.
        iterations: usize,
    },
    /// The Newton matrix was singular.
    #[error("singular Newton matrix at t = {time} s (step {step}); the model may be ill-posed at this state")]
    Singular {
        /// Time (s).
        time: f64,
        /// Step index.
        step: usize,
    },
    /// A state became NaN or infinite.
    #[error("state '{state}' became non-finite at t = {time} s (step {step})")]
    NonFinite {
        /// Time (s).
        time: f64,
        /// Step index.
        step: usize,
        /// The state's name.
        state: String,
    },
    /// The model failed to evaluate (a signal block error, a resistive loop, ...).
    #[error("at t = {time} s (step {step}): {source}")]
    Model {
        /// Time (s).
        time: f64,
        /// Step index.
        step: usize,
        /// The model's error.
        #[source]
        source: PhsError,
    },
    /// An option out of range.
    #[error("invalid option {option} = {value}: {reason}")]
    InvalidOption {
        /// The option's name.
        option: String,
        /// Its value, printed.
        value: String,
        /// What it must satisfy.
        reason: String,
    },
    /// An integrator name that is not known.
    #[error("unknown integrator '{name}'; expected one of: discrete-gradient, midpoint, gauss2, gauss3, rk4, euler")]
    UnknownIntegrator {
        /// The name given.
        name: String,
    },
}
