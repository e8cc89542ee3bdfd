//! `phs check`: the compiled system, its matrices at x0, the planned steps and the trace columns.

use std::io::Write;
use std::path::Path;

use crate::args::SimArgs;
use crate::error::{CliError, io};
use crate::run::{load, options, short_step_note};

pub(crate) fn check(path: &Path, a: &SimArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (model, sys) = load(path, a)?;
    let opts = options(&model, a)?;
    let plan = opts.schedule().map_err(|e| CliError::Usage(e.to_string()))?;
    model.block_clock(&sys, &opts)?;
    let name = model.name.clone().unwrap_or_else(|| path.display().to_string());
    writeln!(out, "model '{name}': {} states, {} inputs, {} signals", sys.n_states(), sys.n_inputs(), sys.n_signals())
        .map_err(io)?;
    write!(out, "{}", sys.describe()).map_err(io)?;
    // the start a run would take, refused here as a run would refuse it (an inconsistent start,
    // a method that solves no constraints)
    let x0 = phs_solvers::start_state(&sys, &sys.initial_state(), &opts)
        .map_err(|e| crate::run::setup_error(&model, true, opts.dt, e))?;
    let h0 = sys.hamiltonian(&x0);
    writeln!(out, "H(x0) = {} J", short(h0)).map_err(io)?;
    let required = model.requirement_values();
    if !required.is_empty() {
        writeln!(out, "requirements ({}), each met:", required.len()).map_err(io)?;
        for (condition, values) in &required {
            writeln!(out, "  {condition}  ({values})").map_err(io)?;
        }
    }
    constraints(&sys, &x0, out)?;
    let mats = sys.matrices_at_initial().map_err(|e| CliError::Failed(e.to_string()))?;
    if sys.n_states() <= 12 {
        let names = sys.state_names();
        for (label, m) in [("J", &mats.interconnection), ("R", &mats.dissipation), ("G", &mats.input)] {
            // rows without columns: only G, of a model with states and no inputs
            if m.nrows() > 0 && m.ncols() == 0 {
                writeln!(out, "{label} at x0: none (the model has no inputs)").map_err(io)?;
                continue;
            }
            writeln!(out, "{label} at x0 (rows: {}):", names.join(", ")).map_err(io)?;
            for row in m.to_rows() {
                let cells: Vec<String> = row.iter().map(|v| format!("{v:>10.4}")).collect();
                writeln!(out, "  [{}]", cells.join(" ")).map_err(io)?;
            }
        }
    } else {
        writeln!(
            out,
            "J, R, G at x0: {} × {} with {}, {}, {} nonzeros",
            sys.n_states(),
            sys.n_states(),
            mats.interconnection.nnz(),
            mats.dissipation.nnz(),
            mats.input.nnz()
        )
        .map_err(io)?;
    }
    writeln!(
        out,
        "simulation: {} with {} steps of dt = {} s to t = {} s",
        opts.method,
        plan.steps,
        plan.dt,
        plan.end()
    )
    .map_err(io)?;
    if plan.has_short_last_step() {
        writeln!(out, "note: {}", short_step_note(&plan)).map_err(io)?;
    }
    writeln!(out, "trace columns (`phs simulate`; exact definitions in the docs of phs_solvers::Trace):")
        .map_err(io)?;
    let defs = phs_solvers::trace_column_definitions(&sys);
    let width = defs.iter().map(|(n, _)| n.chars().count()).max().unwrap_or(1).min(32);
    for (name, def) in defs.iter().take(64) {
        writeln!(out, "  {name:<width$}  {def}").map_err(io)?;
    }
    if defs.len() > 64 {
        writeln!(out, "  … and {} more", defs.len() - 64).map_err(io)?;
    }
    for b in sys.energy_blocks() {
        if let phs_core::EnergyLaw::Vector(h) = &b.law {
            for state in (0..b.len).filter(|&k| h.independent_of(k)).filter_map(|k| sys.states().get(b.start + k)) {
                writeln!(
                    out,
                    "note: the energy of '{}' does not depend on {}: it stores nothing there (a cyclic coordinate, \
                     such as a horizontal arm's first joint; other elements may read it)",
                    b.element, state.name
                )
                .map_err(io)?;
            }
        }
    }
    let x0 = sys.initial_state();
    for b in sys.energy_blocks() {
        if let phs_core::EnergyLaw::Vector(h) = &b.law {
            let lines = h.report(x0.get(b.start..b.start + b.len).unwrap_or_default());
            if !lines.is_empty() {
                writeln!(out, "energy of '{}':", b.element).map_err(io)?;
            }
            for line in lines {
                match line.strip_prefix("warning:") {
                    Some(w) => writeln!(out, "warning: '{}':{w}", b.element).map_err(io)?,
                    None => writeln!(out, "  {line}").map_err(io)?,
                }
            }
        }
    }
    let unbounded = sys.unbounded_storages();
    // say how an energy of several states was judged bounded below: no proof, a probe
    for b in sys.energy_blocks().iter().filter(|b| b.len > 1 && !unbounded.iter().any(|u| *u.element == *b.element)) {
        let how = match &b.law {
            phs_core::EnergyLaw::Vector(h) if h.quadratic().is_some() => "Q ⪰ 0 by Cholesky",
            _ if b.len <= phs_core::DIAGONAL_PROBE_STATES => {
                "no fall found by the probe, a heuristic and not a proof: along each state's ray, each pair's \
                 diagonals and each direction where ∇²H < 0, from 0 and from x0, 10⁻⁶ … 10¹⁶"
            }
            _ => {
                "no fall found by the probe, a heuristic and not a proof: along each state's ray from 0 and from x0, \
                  10⁻⁶ … 10¹⁶"
            }
        };
        let periodic = match &b.law {
            phs_core::EnergyLaw::Vector(h) => (0..b.len).filter(|&k| h.period(k).is_some()).count(),
            phs_core::EnergyLaw::Scalar(_) => 0,
        };
        let skipped = match periodic {
            0 => String::new(),
            k => format!(
                "; {k} periodic state{} (angles) not probed: bounded over a period",
                if k == 1 { "" } else { "s" }
            ),
        };
        writeln!(out, "energy of '{}' ({} states): bounded below ({how}{skipped})", b.element, b.len).map_err(io)?;
    }
    for u in unbounded {
        writeln!(
            out,
            "warning: storage '{}' has an energy that is not bounded below ({}); `phs audit` will not call this \
             system passive",
            u.element, u.reason
        )
        .map_err(io)?;
    }
    writeln!(out, "ok").map_err(io)?;
    Ok(())
}

/// What `phs check` says about each constraint at the start: its kind and elements, its index,
/// its residual (and for a position constraint the rate along it), and its multiplier.
fn constraints(sys: &phs_core::Phs, x0: &[f64], out: &mut dyn Write) -> Result<(), CliError> {
    use phs_core::ConstraintKind;
    if sys.constraints().is_empty() {
        return Ok(());
    }
    let status =
        sys.constraint_status(0.0, x0, &sys.initial_block_state()).map_err(|e| CliError::Failed(e.to_string()))?;
    let header = if sys.constraints().iter().any(|c| c.is_solved_by_step()) {
        "a port-Hamiltonian DAE: discrete-gradient and midpoint solve them at every step"
    } else {
        "solved out of the equations: an ODE whose flow keeps them, for every method"
    };
    writeln!(out, "constraints at x0 ({header}):").map_err(io)?;
    for (c, s) in sys.constraints().iter().zip(&status) {
        let what = match &c.kind {
            ConstraintKind::Holonomic { .. } => format!("on the states of '{}': {}", c.element, c.equation),
            ConstraintKind::Multiplier { input, storage, forced_by, eliminated } => {
                let multiplier = sys.inputs().get(*input).map_or("?", |i| i.name.as_str());
                let how = if *eliminated {
                    "solved out of the equations (constraints = \"eliminate\")".to_owned()
                } else {
                    format!("multiplier {multiplier}")
                };
                format!("'{storage}' in derivative causality, fixed by '{forced_by}'; {how}")
            }
        };
        // `0e0` reads as a typo: zero is 0
        let num = |v: f64| if v == 0.0 { "0".to_owned() } else { format!("{v:.3e}") };
        let drift = if s.index == 3 { format!(", its rate ∇g·ẋ {}", num(s.drift_value)) } else { String::new() };
        writeln!(out, "  {:<24} {what}; index {}; residual {}{drift}", c.name, s.index, num(s.value)).map_err(io)?;
    }
    Ok(())
}

/// `v` to ten significant digits, trailing zeros dropped (`1.47e1`, not `1.4699999999999998e1`),
/// and zero as `0` (`0e0` reads as a typo).
fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.9e}");
    match s.split_once('e') {
        Some((mantissa, exp)) if mantissa.contains('.') => {
            let m = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{exp}")
        }
        _ => s,
    }
}
