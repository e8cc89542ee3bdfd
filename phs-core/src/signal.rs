//! Signal blocks: computational units that read measured quantities and write modulation signals.
//!
//! A block does no power work. It reads measurements (states, port efforts and flows, outputs of
//! other blocks, time) and writes signals that set the ratio of an MTF/MGY, the value of a
//! modulated source, or a parameter of a modulated resistor. Power only moves through bonds, so
//! the closed loop stays a port-Hamiltonian system with a skew `J` however the signals vary.
//!
//! # Timing
//!
//! Each block has a [`BlockTiming`] ([`SignalBlock::timing`]): *continuous* (evaluated at every
//! evaluation point of the integrator), *sampled* at its own rate (evaluated at its sample
//! instants, its outputs held in between: a zero-order hold), or the run's *default* (the
//! simulation's `SignalMode`: continuous, or sampled at the run's rate). A block that declares
//! itself [`continuous`](SignalBlock::continuous) (a transducer) defaults to continuous timing.
//! A wrapper (`phs_elements::Timed`, or `mode`/`rate` in a model file) sets the timing of any
//! block.
//!
//! # Evaluation order within a step
//!
//! For a step from `t` to `t + h` (step `k`, `t = t_start + k·dt`) the simulation loop
//! (`phs_solvers::Simulation::step`) does, in this order:
//!
//! 1. **Samples**, when `k` is a sample step of some rate (`k` a multiple of that rate's period
//!    in steps; step 0 is a sample step of every rate): every continuous block and every
//!    sampled block *due* at `k` is evaluated at `(t, x(t))` in the topological order of the
//!    signal links (a block after every block it reads); a sampled block that is not due keeps
//!    its held outputs, and a block reading it sees the held value. Then each due block, in the
//!    same order, is evaluated again and [committed](SignalBlock::commit) (its state updated with
//!    the inputs it saw). Its outputs, computed from the state *before* the commit, are held
//!    until its next sample.
//! 2. **The step**: at every evaluation point of the scheme (the midpoint for the discrete
//!    gradient and implicit midpoint, the stages of Gauss–Legendre and RK4, every Newton
//!    iteration) the continuous blocks are evaluated in topological order, with their state
//!    read-only; the sampled blocks are not evaluated (their outputs are held). A part's
//!    signal port that copies a sampled block's output ([`SignalBlock::passes_through`]) is
//!    sampled with that block: its value is the held one at every point anyway.
//! 3. **Commits** after the step is accepted: every continuous block, in topological order, is
//!    evaluated at `(t_{k+1}, x(t_{k+1}))`, `t_{k+1} = t_start + (k+1)·dt` the schedule's time
//!    of step `k + 1`, and committed. A step with switches (below) ends with a trial that
//!    evaluated them at its end time `t + h` (rounded): when that is `t_{k+1}` to the bit, the
//!    commit uses those outputs instead of evaluating again.
//!
//! Before the first step, every continuous block is also committed once at
//! `(t_start, x(t_start))`, so that a block's state always knows the instant of its last commit
//! (a sampled block's first commit is its sample at step 0). So the state of a block changes
//! exactly once per commit point: once per accepted step for a continuous block, once per sample
//! for a sampled one; never inside Newton iterations or stages. When no block is sampled, step 1
//! does not happen and every block is continuous.
//!
//! A block therefore computes its outputs from its inputs and its state only (evaluate must be a
//! pure function of them); what it remembers goes into [`SignalBlock::commit`].
//!
//! # Switches
//!
//! Some decisions cannot be taken by a function of the evaluation point. The energy tank's gate
//! (Tadele et al. 2014, eq. (14): no power from an empty tank) is the example: with a load
//! pulling the plant back, opening the gate makes the power flow out of the empty tank and
//! closing it makes the plant move the other way, so an implicit step has no solution with the
//! gate either open or closed. Its sound meaning is Filippov's: the gate is a value σ ∈ [0, 1]
//! that is whatever keeps the tank at its floor, here the force that holds the load at zero
//! velocity, doing no work.
//!
//! A block with a *switch* keeps σ in a slot of its state ([`SignalBlock::switch_slot`]) and
//! reads it there when evaluated; the step solves for it. Each step first tries σ = 1; after a
//! trial the block says from its inputs at the step's end whether that σ was admissible
//! ([`SignalBlock::switch_margin`] ≥ 0). If not, the step takes the largest admissible σ in
//! [0, 1] (σ = 0 must always be admissible), found by a bracketing search in which every trial is
//! an ordinary step with σ fixed; so the discrete energy balance of the accepted step is exact
//! as for any step, and the margin holds at its end. A switch block is continuous.

use std::fmt::Debug;

use crate::laws::ParameterViolation;

/// The error a block reports from [`SignalBlock::evaluate`]; the solver adds time and step.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalError {
    /// What went wrong, in the block's words.
    pub message: String,
}

impl SignalError {
    /// A new error with a message.
    pub fn new(message: impl Into<String>) -> Self {
        Self { message: message.into() }
    }
}

impl std::fmt::Display for SignalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// What a block sees when it is evaluated.
#[derive(Debug, Clone, Copy)]
pub struct SignalContext<'a> {
    /// Time (s) of the evaluation point.
    pub time: f64,
    /// The block's inputs, in the order of [`SignalBlock::inputs`].
    pub inputs: &'a [f64],
    /// The block's discrete state (read-only during evaluation).
    pub state: &'a [f64],
}

/// When a block is evaluated (see the [module docs](self#timing)).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum BlockTiming {
    /// The run's default: continuous, or sampled at the run's rate (the simulation's
    /// `SignalMode`).
    #[default]
    Default,
    /// At every evaluation point of the scheme, whatever the run's mode.
    Continuous,
    /// At its own rate (Hz) with zero-order hold, whatever the run's mode; the period `1/rate`
    /// must be a whole number of steps.
    Sampled {
        /// Sampling rate (Hz).
        rate: f64,
    },
}

/// A computational unit. Object safe; graphs hold blocks as `Arc<dyn SignalBlock>`.
pub trait SignalBlock: Send + Sync + Debug {
    /// Names of the inputs (measured quantities), in order.
    fn inputs(&self) -> Vec<String>;
    /// Names of the outputs (signals), in order. They become trace columns `block.output`.
    fn outputs(&self) -> Vec<String>;
    /// Computes the outputs from the inputs; must not allocate in a hot loop.
    fn evaluate(&self, ctx: &SignalContext<'_>, outputs: &mut [f64]) -> Result<(), SignalError>;
    /// True for a block that models a physical transducer or interface rather than a digital
    /// controller (e.g. the conversion of a held force command into an MTF ratio): it is
    /// evaluated at every evaluation point even in sampled mode, where only the other blocks
    /// are held. Default false.
    fn continuous(&self) -> bool {
        false
    }
    /// The block's timing: by default [`BlockTiming::Continuous`] for a
    /// [`continuous`](Self::continuous) block and [`BlockTiming::Default`] otherwise.
    fn timing(&self) -> BlockTiming {
        if self.continuous() { BlockTiming::Continuous } else { BlockTiming::Default }
    }
    /// Checks the block's parameters (the compiler calls it and names the block; default: no
    /// parameters to check).
    fn validate(&self) -> Result<(), ParameterViolation> {
        Ok(())
    }
    /// Length of the block's discrete state (default 0).
    fn state_len(&self) -> usize {
        0
    }
    /// Initial discrete state (default: zeros).
    fn init_state(&self, state: &mut [f64]) {
        state.fill(0.0);
    }
    /// Updates the discrete state at a commit point (once per accepted step for a continuous
    /// block, once per sample for a sampled one, and for a continuous block once at the start of
    /// the run; see the [module docs](self#evaluation-order-within-a-step)), with the time and
    /// the inputs there.
    fn commit(&self, time: f64, inputs: &[f64], state: &mut [f64]) {
        let _ = (time, inputs, state);
    }
    /// For a block with a switch (see the [module docs](self#switches)): the index, in its
    /// state, of the slot that holds the switch value σ ∈ [0, 1] each step solves for. The
    /// block initialises it (to 1) and reads it when evaluated; it must not change it in
    /// [`commit`](Self::commit). Default `None`: no switch.
    fn switch_slot(&self) -> Option<usize> {
        None
    }
    /// For a block with a switch: how far the σ of a trial step is from inadmissible, from the
    /// block's `inputs` at the step's end `time` and its `state` (σ in its slot, the rest as
    /// committed at the step's start). Admissible is `≥ 0`; the block scales the margin so that
    /// round-off is near 1e-15, and guarantees `≥ 0` at σ = 0. Default 0 (always admissible).
    fn switch_margin(&self, time: f64, inputs: &[f64], state: &[f64]) -> f64 {
        let _ = (time, inputs, state);
        0.0
    }
    /// `Some(default)` for an input of the whole compiled system, whose one output the caller
    /// sets between steps ([`Workspace::set_signal_input`](crate::Workspace::set_signal_input):
    /// a controller's measured or commanded signals); `default` until then. Only an open
    /// signal input at the top level of a model is one ([`SignalRelay`]).
    fn open_input(&self) -> Option<f64> {
        None
    }
    /// True when the block's one output is its one input, unchanged (a part's signal port):
    /// the system then copies the value without calling [`evaluate`](Self::evaluate).
    fn passes_through(&self) -> bool {
        false
    }
    /// The name of output `output` of this block when the block is named `block` (a trace
    /// column): `block.output` by default.
    fn signal_name(&self, block: &str, output: &str) -> String {
        format!("{block}.{output}")
    }
}

/// Which way a part's signal port carries its signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalDirection {
    /// Into the part: links from outside reach the elements inside that read it.
    Input,
    /// Out of the part: an inner signal that links outside (and the trace) can read.
    Output,
}

/// A measurement recorded as a trace column of its own (`w.flow`, `spring.effort`): one input
/// `value`, fed by a measured effort or flow, passed through at every evaluation point (it is
/// [`continuous`](SignalBlock::continuous)), its signal named `column`. It is what
/// [`BondGraph::probe`](crate::BondGraph::probe) adds, so that a junction's common flow or
/// effort, or a port's, is a column rather than a quantity a user recomputes from momenta.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// The trace column (`w.flow`).
    pub column: String,
}

/// The name of a probe's block for its column: `w.flow` → `w:flow` (`:` cannot clash with the
/// `.` of hierarchy, which names may not contain).
pub fn probe_block_name(column: &str) -> String {
    column.replace('.', ":")
}

/// The column a probe's block records (`w:flow` → `w.flow`, `lever:flow:1` → `lever.flow.1`),
/// or `None` when `block` is not named as a probe is.
pub fn probe_column(block: &str) -> Option<String> {
    let (element, rest) = block.split_once(':')?;
    let quantity = rest.split(':').next()?;
    matches!(quantity, "effort" | "flow").then(|| format!("{element}.{}", rest.replace(':', ".")))
}

impl SignalBlock for Probe {
    fn inputs(&self) -> Vec<String> {
        vec!["value".to_owned()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".to_owned()]
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, outputs: &mut [f64]) -> Result<(), SignalError> {
        if let (Some(o), Some(&v)) = (outputs.first_mut(), ctx.inputs.first()) {
            *o = v;
        }
        Ok(())
    }
    fn continuous(&self) -> bool {
        true
    }
    fn signal_name(&self, _block: &str, _output: &str) -> String {
        self.column.clone()
    }
}

/// The relay a part's signal port becomes when the part is flattened: one input `value` (left
/// out for an input port of a graph compiled on its own, which then reads its default), one
/// output, named after the port alone (`ctrl.E_tot`, not `ctrl.E_tot.value`). It passes its
/// input through at every evaluation point (it is [`continuous`](SignalBlock::continuous)), so
/// it adds no hold and no delay: a sampled source stays held, a continuous one continuous.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalRelay {
    /// True when nothing feeds it: it outputs `default`.
    pub open: bool,
    /// The value of an open input port.
    pub default: f64,
}

impl SignalBlock for SignalRelay {
    fn inputs(&self) -> Vec<String> {
        if self.open { Vec::new() } else { vec!["value".to_owned()] }
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".to_owned()]
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, outputs: &mut [f64]) -> Result<(), SignalError> {
        let v = if self.open { self.default } else { ctx.inputs.first().copied().unwrap_or(self.default) };
        if let Some(o) = outputs.first_mut() {
            *o = v;
        }
        Ok(())
    }
    fn continuous(&self) -> bool {
        true
    }
    fn signal_name(&self, block: &str, _output: &str) -> String {
        block.to_owned()
    }
    fn open_input(&self) -> Option<f64> {
        self.open.then_some(self.default)
    }
    fn passes_through(&self) -> bool {
        !self.open
    }
}
