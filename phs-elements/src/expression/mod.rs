//! Constitutive laws and control laws written as expressions, with exact derivatives.
//!
//! `H = "0.5*k*q^2 + 0.25*a*q^4"` becomes a [`StorageLaw`](phs_core::StorageLaw)
//! ([`ExprStorage`]) whose gradient and Hessian come from automatic differentiation (no finite
//! differences, no derivative written by hand): a law of one variable by second-order dual
//! numbers in one forward pass; an energy of several states ([`ExprHamiltonian`]) by a tape
//! recorded once, its gradient one reverse sweep and its Hessian forward directional passes
//! (see the private `tape` module); `e = "c*f*abs(f)"`
//! becomes a [`ResistiveLaw`](phs_core::ResistiveLaw) ([`ExprResistor`]); an [`ExprBlock`] is a
//! signal block whose outputs (and local definitions) are expressions of its inputs, evaluated
//! in order, so that a whole control law is one block.
//!
//! # Grammar
//!
//! Operands: numbers (`2`, `0.5`, `1e-3`), variables (the law's variable, a block's inputs,
//! `t`, its earlier definitions), parameters (bound to numbers when the expression is parsed,
//! so they cost nothing at run time), the constant `pi`, parentheses and function calls.
//! Operators, from the loosest to the tightest binding:
//!
//! | level | operators                     | associativity                        | example                    |
//! |-------|-------------------------------|--------------------------------------|----------------------------|
//! | 1     | `or`                          | left                                 | `a < 0 or a > 1`           |
//! | 2     | `and`                         | left                                 | `a > 0 and b > 0`          |
//! | 3     | `not` (prefix)                | right                                | `not a < b` = `not (a < b)`|
//! | 4     | `<` `<=` `>` `>=` `==` `!=`   | none: `a < b < c` is an error        | `x*x > 2*E`                |
//! | 5     | `+` `-`                       | left                                 | `1 - 2 - 3` = `-4`         |
//! | 6     | `*` `/`                       | left                                 | `8 / 2 / 2` = `2`          |
//! | 7     | unary `-` `+`                 | right                                | `-x*y` = `(-x)*y`          |
//! | 8     | `^`                           | right, and tighter than unary minus  | `-q^2` = `-(q^2)`, `2^3^2` = `2^9` |
//!
//! Truth values are numbers: comparisons, `and`, `or` and `not` give 1 (true) or 0 (false),
//! and a condition is true when it is neither 0 nor NaN. Comparisons follow IEEE: every
//! comparison with NaN is false except `!=`.
//!
//! Functions (`log` is the natural logarithm, like `ln`):
//!
//! | function                                    | meaning                                                  |
//! |---------------------------------------------|----------------------------------------------------------|
//! | `sin cos tan sinh cosh tanh atan exp ln log sqrt abs sign` | one argument                              |
//! | `atan2(y, x)`                               | the angle of `(x, y)`, in (−π, π]                        |
//! | `pow(a, b)`                                 | `a^b`                                                    |
//! | `if(c, a, b)`                               | `a` when `c` is true, else `b`                           |
//! | `min(a, b, …)`, `max(a, b, …)`              | two or more arguments, folded from the left              |
//! | `clamp(x, lo, hi)`                          | `min(max(x, lo), hi)` (`hi` when `lo > hi`; `lo` for NaN `x`) |
//!
//! Both branches of an `if` are evaluated (no short circuit); the other one's value, even
//! NaN or infinite, is discarded. `min` and `max` return the value of `f64::min`/`f64::max`.
//!
//! # Derivatives through the piecewise functions
//!
//! Storage and dissipation laws are differentiated through `if`, `min`, `max` and `clamp`:
//! the derivatives are those of the *branch taken* at the point (the argument that `min`/`max`
//! returns). Comparisons, `and`, `or`, `not` and `sign` are piecewise constant, with zero
//! derivatives. At a kink, where the branches meet, this is the one-sided derivative of the
//! branch taken:
//!
//! * `if(c, a, b)` takes `a` exactly when `c` holds, so `if(x > 0, a, b)` at `x = 0` has the
//!   derivatives of `b` and `if(x >= 0, a, b)` those of `a`;
//! * `max(a, b)` and `min(a, b)` take their *first* argument at equality: `max(x, 0)` at
//!   `x = 0` has derivative 1, `max(0, x)` derivative 0;
//! * `clamp(x, lo, hi)` at `x = lo` or `x = hi` takes `x` (the inside): derivative 1;
//! * `abs(x)` at 0 has derivative 0.
//!
//! A law with a kink has no second derivative there; implicit integrators see the Hessian of
//! the branch taken, which is what a Newton iteration needs on either side.
//!
//! # Errors
//!
//! Any text gives a `Result`, never a panic. An [`ExprError`] names the unexpected token and
//! its column (in characters, not bytes), and displays the expression with a caret under the
//! culprit: `"x > > 2"` is "unexpected '>': comparisons need a left and a right operand" at
//! column 5, `"maxx(a, b)"` is "unknown function 'maxx' (did you mean 'max'?)", `"if(c, a)"`
//! is "if takes 3 arguments, got 2", `"q−1"` (a Unicode minus) is "unexpected '−' (U+2212);
//! write '-'". Expressions are at most [`MAX_SOURCE_LEN`] bytes and [`MAX_OPERATIONS`]
//! operations after constant folding, so evaluation runs on the stack without allocating.

use std::collections::BTreeMap;
use std::fmt;

mod block;
mod eval;
mod laws;
mod node;
mod parse;
mod rust;
mod tape;
// ── model-file declarations (see `crate::registry`) ──

/// The expression block of model files.
pub(crate) const TYPES: &[TypeDecl] = &[TypeDecl {
    name: "expression_block",
    summary: "signal block: outputs (and local definitions) as expressions of its inputs, t and the parameters",
    fields: &[
        opt("inputs", "", "none", "input names: inputs = [\"x\", \"v\"]"),
        req("outputs", "", "outputs = { F = \"k*(x_d - x)\" }, in order; later ones may use earlier ones"),
        opt("locals", "", "none", "local definitions, in order: locals = { x_e = \"x_d - x\" }"),
        MODE,
        RATE,
    ],
    ports: NONE,
    inputs: &["*"],
    outputs: &["*"],
    states: NONE,
    example: "inputs = [\"x\"]\noutputs = { y = \"2*x\" }",
    build: Build::Element(build_expression_block),
}];

/// `expression_block`: outputs (and locals) as expressions, in the order they are written.
fn build_expression_block(r: &dyn FieldReader, g: &mut BondGraph) -> Result<ElementId, FieldError> {
    let inputs =
        r.names("inputs").map_err(|_| FieldError::invalid("inputs", "inputs are names: inputs = [\"x\", \"v\"]"))?;
    if !r.has("outputs") {
        return Err(FieldError::invalid(
            "outputs",
            format!("'{}' needs outputs = {{ name = \"expression\", … }}", r.name()),
        )
        .with_help("e.g. outputs = { F = \"k*(x_d - x) - b*v\" }; the inputs, t and the parameters are known"));
    }
    let outputs = r.definitions("outputs")?;
    let locals = if r.has("locals") { r.definitions("locals")? } else { Vec::new() };
    let locs: Vec<(&str, &str)> = locals.iter().map(|d| (d.name.as_str(), d.text.as_str())).collect();
    let outs: Vec<(&str, &str)> = outputs.iter().map(|d| (d.name.as_str(), d.text.as_str())).collect();
    let ins: Vec<&str> = inputs.iter().map(String::as_str).collect();
    let block = ExprBlock::with_locals(&ins, &locs, &outs, r.parameters()).map_err(|error| {
        // the definition the error is in: its own expression, placed in the source
        let def = error.definition.as_deref().and_then(|d| locals.iter().chain(&outputs).find(|x| x.name == d));
        match def {
            Some(d) if d.text == error.source => FieldError::expression("outputs", Some(d.clone()), &d.text, error),
            Some(d) => FieldError::At { key: "outputs".into(), span: Some(d.span.clone()), message: error.message },
            None => FieldError::At { key: "inputs".into(), span: None, message: error.message },
        }
    })?;
    add_timed(g, r.name(), block, r.timing()?)
}

#[cfg(test)]
mod tests;

pub use block::{ExprBlock, MAX_BLOCK_VALUES};
pub use laws::{ExprHamiltonian, ExprResistor, ExprStorage};

use node::Node;
use parse::{Parser, Scope};
use phs_core::{BondGraph, ElementId};

use crate::registry::{Build, FieldError, FieldReader, MODE, NONE, RATE, TypeDecl, add_timed, opt, req};

/// Longest expression (operations after constant folding) that evaluates on the stack.
pub const MAX_OPERATIONS: usize = 256;

/// Longest expression text (bytes) that is parsed at all: an expression has at most
/// [`MAX_OPERATIONS`] operations, and a file's 64 MiB string is not worth copying into characters.
pub const MAX_SOURCE_LEN: usize = 64 * 1024;

/// A parse or binding error with its position. Any text gives a `Result`, never a panic; the
/// column counts characters (not bytes), so `"q−1"` (a Unicode minus) is "unexpected '−'" at
/// column 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExprError {
    /// What is wrong.
    pub message: String,
    /// 1-based column (in characters) in the expression.
    pub column: usize,
    /// The expression.
    pub source: String,
    /// In an [`ExprBlock`]: the name of the output or local whose expression (or name) this is.
    pub definition: Option<String>,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(d) = &self.definition {
            write!(f, "in '{d}': ")?;
        }
        writeln!(f, "{} at column {}", self.message, self.column)?;
        writeln!(f, "  {}", self.source)?;
        // the caret under the culprit's character: tabs in the expression are repeated so that
        // it stays aligned
        let pad: String = self
            .source
            .chars()
            .take(self.column.saturating_sub(1))
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        write!(f, "  {pad}^")
    }
}

impl std::error::Error for ExprError {}

/// Buffers for an expression's derivatives ([`Expression::scratch`]).
#[derive(Debug, Clone, Default)]
pub struct DerivativeScratch(tape::Scratch);

/// A parsed expression, parameters bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Expression {
    nodes: Vec<Node>,
    source: String,
    variables: Vec<String>,
}

impl Expression {
    /// Parses `source` as a function of `variable` with the named `params` bound.
    pub fn parse(source: &str, variable: &str, params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Self::parse_multi(source, &[variable], params)
    }

    /// Parses `source` as a function of several `variables` (evaluate with
    /// [`eval_values`](Self::eval_values)).
    pub fn parse_multi(source: &str, variables: &[&str], params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Self::parse_in(source, &Scope { variables, params, this: None, later: &[] })
    }

    fn parse_in(source: &str, scope: &Scope<'_>) -> Result<Self, ExprError> {
        if source.len() > MAX_SOURCE_LEN {
            return Err(ExprError {
                message: format!("expression too long ({} bytes; at most {MAX_SOURCE_LEN})", source.len()),
                column: 1,
                source: source.chars().take(80).collect(),
                definition: None,
            });
        }
        let chars: Vec<char> = source.chars().collect();
        let mut p = Parser::new(&chars, scope, source);
        let root = p.parse()?;
        let nodes = node::merge_and_prune(&p.nodes, root);
        if nodes.len() > MAX_OPERATIONS {
            return Err(ExprError {
                message: format!("expression too long ({} operations; at most {MAX_OPERATIONS})", nodes.len()),
                column: 1,
                source: source.to_owned(),
                definition: None,
            });
        }
        Ok(Self {
            nodes,
            source: source.to_owned(),
            variables: scope.variables.iter().map(|v| (*v).to_owned()).collect(),
        })
    }

    /// The text it was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The variables, in the order [`eval_values`](Self::eval_values) takes them.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }

    /// The value at `values` (one per variable), without derivatives and without allocating.
    /// A variable without a value (`values` too short) reads as NaN.
    pub fn eval_values(&self, values: &[f64]) -> f64 {
        eval::values(&self.nodes, values)
    }

    /// The value at `values` ([`eval_values`](Self::eval_values)) and the sum of the
    /// magnitudes of the terms its top level adds and subtracts (`|a| + |b|` for `a - b`).
    pub fn eval_values_and_terms(&self, values: &[f64]) -> (f64, f64) {
        eval::values_and_terms(&self.nodes, values)
    }

    /// The value at `x` (one value per variable) and the gradient into `grad` (one entry per
    /// variable; a shorter `grad` gets the first entries), exact to round-off (reverse-mode
    /// automatic differentiation: one pass that records the values and local slopes, one
    /// reverse sweep for the whole gradient), without allocating.
    pub fn eval_gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        tape::with_stack_tape(|t| self.gradient_on(t, x, grad))
    }

    /// The Hessian at `x` into `hess` (column-major `n × n`, `n` the number of variables),
    /// without allocating: the diagonal from one pass per variable, each mixed derivative from
    /// the second derivative along `e_a + e_b` (`∂_ab = (f''(e_a + e_b) − ∂_aa − ∂_bb)/2`), all
    /// over one recorded evaluation.
    pub fn eval_hessian(&self, x: &[f64], hess: &mut [f64]) {
        tape::with_stack_tape(|t| self.hessian_on(t, x, hess));
    }

    /// Buffers for [`eval_gradient_in`](Self::eval_gradient_in) and
    /// [`eval_hessian_in`](Self::eval_hessian_in), sized for this expression: kept across
    /// evaluations they save clearing the stack buffers each time.
    pub fn scratch(&self) -> DerivativeScratch {
        DerivativeScratch(tape::Scratch::new(&self.nodes))
    }

    /// [`eval_gradient`](Self::eval_gradient) in `scratch` (from [`scratch`](Self::scratch)
    /// of this expression).
    pub fn eval_gradient_in(&self, scratch: &mut DerivativeScratch, x: &[f64], grad: &mut [f64]) -> f64 {
        let mut tape = scratch.0.recorded(&self.nodes, x);
        let value = tape.value(&self.nodes);
        self.gradient_of(&mut tape, value, grad);
        value
    }

    /// [`eval_hessian`](Self::eval_hessian) in `scratch`.
    pub fn eval_hessian_in(&self, scratch: &mut DerivativeScratch, x: &[f64], hess: &mut [f64]) {
        self.hessian_of(&mut scratch.0.recorded(&self.nodes, x), hess);
    }

    fn gradient_on(&self, tape: &mut tape::Tape<'_>, x: &[f64], grad: &mut [f64]) -> f64 {
        let value = tape.record(&self.nodes, x);
        self.gradient_of(tape, value, grad);
        value
    }

    /// The gradient from a tape recorded at the point, whose value is `value`.
    fn gradient_of(&self, tape: &mut tape::Tape<'_>, value: f64, grad: &mut [f64]) {
        let n = self.variables.len().min(grad.len());
        if value.is_finite() {
            tape.gradient(&self.nodes, &mut grad[..n]);
        } else {
            // no energy here, so no gradient either: the step sees a non-finite one and says so
            grad[..n].fill(f64::NAN);
        }
    }

    fn hessian_on(&self, tape: &mut tape::Tape<'_>, x: &[f64], hess: &mut [f64]) {
        tape.record(&self.nodes, x);
        self.hessian_of(tape, hess);
    }

    /// The Hessian from a tape recorded at the point: the diagonal from a direction per
    /// variable, each mixed derivative from the second derivative along `e_a + e_b` (skipped,
    /// zero, where no operation combines the two), [`tape::LANES`] directions a pass.
    fn hessian_of(&self, tape: &mut tape::Tape<'_>, hess: &mut [f64]) {
        let n = self.variables.len();
        if hess.len() < n * n {
            hess.fill(f64::NAN);
            return;
        }
        hess[..n * n].fill(0.0);
        let diagonal = (0..n).map(|a| (a, None));
        let mixed = (0..n).flat_map(|a| (a + 1..n).map(move |b| (a, Some(b))));
        let mut dirs = [(0, None); tape::LANES];
        let mut k = 0;
        for dir in diagonal.chain(mixed) {
            if let (a, Some(b)) = dir
                && !tape.couples(a, b)
            {
                continue;
            }
            dirs[k] = dir;
            k += 1;
            if k == tape::LANES {
                self.raw_second_derivatives(tape, &dirs, hess);
                k = 0;
            }
        }
        if k > 0 {
            self.raw_second_derivatives(tape, &dirs[..k], hess);
        }
        // ∂_ab = (f''(e_a + e_b) − ∂_aa − ∂_bb)/2, mirrored
        for a in 0..n {
            for b in a + 1..n {
                let h =
                    if tape.couples(a, b) { 0.5 * (hess[a + b * n] - hess[a + a * n] - hess[b + b * n]) } else { 0.0 };
                hess[a + b * n] = h;
                hess[b + a * n] = h;
            }
        }
    }

    /// The second derivatives along `dirs` into `hess`: `∂_aa` on the diagonal, the one along
    /// `e_a + e_b` above it.
    fn raw_second_derivatives(&self, tape: &mut tape::Tape<'_>, dirs: &[(usize, Option<usize>)], hess: &mut [f64]) {
        let n = self.variables.len();
        let mut out = [(0.0, 0.0); tape::LANES];
        tape.along(&self.nodes, dirs, &mut out);
        for (&(a, b), &(_, dd)) in dirs.iter().zip(&out) {
            hess[a + b.unwrap_or(a) * n] = dd;
        }
    }

    /// True when the expression reads variable `k` somewhere (after constant folding).
    pub fn uses_variable(&self, k: usize) -> bool {
        self.nodes.iter().any(|n| matches!(n, Node::Var(v) if *v == k))
    }

    /// `(value, d/dx, d²/dx²)` at `x` (one-variable expressions), without allocating. Through
    /// `if`, `min`, `max` and `clamp` these are the derivatives of the branch taken (see the
    /// [module docs](self#derivatives-through-the-piecewise-functions)).
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let r = eval::dual(&self.nodes, x);
        (r.v, r.d, r.dd)
    }

    /// True when the expression is `c·x` by its form: sums, differences and negations of such
    /// terms, each a product of the variable with constants or a quotient by one (`0.1*f`,
    /// `f/r`, `2*f - f/4`); an offset, a power or a function of the variable is not.
    pub fn is_homogeneous_linear(&self) -> bool {
        self.variables.len() == 1 && rust::homogeneous_linear(&self.nodes)
    }

    /// The expression of one variable as Rust source of `x`, computing what
    /// [`eval`](Self::eval) computes (for `phs generate`); `None` for several variables.
    pub fn rust_source(&self) -> Option<phs_core::LawSource> {
        (self.variables.len() <= 1).then(|| rust::law_source(&self.nodes)).flatten()
    }
}

/// The ASCII operator a typographic character stands for (`−` for `-`, `·` for `*`, …).
pub fn ascii_lookalike(c: char) -> Option<char> {
    Some(match c {
        '\u{2212}' | '\u{2013}' | '\u{2014}' | '\u{2010}' | '\u{2011}' | '\u{FE63}' | '\u{FF0D}' => '-',
        '\u{00B7}' | '\u{22C5}' | '\u{00D7}' | '\u{2219}' | '\u{2217}' | '\u{FF0A}' => '*',
        '\u{00F7}' | '\u{2215}' | '\u{2044}' | '\u{FF0F}' => '/',
        '\u{FF0B}' | '\u{FE62}' => '+',
        '\u{FF08}' => '(',
        '\u{FF09}' => ')',
        _ => return None,
    })
}
