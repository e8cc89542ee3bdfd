//! The checks a run of a port-Hamiltonian DAE makes before its first step: a method that
//! solves constraints, and an initial state that satisfies them (the constraint itself, and for
//! a position constraint of a mechanism its derivative along the motion: the velocity must not
//! leave it).

use phs_core::{ConstraintKind, Phs, PhsError};

use crate::error::SolverError;
use crate::method::Method;

/// The relative violation up to which a start is consistent (as at build time).
const TOLERANCE: f64 = phs_core::constraint::CONSISTENCY_TOLERANCE;

/// Checks that `method` solves `sys`'s constraints and that `(t0, x0)` satisfies them.
pub(crate) fn check_start(sys: &Phs, method: Method, t0: f64, x0: &[f64]) -> Result<(), SolverError> {
    let cons = sys.constraints();
    if cons.is_empty() {
        return Ok(());
    }
    let bs = sys.initial_block_state();
    let status =
        sys.constraint_status(t0, x0, &bs).map_err(|source| SolverError::Model { time: t0, step: 0, source })?;
    if !matches!(method, Method::DiscreteGradient | Method::Midpoint) {
        let names: Vec<String> = cons.iter().map(|c| format!("'{}'", c.name)).collect();
        return Err(SolverError::ConstraintsNeedMethod {
            method: method.name().to_owned(),
            constraints: names.join(", "),
            index: status.iter().map(|s| s.index).max().unwrap_or(1),
        });
    }
    for (c, s) in cons.iter().zip(&status) {
        let values = || {
            sys.states()
                .iter()
                .zip(x0)
                .filter(|(info, _)| info.element == c.element || matches!(c.kind, ConstraintKind::Multiplier { .. }))
                .map(|(info, v)| format!("{} = {v}", info.name))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let inconsistent = |detail: String, hint: &str| SolverError::InconsistentStart {
            source: PhsError::InconsistentStart {
                element: c.element.to_string(),
                constraint: c.name.to_string(),
                equation: c.equation.clone(),
                detail: format!("{detail}; start from a state that satisfies it{hint}"),
            },
        };
        if s.residual > TOLERANCE || !s.value.is_finite() {
            let hint = match c.kind {
                ConstraintKind::Multiplier { .. } => " (or set [simulation] start = \"project\")",
                ConstraintKind::Holonomic { .. } => "",
            };
            return Err(inconsistent(format!("its residual is {:.3e} at {}", s.value, values()), hint));
        }
        if s.drift > TOLERANCE {
            return Err(inconsistent(
                format!(
                    "the state moves off it: its rate ∇g·ẋ = {:.3e} at {} (a velocity along the constraint's gradient)",
                    s.drift_value,
                    values()
                ),
                "",
            ));
        }
    }
    Ok(())
}
