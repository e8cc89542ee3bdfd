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
        "Newton did not converge at t = {t} s (step {step}): residual {residual:.3e} against a tolerance of \
         {tolerance:e} after {iterations} iteration{plural} (try a smaller dt, or more iterations, or check the \
         model near this state)",
        t = Seconds(*.time), plural = if *.iterations == 1 { "" } else { "s" })]
    NewtonFailed {
        /// Time at the start of the failed step (s).
        time: f64,
        /// Index of the failed step.
        step: usize,
        /// Scaled residual norm reached.
        residual: f64,
        /// The tolerance the residual had to reach (relative; the run's Newton tolerance, raised
        /// to the round-off of the model's longest flow row).
        tolerance: f64,
        /// Iterations taken.
        iterations: usize,
    },
    /// Newton's method did not converge on a step of a system with constraints: states and
    /// multipliers together.
    #[error(
        "Newton did not converge at t = {t} s (step {step}) on the constraints ({constraints}): residual {residual:.3e} \
         after {iterations} iterations; the multipliers could not hold them over the step (a constraint whose gradient \
         vanishes there, or a motion the constraints do not allow): try a smaller dt, or check the constraints near \
         this state", t = Seconds(*.time))]
    ConstrainedNewtonFailed {
        /// Time at the start of the failed step (s).
        time: f64,
        /// Index of the failed step.
        step: usize,
        /// Scaled residual norm reached.
        residual: f64,
        /// Iterations taken.
        iterations: usize,
        /// The constraints the step solved for, comma-separated.
        constraints: String,
    },
    /// The Newton matrix was singular.
    #[error("singular Newton matrix at t = {t} s (step {step}); the model may be ill-posed at this state", t = Seconds(*.time))]
    Singular {
        /// Time (s).
        time: f64,
        /// Step index.
        step: usize,
    },
    /// A `discrete-gradient4` step whose dampers returned energy: its backward sub-step
    /// amplified a damped mode (see [`Method::DiscreteGradient4`](crate::Method::DiscreteGradient4)).
    #[error(
        "at t = {t} s (step {step}) the dampers returned {energy:.3e} J in one step (of {stored:.3e} J stored): \
         discrete-gradient4's backward sub-step amplifies a damped mode whose decay rate λ (e.g. b/m) has h·λ \
         between 1.13 and 1.20; take a step with h·λ < 1 for every damping rate, or use discrete-gradient", t = Seconds(*.time))]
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
    #[error("state '{state}' became non-finite at t = {t} s (step {step})", t = Seconds(*.time))]
    NonFinite {
        /// Time (s).
        time: f64,
        /// Step index.
        step: usize,
        /// The state's name.
        state: String,
    },
    /// The model failed to evaluate (a signal block error, a resistive loop, ...).
    #[error("at t = {t} s (step {step}): {source}", t = Seconds(*.time))]
    Model {
        /// Time (s).
        time: f64,
        /// Step index.
        step: usize,
        /// The model's error.
        #[source]
        source: PhsError,
    },
    /// The initial state violates a constraint (see `phs_core::constraint`), or a
    /// constraint's Jacobian is singular there.
    #[error("{source}")]
    InconsistentStart {
        /// The constraint's error, naming the element, the constraint and the values.
        source: PhsError,
    },
    /// A system with constraints (a port-Hamiltonian DAE) run with a method that does not
    /// solve them.
    #[error(
        "the model has constraints ({constraints}, index {index}), which {method} does not solve: use discrete-gradient \
         or midpoint, which keep the constraints at every step and their multipliers' work at zero{hint}"
    )]
    ConstraintsNeedMethod {
        /// The method asked for.
        method: String,
        /// The constraints, comma-separated.
        constraints: String,
        /// The highest index among them.
        index: u8,
        /// What else may be done (solve them out), or empty.
        hint: String,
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
        /// Its period is a number of steps, just not a whole one (≥ 1): a nearer rate (or
        /// another step) would do; false for a sampled block with a switch, or a period too
        /// long to count.
        fractional: bool,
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
    #[error("writing the output at t = {t} s (step {step}) failed: {message}", t = Seconds(*.time))]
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

/// A time for a message: rounded to 12 significant digits, then printed in the shortest form
/// (`2.28`, not the `2.2800000000000002` that `k · dt` accumulates).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Seconds(pub f64);

impl std::fmt::Display for Seconds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match format!("{:.11e}", self.0).parse::<f64>() {
            Ok(v) if self.0.is_finite() => write!(f, "{v}"),
            _ => write!(f, "{}", self.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Seconds;

    #[test]
    fn times_print_without_accumulated_round_off() {
        assert_eq!(Seconds(228.0 * 0.01).to_string(), "2.28");
        assert_eq!(Seconds(0.1 + 0.2).to_string(), "0.3");
        assert_eq!(Seconds(1e-5).to_string(), "0.00001");
        assert_eq!(Seconds(0.0).to_string(), "0");
        assert_eq!(Seconds(f64::NAN).to_string(), "NaN");
    }
}
