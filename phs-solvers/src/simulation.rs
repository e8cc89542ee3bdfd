//! The simulation loop: a compiled system, an initial state, an integrator, a step, an end
//! time → a [`Trace`] and a [`Ledger`].
//!
//! Set-up ([`Simulation::new`]) allocates everything: workspaces, the Newton matrix and its
//! factorization, the trace and the ledger for the whole run. [`Simulation::step`] then
//! allocates nothing (a test counts allocations around a few hundred steps).

use phs_core::{BlockSelection, Phs};
use serde::Serialize;

use crate::error::SolverError;
use crate::ledger::{FlowEntry, Ledger, RoutedEntry, StepTotals, StorageEntry, SubsystemEntry};
use crate::method::{GradientKind, Method};
use crate::stepper::{Statistics, StepFailure, Stepper};
use crate::trace::Trace;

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
    #[serde(serialize_with = "ser_method")]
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
    /// Newton tolerance on the residual, relative to the state's magnitude.
    pub newton_tolerance: f64,
    /// Newton iteration limit per step.
    pub max_iterations: usize,
}

fn ser_method<S: serde::Serializer>(m: &Method, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(m.name())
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
        }
    }
}

impl SimulationOptions {
    /// Defaults with this method, step and end time.
    pub fn new(method: Method, dt: f64, t_end: f64) -> Self {
        Self { method, dt, t_end, ..Self::default() }
    }
}

/// What a finished (or failed) run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// The recorded rows.
    pub trace: Trace,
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
}

/// A failed run: the error and everything computed before it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationFailure {
    /// What went wrong, with time and step.
    pub error: SolverError,
    /// The trace and ledger up to the failure.
    pub partial: SimulationResult,
}

impl std::fmt::Display for SimulationFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({} rows computed)", self.error, self.partial.trace.len())
    }
}

impl std::error::Error for SimulationFailure {}

/// A running simulation, advanced step by step or to the end.
pub struct Simulation<'a> {
    sys: &'a Phs,
    opts: SimulationOptions,
    stepper: Stepper,
    x: Vec<f64>,
    x_new: Vec<f64>,
    t: f64,
    k: usize,
    n_steps: usize,
    block_state: Vec<f64>,
    trace: Trace,
    ledger: Ledger,
    block_h: Vec<f64>,
    h_total: f64,
    cum_dissipated: f64,
    cum_supplied: f64,
    samples_every: usize,
    recorded_k: usize,
}

/// Runs a simulation to the end.
pub fn simulate(sys: &Phs, x0: &[f64], opts: SimulationOptions) -> Result<SimulationResult, Box<SimulationFailure>> {
    match Simulation::new(sys, x0, opts) {
        Ok(sim) => sim.run(),
        Err(error) => Err(Box::new(SimulationFailure {
            error,
            partial: SimulationResult {
                trace: Trace::default(),
                ledger: empty_ledger(sys, x0),
                final_state: x0.to_vec(),
                final_time: opts.t_start,
                stats: Statistics::default(),
                options: opts,
            },
        })),
    }
}

fn empty_ledger(sys: &Phs, x0: &[f64]) -> Ledger {
    let h0 = if x0.len() == sys.n_states() { sys.hamiltonian(x0) } else { f64::NAN };
    Ledger {
        storage: Vec::new(),
        dissipators: Vec::new(),
        inputs: Vec::new(),
        modulated: Vec::new(),
        subsystems: Vec::new(),
        steps: Vec::new(),
        initial_energy: h0,
        max_energy: h0,
        max_created: 0.0,
        created_step: None,
    }
}

fn invalid(option: &str, value: impl std::fmt::Display, reason: &str) -> SolverError {
    SolverError::InvalidOption { option: option.into(), value: value.to_string(), reason: reason.into() }
}

impl<'a> Simulation<'a> {
    /// Sets a run up; checks the options and the initial state.
    pub fn new(sys: &'a Phs, x0: &[f64], opts: SimulationOptions) -> Result<Self, SolverError> {
        let n = sys.n_states();
        if x0.len() != n {
            return Err(invalid("initial state length", x0.len(), &format!("the system has {n} states")));
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(SolverError::NonFinite { time: opts.t_start, step: 0, state: sys.states()[i].name.clone() });
        }
        if !(opts.dt > 0.0 && opts.dt.is_finite()) {
            return Err(invalid("dt", opts.dt, "must be finite and > 0"));
        }
        if !(opts.t_end >= opts.t_start && opts.t_end.is_finite()) {
            return Err(invalid("t_end", opts.t_end, "must be finite and ≥ t_start"));
        }
        if opts.decimation == 0 {
            return Err(invalid("decimation", 0, "must be ≥ 1"));
        }
        if opts.newton_tolerance.is_nan() || opts.newton_tolerance <= 0.0 {
            return Err(invalid("newton_tolerance", opts.newton_tolerance, "must be > 0"));
        }
        let samples_every = match opts.mode {
            SignalMode::Continuous => 0,
            SignalMode::Sampled { rate } => {
                if !(rate > 0.0 && rate.is_finite()) {
                    return Err(invalid("rate", rate, "must be finite and > 0"));
                }
                let steps = 1.0 / (rate * opts.dt);
                let k = steps.round();
                if k < 1.0 || (steps - k).abs() > 1e-6 * k {
                    return Err(invalid(
                        "rate",
                        rate,
                        &format!("the sample period 1/rate must be a whole number of steps dt = {}", opts.dt),
                    ));
                }
                k as usize
            }
        };
        let span = opts.t_end - opts.t_start;
        let n_steps = ((span / opts.dt) - 1e-9).ceil().max(0.0) as usize;
        let stepper = Stepper::new(sys, opts.method, opts.gradient, opts.newton_tolerance, opts.max_iterations);
        let mut names = vec!["t".to_owned()];
        names.extend(sys.state_names());
        names.extend(sys.inputs().iter().map(|i| i.name.clone()));
        names.extend(sys.inputs().iter().map(|i| i.output.clone()));
        names.extend(sys.signal_names().iter().cloned());
        names.extend(["H", "dissipated", "supplied", "residual"].map(String::from));
        let rows = n_steps / opts.decimation + 2;
        let trace = Trace::with_capacity(names, rows);
        let block_h: Vec<f64> = sys.energy_blocks().iter().map(|b| b.energy(x0)).collect();
        let h0: f64 = block_h.iter().sum();
        let dissipators = sys.dissipator_names();
        let inputs = sys.inputs();
        let mut subsystems: Vec<SubsystemEntry> = Vec::new();
        for (p, (inst, _)) in sys.subsystem_ports().iter().enumerate() {
            if let Some(s) = subsystems.iter_mut().find(|s| &s.instance == inst) {
                s.ports.push(p);
                continue;
            }
            let prefix = format!("{inst}.");
            let blocks: Vec<usize> = sys
                .energy_blocks()
                .iter()
                .enumerate()
                .filter(|(_, b)| b.element.starts_with(&prefix))
                .map(|(i, _)| i)
                .collect();
            let h0s = blocks.iter().map(|&b| block_h[b]).sum();
            subsystems.push(SubsystemEntry {
                instance: inst.clone(),
                supplied: 0.0,
                stored_change: 0.0,
                dissipated: 0.0,
                max_created: 0.0,
                dissipators: dissipators
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| d.starts_with(&prefix))
                    .map(|(i, _)| i)
                    .collect(),
                blocks,
                ports: vec![p],
                h0: h0s,
            });
        }
        let ledger = Ledger {
            storage: sys
                .energy_blocks()
                .iter()
                .zip(&block_h)
                .map(|(b, &h)| StorageEntry { element: b.element.clone(), initial: h, last: h })
                .collect(),
            dissipators: dissipators.into_iter().map(|name| FlowEntry { name, energy: 0.0, min_step: 0.0 }).collect(),
            inputs: inputs.iter().map(|i| FlowEntry { name: i.name.clone(), energy: 0.0, min_step: 0.0 }).collect(),
            modulated: sys
                .modulated_elements()
                .iter()
                .map(|m| RoutedEntry { element: m.clone(), routed: 0.0, net: 0.0, max_step_net: 0.0 })
                .collect(),
            subsystems,
            steps: Vec::with_capacity(n_steps),
            initial_energy: h0,
            max_energy: h0,
            max_created: 0.0,
            created_step: None,
        };
        let mut sim = Self {
            sys,
            opts,
            stepper,
            x: x0.to_vec(),
            x_new: vec![0.0; n],
            t: opts.t_start,
            k: 0,
            n_steps,
            block_state: sys.initial_block_state(),
            trace,
            ledger,
            block_h,
            h_total: h0,
            cum_dissipated: 0.0,
            cum_supplied: 0.0,
            samples_every,
            recorded_k: usize::MAX,
        };
        // the first row: an evaluation at the initial point
        let (t, x) = (sim.t, sim.x.clone());
        let mut f = vec![0.0; n];
        sys.rhs(t, &x, &sim.block_state, &mut sim.stepper.ws, &mut f).map_err(|source| SolverError::Model {
            time: t,
            step: 0,
            source,
        })?;
        sys.outputs_inplace(&mut sim.stepper.ws);
        let (u, y) = (sim.stepper.ws.inputs().to_vec(), sim.stepper.ws.outputs().to_vec());
        sim.record(&u, &y, 0.0);
        Ok(sim)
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
    /// True when the end time is reached.
    pub fn is_finished(&self) -> bool {
        self.k >= self.n_steps
    }

    fn record(&mut self, u: &[f64], y: &[f64], residual: f64) {
        let sys = self.sys;
        let ws = &self.stepper.ws;
        let row = self.trace.push_row();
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
        row[c] = self.h_total;
        row[c + 1] = self.cum_dissipated;
        row[c + 2] = self.cum_supplied;
        row[c + 3] = residual;
        self.recorded_k = self.k;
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

    /// Takes one step. Returns `Ok(false)` once the end time is reached.
    pub fn step(&mut self) -> Result<bool, SolverError> {
        if self.is_finished() {
            return Ok(false);
        }
        let sys = self.sys;
        let t = self.t;
        let h = if self.k + 1 == self.n_steps { self.opts.t_end - t } else { self.opts.dt };
        if self.samples_every > 0 && self.k.is_multiple_of(self.samples_every) {
            // a controller sample: evaluate the blocks at (t, x), hold their outputs
            sys.update(t, &self.x, &self.block_state, &mut self.stepper.ws)
                .and_then(|_| {
                    sys.commit_blocks(t, &self.x, &mut self.block_state, BlockSelection::Sampled, &mut self.stepper.ws)
                })
                .map_err(|source| SolverError::Model { time: t, step: self.k, source })?;
            self.stepper.held = true;
        }
        let res = self.stepper.step(sys, t, h, &self.x, &self.block_state, &mut self.x_new);
        res.map_err(|f| self.fail(f))?;
        if let Some(i) = self.x_new.iter().position(|v| !v.is_finite()) {
            return Err(SolverError::NonFinite { time: t + h, step: self.k, state: sys.states()[i].name.clone() });
        }
        // the ledger of the step
        let mut stored = 0.0;
        if let Some(k) = sys.quadratic_diagonal() {
            // one block per state, in state order
            for (i, hb_old) in self.block_h.iter_mut().enumerate() {
                let hb = 0.5 * k[i] * self.x_new[i] * self.x_new[i];
                stored += hb - *hb_old;
                *hb_old = hb;
            }
        } else {
            for (b, blk) in sys.energy_blocks().iter().enumerate() {
                let hb = blk.energy(&self.x_new);
                stored += hb - self.block_h[b];
                self.block_h[b] = hb;
            }
        }
        let lg = &self.stepper.ledger;
        let (d, s) = (lg.total_dissipated(), lg.total_supplied());
        let residual = stored + d - s;
        for (e, &v) in self.ledger.dissipators.iter_mut().zip(&lg.dissipated) {
            e.energy += v;
            e.min_step = e.min_step.min(v);
        }
        for (e, &v) in self.ledger.inputs.iter_mut().zip(&lg.supplied) {
            e.energy += v;
            e.min_step = e.min_step.min(v);
        }
        for (k, e) in self.ledger.modulated.iter_mut().enumerate() {
            e.routed += lg.routed[k];
            e.net += lg.routed_net[k];
            e.max_step_net = e.max_step_net.max(lg.routed_net[k].abs());
        }
        for sub in self.ledger.subsystems.iter_mut() {
            let supplied: f64 = sub.ports.iter().map(|&p| lg.boundary[p]).sum();
            sub.supplied += supplied;
            sub.dissipated += sub.dissipators.iter().map(|&i| lg.dissipated[i]).sum::<f64>();
            let hs: f64 = sub.blocks.iter().map(|&b| self.block_h[b]).sum();
            sub.stored_change = hs - sub.h0;
            sub.max_created = sub.max_created.max(sub.stored_change - sub.supplied);
        }
        self.h_total += stored;
        self.cum_dissipated += d;
        self.cum_supplied += s;
        self.ledger.max_energy = self.ledger.max_energy.max(self.h_total);
        let created = self.h_total - self.ledger.initial_energy - self.cum_supplied;
        if created > self.ledger.max_created {
            self.ledger.max_created = created;
            self.ledger.created_step = Some(self.k);
        }
        self.ledger.steps.push(StepTotals { t: t + h, stored, dissipated: d, supplied: s, residual });
        let which = if self.samples_every == 0 { BlockSelection::All } else { BlockSelection::Continuous };
        sys.commit_blocks(t + h, &self.x_new, &mut self.block_state, which, &mut self.stepper.ws)
            .map_err(|source| SolverError::Model { time: t + h, step: self.k, source })?;
        std::mem::swap(&mut self.x, &mut self.x_new);
        self.t = t + h;
        self.k += 1;
        if self.k.is_multiple_of(self.opts.decimation) || self.is_finished() {
            let (u, y) = (std::mem::take(&mut self.stepper.ledger.u), std::mem::take(&mut self.stepper.ledger.y));
            self.record(&u, &y, residual);
            self.stepper.ledger.u = u;
            self.stepper.ledger.y = y;
        }
        Ok(!self.is_finished())
    }

    /// Runs to the end; on failure returns the error with everything computed before it.
    pub fn run(mut self) -> Result<SimulationResult, Box<SimulationFailure>> {
        while !self.is_finished() {
            if let Err(error) = self.step() {
                return Err(Box::new(SimulationFailure { error, partial: self.finish() }));
            }
        }
        Ok(self.finish())
    }

    /// Stops here and returns what was computed.
    pub fn finish(mut self) -> SimulationResult {
        for (e, &h) in self.ledger.storage.iter_mut().zip(&self.block_h) {
            e.last = h;
        }
        if self.recorded_k != self.k {
            let (u, y) = (self.stepper.ledger.u.clone(), self.stepper.ledger.y.clone());
            let r = self.ledger.steps.last().map_or(0.0, |s| s.residual);
            self.record(&u, &y, r);
        }
        SimulationResult {
            trace: self.trace,
            ledger: self.ledger,
            final_state: self.x,
            final_time: self.t,
            stats: self.stepper.stats,
            options: self.opts,
        }
    }
}

impl SimulationResult {
    /// A JSON summary: options, statistics, energies, the audit at `rel_tol = 1e-12`.
    pub fn summary_json(&self) -> serde_json::Value {
        let audit = self.ledger.audit(1e-12);
        serde_json::json!({
            "integrator": self.options.method.name(),
            "options": self.options,
            "final_time": self.final_time,
            "stats": self.stats,
            "initial_energy": self.ledger.initial_energy,
            "final_energy": self.ledger.final_energy(),
            "supplied": self.ledger.total_supplied(),
            "dissipated": self.ledger.total_dissipated(),
            "max_abs_residual": audit.max_abs_residual,
            "max_rel_residual": audit.max_rel_residual,
            "balanced": audit.balanced,
            "passive": audit.passive,
            "ledger": self.ledger,
        })
    }
}
