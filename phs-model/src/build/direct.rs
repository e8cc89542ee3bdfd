//! A PHS written directly in a model file (`type = "phs"`): states, the energy matrix `Q`, `J`,
//! `R` and the ports as matrices and tables.

use phs_core::Variable;

use super::reader::Fields;
use crate::Value;
use crate::diag::Diagnostic;

fn as_rows(m: &[Vec<f64>]) -> Vec<&[f64]> {
    m.iter().map(Vec::as_slice).collect()
}

impl Fields<'_> {
    #[allow(clippy::ptr_arg)]
    fn matrix(&self, key: &str, rows: usize, cols: usize) -> Result<Vec<Vec<f64>>, Diagnostic> {
        let bad = || {
            self.model
                .diag(&self.span(key), format!("`{key}` of '{}' must be a {rows}×{cols} matrix [[…], …]", self.el.name))
        };
        let Some(Value::Array(r)) = self.get(key) else { return Err(bad()) };
        if r.len() != rows {
            return Err(bad());
        }
        r.iter()
            .map(|row| match row {
                Value::Array(c) if c.len() == cols => c.iter().map(|v| self.number_of(key, v)).collect(),
                _ => Err(bad()),
            })
            .collect()
    }

    /// A PHS written directly: `states`, quadratic energy `Q`, `J`, optional `R`, `ports`
    /// (tables `{ name, variable = "effort"|"flow", g = [...] }`), optional `initial`.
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
        let q = self.matrix("Q", n, n)?;
        let j = self.matrix("J", n, n)?;
        let r = if self.get("R").is_some() { self.matrix("R", n, n)? } else { vec![vec![0.0; n]; n] };
        let names: Vec<&str> = states.iter().map(String::as_str).collect();
        let mut b = phs_core::DirectPhs::builder(&names, phs_core::QuadraticEnergy::from_rows(&as_rows(&q)))
            .interconnection(phs_core::Matrix::from_rows(&as_rows(&j)))
            .dissipation(phs_core::Matrix::from_rows(&as_rows(&r)));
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
            let g: Vec<f64> = match t.get("g") {
                Some(Value::Array(c)) if c.len() == n => {
                    c.iter().map(|v| self.number_of("ports", v)).collect::<Result<_, _>>()?
                }
                _ => {
                    return Err(self
                        .model
                        .diag(&self.span("ports"), format!("port '{pname}' needs g = [{n} numbers]")));
                }
            };
            b = b.port(&pname, var, &g);
        }
        if let Some(Value::Array(x0)) = self.get("initial") {
            let x: Vec<f64> = x0.iter().map(|v| self.number_of("initial", v)).collect::<Result<_, _>>()?;
            b = b.initial(&x);
        }
        b.build(&self.el.name).map_err(|e| self.model.diag(&self.el.spans.name, e.to_string()))
    }
}
