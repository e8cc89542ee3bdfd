//! `[simulation]`: the run's settings in a model file (integrator, step, end, signal mode,
//! columns, probes, and what to do with constraints and an inconsistent start).

use toml::Spanned;
use toml::de::DeValue;

use super::Ctx;
use crate::diag::Diagnostic;
use crate::{SimulationDef, Value};

const SIM_KEYS: [&str; 11] = [
    "integrator",
    "dt",
    "t_end",
    "mode",
    "rate",
    "decimation",
    "max_iterations",
    "columns",
    "probes",
    "constraints",
    "start",
];

pub(super) fn simulation(ctx: &Ctx<'_>, v: &Spanned<DeValue<'_>>) -> Result<SimulationDef, Diagnostic> {
    let DeValue::Table(t) = v.get_ref() else {
        return Err(ctx.diag(ctx.at(v), "[simulation] must be a table"));
    };
    let mut s = SimulationDef::default();
    for (k, x) in t.iter() {
        let key = k.get_ref().as_ref();
        s.spans.insert(key.to_owned(), ctx.at(x));
        match key {
            "integrator" => s.integrator = Some(ctx.string(x, "integrator")?),
            "constraints" | "start" => {
                let v = ctx.string(x, key)?;
                let names: &[&str] = if key == "constraints" {
                    &phs_core::ConstraintMode::NAMES
                } else {
                    &phs_solvers::StartMode::NAMES
                };
                if !names.contains(&v.as_str()) {
                    let what = if key == "constraints" {
                        "what to do with storages in derivative causality"
                    } else {
                        "what to do with an initial state that violates a constraint"
                    };
                    return Err(ctx.diag(
                        ctx.at(x),
                        format!(
                            "{key} = \"{v}\": {what} is one of {}",
                            names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ")
                        ),
                    ));
                }
                if key == "constraints" {
                    s.constraints = Some(v);
                } else {
                    s.start = Some(v);
                }
            }
            "mode" => s.mode = Some(ctx.string(x, "mode")?),
            "dt" => s.dt = Some(ctx.number(x, "dt")?),
            "t_end" => s.t_end = Some(ctx.number(x, "t_end")?),
            "rate" => s.rate = Some(ctx.number(x, "rate")?),
            "decimation" => {
                let d = ctx.number(x, "decimation")?;
                if d < 1.0 || d.fract() != 0.0 {
                    return Err(ctx.diag(ctx.at(x), "decimation must be a whole number ≥ 1"));
                }
                s.decimation = Some(d as usize);
            }
            "max_iterations" => {
                let n = ctx.number(x, "max_iterations")?;
                if !(1.0..=1e6).contains(&n) || n.fract() != 0.0 {
                    return Err(
                        ctx.diag(ctx.at(x), "max_iterations (Newton's, per step) must be a whole number from 1 to 10⁶")
                    );
                }
                s.max_iterations = Some(n as usize);
            }
            "columns" | "probes" => {
                let example =
                    if key == "columns" { "[\"t\", \"mass.p\", …]" } else { "[\"w.flow\", \"spring.effort\", …]" };
                let Value::Array(a) = ctx.value(x)? else {
                    return Err(ctx.diag(ctx.at(x), format!("{key} = {example} (an array of names)")));
                };
                let mut cols = Vec::new();
                for c in a {
                    match c {
                        Value::Text(s) => cols.push(s),
                        _ => return Err(ctx.diag(ctx.at(x), "column names are strings")),
                    }
                }
                if key == "columns" {
                    s.columns = Some(cols);
                } else {
                    s.probes = cols;
                }
            }
            _ => return Err(ctx.unknown_key(k, "[simulation]", &SIM_KEYS)),
        }
    }
    Ok(s)
}
