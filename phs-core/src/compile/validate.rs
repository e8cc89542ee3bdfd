//! Checks on a flat model before causality: every power port bonded once, parameters physical,
//! resistive laws passive.

use crate::element::{Drive, Ratio};
use crate::error::{PhsError, Result};
use crate::graph::{FlatKind, FlatModel};
use crate::laws::ParameterViolation;

/// Connectivity and parameter checks.
pub(crate) fn validate(m: &FlatModel) -> Result<()> {
    for (n, node) in m.nodes.iter().enumerate() {
        connected(m, n)?;
        match &node.kind {
            FlatKind::Storage(_, s) => {
                // the start first: a law checked at a NaN start would take the blame for it
                // the parameter's full name is written only for the message (not once per storage)
                ParameterViolation::finite("initial", s.initial).map_err(|v| {
                    let v = ParameterViolation { parameter: format!("initial {}", s.state), ..v };
                    v.with_field("initial").into_error(&m.names[n])
                })?;
                s.law.validate().map_err(|v| v.into_error(&m.names[n]))?;
            }
            FlatKind::Resistor(r) => {
                r.law.validate().map_err(|v| v.into_error(&m.names[n]))?;
                check_passive(&m.names[n], r.law.as_ref())?;
            }
            FlatKind::Source(s) => {
                if let Drive::Time(f) = &s.drive {
                    f.validate().map_err(|v| v.into_error(&m.names[n]))?;
                }
            }
            FlatKind::Transformer(Ratio::Constant(r)) => {
                ParameterViolation::finite("ratio n", *r).map_err(|v| v.with_field("ratio").into_error(&m.names[n]))?;
            }
            FlatKind::Gyrator(Ratio::Constant(r)) => {
                ParameterViolation::finite("ratio r", *r).map_err(|v| v.with_field("ratio").into_error(&m.names[n]))?;
            }
            FlatKind::Block(b) => {
                b.validate().map_err(|v| v.into_error(&m.names[n]))?;
                if let crate::signal::BlockTiming::Sampled { rate } = b.timing() {
                    ParameterViolation::positive("rate [Hz]", rate)
                        .map_err(|v| v.with_field("rate").into_error(&m.names[n]))?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Every power port of node `n` is bonded (what causality assignment needs).
fn connected(m: &FlatModel, n: usize) -> Result<()> {
    let node = &m.nodes[n];
    let dangling = |port: String| PhsError::DanglingPort { element: m.names[n].to_string(), port };
    match &node.kind {
        FlatKind::Storage(..) | FlatKind::Resistor(_) | FlatKind::Source(_) | FlatKind::External(_) => {
            if m.bonds_of(n).is_empty() {
                return Err(dangling("0".into()));
            }
        }
        FlatKind::Transformer(_) | FlatKind::Gyrator(_) => {
            for p in 0..2 {
                if m.bond_at(n, p).is_none() {
                    return Err(dangling(p.to_string()));
                }
            }
        }
        FlatKind::Direct(d) => {
            for (p, port) in d.ports().iter().enumerate() {
                if m.bond_at(n, p).is_none() {
                    return Err(dangling(port.name.to_string()));
                }
            }
        }
        FlatKind::Junction(_) => {
            if let Some((inst, port)) = node.port_of.as_deref() {
                let inner_only = m.bonds_of(n).len() == 1 && m.bonds_of(n).iter().all(|i| i.port() == 0);
                if m.bonds_of(n).len() < 2 && !(node.free && inner_only) {
                    let outer = m.bonds_of(n).iter().any(|i| i.port() == 1);
                    return Err(if outer {
                        PhsError::DanglingPort { element: m.names[n].to_string(), port: "inside the subsystem".into() }
                    } else {
                        PhsError::DanglingPort { element: inst.clone(), port: port.clone() }
                    });
                }
                // power passes through a port: with both bonds pointing into it (or both out of
                // it) its junction would hand the part the outside's flow reversed, a sign flip
                // no one means
                if let (Some(inner), Some(outer)) = (m.bond_at(n, 0), m.bond_at(n, 1))
                    && m.sigma(inner, n) == m.sigma(outer, n)
                {
                    return Err(PhsError::PortReversed {
                        instance: inst.clone(),
                        port: port.clone(),
                        into: m.sigma(inner, n) > 0.0,
                    });
                }
            } else if m.bonds_of(n).is_empty() {
                return Err(PhsError::LonelyJunction { element: m.names[n].to_string() });
            }
        }
        FlatKind::Block(_) => {}
    }
    Ok(())
}

/// Every power port of every node is bonded: the part of [`validate`] that causality needs.
pub(crate) fn connections(m: &FlatModel) -> Result<()> {
    (0..m.nodes.len()).try_for_each(|n| connected(m, n))
}

/// Flows sampled per decade by [`check_passive`] (log-spaced, both signs).
pub(crate) const PASSIVITY_SAMPLES_PER_DECADE: i32 = 16;

/// Samples `φ(f)·f ≥ 0` at [`PASSIVITY_SAMPLES_PER_DECADE`] log-spaced flows per decade from
/// 1e-6 to 1e6, of both signs (417 flows each way; modulation inputs at 1). A law active only
/// between two samples passes this check; the audit of a run still finds it (a dissipator that
/// gave energy back).
fn check_passive(name: &str, law: &dyn crate::laws::ResistiveLaw) -> Result<()> {
    if let Some(r) = law.linear() {
        return ParameterViolation::non_negative("resistance", r).map_err(|v| v.into_error(name));
    }
    let m = vec![1.0; law.modulation_inputs()];
    let n = PASSIVITY_SAMPLES_PER_DECADE;
    for j in -6 * n..=6 * n {
        for s in [1.0, -1.0] {
            let f = s * 10f64.powf(f64::from(j) / f64::from(n));
            let (e, _) = law.effort(f, &m);
            if !e.is_finite() {
                return Err(PhsError::NonFinite {
                    element: name.to_owned(),
                    what: format!("resistive law at flow {f:e}"),
                });
            }
            if e * f < 0.0 {
                return Err(PhsError::NotPassive { element: name.to_owned(), flow: f, effort: e });
            }
        }
    }
    Ok(())
}
