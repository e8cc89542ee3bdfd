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
    let solves = matches!(method, Method::DiscreteGradient | Method::Midpoint);
    check_start_of(sys, method.name(), solves, t0, x0)
}

/// [`check_start`] for a method called `method` that solves constraints (`solves`) or not.
pub(crate) fn check_start_of(sys: &Phs, method: &str, solves: bool, t0: f64, x0: &[f64]) -> Result<(), SolverError> {
    let cons = sys.constraints();
    if cons.is_empty() {
        return Ok(());
    }
    let bs = sys.initial_block_state();
    let status =
        sys.constraint_status(t0, x0, &bs).map_err(|source| SolverError::Model { time: t0, step: 0, source })?;
    let solved: Vec<usize> = (0..cons.len()).filter(|&c| cons[c].is_solved_by_step()).collect();
    if !solved.is_empty() && !solves {
        let names: Vec<String> = solved.iter().map(|&c| format!("'{}'", cons[c].name)).collect();
        let index = solved.iter().map(|&c| status[c].index).max().unwrap_or(1);
        // constraints between storages may be solved out; an adaptive BDF would need index 1
        let between_storages = solved.iter().all(|&c| matches!(cons[c].kind, ConstraintKind::Multiplier { .. }));
        let mut hint = String::new();
        if between_storages {
            hint.push_str(
                "; or let the compiler solve them out where they are between linear storages ([simulation] \
                 constraints = \"eliminate\"), an ODE every method runs",
            );
        }
        if method.contains("adaptive") && index > 1 {
            hint.push_str("; an adaptive BDF takes index-1 problems only");
        }
        return Err(SolverError::ConstraintsNeedMethod {
            method: method.to_owned(),
            constraints: names.join(", "),
            index,
            hint,
        });
    }
    for (c, s) in cons.iter().zip(&status) {
        let values = || {
            sys.states()
                .iter()
                .zip(x0)
                .filter(|(info, _)| match &c.kind {
                    ConstraintKind::Multiplier { storage, forced_by, .. } => {
                        &info.element == storage || &info.element == forced_by
                    }
                    ConstraintKind::Holonomic { .. } => info.element == c.element,
                })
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
                ConstraintKind::Holonomic { .. } => {
                    " (start = \"project\" moves only constraints between storages: where a constrained state starts is the model's to say)"
                }
            };
            return Err(inconsistent(format!("its residual is {:.3e} at {}", s.value, values()), hint));
        }
        if s.drift > TOLERANCE {
            return Err(inconsistent(
                format!(
                    "the state moves off it: its rate ∇g·ẋ = {:.3e} at {} (the state moves along the constraint's gradient)",
                    s.drift_value,
                    values()
                ),
                "",
            ));
        }
    }
    Ok(())
}

/// An initial state moved onto the constraints between storages ([`project_start`]).
#[derive(Debug, Clone)]
pub(crate) struct Projection {
    /// The projected state.
    pub state: Vec<f64>,
    /// `H(x0) − H(projected)`: the energy the impulse took (J).
    pub loss: f64,
    /// The constraints it restored.
    pub names: Vec<String>,
}

/// Moves `x0` onto the violated constraints of the multipliers of storages in derivative
/// causality (index 2: their output `y = bᵀ∇H` does not see the multiplier) by an impulse
/// through each, `x = x0 + Σ b_c μ_c` (`b_c` the multiplier's column, read off its output row),
/// with `μ` from Newton on `y(∇H(x)) = 0`. The column is where the junction structure lets
/// the multiplier move charge or momentum, so what it conserves is conserved. `None` when no
/// such constraint is violated.
pub(crate) fn project_start(sys: &Phs, t0: f64, x0: &[f64]) -> Result<Option<Projection>, SolverError> {
    let model = |source| SolverError::Model { time: t0, step: 0, source };
    let bs = sys.initial_block_state();
    let status = sys.constraint_status(t0, x0, &bs).map_err(model)?;
    let targets: Vec<usize> = sys
        .constraints()
        .iter()
        .zip(&status)
        .filter(|(_, s)| s.index == 2 && s.residual > TOLERANCE)
        .filter_map(|(c, _)| match c.kind {
            ConstraintKind::Multiplier { input, .. } => Some(input),
            ConstraintKind::Holonomic { .. } => None,
        })
        .collect();
    if targets.is_empty() {
        return Ok(None);
    }
    let n = sys.n_states();
    let mut ws = sys.workspace();
    let mut f = vec![0.0; n];
    // y of each target at x, with every multiplier at 0 (at the co-energy z, or ∇H(x)); returns
    // the largest |∇H(x)|, the outputs' scale
    let mut outputs = |x: &[f64], z: Option<&[f64]>, out: &mut Vec<f64>| -> Result<f64, SolverError> {
        sys.update(t0, x, &bs, &mut ws).map_err(model)?;
        let z0 = ws.co_energy().to_vec();
        sys.flow_inplace(Some(z.unwrap_or(&z0)), &mut ws, &mut f).map_err(model)?;
        sys.outputs_inplace(&mut ws);
        out.clear();
        out.extend(targets.iter().map(|&j| ws.outputs()[j]));
        Ok(z0.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(f64::MIN_POSITIVE))
    };
    // each target's column b: the coefficients of its output in the co-energy
    let mut base = Vec::new();
    let zero = vec![0.0; n];
    outputs(x0, Some(&zero), &mut base)?;
    let mut columns = vec![vec![0.0; n]; targets.len()];
    let mut unit = vec![0.0; n];
    let mut y = Vec::new();
    for i in 0..n {
        unit[i] = 1.0;
        outputs(x0, Some(&unit), &mut y)?;
        unit[i] = 0.0;
        for (c, col) in columns.iter_mut().enumerate() {
            col[i] = y[c] - base[c];
        }
    }
    // Newton on μ (differences for the Jacobian; one iteration for linear storages)
    let m = targets.len();
    let mut mu = vec![0.0; m];
    let mut x = x0.to_vec();
    let mut lu = phs_core::DenseLu::new(m);
    let place = |mu: &[f64], x: &mut [f64]| {
        for i in 0..n {
            x[i] = x0[i] + (0..m).map(|c| columns[c][i] * mu[c]).sum::<f64>();
        }
    };
    let scale = |x: &[f64]| x.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1.0);
    for _ in 0..50 {
        place(&mu, &mut x);
        let z_scale = outputs(&x, None, &mut y)?;
        if y.iter().all(|v| v.abs() <= 1e-14 * z_scale) {
            break;
        }
        let r = y.clone();
        for c in 0..m {
            let keep = mu[c];
            let delta = f64::EPSILON.sqrt() * keep.abs().max(scale(&x));
            mu[c] = keep + delta;
            place(&mu, &mut x);
            outputs(&x, None, &mut y)?;
            mu[c] = keep;
            for k in 0..m {
                lu.matrix_mut()[k + c * m] = (y[k] - r[k]) / delta;
            }
        }
        if !lu.factor() {
            break;
        }
        let mut d = r;
        lu.solve(&mut d);
        for c in 0..m {
            mu[c] -= d[c];
        }
    }
    place(&mu, &mut x);
    let loss = sys.hamiltonian(x0) - sys.hamiltonian(&x);
    let names = sys
        .constraints()
        .iter()
        .filter(|c| matches!(c.kind, ConstraintKind::Multiplier { input, .. } if targets.contains(&input)))
        .map(|c| c.name.to_string())
        .collect();
    Ok(Some(Projection { state: x, loss, names }))
}

/// The state a run of `sys` from `x0` starts from: `x0` projected onto the constraints between
/// storages if `opts.start` asks for it, then checked against every constraint and against the
/// method (what [`Simulation`](crate::Simulation) does before its first step, and `phs check`
/// before it says ok). The projection, if one was made, comes with it.
pub fn start_state(sys: &Phs, x0: &[f64], opts: &crate::SimulationOptions) -> Result<Vec<f64>, SolverError> {
    Ok(start_of(sys, x0, opts)?.0)
}

pub(crate) fn start_of(
    sys: &Phs,
    x0: &[f64],
    opts: &crate::SimulationOptions,
) -> Result<(Vec<f64>, Option<Projection>), SolverError> {
    let projection = match opts.start {
        crate::StartMode::Project => project_start(sys, opts.t_start, x0)?,
        crate::StartMode::Refuse => None,
    };
    let start = projection.as_ref().map_or_else(|| x0.to_vec(), |p| p.state.clone());
    check_start(sys, opts.method, opts.t_start, &start)?;
    Ok((start, projection))
}
