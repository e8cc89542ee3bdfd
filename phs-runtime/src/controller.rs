//! The controller: one tick per period, no allocation, no panic, its budget each tick.

use phs_solvers::{Discard, Method, SignalMode, Simulation, SimulationOptions};

use crate::error::{RuntimeError, TickError};
use crate::part::{ChannelKind, Part};

/// How a controller runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerOptions {
    /// Ticks per second (Hz): the period of a tick is `1/rate`, and every block without a rate
    /// of its own is sampled at it.
    pub rate: f64,
    /// The method of a tick's step; `None`: the part's own (`[simulation] integrator`), or the
    /// discrete gradient.
    pub method: Option<Method>,
    /// Newton's iteration cap per solve of a tick's step (a solve that does not converge
    /// within it fails the tick; the tank's gate tries a bounded number of solves: bounded
    /// work).
    pub max_iterations: usize,
}

impl ControllerOptions {
    /// At `rate` Hz, the part's method, at most 50 Newton iterations a solve.
    pub fn at(rate: f64) -> Self {
        Self { rate, method: None, max_iterations: 50 }
    }
}

/// What went wrong in a tick, as bits (0: nothing). Every fault but [`Faults::OVERDRAWN`] gives
/// every output its safe value ([`Part::safe_outputs`]: its port's or `signal_output`'s `safe`
/// field, 0 by default; "zero" below). [`Faults::BAD_LENGTH`] zeroes the slice it was given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Faults(u32);

impl Faults {
    /// No fault.
    pub const NONE: Faults = Faults(0);
    /// An input was NaN or infinite: this tick's outputs are zero; its step took a non-finite
    /// flow as zero (no energy booked through that port) and a non-finite signal kept its
    /// last value. A non-finite integral leaves its period's work unmeasured (booked nowhere,
    /// not in [`Budget::unbooked`]); the next finite one starts the integral again from itself.
    pub const NON_FINITE_INPUT: Faults = Faults(1);
    /// The step failed (Newton within the cap, a block's error, a non-finite state: the state
    /// is that before the step) or does not balance (the state as the step left it), or the
    /// blocks' sample failed (also on the first tick, which takes no step): the outputs are
    /// zero, and the fault is latched.
    pub const STEP_FAILED: Faults = Faults(2);
    /// A fault latched by an earlier tick: outputs zero until [`Controller::reset`].
    pub const LATCHED: Faults = Faults(4);
    /// The input or output slice does not have the controller's length (in C, also a null
    /// array): the outputs given are zeroed, no step is taken.
    pub const BAD_LENGTH: Faults = Faults(8);
    /// An output came out NaN or infinite: all outputs are zero this tick.
    pub const NON_FINITE_OUTPUT: Faults = Faults(16);
    /// The command held over the last period did more work on the plant than the step could
    /// book (the tank's gate closed within the period, or the command was zeroed by a fault
    /// while the plant pushed energy into the controller): [`Budget::unbooked`] counts it. Not
    /// zeroing: the step has cut the next command already. (A zeroed command whose step still
    /// paid for it did less work than booked: the safe side, `unbooked` rises, unflagged.)
    pub const OVERDRAWN: Faults = Faults(32);

    /// The bits.
    pub fn bits(self) -> u32 {
        self.0
    }
    /// No bit set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// All of `other`'s bits set.
    pub fn contains(self, other: Faults) -> bool {
        self.0 & other.0 == other.0
    }
    /// No bit set but `other`'s.
    pub fn contains_only(self, other: Faults) -> bool {
        self.0 & !other.0 == 0
    }

    /// Each fault with its name, in the order of its bit.
    pub const ALL: [(Faults, &'static str); 6] = [
        (Faults::NON_FINITE_INPUT, "NON_FINITE_INPUT"),
        (Faults::STEP_FAILED, "STEP_FAILED"),
        (Faults::LATCHED, "LATCHED"),
        (Faults::BAD_LENGTH, "BAD_LENGTH"),
        (Faults::NON_FINITE_OUTPUT, "NON_FINITE_OUTPUT"),
        (Faults::OVERDRAWN, "OVERDRAWN"),
    ];
}

/// The names of the bits set, joined by `|` (`STEP_FAILED | LATCHED`), or `none`.
impl std::fmt::Display for Faults {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_empty() {
            return f.write_str("none");
        }
        let mut first = true;
        for (bit, name) in Faults::ALL {
            if self.contains(bit) {
                if !first {
                    f.write_str(" | ")?;
                }
                f.write_str(name)?;
                first = false;
            }
        }
        // bits no fault names (none today)
        let unnamed = self.0 & !Faults::ALL.iter().fold(0, |a, (b, _)| a | b.0);
        if unnamed != 0 {
            write!(f, "{}bits 0x{unnamed:x}", if first { "" } else { " | " })?;
        }
        Ok(())
    }
}

impl std::ops::BitOr for Faults {
    type Output = Faults;
    fn bitor(self, rhs: Faults) -> Faults {
        Faults(self.0 | rhs.0)
    }
}

impl std::ops::BitOrAssign for Faults {
    fn bitor_assign(&mut self, rhs: Faults) {
        self.0 |= rhs.0;
    }
}

/// The controller's energy budget after a tick (the running ledger a robot logs), plain data
/// (`repr(C)`: the C interface hands it out as it is).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Budget {
    /// The controller's time (s): `ticks · T` after the last tick's step.
    pub time: f64,
    /// The energy stored in the controller now (J): the tank, stateful storages.
    pub stored: f64,
    /// The energy that entered the controller through its ports since the start, as its steps
    /// booked it (J; negative: it went to the plant). A source inside the part (the velocity PI
    /// drives its port through one) is not a port: what it supplied is what
    /// `stored − H(x₀) + dissipated − supplied` leaves.
    pub supplied: f64,
    /// The energy its dampers dissipated since the start (J).
    pub dissipated: f64,
    /// The energy through its ports over the last period (J, + into the controller).
    pub last_supplied: f64,
    /// The power through its ports over the last period (W, + into the controller).
    pub last_power: f64,
    /// `ΔH + D − S` of the last step (J): round-off, the discrete gradient's balance (a
    /// step that does not balance fails the tick).
    pub last_residual: f64,
    /// The energy the held commands put into the controller beyond what its steps booked,
    /// since the start (J; negative: the plant got more than the controller paid, the
    /// [`Faults::OVERDRAWN`] ticks). Round-off while the gate is open.
    pub unbooked: f64,
    /// Ticks that completed (a tick that failed or found the controller latched is not
    /// counted; [`time`](Self::time) is where the steps got to).
    pub ticks: u64,
    /// Newton iterations of the last tick's step.
    pub last_iterations: u32,
    /// The faults of the last tick ([`Faults::bits`]).
    pub faults: u32,
}

impl Part {
    /// A controller of this part at a fixed rate ([`Controller::new`]).
    pub fn controller(&self, opts: ControllerOptions) -> Result<Controller, RuntimeError> {
        Controller::new(self, opts)
    }
}

/// A part running as a controller at a fixed rate (see the [crate docs](crate)). It keeps a
/// clone of its part (sharing the compiled system) and borrows nothing, so that it can live
/// anywhere: in a robot's control thread, behind the C interface, in a Python object.
pub struct Controller {
    part: Part,
    opts: ControllerOptions,
    sim: Simulation<'static, Discard>,
    period: f64,
    ticks: u64,
    latched: Option<TickError>,
    budget: Budget,
    /// Each input's conjugate output as the last tick issued it (the command the plant held)
    issued: Vec<f64>,
    /// Each input's integral at the last tick (the ports'; NaN before the first)
    integrals: Vec<f64>,
    /// The energy through the ports since the start, as the steps booked it (J)
    port_supplied: f64,
}

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller").field("opts", &self.opts).field("budget", &self.budget).finish_non_exhaustive()
    }
}

/// A step's balance residual beyond this fraction of the energies it moved fails the tick:
/// the discrete gradient's is round-off (10⁻¹⁶ of them), the ledger's audit allows 10⁻¹⁰.
const BALANCE_TOLERANCE: f64 = 1e-9;

/// The largest Newton cap per solve a controller takes ([`ControllerOptions::max_iterations`]):
/// a tick's iterations are bounded by the cap times the gate's bounded number of solves, and a
/// cap far above what a solve needs only lengthens a failing tick.
pub const MAX_ITERATIONS: usize = 1000;

/// The run's span, in periods: far beyond any robot's uptime (2⁴⁸ ticks: 8900 years at 1 kHz),
/// well inside the 2⁵³ steps a run counts exactly.
const SPAN_TICKS: f64 = 281_474_976_710_656.0;

impl Controller {
    /// A controller of `part` at `opts.rate`, before its first tick (allocates everything a
    /// tick needs).
    pub fn new(part: &Part, opts: ControllerOptions) -> Result<Self, RuntimeError> {
        // the run spans SPAN_TICKS periods: a rate so low that they overflow is refused too
        if !(opts.rate.is_finite()
            && opts.rate > 0.0
            && opts.rate <= crate::MAX_RATE
            && (SPAN_TICKS / opts.rate).is_finite())
        {
            return Err(RuntimeError::Rate(opts.rate));
        }
        if !(1..=MAX_ITERATIONS).contains(&opts.max_iterations) {
            return Err(RuntimeError::Iterations(opts.max_iterations));
        }
        if part.inputs().is_empty() {
            return Err(RuntimeError::NotAPart);
        }
        if part.outputs().is_empty() {
            let inputs = part.input_names().into_iter().map(str::to_owned).collect();
            return Err(RuntimeError::NoOutputs { inputs });
        }
        let method = opts.method.unwrap_or(part.method());
        if !method.keeps_balance(part.system().energy_blocks().iter().all(|b| b.is_quadratic())) {
            return Err(RuntimeError::Method { method, from_part: opts.method.is_none() });
        }
        let period = 1.0 / opts.rate;
        let sim = Self::simulation(part, &opts, period)?;
        let n = part.system().inputs().len();
        let integrals = vec![f64::NAN; n];
        let issued = vec![0.0; n];
        let part = part.clone();
        let mut c = Self {
            part,
            opts,
            sim,
            period,
            ticks: 0,
            latched: None,
            budget: Budget::default(),
            issued,
            integrals,
            port_supplied: 0.0,
        };
        // the budget before the first tick: the part's initial energy
        c.done(Faults::NONE);
        Ok(c)
    }

    /// `model` compiled as a part ([`Part::from_model`]) and run as a controller: a block rate
    /// that the ticks do not divide is a diagnostic at the block's `rate` field, said in ticks
    /// ([`RuntimeError::Model`]), not the run's set-up error.
    pub fn from_model(model: &phs_model::Model, opts: ControllerOptions) -> Result<Self, RuntimeError> {
        let part = Part::from_model(model)?;
        Self::new(&part, opts).map_err(|e| match e {
            RuntimeError::Setup(s) => match model.locate_tick_error(&s, opts.rate) {
                Some(d) => RuntimeError::Model(Box::new(d)),
                None => RuntimeError::Setup(s),
            },
            e => e,
        })
    }

    /// The part file at `path`, with `parameters` set, as a controller
    /// ([`from_model`](Self::from_model)). As `phs replay` and Python's `Model.controller` do,
    /// a law left at 0 Hz (the energy-tank parts' `law_rate`) is sampled at the tick's rate
    /// ([`crate::sample_law_at`]), unless `parameters` give `law_rate` (0: the continuous law).
    pub fn from_file_with(
        path: &std::path::Path,
        parameters: &[(&str, f64)],
        opts: ControllerOptions,
    ) -> Result<Self, RuntimeError> {
        Self::from_model(&crate::part::read_with(path, Some(opts.rate), parameters)?, opts)
    }

    fn simulation(
        part: &Part,
        opts: &ControllerOptions,
        period: f64,
    ) -> Result<Simulation<'static, Discard>, RuntimeError> {
        let method = opts.method.unwrap_or(part.method());
        let sim_opts = SimulationOptions {
            mode: SignalMode::Sampled { rate: opts.rate },
            max_iterations: opts.max_iterations,
            // the rows are not kept: only the first is recorded
            decimation: usize::MAX / 2,
            ..SimulationOptions::new(method, period, period * SPAN_TICKS)
        };
        let columns = phs_solvers::Columns::All;
        Simulation::shared_with_sink(part.shared_system(), part.initial_state(), sim_opts, &columns, Discard::default())
            .map_err(|(e, _)| RuntimeError::Setup(e))
    }

    /// The part it runs.
    pub fn part(&self) -> &Part {
        &self.part
    }

    /// The period of a tick (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// One tick: `inputs` in the order of [`Part::inputs`] (each port's flow now and its
    /// integral since the start, each signal input now), `outputs` written in the order of
    /// [`Part::outputs`] (each port's effort to hold over the coming period, each signal
    /// output). Returns the faults (empty when all went well); see the [crate docs](crate).
    pub fn tick(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Faults {
        if inputs.len() != self.part.inputs().len() || outputs.len() != self.part.outputs().len() {
            outputs.fill(0.0);
            return self.done(Faults::BAD_LENGTH);
        }
        if self.latched.is_some() {
            outputs.copy_from_slice(self.part.safe_outputs());
            return self.done(Faults::LATCHED);
        }
        let mut faults = Faults::NONE;
        if inputs.iter().any(|v| !v.is_finite()) {
            faults |= Faults::NON_FINITE_INPUT;
        }
        // 1. the step over the last period, each port's flow held at its mean over it: the
        // change of its integral over the period
        for (ch, &v) in self.part.inputs().iter().zip(inputs) {
            if let ChannelKind::PortIntegral { input } = ch.kind {
                let last = self.integrals[input];
                let mean =
                    if self.ticks > 0 && v.is_finite() && last.is_finite() { (v - last) / self.period } else { 0.0 };
                self.sim.set_input(input, mean);
                // kept even when not finite: the next finite reading starts the integral again
                // from itself (a zero flow booked for its period too), since the change since
                // the last finite one spans periods whose held commands differed (the fault
                // zeroed them); booked over one period at the new command, it moved energy the
                // plant never exchanged into the tank
                self.integrals[input] = v;
            }
        }
        let iterations_before = self.sim_iterations();
        if self.ticks > 0 {
            let stored_before = self.sim.stored_energy();
            if let Err(e) = self.sim.step() {
                return self.fail(TickError::Step(e), outputs);
            }
            // the step balances to round-off of the energies it moved, or the tick fails
            let (held, booked) = self.port_powers();
            let (held, booked) = (held * self.period, booked * self.period);
            // (the energies of the step itself: what the plant did beyond them is `unbooked`)
            let scale = stored_before.abs().max(self.sim.stored_energy().abs()).max(booked.abs());
            let residual = self.sim.last_residual();
            let balanced = residual.abs() <= BALANCE_TOLERANCE * scale.max(f64::MIN_POSITIVE);
            if !balanced {
                return self.fail(TickError::Unbalanced { time: self.sim.time(), residual, scale }, outputs);
            }
            self.port_supplied += booked;
            // what the held command did beyond what the step booked
            let unbooked = held - booked;
            self.budget.unbooked += unbooked;
            if unbooked < -BALANCE_TOLERANCE * scale.max(held.abs()) {
                faults |= Faults::OVERDRAWN;
            }
        }
        self.budget.last_iterations = u32::try_from(self.sim_iterations() - iterations_before).unwrap_or(u32::MAX);
        // 2. the flows and signals now, and the blocks' sample at (t_k, x_k)
        for (ch, &v) in self.part.inputs().iter().zip(inputs) {
            match ch.kind {
                ChannelKind::Port { input } => self.sim.set_input(input, if v.is_finite() { v } else { 0.0 }),
                ChannelKind::Signal { input, .. } if v.is_finite() => self.sim.set_signal_input(input, v),
                _ => {}
            }
        }
        if let Err(e) = self.sim.sample().and_then(|()| self.sim.evaluate_now()) {
            return self.fail(TickError::Step(e), outputs);
        }
        // 3. the outputs at (t_k, x_k)
        let ws = self.sim.workspace();
        for (ch, o) in self.part.outputs().iter().zip(outputs.iter_mut()) {
            *o = match ch.kind {
                ChannelKind::Port { input } | ChannelKind::PortIntegral { input } => ws.outputs()[input],
                ChannelKind::Signal { signal, .. } => ws.signals()[signal],
            };
        }
        if outputs.iter().any(|v| !v.is_finite()) {
            faults |= Faults::NON_FINITE_OUTPUT;
        }
        if !faults.contains_only(Faults::OVERDRAWN) {
            outputs.copy_from_slice(self.part.safe_outputs());
        }
        self.record_issued(outputs);
        self.ticks += 1;
        self.done(faults)
    }

    /// Keeps the port efforts as issued (the commands the plant holds until the next tick).
    fn record_issued(&mut self, outputs: &[f64]) {
        for (ch, &o) in self.part.outputs().iter().zip(outputs) {
            if let ChannelKind::Port { input } = ch.kind {
                self.issued[input] = o;
            }
        }
    }

    /// The power through the ports over the last step (W, + into the controller): as the held
    /// commands did it (`y_issued ū`) and as the step booked it (`ȳ ū`); zeros before the
    /// first step. Inputs the part drives itself (a source) are not ports.
    fn port_powers(&self) -> (f64, f64) {
        if self.sim.steps_taken() == 0 {
            return (0.0, 0.0);
        }
        let (u, y) = self.sim.last_port_pair();
        let (mut held, mut booked) = (0.0, 0.0);
        for ch in self.part.outputs() {
            if let ChannelKind::Port { input } = ch.kind {
                held += self.issued[input] * u[input];
                booked += y[input] * u[input];
            }
        }
        (held, booked)
    }

    fn sim_iterations(&self) -> usize {
        self.sim.statistics().newton_iterations
    }

    /// Latches a failed tick's error, gives the outputs their safe values.
    fn fail(&mut self, e: TickError, outputs: &mut [f64]) -> Faults {
        self.latched = Some(e);
        outputs.copy_from_slice(self.part.safe_outputs());
        self.done(Faults::STEP_FAILED)
    }

    /// Updates the budget after a tick with `faults`.
    fn done(&mut self, faults: Faults) -> Faults {
        let (_, power) = self.port_powers();
        self.budget = Budget {
            time: self.sim.time(),
            stored: self.sim.stored_energy(),
            supplied: self.port_supplied,
            dissipated: self.sim.dissipated(),
            last_supplied: power * self.period,
            last_power: power,
            last_residual: self.sim.last_residual(),
            unbooked: self.budget.unbooked,
            ticks: self.ticks,
            last_iterations: self.budget.last_iterations,
            faults: faults.bits(),
        };
        faults
    }

    /// The work of the ticks so far: steps, evaluations, Newton iterations, factorizations,
    /// the switch's trials (the energy tank's gate).
    pub fn statistics(&self) -> &phs_solvers::Statistics {
        self.sim.statistics()
    }

    /// The budget after the last tick.
    pub fn budget(&self) -> Budget {
        self.budget
    }

    /// The energy stored now in the part's storage `b` (in the order of [`Part::storages`]:
    /// the tank's level); NaN past the last.
    pub fn storage_energy(&self, b: usize) -> f64 {
        self.sim.block_energy(b)
    }

    /// Any signal of the part now, by index in [`phs_core::Phs::signal_names`] (the gate's
    /// opening, a limit's state); NaN past the last.
    pub fn signal(&self, s: usize) -> f64 {
        self.sim.workspace().signals().get(s).copied().unwrap_or(f64::NAN)
    }

    /// The error that latched [`Faults::STEP_FAILED`], if one did.
    pub fn latched_error(&self) -> Option<&TickError> {
        self.latched.as_ref()
    }

    /// Starts again from the part's initial state, the fault cleared (allocates: not for the
    /// loop itself).
    pub fn reset(&mut self) -> Result<(), RuntimeError> {
        self.sim = Self::simulation(&self.part, &self.opts, self.period)?;
        self.ticks = 0;
        self.latched = None;
        self.budget = Budget::default();
        self.integrals.fill(f64::NAN);
        self.issued.fill(0.0);
        self.port_supplied = 0.0;
        self.done(Faults::NONE);
        Ok(())
    }
}
