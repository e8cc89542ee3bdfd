//! Configuration-modulated two-ports: an `mtf` or `mgy` whose `ratio` is an expression of the
//! configuration, `ratio = "l*cos(theta)"` with `of = { theta = "body.theta" }`. Added once
//! every element exists (the states it reads may be declared after it), before the links.

use std::collections::BTreeMap;

use phs_core::BondGraph;

use super::Defs;
use super::links::measure;
use super::reader::{Fields, Reader};
use crate::Model;
use crate::Value;
use crate::diag::Diagnostic;

/// Adds the ratio block and its links for every two-port of `defs` with a `ratio` expression.
pub(super) fn ratios(
    model: &Model,
    g: &mut BondGraph,
    defs: &Defs<'_>,
    params: &BTreeMap<String, f64>,
) -> Result<(), Diagnostic> {
    // a vector transformer's names are its part's signal inputs: link what they read
    for el in defs.iter().filter(|el| el.kind == "vector_mtf") {
        let f = Fields { model, el, params };
        if f.get("of").is_none() {
            continue;
        }
        let Some(id) = g.id(&el.name) else { continue };
        for (name, text, span) in f.definitions("of")? {
            let m = measure(model, g, defs, &text, &text, &span)?;
            g.link(m, id, &name).map_err(|e| model.diag(&span, e.to_string()))?;
        }
    }
    for el in defs.iter().filter(|el| matches!(el.kind.as_str(), "mtf" | "mgy")) {
        let f = Fields { model, el, params };
        let (ratio, of) = match (f.get("ratio"), f.get("of")) {
            (None, None) => continue,
            (Some(Value::Text(r)), Some(_)) => (r.clone(), f.definitions("of")?),
            (Some(Value::Text(r)), None) => (r.clone(), Vec::new()),
            (Some(_), _) => {
                return Err(model
                    .diag(&f.span("ratio"), format!("the ratio of '{}' is an expression of `of`'s names", el.name))
                    .help("ratio = \"l*cos(theta)\", of = { theta = \"body.theta\" }; a constant ratio is a `tf`"));
            }
            (None, Some(_)) => {
                return Err(model
                    .diag(&f.span("of"), format!("'{}' has `of` but no `ratio` expression", el.name))
                    .help("ratio = \"l*cos(theta)\" names what `of` reads"));
            }
        };
        let mut sources = Vec::with_capacity(of.len());
        for (name, text, span) in &of {
            sources.push((name.as_str(), measure(model, g, defs, text, text, span)?));
        }
        let Some(id) = g.id(&el.name) else { continue };
        let reader = Reader::new(Fields { model, el, params });
        phs_elements::configuration_ratio(g, id, &el.name, &ratio, &sources, params).map_err(|e| reader.place(e))?;
    }
    Ok(())
}
