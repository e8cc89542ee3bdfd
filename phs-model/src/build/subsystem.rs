//! An instance of a part the model file defines (`type = "subsystem"`, `of = "…"`): its
//! parameter scope (the enclosing parameters, the part's own defaults, the instance's
//! `params`, values set from outside), then its graph, built like any model's.

use std::collections::{BTreeMap, HashMap};

use phs_core::{BondGraph, ElementId, PhsError};

use super::reader::Fields;
use super::{graph_in, located};
use crate::diag::{Diagnostic, nearest, short, short_list};
use crate::requirements::Unmet;
use crate::{Model, Value};

/// Adds the instance `f` describes to `g`; `definitions` are the parts in scope by name, `path`
/// the enclosing instance path, `overrides` the values set from outside.
pub(super) fn instance(
    f: &Fields<'_>,
    definitions: &HashMap<&str, &Model>,
    path: &str,
    overrides: &BTreeMap<String, BTreeMap<String, f64>>,
    g: &mut BondGraph,
) -> Result<ElementId, Diagnostic> {
    let (model, name) = (f.model, f.el.name.as_str());
    let of = f.text("of")?.ok_or_else(|| f.missing("of"))?;
    let Some(def) = definitions.get(of.as_str()) else {
        let d = model.diag(&f.span("of"), format!("no subsystem definition called '{}'", short(&of)));
        return Err(match nearest(&of, model.subsystems.iter().map(|(n, _)| n.as_str())) {
            Some(n) => d.help(format!("did you mean '{n}'?")),
            None => d.help("define it with [[subsystem]] name = \"…\" (inline or file = \"…\")"),
        });
    };
    if def.elements.is_empty() {
        return Err(model
            .diag(&f.span("of"), format!("subsystem '{of}' has no elements"))
            .help("give the definition [[subsystem.element]] tables, or remove the instance"));
    }
    // the part's scope: its own parameters (declared with their defaults), then the
    // instance's `params`, then values set from outside. Not the enclosing model's: a part
    // that used one it does not declare would work here and fail when run alone, so the name
    // is reported as unknown in the part (declare it, and pass it with `params`)
    let mut scope: BTreeMap<String, f64> = BTreeMap::new();
    scope.extend(def.parameters.iter().map(|(k, v)| (k.clone(), *v)));
    match f.get("params") {
        None => {}
        Some(Value::Table(t)) => {
            for (k, v) in t {
                if !def.parameters.contains_key(k) {
                    let known: Vec<&str> = def.parameters.keys().map(String::as_str).collect();
                    let d = model.diag(
                        &f.span("params"),
                        format!("part '{of}' has no parameter '{}' (set by instance '{name}')", short(k)),
                    );
                    return Err(match nearest(k, known.iter().copied()) {
                        Some(n) => d.help(format!("did you mean '{n}'? (its parameters: {})", known.join(", "))),
                        None if known.is_empty() => {
                            d.help(format!("'{of}' declares no parameters: add them under its [parameters]"))
                        }
                        None => d.help(format!("its parameters: {}", short_list(known.iter().copied(), 20))),
                    });
                }
                // a number, or a parameter of the enclosing scope by name
                scope.insert(k.clone(), f.number_of("params", v)?);
            }
        }
        Some(_) => {
            return Err(model
                .diag(&f.span("params"), format!("`params` of '{name}' must be a table"))
                .help("write params = { k = 3.5, E_max = \"E_lim\" } (numbers or parameter names)"));
        }
    }
    let inner = format!("{path}{name}");
    if let Some(set) = overrides.get(&inner) {
        scope.extend(set.iter().map(|(k, v)| (k.clone(), *v)));
    }
    // the part's declared bounds (`min`, `max`), placed where the value came from
    for (k, info) in &def.parameter_info {
        let Some(why) = scope.get(k).and_then(|v| info.violation(*v)) else { continue };
        let value = scope.get(k).copied().unwrap_or(f64::NAN);
        let from_set = overrides.get(&inner).is_some_and(|o| o.contains_key(k));
        let message = format!("parameter '{k}' of part '{of}' is {value} in instance '{name}': {why}");
        return Err(if from_set {
            model.diag(&f.el.spans.name, format!("{message} (set with --set {inner}.{k})"))
        } else {
            model.diag(&f.span("params"), message).help(format!("'{of}' declares its bounds under [parameters]"))
        });
    }
    let scope = super::derived_scope(def, scope)?;
    // the part's requirements, placed at the instance that gave the values, named by its path
    // (a part's instances of another part share their lines)
    for r in &def.requirements {
        match r.unmet(&scope) {
            None => {}
            Some(Unmet::Values(values, nan)) => {
                // set from outside: a parameter the condition names (the instance's `params`
                // gave the rest)
                let set = overrides.get(&inner).is_some_and(|o| r.names(&scope).iter().any(|n| o.contains_key(*n)));
                let message = format!("instance '{inner}' of part '{of}': {}", r.describe("", &values, nan));
                let span = if set || f.get("params").is_none() { f.el.spans.name.clone() } else { f.span("params") };
                let fix = if set { "set values that meet it" } else { "give the instance params that meet it" };
                let at = r.written_at(&def.file, &def.src);
                return Err(model.diag(&span, message).help(format!("'{of}' requires it (at {at}): {fix}")));
            }
            Some(unmet) => return Err(r.diagnostic(&def.file, &def.src, unmet, "", "")),
        }
    }
    let part = graph_in(def, &scope, &format!("{inner}."), overrides)?;
    let at = |e: PhsError| located(model, &f.el.spans.name, e);
    g.add_subsystem(name, part).map_err(at)
}
