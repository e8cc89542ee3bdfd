//! Probes: measured efforts and flows recorded as trace columns of their own. They come from
//! `[simulation] probes = ["w.flow", …]` and from the `columns` a run selects (a file's
//! `columns`, or the command's `--columns`) that name one, so `--columns t,w.flow` works without
//! declaring anything. They are added to the graph that is compiled, not to the one that is
//! drawn: a probe is a recording, not a part of the model.

use std::collections::HashSet;

use phs_core::{BondGraph, ElementKind, Measure};

use crate::diag::{Diagnostic, nearest};
use crate::{Model, Span};

/// Where a candidate came from: `probes` (every name must be a probe) or `columns` (a name that
/// is not one is left to the column check of the run).
#[derive(Clone, Copy, PartialEq)]
enum Origin {
    Probes,
    Columns,
}

/// Adds the model's probes, and those of `extra_columns` (the command's `--columns`), to `g`.
pub(crate) fn add_probes(model: &Model, g: &mut BondGraph, extra_columns: &[String]) -> Result<(), Diagnostic> {
    let sim = model.simulation.as_ref();
    let span_of = |key: &str| sim.and_then(|s| s.spans.get(key)).cloned().unwrap_or(0..0);
    let (probe_span, column_span) = (span_of("probes"), span_of("columns"));
    let mut seen = HashSet::new();
    let file_columns = sim.and_then(|s| s.columns.as_deref()).unwrap_or_default();
    let candidates = sim
        .map_or(&[][..], |s| s.probes.as_slice())
        .iter()
        .map(|c| (c, Origin::Probes, &probe_span))
        .chain(file_columns.iter().map(|c| (c, Origin::Columns, &column_span)))
        .chain(extra_columns.iter().map(|c| (c, Origin::Columns, &column_span)));
    for (column, origin, span) in candidates {
        if seen.insert(column.as_str()) {
            add(model, g, column, origin, span)?;
        }
    }
    Ok(())
}

fn add(model: &Model, g: &mut BondGraph, column: &str, origin: Origin, span: &Span) -> Result<(), Diagnostic> {
    let refuse = |message: String| model.diag(span, format!("probe '{column}': {message}"));
    let mut parts = column.splitn(3, '.');
    let (element, quantity, port) = (parts.next().unwrap_or(""), parts.next(), parts.next());
    let effort = match quantity {
        Some("effort") => true,
        Some("flow") => false,
        _ if origin == Origin::Columns => return Ok(()),
        _ => {
            return Err(refuse("write ELEMENT.effort or ELEMENT.flow (ELEMENT.flow.K for port K)".into())
                .help("a 1-junction's `w.flow` is its common flow, a 0-junction's `n.effort` its common effort"));
        }
    };
    let Some(id) = g.id(element) else {
        if origin == Origin::Columns {
            return Ok(());
        }
        let names: Vec<String> = model.elements.iter().map(|e| e.name.to_string()).collect();
        let d = refuse(format!("no element '{element}' at the top level of the model"));
        return Err(match nearest(element, names.iter().map(String::as_str)) {
            Some(n) => d.help(format!("did you mean '{n}'?")),
            None => d.help("a probe names a top-level element, junction or part instance"),
        });
    };
    let Some(el) = g.element(id) else { return Ok(()) };
    let word = if effort { "effort" } else { "flow" };
    // a name that is a column already (a block's output, a part's signal, a direct PHS' state)
    let rest = port.map_or(word.to_owned(), |p| format!("{word}.{p}"));
    let is_column =
        el.signal_outputs().contains(&rest) || matches!(&el.kind, ElementKind::Direct(d) if d.states().contains(&rest));
    if is_column || matches!(el.kind, ElementKind::Block(_) | ElementKind::SignalPort(..)) {
        return match origin {
            Origin::Columns => Ok(()),
            Origin::Probes if is_column => Ok(()),
            Origin::Probes => Err(refuse(format!("'{element}' is a signal block: its outputs are columns already"))),
        };
    }
    let port = match port {
        None => None,
        Some(p) => match p.parse::<usize>() {
            Ok(k) => Some(k),
            Err(_) => match el.port_names().iter().position(|n| n == p) {
                Some(k) => Some(k),
                None => {
                    return Err(refuse(format!(
                        "'{element}' has no port '{p}' (its ports: {})",
                        el.port_names().join(", ")
                    )));
                }
            },
        },
    };
    let measure = match (effort, port) {
        (true, None) => Measure::effort(id),
        (true, Some(k)) => Measure::effort_at(id, k),
        (false, None) => Measure::flow(id),
        (false, Some(k)) => Measure::flow_at(id, k),
    };
    g.probe_as(measure, column).map_err(|e| refuse(e.to_string()))?;
    Ok(())
}

/// The span of the file's key that names `column` as a probe (`probes`, or `columns`), if any.
pub(crate) fn declared_at(model: &Model, column: &str) -> Option<Span> {
    let sim = model.simulation.as_ref()?;
    let in_columns = sim.columns.as_deref().unwrap_or_default().iter().any(|c| c == column);
    let key = if sim.probes.iter().any(|c| c == column) {
        "probes"
    } else if in_columns {
        "columns"
    } else {
        return None;
    };
    sim.spans.get(key).cloned()
}
