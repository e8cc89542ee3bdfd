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
    /// The rate is not a finite positive number of hertz, is so low that the 2⁴⁸ ticks a
    /// controller counts would not have a finite span, or is above
    /// [`MAX_RATE`](crate::MAX_RATE).
    Rate(f64),
    /// Newton's cap per solve is 0 or above [`MAX_ITERATIONS`](crate::MAX_ITERATIONS) (a
    /// tick's work is bounded).
    Iterations(usize),
    /// The tick's method does not keep the energy balance of this part's step (Euler, RK4;
    /// midpoint and Gauss–Legendre for an energy that is not quadratic): a tick that does not
    /// balance fails.
    Method {
        /// The method.
        method: phs_solvers::Method,
        /// It is the part's own (`[simulation] integrator`), not the controller's options'.
        from_part: bool,
    },
    /// The model has no open power port and no signal input: nothing to measure, so it is not
    /// a part (a closed model runs with `phs simulate`).
    NotAPart,
    /// A model with inputs but no output (no open power port, no `signal_output`): a controller
    /// that would command nothing, such as a closed model whose subsystem has unlinked signal
    /// inputs.
    NoOutputs {
        /// The inputs it has.
        inputs: Vec<String>,
    },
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
            RuntimeError::Rate(r) if r.is_finite() && *r > crate::MAX_RATE => write!(
                f,
                "rate = {r:?} Hz: too high (at most 1 GHz: at a period of {:e} s a tick's increments fall below the \
                 states' last digits, and the controller's states would stand still)",
                1.0 / r
            ),
            RuntimeError::Rate(r) if r.is_finite() && *r > 0.0 => {
                write!(f, "rate = {r:?} Hz: too low (a controller counts up to 2⁴⁸ ticks, whose span must be finite)")
            }
            RuntimeError::Rate(r) => write!(f, "rate = {r:?} Hz: must be finite and > 0"),
            RuntimeError::Iterations(n) => write!(
                f,
                "max_iterations = {n}: must be 1 to {} (Newton's cap per solve: a tick's work is bounded)",
                crate::MAX_ITERATIONS
            ),
            RuntimeError::Method { method, from_part } => write!(
                f,
                "integrator '{method}'{} does not keep this part's energy balance, which every tick checks: use \
                 discrete-gradient (or midpoint or gauss2/gauss3 when every energy is quadratic)",
                if *from_part { " (the part's [simulation] integrator)" } else { "" }
            ),
            RuntimeError::NotAPart => write!(
                f,
                "the model has no open power port (`type = \"port\"`) and no `signal_input`: a controller \
                 has nothing to measure (a closed model runs with `phs simulate`)"
            ),
            RuntimeError::NoOutputs { inputs } => write!(
                f,
                "the model has no open power port (`type = \"port\"`) and no `signal_output`: a controller \
                 would command nothing (it reads {}; a closed model runs with `phs simulate`)",
                inputs.join(", ")
            ),
            RuntimeError::Parameter { name, message } => write!(f, "parameter '{name}': {message}"),
        }
    }
}

impl std::error::Error for RuntimeError {}

/// Why a tick failed (latched: [`Faults::STEP_FAILED`](crate::Faults::STEP_FAILED)).
#[derive(Debug)]
pub enum TickError {
    /// The step failed: Newton within its cap, a block's error, a non-finite value.
    Step(SolverError),
    /// The step converged but does not balance: `ΔH + D − S` is not round-off of the energies
    /// involved (a measurement far out of the controller's scale: a position that jumped by
    /// 10¹⁵ m in a period).
    Unbalanced {
        /// The step's end (s).
        time: f64,
        /// Its residual `ΔH + D − S` (J).
        residual: f64,
        /// The energies it is measured against (J).
        scale: f64,
    },
}

impl fmt::Display for TickError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TickError::Step(e) => write!(f, "{e}"),
            TickError::Unbalanced { time, residual, scale } => write!(
                f,
                "at t = {time} s the step does not balance: ΔH + D − S = {residual:e} J against energies of {scale:e} J \
                 (a measurement out of the controller's scale?)"
            ),
        }
    }
}

impl std::error::Error for TickError {}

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
