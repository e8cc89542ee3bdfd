//! A PHS written directly in a model file (`type = "phs"`): states, the energy (a matrix `Q`,
//! or `H` as an expression of the states), `J`, `R` and the ports' columns of `G`, whose entries
//! may be expressions of the states: `ẋ = (J(x) − R(x)) ∇H(x) + G(x) u`.

use std::sync::Arc;

use phs_core::{Matrix, Variable};
use phs_elements::Expression;

use super::reader::Fields;
use crate::Value;
use crate::diag::Diagnostic;

fn as_rows(m: &[Vec<f64>]) -> Vec<&[f64]> {
    m.iter().map(Vec::as_slice).collect()
}

/// An entry of `J`, `R` or a column of `G`: a number (or an expression of the parameters), or
/// an expression of the states.
#[derive(Clone)]
enum Entry {
    Number(f64),
    State(Arc<Expression>),
}

/// A matrix of entries: constant when every entry is a number, else a function of the local
/// state on the pattern of its nonzero entries, evaluated at the step's midpoint like any
/// state-dependent structure.
fn matrix_of(rows: usize, cols: usize, at: impl Fn(usize, usize) -> Entry) -> Matrix {
    let mut entries = Vec::new();
    let mut pattern = Vec::new();
    let mut values = Vec::new();
    let mut dynamic = false;
    for i in 0..rows {
        for j in 0..cols {
            match at(i, j) {
                Entry::Number(0.0) => {}
                Entry::Number(v) => {
                    entries.push((i, j, v));
                    pattern.push((i, j));
                    values.push(Entry::Number(v));
                }
                e @ Entry::State(_) => {
                    dynamic = true;
                    pattern.push((i, j));
                    values.push(e);
                }
            }
        }
    }
    if !dynamic {
        return Matrix::Constant { rows, cols, entries };
    }
    Matrix::function(rows, cols, pattern, move |x, _m, out| {
        for (o, e) in out.iter_mut().zip(&values) {
            *o = match e {
                Entry::Number(v) => *v,
                Entry::State(e) => e.eval_values(x),
            };
        }
    })
}

/// `m[i][j]` (a zero outside, which the shapes checked above never reach).
fn cell(m: &[Vec<Entry>], i: usize, j: usize) -> Entry {
    m.get(i).and_then(|r| r.get(j)).cloned().unwrap_or(Entry::Number(0.0))
}

impl Fields<'_> {
    fn matrix(&self, key: &str, rows: usize, cols: usize) -> Result<Vec<Vec<f64>>, Diagnostic> {
        let bad = || {
            self.model
                .diag(&self.span(key), format!("`{key}` of '{}' must be a {rows}×{cols} matrix [[…], …]", self.el.name))
        };
        self.rows_of(key, Some((rows, cols)), bad, |v| self.number_of(key, v))?.ok_or_else(bad)
    }

    /// One entry: a number, a parameter or an expression of the parameters; or an expression
    /// of the states (and the parameters).
    fn entry(&self, key: &str, v: &Value, states: &[&str]) -> Result<Entry, Diagnostic> {
        let Value::Text(text) = v else { return self.number_of(key, v).map(Entry::Number) };
        let e = Expression::parse_multi(text, states, self.params).map_err(|e| {
            self.model.diag(&self.span(key), format!("`{key}` of '{}': {e}", self.el.name)).help(format!(
                "an entry is a number, a parameter, or an expression of the states ({}) and the parameters",
                states.join(", ")
            ))
        })?;
        if (0..states.len()).any(|k| e.uses_variable(k)) {
            return Ok(Entry::State(Arc::new(e)));
        }
        let v = e.eval_values(&[]);
        if v.is_finite() {
            Ok(Entry::Number(v))
        } else {
            Err(self
                .model
                .diag(&self.span(key), format!("an entry of `{key}` of '{}' is {v} (not finite)", self.el.name)))
        }
    }

    /// A matrix whose entries may be expressions of the states.
    fn state_matrix(&self, key: &str, rows: usize, cols: usize, states: &[&str]) -> Result<Matrix, Diagnostic> {
        let bad = || {
            self.model.diag(
                &self.span(key),
                format!("`{key}` of '{}' must be a {rows}×{cols} matrix [[…], …] (one row per state)", self.el.name),
            )
        };
        let cells = self.rows_of(key, Some((rows, cols)), bad, |v| self.entry(key, v, states))?.ok_or_else(bad)?;
        Ok(matrix_of(rows, cols, |i, j| cell(&cells, i, j)))
    }

    /// A PHS written directly: `states`, the energy (`Q`, or `H` an expression of the states),
    /// `J`, optional `R`, `ports` (tables `{ name, variable = "effort"|"flow", g = [...] }`),
    /// optional `initial`; entries of `J`, `R` and `g` may be expressions of the states.
    pub(crate) fn direct(&self) -> Result<phs_core::DirectPhs, Diagnostic> {
        let Some(Value::Array(st)) = self.get("states") else {
            return Err(self.model.diag(&self.span("states"), format!("'{}' needs states = [\"q\", …]", self.el.name)));
        };
        let states: Vec<String> = st
            .iter()
            .map(|v| match v {
                Value::Text(s) => Ok(s.clone()),
                _ => Err(self.model.diag(&self.span("states"), "state names are strings")),
            })
            .collect::<Result<_, _>>()?;
        let n = states.len();
        let names: Vec<&str> = states.iter().map(String::as_str).collect();
        let mut x0 = vec![0.0; n];
        if let Some(Value::Array(v)) = self.get("initial") {
            x0 = v.iter().map(|v| self.number_of("initial", v)).collect::<Result<_, _>>()?;
        }
        let builder = match (self.get("Q"), self.get("H")) {
            (Some(_), Some(_)) => {
                return Err(self.model.diag(&self.span("H"), format!("'{}': give Q or H, not both", self.el.name)));
            }
            (Some(_), None) => {
                let q = self.matrix("Q", n, n)?;
                phs_core::DirectPhs::builder(&names, phs_core::QuadraticEnergy::from_rows(&as_rows(&q)))
            }
            (None, Some(Value::Text(h))) => {
                let e = phs_elements::expression::ExprHamiltonian::new(&names, h, self.params)
                    .map_err(|e| self.model.diag(&self.span("H"), format!("`H` of '{}': {e}", self.el.name)))?;
                let e = e.with_initial(&x0);
                phs_core::DirectPhs::builder(&names, e)
            }
            (None, Some(_)) => {
                return Err(self.model.diag(&self.span("H"), "H is an expression of the states: H = \"0.5*q^2 + …\""));
            }
            (None, None) => {
                return Err(self.model.diag(
                    &self.el.spans.name,
                    format!("'{}' needs its energy: Q = [[…]] or H = \"…\"", self.el.name),
                ));
            }
        };
        let j = self.state_matrix("J", n, n, &names)?;
        let r = if self.get("R").is_some() { self.state_matrix("R", n, n, &names)? } else { Matrix::zeros(n, n) };
        let mut b = builder.interconnection(j).dissipation(r);
        let mut g_cols: Vec<Vec<Entry>> = Vec::new();
        let mut port_list: Vec<(String, Variable)> = Vec::new();
        let Some(Value::Array(ports)) = self.get("ports") else {
            return Err(self
                .model
                .diag(&self.span("ports"), format!("'{}' needs ports = [{{ name, variable, g }}, …]", self.el.name)));
        };
        for p in ports {
            let Value::Table(t) = p else {
                return Err(self
                    .model
                    .diag(&self.span("ports"), "each port is { name = …, variable = \"effort\"|\"flow\", g = […] }"));
            };
            let pname = match t.get("name") {
                Some(Value::Text(s)) => s.clone(),
                _ => return Err(self.model.diag(&self.span("ports"), "a port needs name = \"…\"")),
            };
            let var = match t.get("variable") {
                Some(Value::Text(v)) if v == "effort" => Variable::Effort,
                Some(Value::Text(v)) if v == "flow" => Variable::Flow,
                _ => {
                    return Err(self
                        .model
                        .diag(&self.span("ports"), format!("port '{pname}' needs variable = \"effort\" or \"flow\"")));
                }
            };
            let g: Vec<Entry> = match t.get("g") {
                Some(Value::Array(c)) if c.len() == n => {
                    c.iter().map(|v| self.entry("ports", v, &names)).collect::<Result<_, _>>()?
                }
                _ => {
                    return Err(self
                        .model
                        .diag(&self.span("ports"), format!("port '{pname}' needs g = [{n} numbers or expressions]")));
                }
            };
            g_cols.push(g);
            port_list.push((pname, var));
        }
        let g = matrix_of(n, port_list.len(), |i, j| cell(&g_cols, j, i));
        let ports: Vec<(&str, Variable)> = port_list.iter().map(|(p, v)| (p.as_str(), *v)).collect();
        b = b.input_matrix(g, &ports);
        b = b.initial(&x0);
        if self.get("constraints").is_some() {
            for (cname, text, span) in self.definitions("constraints")? {
                let c = phs_elements::field::constraint(&names, &cname, &text, self.params)
                    .map_err(|e| self.model.diag(&span, format!("constraint '{cname}' of '{}': {e}", self.el.name)))?;
                b = b.constraint(c);
            }
        }
        b.build(&self.el.name).map_err(|e| {
            // at the matrix the error is about
            let key = match &e {
                phs_core::PhsError::InconsistentStart { .. } | phs_core::PhsError::SingularConstraint { .. } => {
                    "constraints"
                }
                phs_core::PhsError::NotSkewSymmetric { .. } => "J",
                phs_core::PhsError::NotSymmetric { .. } | phs_core::PhsError::NotPositiveSemidefinite { .. } => "R",
                _ => "",
            };
            let span = if self.get(key).is_some() { self.span(key) } else { self.el.spans.name.clone() };
            self.model.diag(&span, e.to_string())
        })
    }
}
