//! The `[[link]]`s of a model file: a measured quantity (`elem.state`, `elem.effort.k`,
//! `block.output`, a part's signal port by its name alone) into a signal input.

use phs_core::{BondGraph, Measure, PhsError};

use super::Defs;
use super::bonds::lookup;
use crate::Model;
use crate::diag::{Diagnostic, nearest};

/// How to read an arm's joints, for a link that tried (`arm.q1`, `arm.body.q1`).
const ARM_JOINTS: &str = "an arm's joint positions and velocities are signals with `joint_signals = true` on the \
                          arm: `arm.joints.q1`, `arm.joints.q1_velocity` (named after its joints)";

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
        let m = measure(model, g, defs, &from_text, &l.from, &l.from_span)?;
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

/// The measured quantity `text` names (`elem.state`, `elem.effort.k`, `block.output`, a direct
/// PHS's or a field's state by its name, `body.theta`), for a link or a configuration ratio;
/// `shown` is what the user wrote (a part's signal port alone), `span` where.
pub(super) fn measure(
    model: &Model,
    g: &BondGraph,
    defs: &Defs<'_>,
    text: &str,
    shown: &str,
    span: &crate::Span,
) -> Result<Measure, Diagnostic> {
    let (src, q) = text.split_once('.').ok_or_else(|| {
        model.diag(span, format!("link source '{shown}' needs a quantity")).help(
            "write \"element.state\", \"element.effort\", \"element.flow\" (\".k\" for port k) or \"block.output\"",
        )
    })?;
    let (sid, sdef) = lookup(model, g, defs, src, span)?;
    let (quantity, port) = match q.split_once('.') {
        Some((a, p)) => (a, Some(p)),
        None => (q, None),
    };
    // a block's output, a part's signal output, or an output of a block inside a part
    if g.element(sid).is_some_and(|e| !e.signal_outputs().is_empty() || e.readable_outputs().iter().any(|o| o == q)) {
        return Ok(Measure::output(sid, q));
    }
    // a state of a direct PHS or a field by its name; `state` alone only when it has one
    if let Some(phs_core::ElementKind::Direct(d)) = g.element(sid).map(|e| &e.kind) {
        if let Some(k) = d.states().iter().position(|s| s == q) {
            return Ok(Measure::state_k(sid, k));
        }
        let names = d.states().join(", ");
        let several = d.states().len() > 1;
        match (quantity, port) {
            ("state", None) if several => {
                return Err(model.diag(span, format!("'{src}' has several states ({names}): name one")).help(format!(
                    "write \"{src}.{}\" (or \"{src}.state.k\", k from 0)",
                    d.states().first().map_or("", String::as_str)
                )));
            }
            ("state", Some(p)) if p.parse::<usize>().is_ok_and(|k| k >= d.states().len()) => {
                return Err(model
                    .diag(span, format!("'{src}' has no state {p}: its states are {names} (k from 0)"))
                    .help(format!("write \"{src}.NAME\" with NAME one of {names}")));
            }
            ("state" | "effort" | "flow", _) => {}
            (other, _) => {
                let d2 = model.diag(span, format!("'{other}' is not a state or quantity of '{src}' ({})", sdef.kind));
                let all: Vec<&str> = d.states().iter().map(String::as_str).chain(["state", "effort", "flow"]).collect();
                return Err(match nearest(other, all.iter().copied()) {
                    Some(n) => d2.help(format!("did you mean '{n}'? (its states: {names}; or effort, flow)")),
                    None => d2.help(format!("its states: {names}; its power variables: effort, flow (.k for port k)")),
                });
            }
        }
    }
    // a part's inner signal (`arm.tip.x`) that is not there: name what is
    if let (Some(el @ phs_core::Element { kind: phs_core::ElementKind::Subsystem(_), .. }), Some(_)) =
        (g.element(sid), port)
        && !matches!(quantity, "state" | "effort" | "flow")
    {
        let outputs = el.readable_outputs();
        let d = model.diag(span, format!("'{src}' has no signal '{q}'"));
        // the body's states, or the joints' signals of an arm that has none
        if sdef.kind == "arm"
            && (q.starts_with("body.") || q.starts_with("joints."))
            && !outputs.iter().any(|o| o.starts_with("joints."))
        {
            return Err(d.help(ARM_JOINTS));
        }
        return Err(match nearest(q, outputs.iter().map(String::as_str)) {
            Some(n) => d.help(format!("did you mean '{src}.{n}'? (its signals: {})", outputs.join(", "))),
            None if outputs.is_empty() => d.help(format!(
                "'{src}' ({}) has no signals to read: a part's states are trace columns, not signals; to \
                 read one from outside, give the part a `signal_output` fed by a link from the state inside it",
                sdef.kind
            )),
            None => d.help(format!("its signals: {}", outputs.join(", "))),
        });
    }
    let port_idx = match port {
        None => None,
        Some(p) => Some(p.parse::<usize>().map_err(|_| model.diag(span, format!("'{p}' is not a port number")))?),
    };
    Ok(match (quantity, port_idx) {
        ("state", None) => Measure::state(sid),
        ("state", Some(k)) => Measure::state_k(sid, k),
        ("effort", None) => Measure::effort(sid),
        ("effort", Some(k)) => Measure::effort_at(sid, k),
        ("flow", None) => Measure::flow(sid),
        ("flow", Some(k)) => Measure::flow_at(sid, k),
        (other, _) => {
            let d = model.diag(span, format!("'{other}' is not a quantity of '{}' ({})", src, sdef.kind));
            if sdef.kind == "arm" {
                return Err(d.help(ARM_JOINTS));
            }
            return Err(match nearest(other, ["state", "effort", "flow"]) {
                Some(n) => d.help(format!("did you mean '{n}'? (state, effort, flow)")),
                None => d.help("quantities: state, effort, flow; blocks: their outputs"),
            });
        }
    })
}
