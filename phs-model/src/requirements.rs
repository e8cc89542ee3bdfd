//! A model's requirements on its parameters (`[[require]]`): relations that one parameter's
//! bounds cannot say. The energy-tank part requires `H0 > epsilon`: a tank that starts at its
//! empty threshold never lets the controller act, and nothing else would tell its user.
//!
//! A requirement is checked with the file's defaults when the file is read, and with the
//! values a build uses when the model is built (a part instance's `params`, values set from
//! outside with `--set` or [`Model::set`]). Not at each `set`: a relation between two
//! parameters may only hold once both are set, whichever is set first.

use std::collections::BTreeMap;

use crate::Model;
use crate::diag::{Diagnostic, short};

/// A relation the parameters must satisfy: its `condition` is an expression of them that is
/// true (non-zero) for every value the model is built with.
///
/// ```toml
/// [[require]]
/// condition = "H0 > epsilon"
/// message = "the tank must start above its empty threshold"
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Requirement {
    /// The condition, an expression of the parameters (`H0 > epsilon`, `k_min <= k_max`).
    pub condition: String,
    /// Why it is required, said with the error (optional).
    pub message: Option<String>,
    /// Where the condition is written in the file (`None`: added in code, written nowhere).
    pub(crate) span: Option<std::ops::Range<usize>>,
}

/// A requirement that does not hold, or is not an expression of the parameters.
pub(crate) enum Unmet {
    /// The values of the parameters it names (`H0 = 0.005, epsilon = 0.01`), and whether the
    /// condition came out NaN (rather than 0).
    Values(String, bool),
    /// The condition does not parse against the parameters.
    Expression(phs_elements::ExprError),
}

impl Requirement {
    /// A requirement for a model built in code (written nowhere: its errors have no line).
    pub fn new(condition: impl Into<String>, message: Option<String>) -> Self {
        Self { condition: condition.into(), message, span: None }
    }

    /// `None` when the condition holds for the parameters `scope`.
    pub(crate) fn unmet(&self, scope: &BTreeMap<String, f64>) -> Option<Unmet> {
        match phs_elements::Expression::parse_multi(&self.condition, &[], scope) {
            Err(e) => Some(Unmet::Expression(e)),
            Ok(e) => {
                let v = e.eval_values(&[]);
                // an expression's truth: non-zero and not NaN (as `if` and `and` read it)
                (v == 0.0 || v.is_nan()).then(|| Unmet::Values(self.values(scope), v.is_nan()))
            }
        }
    }

    /// The parameters of `scope` the condition names, in the order it names them.
    pub(crate) fn names<'c>(&'c self, scope: &BTreeMap<String, f64>) -> Vec<&'c str> {
        let mut seen: Vec<&str> = Vec::new();
        for word in self.condition.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
            if scope.contains_key(word) && !seen.contains(&word) {
                seen.push(word);
            }
        }
        seen
    }

    /// The parameters the condition names, with their values (`H0 = 0.005`; a very small or
    /// large value in exponent form, `1e-20`, not twenty zeros).
    fn values(&self, scope: &BTreeMap<String, f64>) -> String {
        let shown =
            |v: f64| if v == 0.0 || (1e-4..1e15).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") };
        let names: Vec<String> = self.names(scope).iter().map(|w| format!("{w} = {}", shown(scope[*w]))).collect();
        if names.is_empty() { "it names no parameter".to_owned() } else { names.join(", ") }
    }

    /// `requirement `H0 > epsilon` does not hold for the defaults (H0 = 0.005, epsilon = 0.01):
    /// why`, `what` saying for which values (may be empty); a long condition is shortened.
    pub(crate) fn describe(&self, what: &str, values: &str, nan: bool) -> String {
        let what = if what.is_empty() { String::new() } else { format!(" {what}") };
        let nan = if nan { "; it is NaN" } else { "" };
        let mut s = format!("requirement `{}` does not hold{what} ({values}{nan})", short(&self.condition));
        if let Some(m) = self.message.as_deref().filter(|m| !m.trim().is_empty()) {
            s.push_str(": ");
            s.push_str(m);
        }
        s
    }

    /// Where the condition is written, `file:line`, for a message given elsewhere.
    pub(crate) fn written_at(&self, file: &str, src: &str) -> String {
        match &self.span {
            Some(span) => format!("{file}:{}", src.get(..span.start).map_or(0, |b| b.matches('\n').count()) + 1),
            None => "added in code".to_owned(),
        }
    }

    /// The error for `unmet` placed at the condition in `file` (`src`), `what` saying for which
    /// values (`for the defaults`, `for the values it is built with`) and `fix` what to do.
    pub(crate) fn diagnostic(&self, file: &str, src: &str, unmet: Unmet, what: &str, fix: &str) -> Diagnostic {
        let expression =
            "a requirement's condition is an expression of its file's (or part's) parameters, e.g. \"H0 > epsilon\"";
        match (unmet, &self.span) {
            (Unmet::Values(values, nan), Some(span)) => {
                Diagnostic::at(file, src, span.clone(), self.describe(what, &values, nan)).help(fix.to_owned())
            }
            (Unmet::Expression(e), Some(span)) => {
                crate::diag::expression_at(file, src, span, &self.condition, &e).help(expression)
            }
            // added in code: no line to point at
            (Unmet::Values(values, nan), None) => Diagnostic::whole_file(
                file,
                format!("{} (a requirement added in code)", self.describe(what, &values, nan)),
            )
            .help(fix.to_owned()),
            (Unmet::Expression(e), None) => Diagnostic::whole_file(
                file,
                format!(
                    "requirement `{}` (added in code): {} at column {}",
                    short(&self.condition),
                    e.message,
                    e.column
                ),
            )
            .help(expression),
        }
    }
}

impl Model {
    /// Each of the model's own requirements with the values of the parameters it names, as the
    /// model would be built now: `("H0 > epsilon", "H0 = 6, epsilon = 0.01")` (what `phs check`
    /// prints; a model that compiles meets them all).
    pub fn requirement_values(&self) -> Vec<(String, String)> {
        let scope = self.with_derived(self.parameters.clone()).unwrap_or_else(|_| self.parameters.clone());
        self.requirements.iter().map(|r| (r.condition.clone(), r.values(&scope))).collect()
    }
}

/// The first of `model`'s requirements that the parameters `scope` it is built with (its
/// defaults, or values set from outside) do not meet, as an error at its condition.
pub(crate) fn check_built(model: &Model, scope: &BTreeMap<String, f64>) -> Result<(), Diagnostic> {
    for r in &model.requirements {
        if let Some(unmet) = r.unmet(scope) {
            let fix = "change the values (set with --set or Model.set, or the defaults) so that it holds";
            return Err(r.diagnostic(&model.file, &model.src, unmet, "for the values it is built with", fix));
        }
    }
    Ok(())
}
