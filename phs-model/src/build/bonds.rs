//! The `[[bond]]`s of a model file: each end looked up by name (`elem` or `elem.PORT`), and a
//! refused bond placed at the end it concerns.
//!
//! A bond between two *groups of ports* is several bonds in one: `from = "arm.tip"`, where
//! `arm` has no port `tip` but ports `tip_x`, `tip_y`, `tip_z`, names the group `tip`, and the
//! other end must name a group with the same suffixes (`to = "wall.contact"` for ports
//! `contact_x`, `contact_y`, `contact_z`); each pair of ports with the same suffix is bonded,
//! in the order of the first end's ports. A Cartesian tip meets a 3-D controller or environment
//! in one bond. A suffix only one end has is allowed when that port is free (`free = true`, an
//! arm's tip): it stays unbonded, so a 3-D controller serves a planar arm.

use phs_core::{BondGraph, ElementId, PhsError, PortRef};

use super::Defs;
use crate::diag::{Diagnostic, nearest, short};
use crate::{ElementDef, Model};

/// Adds every bond of `model` to `g`, whose elements are `defs` in order.
pub(super) fn bond_all(model: &Model, g: &mut BondGraph, defs: &Defs<'_>) -> Result<(), Diagnostic> {
    for b in &model.bonds {
        let (from_group, to_group) = (group(g, defs, &b.from), group(g, defs, &b.to));
        let from_is_group = from_group.is_some();
        let pairs = match (from_group, to_group) {
            (None, None) => {
                vec![(port_ref(model, g, defs, &b.from, &b.from_span)?, port_ref(model, g, defs, &b.to, &b.to_span)?)]
            }
            (Some(a), Some(c)) => {
                // an axis only one side has must be a free port there (it stays unbonded: a
                // 3-D controller on a planar tip leaves its z port free)
                let strict = |x: &[(String, PortRef, bool)], y: &[(String, PortRef, bool)]| {
                    x.iter().any(|(s, _, free)| !free && !y.iter().any(|(t, _, _)| t == s))
                };
                if strict(&a, &c) || strict(&c, &a) {
                    let list = |x: &[(String, PortRef, bool)]| {
                        x.iter().map(|(s, _, _)| s.as_str()).collect::<Vec<_>>().join(", ")
                    };
                    return Err(model
                        .diag(
                            &b.to_span,
                            format!(
                                "the groups of ports '{}' ({}) and '{}' ({}) have different axes: a bond between groups pairs the ports by suffix",
                                b.from,
                                list(&a),
                                b.to,
                                list(&c)
                            ),
                        )
                        .help("an axis only one side has must be a free port of its part (`free = true`), which stays unbonded"));
                }
                a.iter()
                    .filter_map(|(suffix, p, _)| c.iter().find(|(t, _, _)| t == suffix).map(|(_, q, _)| (*p, *q)))
                    .collect()
            }
            (Some(a), None) | (None, Some(a)) => {
                let (grouped, single, span) =
                    if from_is_group { (&b.from, &b.to, &b.to_span) } else { (&b.to, &b.from, &b.from_span) };
                let suffixes: Vec<&str> = a.iter().map(|(s, _, _)| s.as_str()).collect();
                return Err(model
                    .diag(
                        span,
                        format!(
                            "'{grouped}' is a group of ports ({}): the other end, '{single}', must be a group with the same axes",
                            suffixes.iter().map(|s| format!("{grouped}_{s}")).collect::<Vec<_>>().join(", ")
                        ),
                    )
                    .help(format!(
                        "bond each port on its own (from = \"{grouped}_{}\"), or name a group of the other element",
                        suffixes.first().copied().unwrap_or_default()
                    )));
            }
        };
        for (from, to) in pairs {
            bond_one(model, g, b, from, to)?;
        }
    }
    Ok(())
}

/// The ports of the group `text` names (`elem.G`: `elem` has no port `G` but ports `G_s`),
/// each with its suffix `s` and whether it is free (may stay unbonded); `None` when `text` is
/// not a group.
fn group(g: &BondGraph, defs: &Defs<'_>, text: &str) -> Option<Vec<(String, PortRef, bool)>> {
    let (name, port) = text.split_once('.')?;
    let id = g.id(name)?;
    defs.get(id.index())?;
    let element = g.element(id)?;
    let names = element.port_names();
    if names.iter().any(|n| n == port) || port.parse::<usize>().is_ok() {
        return None;
    }
    let prefix = format!("{port}_");
    let members: Vec<(String, PortRef, bool)> = names
        .iter()
        .filter_map(|n| {
            let suffix = n.strip_prefix(&prefix)?;
            Some((suffix.to_owned(), g.port_named(id, n).ok()?, element.is_free_port(n)))
        })
        .collect();
    (members.len() > 1).then_some(members)
}

/// One bond of `b` (of its pairs, for groups), a refusal placed at the end it concerns.
fn bond_one(
    model: &Model,
    g: &mut BondGraph,
    b: &crate::Connection,
    from: PortRef,
    to: PortRef,
) -> Result<(), Diagnostic> {
    g.bond(from, to).map_err(|e| {
        let culprit = match &e {
            PhsError::NoSuchPort { element, .. }
            | PhsError::PortConnectedTwice { element, .. }
            | PhsError::WrongPortKind { element, .. }
            | PhsError::SelfBond { element } => Some(element.as_str()),
            _ => None,
        };
        let from_name = b.from.split('.').next().unwrap_or(&b.from);
        let span = if culprit == Some(from_name) && b.from != b.to { &b.from_span } else { &b.to_span };
        model.diag(span, e.to_string())
    })?;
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
