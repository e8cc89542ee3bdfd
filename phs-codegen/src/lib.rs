//! Rust source for a compiled system's step: `phs generate`.
//!
//! A small model stepped by the library pays for its generality on every step: the state and
//! the co-energy go through programs of index arrays, each storage's law through a pointer, the
//! ledger through its booking of every element. For a model the size of a controller or a
//! 1-DOF plant that is most of the step. [`generate`] writes the same step as one Rust module
//! with no dependency and no allocation: the discrete gradient of each storage written out,
//! `ẋ = (J − R) z + G u` as sums of the nonzero entries, Newton's matrix factored by
//! straight-line code on its pattern (its fill-in worked out here), and the energy booked storage by
//! storage, dissipator by dissipator and input by input, with each step's balance residual. A
//! linear model's step matrix is factored here, and the step solves with its numbers.
//!
//! What is generated (the rest is refused with the element that stops it, [`CodegenError`]):
//! a constant structure (no modulated element), one-state storages whose law is quadratic or
//! has a Rust form ([`phs_core::LawSource`]: the library's springs, masses, hardening springs,
//! pendulum gravity), linear dissipators, inputs that are sources or the caller's (each step
//! takes them at its midpoint; when every input is a source whose time function has a Rust
//! form, [`phs_core::TimeFunction::source`], the module writes them out as `inputs(t)`), no
//! signal block, no constraint, no resistor straight across an input, and at most
//! [`MAX_STATES`] states.
//!
//! The generated step is the library's discrete gradient (`x' = x + h F(∇̄H)`, Newton to the
//! same relative tolerance, the result formed from the converged discrete gradient) and
//! agrees with it to round-off, not bit for bit: its sums run in another order.
#![forbid(unsafe_code)]

mod emit;
mod lu;
mod plan;

use std::fmt;

use phs_core::Phs;

/// The most states a generated step takes: its straight-line code grows with the factor's
/// entries, and a large model is the library's (whose step is within 1.1–1.5× of hand-written
/// code from 10³ states on).
pub const MAX_STATES: usize = 64;

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The step (s): the generated code steps at this one `dt`.
    pub dt: f64,
    /// Newton's tolerance on `max |r| / max(|x|, |x'|)` (the library's default, 1e-12).
    pub tolerance: f64,
    /// Newton's cap per step (the library's default, 50).
    pub max_iterations: usize,
    /// What the module's first line says it was generated from (a model file's name).
    pub source: String,
}

impl Options {
    /// At `dt`, with the library's Newton settings (those of [`phs_solvers::SimulationOptions`]).
    pub fn new(dt: f64, source: &str) -> Self {
        let library = phs_solvers::SimulationOptions::new(phs_solvers::Method::DiscreteGradient, dt, dt);
        Self {
            dt,
            tolerance: library.newton_tolerance,
            max_iterations: library.max_iterations,
            source: source.to_owned(),
        }
    }
}

/// Why a system was not generated: the element that stops it (when one does) and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CodegenError {
    /// The element, when one element is the cause.
    pub element: Option<String>,
    /// What is not supported, or what is wrong with the options.
    pub message: String,
}

impl CodegenError {
    fn at(element: &str, message: impl Into<String>) -> Self {
        Self { element: Some(element.to_owned()), message: message.into() }
    }
    fn whole(message: impl Into<String>) -> Self {
        Self { element: None, message: message.into() }
    }
}

impl fmt::Display for CodegenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.element {
            Some(e) => write!(f, "element '{e}': {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for CodegenError {}

/// The module text of `sys`'s step at `opts.dt` (see the crate docs).
pub fn generate(sys: &Phs, opts: &Options) -> Result<String, CodegenError> {
    let plan = plan::Plan::new(sys, opts)?;
    Ok(emit::module(&plan, opts))
}
