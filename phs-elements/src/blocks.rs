//! Basic signal blocks (computational units): constants, gains, time references, blocks from
//! closures, and [`Timed`], which sets the timing of any block. The blocks with state are in
//! [`stateful`](crate::stateful); the energy-tank controller law implements the same trait.

use std::fmt;
use std::sync::Arc;

use crate::registry::{Build, MODE, NONE, RATE, TypeDecl, VALUE, add_timed, profile, req};
use phs_core::{BlockTiming, ParameterViolation, SignalBlock, SignalContext, SignalError, TimeFunction};

/// A block with no inputs and one output `value`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    /// The value.
    pub value: f64,
}

impl Constant {
    /// The constant `value`.
    pub fn new(value: f64) -> Self {
        Self { value }
    }
}

impl SignalBlock for Constant {
    fn inputs(&self) -> Vec<String> {
        vec![]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".into()]
    }
    fn evaluate(&self, _ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = self.value;
        Ok(())
    }
}

/// `value = k · input`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain {
    /// The gain `k`.
    pub gain: f64,
}

impl Gain {
    /// The gain `k`.
    pub fn new(gain: f64) -> Self {
        Self { gain }
    }
}

impl SignalBlock for Gain {
    fn inputs(&self) -> Vec<String> {
        vec!["input".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".into()]
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = self.gain * ctx.inputs[0];
        Ok(())
    }
}

/// `value = f(t)`: a reference or a modulation schedule.
#[derive(Debug, Clone)]
pub struct TimeSignal(pub Arc<dyn TimeFunction>);

impl TimeSignal {
    /// From a profile or any time function.
    pub fn new(f: impl TimeFunction + 'static) -> Self {
        Self(Arc::new(f))
    }
}

impl SignalBlock for TimeSignal {
    fn inputs(&self) -> Vec<String> {
        vec![]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".into()]
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = self.0.value(ctx.time);
        Ok(())
    }
}

type BlockFn = Arc<dyn Fn(f64, &[f64], &mut [f64]) -> Result<(), SignalError> + Send + Sync>;

/// A stateless block from a closure `(t, inputs, outputs)`.
#[derive(Clone)]
pub struct FnBlock {
    inputs: Vec<String>,
    outputs: Vec<String>,
    f: BlockFn,
}

impl fmt::Debug for FnBlock {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "FnBlock({:?} -> {:?})", self.inputs, self.outputs)
    }
}

impl FnBlock {
    /// A block with named inputs and outputs.
    pub fn new(
        inputs: &[&str],
        outputs: &[&str],
        f: impl Fn(f64, &[f64], &mut [f64]) -> Result<(), SignalError> + Send + Sync + 'static,
    ) -> Self {
        Self {
            inputs: inputs.iter().map(|s| (*s).to_owned()).collect(),
            outputs: outputs.iter().map(|s| (*s).to_owned()).collect(),
            f: Arc::new(f),
        }
    }
}

impl SignalBlock for FnBlock {
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn outputs(&self) -> Vec<String> {
        self.outputs.clone()
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        (self.f)(ctx.time, ctx.inputs, out)
    }
}

/// Any block with its own [`BlockTiming`], overriding the block's and the run's default: e.g.
/// `Timed::sampled(law, 100.0)` runs `law` at 100 Hz with zero-order hold inside a continuous
/// run (or beside blocks of other rates); `Timed::continuous(block)` evaluates it at every
/// evaluation point inside a sampled run. A model file's `mode` / `rate` fields do the same.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timed<B> {
    /// The block.
    pub block: B,
    /// Its timing ([`BlockTiming::Default`] keeps the block's own).
    pub timing: BlockTiming,
}

impl<B: SignalBlock> Timed<B> {
    /// `block` with `timing`.
    pub fn new(block: B, timing: BlockTiming) -> Self {
        Self { block, timing }
    }
    /// `block` sampled at `rate` Hz.
    pub fn sampled(block: B, rate: f64) -> Self {
        Self::new(block, BlockTiming::Sampled { rate })
    }
    /// `block` evaluated at every evaluation point.
    pub fn continuous(block: B) -> Self {
        Self::new(block, BlockTiming::Continuous)
    }
}

impl<B: SignalBlock> SignalBlock for Timed<B> {
    fn inputs(&self) -> Vec<String> {
        self.block.inputs()
    }
    fn outputs(&self) -> Vec<String> {
        self.block.outputs()
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        self.block.evaluate(ctx, out)
    }
    fn continuous(&self) -> bool {
        self.timing() == BlockTiming::Continuous
    }
    fn timing(&self) -> BlockTiming {
        match self.timing {
            BlockTiming::Default => self.block.timing(),
            t => t,
        }
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        self.block.validate()
    }
    fn state_len(&self) -> usize {
        self.block.state_len()
    }
    fn init_state(&self, state: &mut [f64]) {
        self.block.init_state(state);
    }
    fn commit(&self, time: f64, inputs: &[f64], state: &mut [f64]) {
        self.block.commit(time, inputs, state);
    }
    fn switch_slot(&self) -> Option<usize> {
        self.block.switch_slot()
    }
    fn switch_margin(&self, time: f64, inputs: &[f64], state: &[f64]) -> f64 {
        self.block.switch_margin(time, inputs, state)
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// The stateless signal blocks of model files.
pub(crate) const TYPES: &[TypeDecl] = &[
    TypeDecl {
        name: "constant",
        summary: "signal block: a constant",
        fields: &[req("value", "", "the value"), MODE, RATE],
        ports: NONE,
        inputs: NONE,
        outputs: VALUE,
        states: NONE,
        example: "value = 1.0",
        build: Build::Element(|r, g| add_timed(g, r.name(), Constant::new(r.num("value")?), r.timing()?)),
    },
    TypeDecl {
        name: "gain",
        summary: "signal block: value = gain × input",
        fields: &[req("gain", "", "the gain"), MODE, RATE],
        ports: NONE,
        inputs: &["input"],
        outputs: VALUE,
        states: NONE,
        example: "gain = 2.0",
        build: Build::Element(|r, g| add_timed(g, r.name(), Gain::new(r.num("gain")?), r.timing()?)),
    },
    TypeDecl {
        name: "time_signal",
        summary: "signal block: a time profile",
        fields: &[profile("value", ""), MODE, RATE],
        ports: NONE,
        inputs: NONE,
        outputs: VALUE,
        states: NONE,
        example: "value = { kind = \"sine\", amplitude = 1.0, frequency = 2.0 }",
        build: Build::Element(|r, g| add_timed(g, r.name(), TimeSignal::new(r.profile("value")?), r.timing()?)),
    },
];
