//! The audit as test assertions: each panics with the audit's findings and the ledger's table
//! when the run breaks the balance or passivity.

use super::AUDIT_TOLERANCE;
use crate::output::Sink;
use crate::result::SimulationResult;

/// Panics unless every step's residual `|ΔH + D − S|` is at most `rel_tol` times the energy
/// scale of the run; the message names the worst step.
#[track_caller]
pub fn assert_power_balance<S: Sink>(result: &SimulationResult<S>, rel_tol: f64) {
    let audit = result.ledger.audit(rel_tol);
    if !audit.balanced {
        panic!("power balance violated ({}):\n{audit}", result.options.method);
    }
}

/// Panics if the system, any dissipator, modulated element or subsystem created energy beyond
/// [`AUDIT_TOLERANCE`] of the energy scale, or a storage is not bounded below; the message says
/// which and when. Energy supplied through any input counts as supplied from outside.
#[track_caller]
pub fn assert_passive<S: Sink>(result: &SimulationResult<S>) {
    let audit = result.ledger.audit(AUDIT_TOLERANCE);
    if !audit.passive {
        panic!("passivity violated ({}):\n{audit}", result.options.method);
    }
}

/// Panics unless the run is passive with respect to `ports` alone: the stored energy never
/// exceeds its start plus what these inputs supplied, so energy injected by any other input
/// (an active source inside the loop) is a violation. `ports` must be empty (a closed
/// system), all inputs, or a set watched with
/// [`Simulation::watch_ports`](crate::Simulation::watch_ports) before the run.
#[track_caller]
pub fn assert_passive_wrt<S: Sink>(result: &SimulationResult<S>, ports: &[&str]) {
    let Some(audit) = result.ledger.audit_wrt(AUDIT_TOLERANCE, ports) else {
        panic!(
            "passivity w.r.t. {ports:?} was not tracked: call Simulation::watch_ports(&{ports:?}) before the run \
             (the empty set and the set of all inputs are always tracked)"
        );
    };
    if !audit.passive {
        panic!("passivity w.r.t. {ports:?} violated ({}):\n{audit}", result.options.method);
    }
}

/// Panics if anything was supplied from outside: the closed-loop check, passivity with respect
/// to no port at all. The stored energy may never rise above its start (beyond
/// [`AUDIT_TOLERANCE`]) and no input may have supplied net energy at any instant.
#[track_caller]
pub fn assert_no_external_supply<S: Sink>(result: &SimulationResult<S>) {
    assert_passive_wrt(result, &[]);
}
