//! Basic signal blocks (computational units): constants, gains, time references, and blocks
//! from closures. The energy-tank controller law implements the same trait.

use std::fmt;
use std::sync::Arc;

use phs_core::{SignalBlock, SignalContext, SignalError, TimeFunction};

/// A block with no inputs and one output `value`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant(pub f64);

impl SignalBlock for Constant {
    fn inputs(&self) -> Vec<String> {
        vec![]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".into()]
    }
    fn evaluate(&self, _ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = self.0;
        Ok(())
    }
}

/// `value = k · input`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain(pub f64);

impl SignalBlock for Gain {
    fn inputs(&self) -> Vec<String> {
        vec!["input".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".into()]
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = self.0 * ctx.inputs[0];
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
