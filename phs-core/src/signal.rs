//! Signal blocks: computational units that read measured quantities and write modulation signals.
//!
//! A block does no power work. It reads measurements (states, port efforts and flows, outputs of
//! other blocks, time) and writes signals that set the ratio of an MTF/MGY, the value of a
//! modulated source, or a parameter of a modulated resistor. Power only moves through bonds, so
//! the closed loop stays a port-Hamiltonian system with a skew `J` however the signals vary.
//!
//! A block may keep a small discrete state (a gate with hysteresis, a switch counter). The
//! solvers evaluate [`SignalBlock::evaluate`] as often as they like (inside Newton iterations,
//! at stage points) with the state read-only, and call [`SignalBlock::commit`] exactly once per
//! accepted step or sample. That is what makes the same block usable in continuous mode (law
//! evaluated inside the implicit step) and in sampled mode (zero-order hold at a controller rate).
//! A block that declares itself [`continuous`](SignalBlock::continuous) is evaluated (and
//! committed) at every step in both modes.

use std::fmt::Debug;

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
    /// Length of the block's discrete state (default 0).
    fn state_len(&self) -> usize {
        0
    }
    /// Initial discrete state (default: zeros).
    fn init_state(&self, state: &mut [f64]) {
        state.fill(0.0);
    }
    /// Updates the discrete state once per accepted step (or sample), with the inputs of the
    /// evaluation point that the step used.
    fn commit(&self, time: f64, inputs: &[f64], state: &mut [f64]) {
        let _ = (time, inputs, state);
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
}
