//! Storage and dissipation laws given as expressions: [`ExprStorage`], [`ExprResistor`].

use std::collections::BTreeMap;
use std::sync::Arc;

use phs_core::{Dissipator, Element, ElementKind, IntoElement, ResistiveLaw, Storage, StorageKind, StorageLaw};

use super::{ExprError, Expression};

/// A storage element with `H` given as an expression of its state.
#[derive(Debug, Clone)]
pub struct ExprStorage {
    kind: StorageKind,
    state: String,
    initial: f64,
    h: Expression,
}

impl ExprStorage {
    /// A C-type (`StorageKind::C`, effort `H'(x)`) or I-type storage with energy `h` in the
    /// state `state` (`"q"`, `"p"`, …), parameters bound from `params`.
    pub fn new(kind: StorageKind, state: &str, h: &str, params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Ok(Self { kind, state: state.to_owned(), initial: 0.0, h: Expression::parse(h, state, params)? })
    }
    /// Sets the initial state.
    pub fn with_initial(mut self, x0: f64) -> Self {
        self.initial = x0;
        self
    }
}

impl StorageLaw for ExprStorage {
    fn relocated(&self) -> Option<std::sync::Arc<dyn StorageLaw>> {
        Some(std::sync::Arc::new(self.clone()))
    }
    fn energy(&self, x: f64) -> f64 {
        self.h.eval(x).0
    }
    fn gradient(&self, x: f64) -> f64 {
        self.h.eval(x).1
    }
    fn hessian(&self, x: f64) -> f64 {
        self.h.eval(x).2
    }
    fn validate(&self) -> Result<(), phs_core::ParameterViolation> {
        let (h, g, hh) = self.h.eval(self.initial);
        if h.is_finite() && g.is_finite() && hh.is_finite() {
            Ok(())
        } else {
            Err(phs_core::ParameterViolation::new(
                &format!("H = {}", self.h.source()),
                h,
                &format!(
                    "must be finite (with its derivatives) at the initial state {} = {}",
                    self.state, self.initial
                ),
            )
            .with_field("H"))
        }
    }
    fn describe(&self) -> String {
        self.h.source().to_owned()
    }
    fn source(&self) -> Option<phs_core::LawSource> {
        self.h.rust_source()
    }
}

impl IntoElement for ExprStorage {
    fn into_element(self) -> Element {
        let (kind, state, initial) = (self.kind, self.state.clone(), self.initial);
        Element::new(
            ElementKind::Storage(Storage { kind, law: Arc::new(self), state: state.into(), initial }),
            "storage",
        )
    }
}

/// A resistive element with `e = φ(f)` given as an expression of the flow `f`.
#[derive(Debug, Clone)]
pub struct ExprResistor {
    e: Expression,
}

impl ExprResistor {
    /// From an expression of `f`, parameters bound from `params`.
    pub fn new(e: &str, params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Ok(Self { e: Expression::parse(e, "f", params)? })
    }
}

impl ResistiveLaw for ExprResistor {
    fn effort(&self, flow: f64, _m: &[f64]) -> (f64, f64) {
        let (v, d, _) = self.e.eval(flow);
        (v, d)
    }
    fn describe(&self) -> String {
        format!("e = {}", self.e.source())
    }
    fn is_linear(&self) -> bool {
        self.e.is_homogeneous_linear()
    }
}

impl IntoElement for ExprResistor {
    fn into_element(self) -> Element {
        Element::new(ElementKind::Resistor(Dissipator { law: Arc::new(self) }), "dissipator")
    }
}

/// An energy `H(x₁…xₙ)` of several states given as an expression (a field's, or a PHS written
/// directly): the gradient by one reverse sweep over a recorded tape and the Hessian by forward
/// directional passes over it, exact to round-off, without allocating.
#[derive(Debug)]
pub struct ExprHamiltonian {
    h: Expression,
    initial: Vec<f64>,
    /// The derivatives' buffers, kept across evaluations (a step evaluates `∇H` and `∇²H`
    /// several times; a lock uncontended costs less than clearing stack buffers each time)
    scratch: std::sync::Mutex<super::DerivativeScratch>,
}

impl Clone for ExprHamiltonian {
    fn clone(&self) -> Self {
        Self { h: self.h.clone(), initial: self.initial.clone(), scratch: std::sync::Mutex::new(self.h.scratch()) }
    }
}

impl ExprHamiltonian {
    /// `h` as a function of `states` (their names in the expression), parameters bound.
    pub fn new(states: &[&str], h: &str, params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        let h = Expression::parse_multi(h, states, params)?;
        let scratch = std::sync::Mutex::new(h.scratch());
        Ok(Self { h, initial: vec![0.0; states.len()], scratch })
    }
    /// The state at which [`validate`](phs_core::Hamiltonian::validate) checks that `H` and
    /// its derivatives are finite.
    pub fn with_initial(mut self, x0: &[f64]) -> Self {
        self.initial = x0.to_vec();
        self
    }
    /// The expression.
    pub fn expression(&self) -> &Expression {
        &self.h
    }
}

impl phs_core::Hamiltonian for ExprHamiltonian {
    fn dim(&self) -> usize {
        self.h.variables().len()
    }
    fn energy(&self, x: &[f64]) -> f64 {
        self.h.eval_values(x)
    }
    fn energy_and_scale(&self, x: &[f64]) -> (f64, f64) {
        // the terms of `T + V` (or `p^2/(2*m) - 100*exp(…)`) may cancel: their magnitudes
        self.h.eval_values_and_terms(x)
    }
    fn gradient(&self, x: &[f64], out: &mut [f64]) {
        match self.scratch.try_lock() {
            Ok(mut s) => {
                self.h.eval_gradient_in(&mut s, x, out);
            }
            // another thread holds it (a shared system stepped in parallel): the stack
            Err(_) => {
                self.h.eval_gradient(x, out);
            }
        }
    }
    fn hessian(&self, x: &[f64], out: &mut [f64]) {
        match self.scratch.try_lock() {
            Ok(mut s) => self.h.eval_hessian_in(&mut s, x, out),
            Err(_) => self.h.eval_hessian(x, out),
        }
    }
    fn describe(&self) -> String {
        self.h.source().to_owned()
    }
    fn independent_of(&self, k: usize) -> bool {
        !self.h.uses_variable(k)
    }
    fn validate(&self) -> Result<(), phs_core::ParameterViolation> {
        let n = self.dim();
        let mut g = vec![0.0; n];
        let mut hh = vec![0.0; n * n];
        let h = self.h.eval_gradient(&self.initial, &mut g);
        self.h.eval_hessian(&self.initial, &mut hh);
        if h.is_finite() && g.iter().chain(&hh).all(|v| v.is_finite()) {
            return Ok(());
        }
        let at: Vec<String> = self.h.variables().iter().zip(&self.initial).map(|(s, v)| format!("{s} = {v}")).collect();
        Err(phs_core::ParameterViolation::new(
            &format!("H = {}", self.h.source()),
            h,
            &format!("must be finite (with its derivatives) at the initial state {}", at.join(", ")),
        )
        .with_field("H"))
    }
}
