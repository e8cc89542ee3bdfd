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
//! or, when it says nothing, the run's [`SignalMode`](crate::SignalMode). [`BlockClock`] turns that into a period in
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

use std::sync::Arc;

use phs_core::Phs;

mod external;
mod system_ref;

use system_ref::SystemRef;

use crate::clock::BlockClock;
use crate::error::SolverError;
use crate::ledger::{Booking, Ledger, PortSetEntry};
use crate::options::{Schedule, SimulationOptions, TRACE_RESERVE_BYTES, invalid};
use crate::output::{Columns, Sink};
use crate::result::{SimulationFailure, SimulationResult};
use crate::stepper::{Statistics, StepAt, StepFailure, Stepper, Stored};
use crate::trace::Trace;
use crate::trace::{resolve, trace_columns};

/// A running simulation, advanced step by step or to the end.
pub struct Simulation<'a, S: Sink = Trace> {
    sys: SystemRef<'a>,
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
    /// The ledger being booked, with the running energies it is formed from.
    booking: Booking,
    recorded_k: usize,
    /// The step whose start was sampled ahead of it ([`Simulation::sample`]; `usize::MAX`: none)
    sampled_k: usize,
    /// The workspace holds the sample's evaluation at `(t, x)`, inputs unchanged since
    sampled_fresh: bool,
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
        let rows = opts.trace_rows(&schedule, width)?;
        let mut sim = Self::with_sink(sys, x0, opts, columns, Trace::default()).map_err(|(e, _)| e)?;
        let reserve = rows.min(TRACE_RESERVE_BYTES / (8 * width.max(1)));
        sim.sink.reserve_rows(reserve);
        Ok(sim)
    }
}

impl<S: Sink> Simulation<'static, S> {
    /// [`with_sink`](Simulation::with_sink) for a run that shares the system instead of
    /// borrowing it, so that it can be kept anywhere (a controller held by Python or C, a
    /// thread of its own). Steps exactly as a borrowing run does.
    pub fn shared_with_sink(
        sys: Arc<Phs>,
        x0: &[f64],
        opts: SimulationOptions,
        columns: &Columns,
        sink: S,
    ) -> Result<Self, (SolverError, S)> {
        Self::set_up(SystemRef::Shared(sys), x0, opts, columns, sink)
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
        sink: S,
    ) -> Result<Self, (SolverError, S)> {
        Self::set_up(SystemRef::Borrowed(sys), x0, opts, columns, sink)
    }

    fn set_up(
        system: SystemRef<'a>,
        x0: &[f64],
        opts: SimulationOptions,
        columns: &Columns,
        mut sink: S,
    ) -> Result<Self, (SolverError, S)> {
        let held = system.clone();
        let sys: &Phs = &held;
        let (schedule, clock) = match check_setup(sys, x0, &opts, columns) {
            Ok(s) => s,
            Err(e) => return Err((e, sink)),
        };
        // the start: projected onto the constraints between storages if asked, then checked
        let (start, projection) = match crate::consistency::start_of(sys, x0, &opts) {
            Ok(s) => s,
            Err(e) => return Err((e, sink)),
        };
        let start = &start[..];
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
        let mut booking = Booking::new(sys, &opts, start);
        if let Some(p) = &projection {
            booking.book_projection(sys, x0, p);
        }
        let x0 = start;
        let mut sim = Self {
            sys: system,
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
            booking,
            recorded_k: usize::MAX,
            sampled_k: usize::MAX,
            sampled_fresh: false,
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
        self.booking.ledger.port_sets.push(PortSetEntry {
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
        let sys = &*self.sys;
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
        // each holonomic constraint's residual at the state and multiplier over the step
        for (k, con) in sys.constraints().iter().enumerate() {
            if let Some(g) = con.value(&self.x) {
                let pos = self.stepper.con.active.iter().position(|&a| a == k);
                let lambda = if self.k == 0 { 0.0 } else { pos.map_or(0.0, |p| self.stepper.con.lambda[p]) };
                row[c] = g;
                row[c + 1] = lambda;
                c += 2;
            }
        }
        row[c] = self.booking.h_now;
        row[c + 1] = self.booking.cum_dissipated;
        row[c + 2] = self.booking.cum_supplied;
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
            StepFailure::Newton { residual, iterations } if !self.stepper.con.active.is_empty() => {
                let names: Vec<String> =
                    self.stepper.con.active.iter().map(|&c| format!("'{}'", self.sys.constraints()[c].name)).collect();
                SolverError::ConstrainedNewtonFailed { time, step, residual, iterations, constraints: names.join(", ") }
            }
            StepFailure::Newton { residual, iterations } => {
                SolverError::NewtonFailed { time, step, residual, tolerance: self.stepper.tolerance(), iterations }
            }
            StepFailure::Singular => SolverError::Singular { time, step },
            StepFailure::Model(source) => SolverError::Model { time, step, source },
            StepFailure::DampingAmplified { energy, stored } => {
                SolverError::DampingAmplified { time, step, energy, stored }
            }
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
        self.sampled_fresh = false;
        let t = self.t;
        let h = self.schedule.step_length(self.k);
        let t_next = self.schedule.time(self.k + 1);
        // the samples of the blocks due: evaluate at (t, x), commit, hold their outputs (unless
        // the caller sampled them ahead of the step)
        self.sample()?;
        let sys = &*self.sys;
        let at = StepAt { sys, t, h, x: &self.x, bs: &self.block_state };
        let stored = Stored { blocks: &self.booking.block_h, total: self.booking.h_now };
        let res = self.stepper.step(at, stored, &mut self.x_new);
        res.map_err(|f| self.fail(f))?;
        // the switches' values the step solved for hold over it: the commit and the recorded
        // row see them
        for (slot, sigma) in self.stepper.switches.accepted() {
            self.block_state[slot] = sigma;
        }
        let residual = match self.booking.book_step(sys, &self.stepper.ledger, &self.x, &self.x_new, self.k, t_next) {
            Some(r) => r,
            None => return Err(self.non_finite(t_next)),
        };
        if sys.has_blocks() {
            // a switched step's last trial evaluated the blocks at (t + h, x_new) with the σ
            // just written: when that time is t_next itself (t + h rounds to it at most steps),
            // those are the outputs a commit would compute (and the row records)
            let evaluated = self.stepper.evaluated_end() == Some(t_next);
            let (bs, ws) = (&mut self.block_state, &mut self.stepper.ws);
            if evaluated {
                sys.commit_evaluated(t_next, &self.x_new, bs, self.clock.continuous(), ws);
            } else {
                sys.commit_blocks(t_next, &self.x_new, bs, self.clock.continuous(), ws)
                    .map_err(|source| SolverError::Model { time: t_next, step: self.k, source })?;
            }
        }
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
            let r = self.booking.last_residual;
            error = self.record(&u, &y, r).err();
        }
        if let Err(e) = self.sink.finish() {
            error.get_or_insert(SolverError::output(self.t, self.k, &e));
        }
        self.booking.finish(&self.sys, &self.x);
        let result = SimulationResult {
            trace: self.sink,
            ledger: self.booking.ledger,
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

#[cfg(test)]
mod tests {
    use phs_core::{BondGraph, DirectPhs, Matrix, QuadraticEnergy, Variable, compile};

    use super::*;
    use crate::Method;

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
