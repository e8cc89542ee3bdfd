//! The simulation loop: a compiled system, an initial state, an integrator, a step, an end
//! time → recorded rows (into a [`Sink`]) and a [`Ledger`].
//!
//! Set-up ([`Simulation::new`], [`Simulation::with_sink`]) allocates the workspaces, the Newton
//! matrix with its symbolic factorization, and the ledger; the first implicit step allocates
//! the sparse LU's numeric factors. [`Simulation::step`] then allocates nothing (a test counts
//! allocations around a few hundred steps), except what a sink keeps: an in-memory
//! [`Trace`] reserves up to [`TRACE_RESERVE_BYTES`] up front and grows past that.
//!
//! Memory is O(states + what the sink keeps), never O(steps): the ledger aggregates as it goes
//! (unless [`SimulationOptions::ledger_steps`] asks for per-step records), and streaming sinks
//! ([`CsvSink`](crate::CsvSink), [`JsonLinesSink`](crate::JsonLinesSink)) keep one row.
//!
//! # Time grid
//!
//! Step `k` ends at `t_start + k·dt`, computed (not accumulated). When `t_end − t_start` is a
//! whole number of steps (to a relative 1e-9) the run takes exactly that many steps of `dt`
//! and ends at `t_start + n·dt`; otherwise it takes `⌊(t_end − t_start)/dt⌋` steps of `dt` and
//! one shorter last step that lands on `t_end`, which [`Schedule::last_step`] reports (and
//! `phs simulate` prints as a note).
//!
//! # Signal blocks: timing and evaluation order
//!
//! Each block runs continuously or sampled at a rate: its own [`BlockTiming`](phs_core::BlockTiming)
//! (set by the block, by `phs_elements::Timed`, or by a model file's `mode`/`rate` on the block)
//! or, when it says nothing, the run's [`SignalMode`]. [`BlockClock`] turns that into a period in
//! steps per block (0 = continuous); a rate whose period `1/rate` is not a whole number (≥ 1) of
//! steps `dt` is refused at set-up ([`SolverError::InvalidBlockRate`] names the block). Blocks of
//! one period form a rate group, sampled at steps `0, p, 2p, …` (times `t_start + j·p·dt`); any
//! number of groups coexist. A short last step is a step like the others (a sample falls on its
//! start if its index is a multiple of the period).
//!
//! Within every block evaluation, blocks run in the topological order of the signal links: a
//! block after every block whose output it reads (a loop of links between blocks is a compile
//! error). [`Simulation::step`] for step `k`, from `t` to `t + h`:
//!
//! 1. if `k` is a sample step of some group, the continuous blocks and the sampled blocks due
//!    at `k` are evaluated at `(t, x(t))`, then each due block is committed (its state updated
//!    with the inputs it saw); their outputs, computed from the state before the commit, are
//!    then **held** until their next sample. Blocks of other groups keep their held outputs, and
//!    blocks reading them see the held values. Measurements a due block reads (states, efforts,
//!    flows) are those at the start of the step;
//! 2. the integrator takes the step: at each of its evaluation points (the midpoint of the
//!    discrete gradient and implicit midpoint, the stages of Gauss–Legendre and RK4, in every
//!    Newton iteration) only the continuous blocks are evaluated (every block when none is
//!    sampled), with their state read-only;
//! 3. after the step is accepted, the continuous blocks are evaluated at `(t + h, x(t + h))`
//!    (the sampled blocks' outputs still those held over the step) and committed.
//!
//! Before the first step (after the first row is recorded from an evaluation of every block at
//! `(t_start, x₀)`), the continuous blocks are committed once at `(t_start, x₀)`. A block's
//! state therefore changes once per accepted step (continuous) or once per sample (sampled),
//! never inside an iteration. A recorded row at `t` shows a continuous block's outputs
//! evaluated at `(t, x(t))` (with the state before its commit there) and a sampled block's
//! outputs as applied over the step ending at `t` (those of its last sample before `t`; a
//! sample due at `t` shows from the next row on). The
//! modulation a sampled controller sets is constant over each of its periods, and the ledger's
//! balance stays exact to round-off: the power-conserving elements it modulates route exactly the
//! work done over the step.

use phs_core::{Phs, quadratic_energy};
use serde::Serialize;

use crate::clock::{BlockClock, period_steps};
use crate::error::SolverError;
use crate::ledger::{
    FlowEntry, FlowTotals, Ledger, PortSetEntry, RoutedEntry, StepTotals, StorageEntry, SubsystemEntry,
    UnboundedStorage,
};
use crate::method::{GradientKind, Method};
use crate::output::{Columns, Sink};
use crate::stepper::{Statistics, StepFailure, Stepper};
use crate::sums;
use crate::trace::Trace;

/// The most steps a run may take: 2⁵³, the largest count for which `t_start + k·dt` has an
/// exactly representable `k`.
pub const MAX_STEPS: f64 = 9_007_199_254_740_992.0;

/// An in-memory [`Trace`] reserves at most this much up front (it grows past it as needed).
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
    /// Keep every step's totals in [`Ledger::steps`] (memory O(steps); off by default, the
    /// ledger aggregates).
    pub ledger_steps: bool,
    /// The largest in-memory trace [`Simulation::new`] accepts (bytes); larger runs are refused
    /// before they start with the decimation that would fit. Streaming sinks are not limited.
    pub max_trace_bytes: usize,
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
                &format!("is longer than the run (t_end − t_start = {span:?} s): nothing to step"),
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
            SignalMode::Sampled { rate } => {
                period_steps(rate, o.dt).map_err(|reason| invalid("rate", rate, &reason))?
            }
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

/// What a finished (or failed) run produced. Its `Debug` output abbreviates the final state
/// (the trace and the ledger abbreviate themselves).
#[derive(Clone, PartialEq)]
pub struct SimulationResult<S = Trace> {
    /// Where the recorded rows went: an in-memory [`Trace`] by default, or the sink given to
    /// [`Simulation::with_sink`].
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

/// Consecutive `discrete-gradient4` steps whose dissipators return energy (beyond 1e-10 of
/// the energy stored or supplied) that stop a run with
/// [`SolverError::DampingAmplified`]: an amplified mode returns energy at every step, growing,
/// while the transient of a dissipation starting from zero lasts a step or two.
const AMPLIFIED_STEPS: usize = 10;

/// A running simulation, advanced step by step or to the end.
pub struct Simulation<'a, S: Sink = Trace> {
    sys: &'a Phs,
    opts: SimulationOptions,
    schedule: Schedule,
    clock: BlockClock,
    stepper: Stepper,
    x: Vec<f64>,
    x_new: Vec<f64>,
    t: f64,
    k: usize,
    block_state: Vec<f64>,
    sink: S,
    /// Selected columns (indices into the full row), `None` for all.
    select: Option<Vec<usize>>,
    /// The full row being recorded, and the selected values.
    row: Vec<f64>,
    picked: Vec<f64>,
    ledger: Ledger,
    /// The running values of `ledger.dissipators` and `ledger.inputs` (written into them when
    /// the run finishes).
    dissipated: FlowTotals,
    supplied: FlowTotals,
    /// Each energy block's `H_b` at the current state; empty when `H = ½ Σ kᵢ xᵢ²`
    /// ([`Phs::quadratic_diagonal`]), whose blocks' energies are recomputed from the state where
    /// they are needed ([`quadratic_energy`], as the system computes them, so the same numbers,
    /// and no pass writing them at every step; the discrete gradient reads no energies then).
    block_h: Vec<f64>,
    /// The same at the step's new state ([`Phs::block_energies_inplace`]), then summed (as the
    /// initial energy is: [`crate::sums`]) and swapped with `block_h`; empty with `block_h`.
    block_h_new: Vec<f64>,
    h_now: f64,
    last_residual: f64,
    cum_dissipated: f64,
    cum_supplied: f64,
    recorded_k: usize,
    /// Consecutive `discrete-gradient4` steps whose dampers returned energy.
    returning_steps: usize,
}

/// Runs a simulation to the end, keeping every column in memory.
pub fn simulate(sys: &Phs, x0: &[f64], opts: SimulationOptions) -> Result<SimulationResult, Box<SimulationFailure>> {
    match Simulation::new(sys, x0, opts) {
        Ok(sim) => sim.run(),
        Err(error) => {
            Err(Box::new(SimulationFailure { error, partial: empty_result(sys, x0, opts, Trace::default()) }))
        }
    }
}

/// Runs a simulation to the end, handing the selected columns to `sink` as they are computed.
pub fn simulate_into<S: Sink>(
    sys: &Phs,
    x0: &[f64],
    opts: SimulationOptions,
    columns: &Columns,
    sink: S,
) -> Result<SimulationResult<S>, Box<SimulationFailure<S>>> {
    // the sink is moved into the simulation; a set-up failure hands back a fresh one only if
    // we keep it, so set-up is checked before the move
    if let Err(error) = check_setup(sys, x0, &opts, columns) {
        return Err(Box::new(SimulationFailure { error, partial: empty_result(sys, x0, opts, sink) }));
    }
    match Simulation::with_sink(sys, x0, opts, columns, sink) {
        Ok(sim) => sim.run(),
        Err((error, sink)) => Err(Box::new(SimulationFailure { error, partial: empty_result(sys, x0, opts, sink) })),
    }
}

fn empty_result<S>(sys: &Phs, x0: &[f64], opts: SimulationOptions, sink: S) -> SimulationResult<S> {
    let h0 = if x0.len() == sys.n_states() { sys.hamiltonian(x0) } else { f64::NAN };
    SimulationResult {
        trace: sink,
        ledger: Ledger::empty(opts.method, h0),
        final_state: x0.to_vec(),
        final_time: opts.t_start,
        stats: Statistics::default(),
        options: opts,
        schedule: None,
    }
}

fn invalid(option: &str, value: impl std::fmt::Debug, reason: &str) -> SolverError {
    // `{:?}` prints numbers short and exact (1e308, 0.001), never as 300 digits
    SolverError::InvalidOption { option: option.into(), value: format!("{value:?}"), reason: reason.into() }
}

/// The names of every trace column of `sys`, in order (see [`Trace`]).
pub fn trace_columns(sys: &Phs) -> Vec<String> {
    use crate::trace::columns::{DISSIPATED, ENERGY, RESIDUAL, SUPPLIED, TIME};
    let mut names = vec![TIME.to_owned()];
    names.extend(sys.state_names());
    names.extend(sys.inputs().iter().map(|i| i.name.to_string()));
    names.extend(sys.inputs().iter().map(|i| i.output.to_string()));
    names.extend(sys.signal_names().iter().map(|n| n.to_string()));
    names.extend([ENERGY, DISSIPATED, SUPPLIED, RESIDUAL].map(String::from));
    names
}

/// Every trace column of `sys` with a one-line definition (the table in [`Trace`]'s docs,
/// per column), for `phs check` and documentation.
pub fn trace_column_definitions(sys: &Phs) -> Vec<(String, String)> {
    use crate::trace::columns::{DISSIPATED, ENERGY, RESIDUAL, SUPPLIED, TIME};
    let mut v = vec![(TIME.to_owned(), "time (s): t_start + k·dt exactly; a short last step ends at t_end".to_owned())];
    for st in sys.states() {
        v.push((st.name.to_string(), format!("state of '{}' at t", st.element)));
    }
    for i in sys.inputs() {
        v.push((
            i.name.to_string(),
            "input ū: step average over the step ending at t (the scheme's quadrature)".into(),
        ));
    }
    for i in sys.inputs() {
        v.push((
            i.output.to_string(),
            format!("output ȳ conjugate to {}: step average; dt·ū·ȳ is the step's supply", i.name),
        ));
    }
    for n in sys.signal_names() {
        v.push((n.to_string(), "signal: block output at (t, x), or the value held since the last sample".into()));
    }
    v.push((ENERGY.into(), "total stored energy H(x(t)) (J), evaluated at the recorded state".into()));
    v.push((DISSIPATED.into(), "energy dissipated since t_start (J), cumulative".into()));
    v.push((
        SUPPLIED.into(),
        "energy supplied through the inputs since t_start (J, + into the system), cumulative".into(),
    ));
    v.push((RESIDUAL.into(), "ΔH + D − S of the step ending at t (J, absolute), 0 on the first row".into()));
    v
}

/// Resolves a column selection into indices of the full row (`t` first).
fn resolve(all: &[String], columns: &Columns) -> Result<Option<Vec<usize>>, SolverError> {
    let Columns::Only(names) = columns else { return Ok(None) };
    let mut idx = vec![0];
    for c in names {
        if c == "t" {
            continue;
        }
        let i = all
            .iter()
            .position(|n| n == c)
            .ok_or_else(|| SolverError::UnknownColumn { name: c.clone(), columns: all.to_vec() })?;
        idx.push(i);
    }
    Ok(Some(idx))
}

fn check_setup(
    sys: &Phs,
    x0: &[f64],
    opts: &SimulationOptions,
    columns: &Columns,
) -> Result<(Schedule, BlockClock), SolverError> {
    let n = sys.n_states();
    if x0.len() != n {
        return Err(invalid("initial state length", x0.len(), &format!("the system has {n} states")));
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(SolverError::NonFinite { time: opts.t_start, step: 0, state: sys.states()[i].name.to_string() });
    }
    resolve(&trace_columns(sys), columns)?;
    let schedule = opts.schedule()?;
    Ok((schedule, BlockClock::new(sys, opts.dt, opts.mode)?))
}

impl<'a> Simulation<'a, Trace> {
    /// Sets a run up that keeps every column in memory; checks the options, the initial state
    /// and that the trace fits in [`SimulationOptions::max_trace_bytes`].
    pub fn new(sys: &'a Phs, x0: &[f64], opts: SimulationOptions) -> Result<Self, SolverError> {
        Self::with_columns(sys, x0, opts, &Columns::All)
    }

    /// [`new`](Self::new) keeping only some columns.
    pub fn with_columns(
        sys: &'a Phs,
        x0: &[f64],
        opts: SimulationOptions,
        columns: &Columns,
    ) -> Result<Self, SolverError> {
        let (schedule, _) = check_setup(sys, x0, &opts, columns)?;
        let all = trace_columns(sys);
        let width = resolve(&all, columns)?.map_or(all.len(), |idx| idx.len());
        let rows = schedule.steps / opts.decimation + 2;
        let bytes = (rows as f64) * (width as f64) * 8.0;
        if bytes > opts.max_trace_bytes as f64 {
            let fit = (opts.max_trace_bytes as f64 / (width as f64 * 8.0)).max(1.0);
            let decimation = (schedule.steps as f64 / fit).ceil().max(1.0);
            return Err(SolverError::TraceTooLarge {
                bytes,
                limit: opts.max_trace_bytes,
                rows,
                columns: width,
                dt: opts.dt,
                t_end: opts.t_end,
                decimation: decimation as u64,
            });
        }
        let mut sim = Self::with_sink(sys, x0, opts, columns, Trace::default()).map_err(|(e, _)| e)?;
        let reserve = rows.min(TRACE_RESERVE_BYTES / (8 * width.max(1)));
        sim.sink.reserve_rows(reserve);
        Ok(sim)
    }
}

impl<'a, S: Sink> Simulation<'a, S> {
    /// Sets a run up that hands the selected `columns` of every recorded row to `sink`. On
    /// failure the sink comes back with the error.
    pub fn with_sink(
        sys: &'a Phs,
        x0: &[f64],
        opts: SimulationOptions,
        columns: &Columns,
        mut sink: S,
    ) -> Result<Self, (SolverError, S)> {
        let (schedule, clock) = match check_setup(sys, x0, &opts, columns) {
            Ok(s) => s,
            Err(e) => return Err((e, sink)),
        };
        let all = trace_columns(sys);
        let select = match resolve(&all, columns) {
            Ok(s) => s,
            Err(e) => return Err((e, sink)),
        };
        let names: Vec<String> = match &select {
            None => all.clone(),
            Some(idx) => idx.iter().map(|&i| all[i].clone()).collect(),
        };
        if let Err(e) = sink.begin(&names) {
            return Err((SolverError::output(opts.t_start, 0, &e), sink));
        }
        let n = sys.n_states();
        let stepper = Stepper::new(
            sys,
            opts.method,
            opts.gradient,
            opts.newton_tolerance,
            opts.max_iterations,
            clock.periods().to_vec(),
        );
        let mut block_h = vec![0.0; sys.energy_blocks().len()];
        sys.block_energies_inplace(x0, &mut block_h);
        // summed as every step's energy is, so that a state that does not move rises by zero
        let h0 = sums::sum(block_h.len(), 0.0, |b| block_h[b]);
        let ledger = initial_ledger(sys, &opts, &block_h, h0);
        if sys.quadratic_diagonal().is_some() {
            block_h = Vec::new();
        }
        let (dissipated, supplied) = (FlowTotals::new(&ledger.dissipators), FlowTotals::new(&ledger.inputs));
        let mut sim = Self {
            sys,
            opts,
            schedule,
            clock,
            stepper,
            x: x0.to_vec(),
            x_new: vec![0.0; n],
            t: opts.t_start,
            k: 0,
            block_state: sys.initial_block_state(),
            picked: vec![0.0; select.as_ref().map_or(0, Vec::len)],
            select,
            row: vec![0.0; all.len()],
            sink,
            ledger,
            dissipated,
            supplied,
            block_h_new: vec![0.0; block_h.len()],
            block_h,
            h_now: h0,
            last_residual: 0.0,
            cum_dissipated: 0.0,
            cum_supplied: 0.0,
            recorded_k: usize::MAX,
            returning_steps: 0,
        };
        // the first row: an evaluation at the initial point
        let (t, x) = (sim.t, sim.x.clone());
        let mut f = vec![0.0; n];
        if let Err(source) = sys.rhs(t, &x, &sim.block_state, &mut sim.stepper.ws, &mut f) {
            return Err((SolverError::Model { time: t, step: 0, source }, sim.sink));
        }
        sys.outputs_inplace(&mut sim.stepper.ws);
        let (u, y) = (sim.stepper.ws.inputs().to_vec(), sim.stepper.ws.outputs().to_vec());
        if let Err(e) = sim.record(&u, &y, 0.0) {
            return Err((e, sim.sink));
        }
        // the continuous blocks' first commit, at the start (the sampled ones commit at their
        // sample at step 0)
        if let Err(source) = sys.commit_blocks(t, &x, &mut sim.block_state, sim.clock.continuous(), &mut sim.stepper.ws)
        {
            return Err((SolverError::Model { time: t, step: 0, source }, sim.sink));
        }
        Ok(sim)
    }

    /// Watches passivity with respect to these inputs only (by name): the ledger then tracks
    /// `max H(t) − H(0) − S_ports(t)`, which [`Ledger::audit_wrt`] and
    /// [`assert_passive_wrt`](crate::assert_passive_wrt) check. Call before the first step.
    pub fn watch_ports(&mut self, ports: &[&str]) -> Result<(), SolverError> {
        if self.k > 0 {
            return Err(invalid("watch_ports", ports, "must be called before the first step"));
        }
        let mut inputs = Vec::new();
        for p in ports {
            let i = self.sys.input_index(p).ok_or_else(|| SolverError::UnknownInput {
                name: (*p).to_owned(),
                inputs: self.sys.inputs().iter().map(|i| i.name.to_string()).collect(),
            })?;
            if !inputs.contains(&i) {
                inputs.push(i);
            }
        }
        self.ledger.port_sets.push(PortSetEntry {
            ports: inputs.iter().map(|&i| self.sys.inputs()[i].name.to_string()).collect(),
            supplied: 0.0,
            max_created: 0.0,
            created_at: None,
            inputs,
        });
        Ok(())
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// Current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }
    /// Steps taken so far.
    pub fn steps_taken(&self) -> usize {
        self.k
    }
    /// The steps planned.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }
    /// When each block runs (its sample period in steps).
    pub fn clock(&self) -> &BlockClock {
        &self.clock
    }
    /// True when the end time is reached.
    pub fn is_finished(&self) -> bool {
        self.k >= self.schedule.steps
    }
    /// The sink (rows so far).
    pub fn sink(&self) -> &S {
        &self.sink
    }

    fn record(&mut self, u: &[f64], y: &[f64], residual: f64) -> Result<(), SolverError> {
        let sys = self.sys;
        let ws = &self.stepper.ws;
        let row = &mut self.row;
        let mut c = 0;
        row[c] = self.t;
        c += 1;
        row[c..c + self.x.len()].copy_from_slice(&self.x);
        c += self.x.len();
        row[c..c + u.len()].copy_from_slice(u);
        c += u.len();
        row[c..c + y.len()].copy_from_slice(y);
        c += y.len();
        let ns = sys.n_signals();
        row[c..c + ns].copy_from_slice(ws.signals());
        c += ns;
        row[c] = self.h_now;
        row[c + 1] = self.cum_dissipated;
        row[c + 2] = self.cum_supplied;
        row[c + 3] = residual;
        self.recorded_k = self.k;
        let written = match &self.select {
            None => self.sink.row(&self.row),
            Some(idx) => {
                for (p, &i) in self.picked.iter_mut().zip(idx) {
                    *p = self.row[i];
                }
                self.sink.row(&self.picked)
            }
        };
        written.map_err(|e| SolverError::output(self.t, self.k, &e))
    }

    fn fail(&self, f: StepFailure) -> SolverError {
        let (time, step) = (self.t, self.k);
        match f {
            StepFailure::Newton { residual, iterations } => {
                SolverError::NewtonFailed { time, step, residual, iterations }
            }
            StepFailure::Singular => SolverError::Singular { time, step },
            StepFailure::Model(source) => SolverError::Model { time, step, source },
        }
    }

    /// The error for a non-finite state after the step to `t_next`, naming the first such state.
    fn non_finite(&self, t_next: f64) -> SolverError {
        let i = self.x_new.iter().position(|v| !v.is_finite()).unwrap_or(0);
        let state = self.sys.states().get(i).map(|s| s.name.to_string()).unwrap_or_default();
        SolverError::NonFinite { time: t_next, step: self.k, state }
    }

    /// Takes one step. Returns `Ok(false)` once the end time is reached.
    pub fn step(&mut self) -> Result<bool, SolverError> {
        if self.is_finished() {
            return Ok(false);
        }
        let sys = self.sys;
        let t = self.t;
        let h = self.schedule.step_length(self.k);
        let t_next = self.schedule.time(self.k + 1);
        if self.clock.is_sample_step(self.k) {
            // the samples of the blocks due: evaluate at (t, x), commit, hold their outputs
            let k = self.k;
            sys.update_selected(t, &self.x, &self.block_state, self.clock.sampling(k), &mut self.stepper.ws)
                .and_then(|_| {
                    sys.commit_blocks(t, &self.x, &mut self.block_state, self.clock.due(k), &mut self.stepper.ws)
                })
                .map_err(|source| SolverError::Model { time: t, step: k, source })?;
        }
        let res = self.stepper.step(sys, t, h, &self.x, &self.block_h, &self.block_state, &mut self.x_new);
        res.map_err(|f| self.fail(f))?;
        if self.opts.method == Method::DiscreteGradient4 {
            // dissipation is exactly non-negative for the other implicit methods; this one's
            // backward sub-step returns damper energy, which the forward ones outweigh unless it
            // amplifies a damped mode: then every step creates energy, more at each. A few
            // steps may show a negative remainder where a dissipation starts from zero (the
            // fourth-order error of its quadrature is then as large as the dissipation itself:
            // 8e-11 J against 3e-8 J supplied at the first step of a driven circuit at rest,
            // two steps of a joint starting to move against friction: the most in any test); a
            // run of `AMPLIFIED_STEPS` is the instability.
            let d = self.stepper.ledger.total_dissipated();
            let scale = self.h_now.abs().max(self.stepper.ledger.total_supplied().abs());
            if d < -1e-10 * scale && d < -f64::MIN_POSITIVE {
                self.returning_steps += 1;
                if self.returning_steps >= AMPLIFIED_STEPS {
                    return Err(SolverError::DampingAmplified {
                        time: t,
                        step: self.k,
                        energy: -d,
                        stored: self.h_now,
                    });
                }
            } else {
                self.returning_steps = 0;
            }
        }
        // the ledger of the step
        // the change of the stored energy and the new energy, summed over the blocks (in
        // lanes: `sums`)
        let (stored, h_new);
        if let Some(k) = sys.quadratic_diagonal() {
            // one block per state, in state order, each `H_b` at x and at x' (see `block_h`)
            let (n, x1, x) = (k.len(), &self.x_new[..k.len()], &self.x[..k.len()]);
            (stored, h_new) = sums::sum2(n, 0.0, |i| {
                let (k, x1, x) = (k[i], x1[i], x[i]);
                let hb = quadratic_energy(k, x1);
                (hb - quadratic_energy(k, x), hb)
            });
            // a state that is not finite makes its ½ k x² and so the sum not finite (NaN for
            // k = 0): the finiteness check of the state rides along
            if !h_new.is_finite() && self.x_new.iter().any(|v| !v.is_finite()) {
                return Err(self.non_finite(t_next));
            }
        } else {
            if self.x_new.iter().any(|v| !v.is_finite()) {
                return Err(self.non_finite(t_next));
            }
            sys.block_energies_inplace(&self.x_new, &mut self.block_h_new);
            let (new, old) = (&self.block_h_new[..], &self.block_h[..self.block_h_new.len()]);
            (stored, h_new) = sums::sum2(new.len(), 0.0, |b| (new[b] - old[b], new[b]));
            std::mem::swap(&mut self.block_h, &mut self.block_h_new);
        }
        let lg = &self.stepper.ledger;
        // the step's totals, summed as the running values are booked
        let (d, s) = (self.dissipated.add(&lg.dissipated), self.supplied.add(&lg.supplied));
        let residual = stored + d - s;
        self.last_residual = residual;
        let l = &mut self.ledger;
        for (k, e) in l.modulated.iter_mut().enumerate() {
            e.routed += lg.routed[k];
            e.net += lg.routed_net[k];
            e.max_step_net = e.max_step_net.max(lg.routed_net[k].abs());
        }
        for sub in l.subsystems.iter_mut() {
            let supplied: f64 = sub.ports.iter().map(|&p| lg.boundary[p]).sum();
            sub.supplied += supplied;
            sub.dissipated += sub.dissipators.iter().map(|&i| lg.dissipated[i]).sum::<f64>();
            let hs: f64 = sub.blocks.iter().map(|&b| block_energy(sys, &self.block_h, &self.x_new, b)).sum();
            sub.stored_change = hs - sub.h0;
            sub.max_created = sub.max_created.max(sub.stored_change - sub.supplied);
        }
        self.h_now = h_new;
        self.cum_dissipated += d;
        self.cum_supplied += s;
        let at = Some((self.k, t_next));
        let rise = h_new - l.initial_energy;
        l.max_energy = l.max_energy.max(h_new);
        if rise > l.max_rise {
            l.max_rise = rise;
            l.rise_at = at;
        }
        let created = rise - self.cum_supplied;
        if created > l.max_created {
            l.max_created = created;
            l.created_at = at;
        }
        for set in l.port_sets.iter_mut() {
            set.supplied += set.inputs.iter().map(|&i| lg.supplied[i]).sum::<f64>();
            let c = rise - set.supplied;
            if c > set.max_created {
                set.max_created = c;
                set.created_at = at;
            }
        }
        let totals = StepTotals { t: t_next, stored, dissipated: d, supplied: s, residual };
        if l.worst.is_none_or(|(_, w)| residual.abs() > w.residual.abs()) {
            l.worst = Some((self.k, totals));
        }
        l.n_steps += 1;
        if self.opts.ledger_steps {
            l.steps.push(totals);
        }
        sys.commit_blocks(t_next, &self.x_new, &mut self.block_state, self.clock.continuous(), &mut self.stepper.ws)
            .map_err(|source| SolverError::Model { time: t_next, step: self.k, source })?;
        std::mem::swap(&mut self.x, &mut self.x_new);
        self.t = t_next;
        self.k += 1;
        if self.k.is_multiple_of(self.opts.decimation) || self.is_finished() {
            let (u, y) = (std::mem::take(&mut self.stepper.ledger.u), std::mem::take(&mut self.stepper.ledger.y));
            let r = self.record(&u, &y, residual);
            self.stepper.ledger.u = u;
            self.stepper.ledger.y = y;
            r?;
        }
        Ok(!self.is_finished())
    }

    /// Runs to the end; on failure returns the error with everything computed before it.
    pub fn run(mut self) -> Result<SimulationResult<S>, Box<SimulationFailure<S>>> {
        while !self.is_finished() {
            if let Err(error) = self.step() {
                return Err(Box::new(SimulationFailure { error, partial: self.finish() }));
            }
        }
        self.try_finish()
    }

    /// Stops here: records the last state if it was not (decimation, failure), flushes the
    /// sink, and returns what was computed, or the sink's error with it.
    pub fn try_finish(mut self) -> Result<SimulationResult<S>, Box<SimulationFailure<S>>> {
        let mut error = None;
        if self.recorded_k != self.k {
            let (u, y) = (self.stepper.ledger.u.clone(), self.stepper.ledger.y.clone());
            let r = self.last_residual;
            error = self.record(&u, &y, r).err();
        }
        if let Err(e) = self.sink.finish() {
            error.get_or_insert(SolverError::output(self.t, self.k, &e));
        }
        for (b, e) in self.ledger.storage.iter_mut().enumerate() {
            e.last = block_energy(self.sys, &self.block_h, &self.x, b);
        }
        self.dissipated.write_into(&mut self.ledger.dissipators);
        self.supplied.write_into(&mut self.ledger.inputs);
        let result = SimulationResult {
            trace: self.sink,
            ledger: self.ledger,
            final_state: self.x,
            final_time: self.t,
            stats: self.stepper.stats,
            options: self.opts,
            schedule: Some(self.schedule),
        };
        match error {
            None => Ok(result),
            Some(error) => Err(Box::new(SimulationFailure { error, partial: result })),
        }
    }

    /// [`try_finish`](Self::try_finish), keeping what was computed even when the sink failed.
    pub fn finish(self) -> SimulationResult<S> {
        match self.try_finish() {
            Ok(r) => r,
            Err(f) => f.partial,
        }
    }
}

/// Energy block `b`'s `H_b` at `x`, of which `block_h` holds the blocks' energies unless `H` is
/// quadratic and diagonal (see `Simulation::block_h`).
fn block_energy(sys: &Phs, block_h: &[f64], x: &[f64], b: usize) -> f64 {
    match sys.quadratic_diagonal() {
        Some(k) => quadratic_energy(k[b], x[b]),
        None => block_h[b],
    }
}

/// The ledger before the first step.
fn initial_ledger(sys: &Phs, opts: &SimulationOptions, block_h: &[f64], h0: f64) -> Ledger {
    let dissipators = sys.dissipator_names();
    // one entry per embedded instance with power ports, in the order of its first port; its
    // storages and dissipators (nested instances' included) come from the compiler's
    // subsystem table, not from the names
    let mut parts: Vec<_> = sys.subsystems().iter().filter(|s| !s.ports.is_empty()).collect();
    parts.sort_by_key(|s| s.ports.first().map(|p| p.index()));
    let subsystems = parts
        .into_iter()
        .map(|s| {
            let blocks: Vec<usize> = s.energy_blocks.iter().map(|b| b.index()).collect();
            SubsystemEntry {
                instance: s.path.clone(),
                supplied: 0.0,
                stored_change: 0.0,
                dissipated: 0.0,
                max_created: 0.0,
                h0: blocks.iter().filter_map(|&b| block_h.get(b)).sum(),
                dissipators: s.dissipators.iter().map(|d| d.index()).collect(),
                blocks,
                ports: s.ports.iter().map(|p| p.index()).collect(),
            }
        })
        .collect();
    // min_step starts above every step, so it is the smallest step's energy (∞ before a step)
    let flow = |name: String| FlowEntry { name, energy: 0.0, min_step: f64::INFINITY, max_cumulative: 0.0 };
    Ledger {
        storage: sys
            .energy_blocks()
            .iter()
            .zip(block_h)
            .map(|(b, &h)| StorageEntry { element: b.element.to_string(), initial: h, last: h })
            .collect(),
        dissipators: dissipators.into_iter().map(flow).collect(),
        inputs: sys.inputs().iter().map(|i| flow(i.name.to_string())).collect(),
        modulated: sys
            .modulated_elements()
            .iter()
            .map(|m| RoutedEntry { element: m.clone(), routed: 0.0, net: 0.0, max_step_net: 0.0 })
            .collect(),
        subsystems,
        unbounded: sys
            .unbounded_storages()
            .into_iter()
            .map(|u| UnboundedStorage { element: u.element, reason: u.reason })
            .collect(),
        all_quadratic: sys.energy_blocks().iter().all(|b| b.is_quadratic()),
        ..Ledger::empty(opts.method, h0)
    }
}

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

#[cfg(test)]
mod tests {
    use phs_core::{BondGraph, DirectPhs, Matrix, QuadraticEnergy, Variable, compile};

    use super::*;

    /// An oscillator `H = (q² + p²)/2` with damping `r` on `p`, starting at `x0`, with one
    /// port on `p` if `port` is given.
    fn oscillator(name: &str, r: f64, x0: [f64; 2], port: Option<Variable>) -> DirectPhs {
        let mut b = DirectPhs::builder(&["q", "p"], QuadraticEnergy::diagonal(&[1.0, 1.0]))
            .interconnection(Matrix::from_rows(&[&[0.0, 1.0], &[-1.0, 0.0]]))
            .dissipation(Matrix::from_rows(&[&[0.0, 0.0], &[0.0, r]]))
            .initial(&x0);
        if let Some(v) = port {
            b = b.port("u", v, &[0.0, 1.0]);
        }
        b.build(name).expect("a valid oscillator")
    }

    /// The ledger's subsystem entries come from the compiler's table: `ctrl` holds the
    /// storage and dissipation of `ctrl.inner` nested in it, and nothing of the sibling
    /// instance `ctrl2` or of the top-level `ctrl_x`, whose names start like it.
    #[test]
    fn subsystem_entries_follow_the_flattening_not_the_names() {
        let mut inner = BondGraph::new();
        inner.add_direct("n", oscillator("n", 0.5, [0.0, 1.0], None)).expect("unique");
        let mut ctrl = BondGraph::new();
        let a = ctrl.add_port("a", Variable::Effort).expect("unique");
        let m = ctrl.add_direct("m", oscillator("m", 0.1, [0.0, 0.0], Some(Variable::Effort))).expect("unique");
        ctrl.bond(a, m.port(0)).expect("free ports");
        ctrl.add_subsystem("inner", inner).expect("unique");
        let mut sibling = BondGraph::new();
        let b = sibling.add_port("b", Variable::Effort).expect("unique");
        let k = sibling.add_direct("k", oscillator("k", 0.3, [0.5, 0.0], Some(Variable::Effort))).expect("unique");
        sibling.bond(b, k.port(0)).expect("free ports");
        let mut top = BondGraph::new();
        let x = top.add_direct("ctrl_x", oscillator("ctrl_x", 0.4, [1.0, 0.0], Some(Variable::Flow))).expect("unique");
        let c = top.add_subsystem("ctrl", ctrl).expect("unique");
        let port = top.port_named(c, "a").expect("the part's port");
        top.bond(x.port(0), port).expect("free ports");
        let y =
            top.add_direct("ctrl2_x", oscillator("ctrl2_x", 0.0, [0.0, 0.2], Some(Variable::Flow))).expect("unique");
        let c2 = top.add_subsystem("ctrl2", sibling).expect("unique");
        let port = top.port_named(c2, "b").expect("the part's port");
        top.bond(y.port(0), port).expect("free ports");
        let sys = compile(&top).expect("a valid model");

        let r = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 0.01, 1.0))
            .expect("runs");
        let l = &r.ledger;
        let instances: Vec<&str> = l.subsystems.iter().map(|s| s.instance.as_str()).collect();
        assert_eq!(instances, ["ctrl", "ctrl2"]);
        let dissipated = |name: &str| l.dissipators.iter().find(|d| d.name == name).map(|d| d.energy);
        let (dm, dn) = (dissipated("ctrl.m").expect("booked"), dissipated("ctrl.inner.n").expect("booked"));
        let entry = &l.subsystems[0];
        assert!(dn > 0.1 && dm > 0.0, "both dissipate: {dm} {dn}");
        assert!((entry.dissipated - (dm + dn)).abs() < 1e-12, "{} vs {}", entry.dissipated, dm + dn);
        // its balance closes only with the nested instance's storage and dissipation in it
        let residual = entry.stored_change + entry.dissipated - entry.supplied;
        assert!(residual.abs() < 1e-12, "ctrl's residual {residual:e}");
        assert!(entry.supplied > 0.01, "ctrl_x pushed energy into ctrl: {}", entry.supplied);
        let sibling = &l.subsystems[1];
        let dk = dissipated("ctrl2.k").expect("booked");
        assert!((sibling.dissipated - dk).abs() < 1e-12);
        let residual = sibling.stored_change + sibling.dissipated - sibling.supplied;
        assert!(residual.abs() < 1e-12, "ctrl2's residual {residual:e}");
    }
}
