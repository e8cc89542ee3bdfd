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

use crate::registry::{TWO, TypeDecl, req};
use phs_core::{Element, ElementKind, IntoElement, Ratio};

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
    TypeDecl::new("mtf", "modulated transformer: the ratio is a signal", |r, g| {
        Ok(g.add(r.name(), ModulatedTransformer)?)
    })
    .ports(TWO)
    .inputs(&["ratio"]),
    TypeDecl::new("mgy", "modulated gyrator: the ratio is a signal", |r, g| Ok(g.add(r.name(), ModulatedGyrator)?))
        .ports(TWO)
        .inputs(&["ratio"]),
];
