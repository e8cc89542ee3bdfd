//! The `[[link]]`s of a model file: a measured quantity (`elem.state`, `elem.effort.k`,
//! `block.output`, a part's signal port by its name alone) into a signal input.

use phs_core::{BondGraph, Measure, PhsError};

use super::Defs;
use super::bonds::lookup;
use crate::Model;
use crate::diag::{Diagnostic, nearest};

/// Adds every link of `model` to `g`, whose elements are `defs` in order.
pub(super) fn link_all(model: &Model, g: &mut BondGraph, defs: &Defs<'_>) -> Result<(), Diagnostic> {
    // a part's signal port is named alone in links: `from = "x_d"`, `to = "E_tot"`
    let is_signal_port = |g: &BondGraph, name: &str| {
        g.id(name)
            .and_then(|id| defs.get(id.index()))
            .is_some_and(|d| matches!(d.kind.as_str(), "signal_input" | "signal_output"))
    };
    for l in &model.links {
        let from_text = if is_signal_port(g, &l.from) { format!("{}.value", l.from) } else { l.from.to_string() };
        let to_text = if is_signal_port(g, &l.to) { format!("{}.value", l.to) } else { l.to.to_string() };
        let (src, q) = from_text.split_once('.').ok_or_else(|| {
            model.diag(&l.from_span, format!("link source '{}' needs a quantity", l.from)).help(
                "write \"element.state\", \"element.effort\", \"element.flow\" (\".k\" for port k) or \"block.output\"",
            )
        })?;
        let (sid, sdef) = lookup(model, g, defs, src, &l.from_span)?;
        let (quantity, port) = match q.split_once('.') {
            Some((a, p)) => (a, Some(p)),
            None => (q, None),
        };
        let port_idx = match port {
            None => None,
            Some(p) => {
                Some(p.parse::<usize>().map_err(|_| model.diag(&l.from_span, format!("'{p}' is not a port number")))?)
            }
        };
        let m = if g.element(sid).map(|e| !e.signal_outputs().is_empty()).unwrap_or(false) {
            Measure::output(sid, q)
        } else {
            match (quantity, port_idx) {
                ("state", None) => Measure::state(sid),
                ("state", Some(k)) => Measure::state_k(sid, k),
                ("effort", None) => Measure::effort(sid),
                ("effort", Some(k)) => Measure::effort_at(sid, k),
                ("flow", None) => Measure::flow(sid),
                ("flow", Some(k)) => Measure::flow_at(sid, k),
                (other, _) => {
                    let d =
                        model.diag(&l.from_span, format!("'{other}' is not a quantity of '{}' ({})", src, sdef.kind));
                    return Err(match nearest(other, ["state", "effort", "flow"]) {
                        Some(n) => d.help(format!("did you mean '{n}'? (state, effort, flow)")),
                        None => d.help("quantities: state, effort, flow; blocks: their outputs"),
                    });
                }
            }
        };
        let (dst, input) = to_text.split_once('.').ok_or_else(|| {
            model
                .diag(&l.to_span, format!("link target '{}' needs an input", l.to))
                .help("write \"element.input\" (e.g. \"mtf.ratio\")")
        })?;
        let (did, _) = lookup(model, g, defs, dst, &l.to_span)?;
        g.link(m, did, input).map_err(|e| {
            let span = match e {
                PhsError::NoSuchPort { .. } => &l.from_span,
                _ => &l.to_span,
            };
            model.diag(span, e.to_string())
        })?;
    }
    Ok(())
}
