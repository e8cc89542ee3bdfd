//! The options of a run, when its signal blocks are evaluated, and the steps it takes.
//!
//! [`SimulationOptions::schedule`] is the one validation of the options shared by the library,
//! model files and the `phs` command; the [`Schedule`] it returns is the time grid the loop
//! steps through (see the time-grid section of [`Simulation`](crate::Simulation)).

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

use crate::error::SolverError;
use crate::method::{GradientKind, Method};

/// The most steps a run may take: 2⁵³, the largest count for which `t_start + k·dt` has an
/// exactly representable `k`.
pub const MAX_STEPS: f64 = 9_007_199_254_740_992.0;

/// An in-memory [`Trace`](crate::Trace) reserves at most this much up front (it grows past it as needed).
pub const TRACE_RESERVE_BYTES: usize = 64 << 20;

/// When the signal blocks (controllers) are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SignalMode {
    /// Inside every evaluation of the scheme (at its evaluation points).
    #[default]
    Continuous,
    /// At a fixed rate (Hz) with zero-order hold, as a digital controller; the period must be a
    /// whole number of steps.
    Sampled {
        /// Sampling rate (Hz).
        rate: f64,
    },
}

/// Options of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimulationOptions {
    /// The integrator.
    #[serde(serialize_with = "crate::method::serialize_name")]
    pub method: Method,
    /// The discrete gradient (for [`Method::DiscreteGradient`]).
    #[serde(skip)]
    pub gradient: GradientKind,
    /// Step (s).
    pub dt: f64,
    /// Start time (s).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// Record every `decimation`-th step (and always the last).
    pub decimation: usize,
    /// Signal-block evaluation mode.
    pub mode: SignalMode,
    /// Newton tolerance on the residual, relative to the state's magnitude. Raised, when
    /// smaller, to `4ε` times the most terms one flow row sums (a junction with `m` bonds
    /// cannot be resolved below about `mε`): it stays 1e-12 for ordinary models and becomes
    /// 8.9e-10 for one junction carrying 10⁶ springs.
    pub newton_tolerance: f64,
    /// Newton iteration limit per step.
    pub max_iterations: usize,
    /// Keep every step's totals in [`Ledger::steps`](crate::Ledger::steps) (memory O(steps); off by default, the
    /// ledger aggregates).
    pub ledger_steps: bool,
    /// The largest in-memory trace [`Simulation::new`](crate::Simulation::new) accepts (bytes); larger runs are refused
    /// before they start with the decimation that would fit. Streaming sinks are not limited.
    pub max_trace_bytes: usize,
    /// What to do with an initial state that violates a constraint between storages.
    pub start: StartMode,
}

/// What a run does with an initial state that violates a constraint between storages (a
/// storage in derivative causality: two capacitors in parallel at different voltages, two
/// rigidly joined masses at different speeds).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StartMode {
    /// Refuse it, naming the constraint and the values (the default).
    #[default]
    Refuse,
    /// Project it onto the constraints by an impulse through each multiplier (conserving what
    /// the junction structure conserves: the charge of a loop of capacitors, the momentum of
    /// rigidly joined masses), and book the energy the impulse takes as dissipated at `t_start`.
    /// Holonomic constraints of a PHS written directly are still refused.
    Project,
}

impl StartMode {
    /// The names a model file uses (`[simulation] start`).
    pub const NAMES: [&'static str; 2] = ["refuse", "project"];

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "refuse" => Some(Self::Refuse),
            "project" => Some(Self::Project),
            _ => None,
        }
    }
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            method: Method::DiscreteGradient,
            gradient: GradientKind::Auto,
            dt: 1e-3,
            t_start: 0.0,
            t_end: 1.0,
            decimation: 1,
            mode: SignalMode::Continuous,
            newton_tolerance: 1e-12,
            max_iterations: 50,
            ledger_steps: false,
            max_trace_bytes: DEFAULT_MAX_TRACE_BYTES,
            start: StartMode::Refuse,
        }
    }
}

/// The default of [`SimulationOptions::max_trace_bytes`]: 4 GiB.
pub const DEFAULT_MAX_TRACE_BYTES: usize = 4 << 30;

impl SimulationOptions {
    /// Defaults with this method, step and end time.
    pub fn new(method: Method, dt: f64, t_end: f64) -> Self {
        Self { method, dt, t_end, ..Self::default() }
    }

    /// The rows an in-memory trace of `width` columns keeps for a run planned as `schedule`
    /// (every `decimation`-th step, the start and the end), or
    /// [`SolverError::TraceTooLarge`] (with the decimation that would fit) past
    /// [`max_trace_bytes`](Self::max_trace_bytes).
    pub fn trace_rows(&self, schedule: &Schedule, width: usize) -> Result<usize, SolverError> {
        let rows = schedule.steps / self.decimation.max(1) + 2;
        let bytes = (rows as f64) * (width as f64) * 8.0;
        if bytes > self.max_trace_bytes as f64 {
            let fit = (self.max_trace_bytes as f64 / (width.max(1) as f64 * 8.0)).max(1.0);
            let decimation = (schedule.steps as f64 / fit).ceil().max(1.0);
            return Err(SolverError::TraceTooLarge {
                bytes,
                limit: self.max_trace_bytes,
                rows,
                columns: width,
                dt: self.dt,
                t_end: self.t_end,
                decimation: decimation as u64,
            });
        }
        Ok(rows)
    }

    /// Checks every option and plans the steps; the one validation shared by the library, model
    /// files and the `phs` command. Errors are [`SolverError::InvalidOption`] naming the option.
    pub fn schedule(&self) -> Result<Schedule, SolverError> {
        let o = self;
        if !(o.dt > 0.0 && o.dt.is_finite()) {
            return Err(invalid("dt", o.dt, "must be finite and > 0"));
        }
        if !o.t_start.is_finite() {
            return Err(invalid("t_start", o.t_start, "must be finite"));
        }
        if !(o.t_end.is_finite() && o.t_end > o.t_start) {
            return Err(invalid("t_end", o.t_end, &format!("must be finite and > t_start = {:?}", o.t_start)));
        }
        if o.decimation == 0 {
            return Err(invalid("decimation", 0, "must be a whole number ≥ 1"));
        }
        if !(o.newton_tolerance > 0.0 && o.newton_tolerance.is_finite()) {
            return Err(invalid("newton_tolerance", o.newton_tolerance, "must be finite and > 0"));
        }
        if o.max_iterations == 0 {
            return Err(invalid("max_iterations", 0, "must be ≥ 1"));
        }
        let span = o.t_end - o.t_start;
        let ratio = span / o.dt;
        if ratio.is_nan() || ratio > MAX_STEPS {
            return Err(invalid(
                "dt",
                o.dt,
                &format!(
                    "t_end − t_start = {span:?} s in steps of {:?} s is {ratio:.3e} steps, more than 2^53 ({MAX_STEPS:.3e}) \
                     that can be counted exactly: increase dt or shorten t_end",
                    o.dt
                ),
            ));
        }
        if o.dt > span {
            return Err(invalid(
                "dt",
                o.dt,
                &format!("longer than the run (t_end − t_start = {span:?} s), so there is nothing to step"),
            ));
        }
        let whole = ratio.round();
        let (steps, last_step) = if whole >= 1.0 && (ratio - whole).abs() <= 1e-9 * whole {
            (whole as usize, o.dt)
        } else {
            let full = ratio.floor();
            let last = o.t_end - (o.t_start + full * o.dt);
            if last <= 1e-9 * o.dt { (full as usize, o.dt) } else { (full as usize + 1, last) }
        };
        let samples_every = match o.mode {
            SignalMode::Continuous => 0,
            SignalMode::Sampled { rate } => period_steps(rate, o.dt).map_err(|e| invalid("rate", rate, &e.reason))?,
        };
        Ok(Schedule { steps, dt: o.dt, last_step, t_start: o.t_start, t_end: o.t_end, samples_every })
    }
}

/// The steps a run takes ([`SimulationOptions::schedule`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Schedule {
    /// Number of steps.
    pub steps: usize,
    /// The step (s).
    pub dt: f64,
    /// The last step (s): `dt`, or shorter when `t_end − t_start` is not a whole number of steps.
    pub last_step: f64,
    /// Start time (s).
    pub t_start: f64,
    /// Requested end time (s).
    pub t_end: f64,
    /// Steps per controller sample in sampled mode (0 in continuous mode).
    pub samples_every: usize,
}

impl Schedule {
    /// True when the last step is shorter than `dt`.
    pub fn has_short_last_step(&self) -> bool {
        self.last_step != self.dt
    }
    /// The time at the end of step `k` (`k = 0`: the start): `t_start + k·dt`, or `t_end` after
    /// a short last step.
    pub fn time(&self, k: usize) -> f64 {
        if k == self.steps && self.has_short_last_step() { self.t_end } else { self.t_start + k as f64 * self.dt }
    }
    /// The length of step `k` (0-based).
    pub fn step_length(&self, k: usize) -> f64 {
        if k + 1 == self.steps { self.last_step } else { self.dt }
    }
    /// The time the run ends at.
    pub fn end(&self) -> f64 {
        self.time(self.steps)
    }
}

pub(crate) fn invalid(option: &str, value: impl std::fmt::Debug, reason: &str) -> SolverError {
    // `{:?}` prints numbers short and exact (1e308, 0.001), never as 300 digits
    SolverError::InvalidOption { option: option.into(), value: format!("{value:?}"), reason: reason.into() }
}

/// Why a rate has no whole number of steps per sample ([`period_steps`]).
pub(crate) struct PeriodError {
    /// What the rate must satisfy.
    pub reason: String,
    /// The period is a number of steps, just not a whole one (≥ 1): a nearer rate would do.
    pub fractional: bool,
}

/// Steps per sample of `rate` Hz with step `dt`, or why there is no whole number of them.
pub(crate) fn period_steps(rate: f64, dt: f64) -> Result<usize, PeriodError> {
    let refused = |reason: String, fractional| Err(PeriodError { reason, fractional });
    if !(rate > 0.0 && rate.is_finite()) {
        return refused("must be finite and > 0".into(), false);
    }
    let per = 1.0 / (rate * dt);
    if per.is_nan() || per > MAX_STEPS {
        let reason = format!("its sample period 1/rate = {:?} s is more steps of dt than can be counted", 1.0 / rate);
        return refused(reason, false);
    }
    let k = per.round();
    if !(k >= 1.0 && (per - k).abs() <= 1e-6 * k) {
        let reason = format!(
            "the sample period 1/rate = {:?} s must be a whole number (≥ 1) of steps dt = {dt:?} s",
            1.0 / rate
        );
        return refused(reason, true);
    }
    Ok(k as usize)
}

impl SignalMode {
    /// The names [`FromStr`] accepts: `continuous`, `sampled`.
    pub const NAMES: [&'static str; 2] = ["continuous", "sampled"];

    /// The rate of `sampled` when nothing gives one (Hz): what `"sampled".parse()` returns, and
    /// the rate of a model file's or the command line's `mode = sampled` without a `rate`.
    pub const DEFAULT_RATE: f64 = 1000.0;

    /// Its name (one of [`SignalMode::NAMES`]; the rate is not part of it).
    pub fn name(self) -> &'static str {
        match self {
            SignalMode::Continuous => Self::NAMES[0],
            SignalMode::Sampled { .. } => Self::NAMES[1],
        }
    }

    /// The sampling rate (Hz), `None` when continuous.
    pub fn rate(self) -> Option<f64> {
        match self {
            SignalMode::Continuous => None,
            SignalMode::Sampled { rate } => Some(rate),
        }
    }

    /// This mode (a model file's) with a front end's `mode` and `rate` over it (the command
    /// line's `--mode`/`--rate`, Python's keywords): a rate alone means sampled at that rate, a
    /// bare `sampled` keeps a sampled mode's rate or takes [`DEFAULT_RATE`](Self::DEFAULT_RATE).
    /// `Err(rate)` when a rate is given with `continuous`.
    pub fn overridden(self, mode: Option<SignalMode>, rate: Option<f64>) -> Result<SignalMode, f64> {
        match (mode, rate) {
            (Some(SignalMode::Continuous), Some(r)) => Err(r),
            (Some(SignalMode::Continuous), None) => Ok(SignalMode::Continuous),
            (_, Some(rate)) => Ok(SignalMode::Sampled { rate }),
            (Some(sampled), None) if self == SignalMode::Continuous => Ok(sampled),
            _ => Ok(self),
        }
    }
}

/// The name only: `continuous` or `sampled` (the rate is [`SignalMode::rate`]).
impl fmt::Display for SignalMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SignalMode {
    type Err = SolverError;
    /// `continuous`, or `sampled` at [`SignalMode::DEFAULT_RATE`] (set the rate afterwards);
    /// anything else is [`SolverError::UnknownSignalMode`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "continuous" => Ok(SignalMode::Continuous),
            "sampled" => Ok(SignalMode::Sampled { rate: Self::DEFAULT_RATE }),
            _ => Err(SolverError::UnknownSignalMode { name: s.to_owned() }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_front_ends_mode_and_rate_over_a_files() {
        let file_sampled = SignalMode::Sampled { rate: 200.0 };
        let c = SignalMode::Continuous;
        // a rate alone samples at it; a bare `sampled` keeps the file's rate or takes the default
        assert_eq!(c.overridden(None, Some(50.0)), Ok(SignalMode::Sampled { rate: 50.0 }));
        assert_eq!(file_sampled.overridden("sampled".parse().ok(), None), Ok(file_sampled));
        assert_eq!(
            c.overridden("sampled".parse().ok(), None),
            Ok(SignalMode::Sampled { rate: SignalMode::DEFAULT_RATE })
        );
        assert_eq!(file_sampled.overridden(Some(c), None), Ok(c));
        assert_eq!(file_sampled.overridden(None, None), Ok(file_sampled));
        assert_eq!(c.overridden(Some(c), Some(10.0)), Err(10.0));
    }

    #[test]
    fn a_trace_past_its_limit_is_refused_with_the_decimation_that_fits() {
        let mut o = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 10.0);
        let plan = o.schedule().unwrap();
        assert_eq!(o.trace_rows(&plan, 4).unwrap(), 10_002);
        o.max_trace_bytes = 8 * 4 * 1000;
        match o.trace_rows(&plan, 4) {
            Err(SolverError::TraceTooLarge { rows, columns, decimation, .. }) => {
                assert_eq!((rows, columns, decimation), (10_002, 4, 10));
            }
            other => panic!("{other:?}"),
        }
    }
}
