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
    /// A `discrete-gradient4` step whose dampers returned energy: its backward sub-step
    /// amplified a damped mode (see [`Method::DiscreteGradient4`](crate::Method::DiscreteGradient4)).
    #[error(
        "at t = {time} s (step {step}) the dampers returned {energy:.3e} J in one step (of {stored:.3e} J stored): \
         discrete-gradient4's backward sub-step amplifies a damped mode whose decay rate λ (e.g. b/m) has h·λ \
         between 1.13 and 1.20; take a step with h·λ < 1 for every damping rate, or use discrete-gradient"
    )]
    DampingAmplified {
        /// Time at the start of the step (s).
        time: f64,
        /// Step index.
        step: usize,
        /// The energy the step's dissipators returned (J, positive).
        energy: f64,
        /// The energy stored at the start of the step (J).
        stored: f64,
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
    /// A signal block's own sampling rate does not fit the run.
    #[error("block '{block}': rate = {rate:?} Hz: {reason}")]
    InvalidBlockRate {
        /// The block's name.
        block: String,
        /// Its rate (Hz).
        rate: f64,
        /// What it must satisfy.
        reason: String,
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
    /// The output sink failed (a closed pipe, a full disk): the rows written until then stay.
    #[error("writing the output at t = {time} s (step {step}) failed: {message}")]
    Output {
        /// Time of the row (s).
        time: f64,
        /// Step index.
        step: usize,
        /// The I/O error's kind (`BrokenPipe` for a closed pipe).
        kind: std::io::ErrorKind,
        /// The I/O error, printed.
        message: String,
    },
    /// A trace column that the system does not have.
    #[error("no column '{name}' in the trace; columns: {}", columns.join(", "))]
    UnknownColumn {
        /// The name asked for.
        name: String,
        /// The columns there are.
        columns: Vec<String>,
    },
    /// An input name that the system does not have.
    #[error("no input '{name}'; inputs: {}", if inputs.is_empty() { "none".to_owned() } else { inputs.join(", ") })]
    UnknownInput {
        /// The name asked for.
        name: String,
        /// The inputs there are.
        inputs: Vec<String>,
    },
    /// An in-memory trace that would not fit in the allowed memory.
    #[error(
        "the trace would keep {rows} rows × {columns} columns = {:.1} GB in memory (limit {:.1} GB) for dt = {dt} s \
         and t_end = {t_end} s: record every {decimation}-th step (decimation = {decimation}), select fewer \
         columns, or stream the rows to a file",
        bytes / 1e9,
        *limit as f64 / 1e9
    )]
    TraceTooLarge {
        /// Bytes it would take.
        bytes: f64,
        /// The limit (bytes).
        limit: usize,
        /// Rows.
        rows: usize,
        /// Columns.
        columns: usize,
        /// The step (s).
        dt: f64,
        /// The end time (s).
        t_end: f64,
        /// A decimation that fits.
        decimation: u64,
    },
    /// An integrator name that is not known.
    #[error("unknown integrator '{name}'; expected one of: {}", crate::Method::NAMES.join(", "))]
    UnknownIntegrator {
        /// The name given.
        name: String,
    },
    /// A signal mode that is not known.
    #[error("unknown mode '{name}'; expected one of: {}", crate::SignalMode::NAMES.join(", "))]
    UnknownSignalMode {
        /// The name given.
        name: String,
    },
    /// A discrete-gradient kind that is not known.
    #[error("unknown discrete gradient '{name}'; expected one of: {}", crate::GradientKind::NAMES.join(", "))]
    UnknownGradient {
        /// The name given.
        name: String,
    },
}

impl SolverError {
    pub(crate) fn output(time: f64, step: usize, e: &std::io::Error) -> Self {
        SolverError::Output { time, step, kind: e.kind(), message: e.to_string() }
    }
}
