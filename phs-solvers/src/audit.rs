//! Helpers for energy-audit tests.
//!
//! ```
//! use phs_core::compile;
//! use phs_solvers::{Method, SimulationOptions, assert_passive, assert_power_balance, simulate};
//! # let g = {
//! #     use phs_core::BondGraph; use phs_elements::*;
//! #     let mut g = BondGraph::new();
//! #     let v = g.add_one("v")?;
//! #     let m = g.add("mass", Mass::new(1.0).with_initial(1.0))?;
//! #     let k = g.add("spring", Spring::new(4.0))?;
//! #     let d = g.add("damper", Damper::new(0.3))?;
//! #     g.bond(v, m)?; g.bond(v, k)?; g.bond(v, d)?;
//! #     g
//! # };
//! let sys = compile(&g)?;
//! let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 5.0))
//!     .expect("runs");
//! assert_power_balance(&run, 1e-12); // |ΔH + D − S| ≤ 1e-12 × energy scale at every step
//! assert_passive(&run);              // no element or subsystem created energy
//! # Ok::<(), phs_core::PhsError>(())
//! ```

use crate::simulation::SimulationResult;

/// Panics unless every step's residual `|ΔH + D − S|` is at most `rel_tol` times the energy
/// scale of the run; the message names the worst step.
#[track_caller]
pub fn assert_power_balance(result: &SimulationResult, rel_tol: f64) {
    let audit = result.ledger.audit(rel_tol);
    if !audit.balanced {
        panic!("power balance violated ({}):\n{audit}", result.options.method);
    }
}

/// Panics if the system, any dissipator, modulated element or subsystem created energy beyond
/// round-off (relative tolerance 1e-9 of the energy scale); the message says which and when.
#[track_caller]
pub fn assert_passive(result: &SimulationResult) {
    let audit = result.ledger.audit(1e-9);
    if !audit.passive {
        panic!("passivity violated ({}):\n{audit}", result.options.method);
    }
}
