//! Power-conserving two-ports: transformers and gyrators, fixed or modulated.
//!
//! Port 0 is the input side (bond into it), port 1 the output side (bond out of it):
//!
//! * TF / MTF: `e₀ = n e₁`, `f₁ = n f₀` (a lever, a gear, an electrical transformer);
//! * GY / MGY: `e₀ = r f₁`, `e₁ = r f₀` (a DC motor's torque constant, a gyroscope).
//!
//! A modulated element's ratio is the signal linked to its input `ratio`. Orient it so that
//! the causality multiplies by the ratio (`phs check` notes when it divides), then a zero
//! ratio, e.g. an energy tank's gate, is harmless.
//!
//! **Configuration-modulated.** The ratio may instead be an expression of the configuration,
//! `ratio = "l*cos(theta)"` with `of = { theta = "body.theta" }` (each name and the state, or
//! any measured quantity, it reads): Karnopp's way to model a linkage, `ẋ = J(q) q̇`, one
//! entry of `J(q)` per transformer. [`configuration_ratio`] adds the continuous expression
//! block that computes it (named `NAME:ratio`); a step evaluates it at the step's midpoint, and
//! since the two-port conserves power for any ratio, the balance stays exact.

use std::collections::BTreeMap;

use crate::expression::ExprBlock;
use crate::registry::{FieldError, TWO, TypeDecl, opt, req};
use phs_core::{
    BondGraph, Element, ElementId, ElementKind, IntoElement, Measure, Ratio, SignalBlock, SignalContext, SignalError,
};

/// Makes the ratio of the modulated two-port `element` (named `name`) an expression `ratio` of
/// measured quantities: `of` names each variable of the expression and what it reads (a
/// state, for a configuration-modulated transformer). Adds the continuous block `NAME:ratio`
/// and its links; returns the block.
pub fn configuration_ratio(
    g: &mut BondGraph,
    element: ElementId,
    name: &str,
    ratio: &str,
    of: &[(&str, Measure)],
    params: &BTreeMap<String, f64>,
) -> Result<ElementId, FieldError> {
    let inputs: Vec<&str> = of.iter().map(|(n, _)| *n).collect();
    let block = ExprBlock::new(&inputs, &[("ratio", ratio)], params)
        .map_err(|error| FieldError::expression("ratio", None, ratio, error))?;
    let id = g.add_block(&format!("{name}:ratio"), ConfigurationRatio { block })?;
    for (input, m) in of {
        g.link(m.clone(), id, input)?;
    }
    g.link(Measure::output(id, "ratio"), element, "ratio")?;
    Ok(id)
}

/// The block of a configuration ratio: the expression, evaluated at every evaluation point
/// (continuous, whatever the run's mode: it is kinematics, not a controller), its signal named
/// after the two-port, `crank.ratio` (inside a part, `jac.vx_w1.ratio`).
#[derive(Debug, Clone)]
struct ConfigurationRatio {
    block: ExprBlock,
}

impl SignalBlock for ConfigurationRatio {
    fn inputs(&self) -> Vec<String> {
        self.block.inputs()
    }
    fn outputs(&self) -> Vec<String> {
        self.block.outputs()
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, outputs: &mut [f64]) -> Result<(), SignalError> {
        self.block.evaluate(ctx, outputs)
    }
    fn continuous(&self) -> bool {
        true
    }
    fn signal_name(&self, block: &str, _output: &str) -> String {
        // the block is `NAME:ratio`, flattened with its part's path (`jac.vx_w1:ratio`)
        block.replace(":ratio", ".ratio")
    }
}

/// The fields of a configuration-modulated ratio (`mtf`, `mgy`).
const CONFIGURATION: &[crate::registry::FieldDecl] = &[
    opt("ratio", "", "a linked signal", "the ratio as an expression of `of`'s names: ratio = \"l*cos(theta)\""),
    opt("of", "", "", "what the ratio's names read: of = { theta = \"body.theta\" } (a state, or any link source)"),
];

/// Transformer with a fixed ratio `n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transformer {
    /// `e₀ = n e₁`, `f₁ = n f₀`.
    pub ratio: f64,
}

impl Transformer {
    /// A transformer (lever arm ratio, gear ratio, turns ratio).
    pub fn new(ratio: f64) -> Self {
        Self { ratio }
    }
}

impl IntoElement for Transformer {
    fn into_element(self) -> Element {
        Element::new(ElementKind::Transformer(Ratio::Constant(self.ratio)), "tf")
    }
}

/// Gyrator with a fixed ratio `r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gyrator {
    /// `e₀ = r f₁`, `e₁ = r f₀`.
    pub ratio: f64,
}

impl Gyrator {
    /// A gyrator (e.g. a motor constant in N·m/A = V·s/rad).
    pub fn new(ratio: f64) -> Self {
        Self { ratio }
    }
}

impl IntoElement for Gyrator {
    fn into_element(self) -> Element {
        Element::new(ElementKind::Gyrator(Ratio::Constant(self.ratio)), "gy")
    }
}

/// Modulated transformer: the ratio is the signal linked to its input `ratio`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModulatedTransformer;

impl IntoElement for ModulatedTransformer {
    fn into_element(self) -> Element {
        Element::new(ElementKind::Transformer(Ratio::Signal), "mtf")
    }
}

/// Modulated gyrator: the ratio is the signal linked to its input `ratio`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModulatedGyrator;

impl IntoElement for ModulatedGyrator {
    fn into_element(self) -> Element {
        Element::new(ElementKind::Gyrator(Ratio::Signal), "mgy")
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// The two-ports of model files.
pub(crate) const TYPES: &[TypeDecl] = &[
    TypeDecl::new("tf", "transformer: e₀ = n e₁, f₁ = n f₀ (power-conserving)", |r, g| {
        Ok(g.add(r.name(), Transformer::new(r.num("ratio")?))?)
    })
    .fields(&[req("ratio", "", "ratio n")])
    .ports(TWO)
    .example("ratio = 2.0"),
    TypeDecl::new("gy", "gyrator: e₀ = r f₁, e₁ = r f₀ (power-conserving)", |r, g| {
        Ok(g.add(r.name(), Gyrator::new(r.num("ratio")?))?)
    })
    .fields(&[req("ratio", "", "ratio r")])
    .ports(TWO)
    .example("ratio = 0.5"),
    TypeDecl::new(
        "mtf",
        "modulated transformer: the ratio is a signal, or an expression of the configuration",
        |r, g| Ok(g.add(r.name(), ModulatedTransformer)?),
    )
    .fields(CONFIGURATION)
    .ports(TWO)
    .inputs(&["ratio"]),
    TypeDecl::new("mgy", "modulated gyrator: the ratio is a signal, or an expression of the configuration", |r, g| {
        Ok(g.add(r.name(), ModulatedGyrator)?)
    })
    .fields(CONFIGURATION)
    .ports(TWO)
    .inputs(&["ratio"]),
];
