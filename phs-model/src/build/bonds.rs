//! The `[[bond]]`s of a model file: each end looked up by name (`elem` or `elem.PORT`), and a
//! refused bond placed at the end it concerns.

use phs_core::{BondGraph, ElementId, PhsError, PortRef};

use super::Defs;
use crate::diag::{Diagnostic, nearest, short};
use crate::{ElementDef, Model};

/// Adds every bond of `model` to `g`, whose elements are `defs` in order.
pub(super) fn bond_all(model: &Model, g: &mut BondGraph, defs: &Defs<'_>) -> Result<(), Diagnostic> {
    for b in &model.bonds {
        let from = port_ref(model, g, defs, &b.from, &b.from_span)?;
        let to = port_ref(model, g, defs, &b.to, &b.to_span)?;
        g.bond(from, to).map_err(|e| {
            let culprit = match &e {
                PhsError::NoSuchPort { element, .. }
                | PhsError::PortConnectedTwice { element, .. }
                | PhsError::WrongPortKind { element, .. } => Some(element.as_str()),
                _ => None,
            };
            let from_name = b.from.split('.').next().unwrap_or(&b.from);
            let span = if culprit == Some(from_name) && b.from != b.to { &b.from_span } else { &b.to_span };
            model.diag(span, e.to_string())
        })?;
    }
    Ok(())
}

pub(super) fn lookup<'a>(
    model: &Model,
    g: &BondGraph,
    defs: &Defs<'a>,
    name: &str,
    span: &std::ops::Range<usize>,
) -> Result<(ElementId, &'a ElementDef), Diagnostic> {
    g.id(name).and_then(|id| Some((id, *defs.get(id.index())?))).ok_or_else(|| {
        let d = model.diag(span, format!("no element called '{}'", short(name)));
        // in name order, as a suggestion must not depend on the file's order
        let mut names: Vec<&str> = defs.iter().map(|d| d.name.as_str()).collect();
        names.sort_unstable();
        match nearest(name, names) {
            Some(n) => d.help(format!("did you mean '{n}'?")),
            None => d.help("declare it with [[element]] name = \"…\""),
        }
    })
}

fn port_ref(
    model: &Model,
    g: &BondGraph,
    defs: &Defs<'_>,
    text: &str,
    span: &std::ops::Range<usize>,
) -> Result<PortRef, Diagnostic> {
    let (name, port) = match text.split_once('.') {
        Some((n, p)) => (n, Some(p)),
        None => (text, None),
    };
    let (id, _) = lookup(model, g, defs, name, span)?;
    match port {
        None => Ok(id.into()),
        Some(p) => match p.parse::<usize>() {
            Ok(k) => Ok(id.port(k)),
            Err(_) => g.port_named(id, p).map_err(|e| {
                let d = model.diag(span, e.to_string());
                let ports = g.element(id).map(|el| el.port_names()).unwrap_or_default();
                match nearest(p, ports.iter().map(String::as_str)) {
                    Some(n) => d.help(format!("did you mean '{name}.{n}'?")),
                    None => d,
                }
            }),
        },
    }
}
