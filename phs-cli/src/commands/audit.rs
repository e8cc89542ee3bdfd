//! `phs audit`: the ledger and the passivity verdict; exit 1 when it fails.

use std::io::Write;
use std::path::Path;

use phs_solvers::{Columns, Discard, Simulation};

use crate::args::SimArgs;
use crate::error::{CliError, io};
use crate::run::{drive, load, options, setup_error};

/// Which inputs `phs audit` counts as ports.
pub(crate) enum Passivity {
    All,
    Closed,
    Ports(Vec<String>),
}

impl Passivity {
    pub(crate) fn from_args(ports: Vec<String>, closed: bool) -> Self {
        if closed {
            Passivity::Closed
        } else if ports.is_empty() {
            Passivity::All
        } else {
            Passivity::Ports(ports)
        }
    }
}

pub(crate) fn audit(
    path: &Path,
    a: &SimArgs,
    tolerance: f64,
    wrt: Passivity,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    if !phs_solvers::AUDIT_TOLERANCE_RANGE.contains(&tolerance) {
        return Err(CliError::Usage(format!(
            "--tolerance {tolerance:?}: must be a number in [1e-16, 1) (relative to the run's energy scale; \
             f64 resolves about 1e-16)"
        )));
    }
    let (model, sys) = load(path, a)?;
    let opts = options(&model, a)?;
    let dt = opts.dt;
    let mut sim =
        Simulation::with_sink(&sys, &sys.initial_state(), opts, &Columns::only::<&str>(&[]), Discard::default())
            .map_err(|(e, _)| setup_error(&model, false, dt, e))?;
    if let Passivity::Ports(p) = &wrt {
        let names: Vec<&str> = p.iter().map(String::as_str).collect();
        sim.watch_ports(&names).map_err(|e| setup_error(&model, false, dt, e))?;
    }
    let (run, failure) = drive(sim);
    let ports: Vec<&str> = run.ledger.inputs.iter().filter(|i| !i.internal).map(|i| i.name.as_str()).collect();
    let internal: Vec<&str> = run.ledger.inputs.iter().filter(|i| i.internal).map(|i| i.name.as_str()).collect();
    let (report, wrt_text) = match &wrt {
        Passivity::All => (run.ledger.audit(tolerance), {
            let listed = if ports.is_empty() { "none".to_owned() } else { ports.join(", ") };
            if internal.is_empty() {
                format!("all inputs ({listed})")
            } else {
                // the sources the model drives from its own state are elements, not ports
                format!(
                    "the inputs driven from outside ({listed}); driven by the model's state (feedback, or a constraint's multiplier), so not ports: {}",
                    internal.join(", ")
                )
            }
        }),
        Passivity::Closed => (
            run.ledger.audit_wrt(tolerance, &[]).unwrap_or_else(|| run.ledger.audit(tolerance)),
            "no port: closed loop, nothing may be supplied from outside".to_owned(),
        ),
        Passivity::Ports(p) => {
            let names: Vec<&str> = p.iter().map(String::as_str).collect();
            (run.ledger.audit_wrt(tolerance, &names).unwrap_or_else(|| run.ledger.audit(tolerance)), p.join(", "))
        }
    };
    writeln!(
        out,
        "{} steps of {} (dt = {} s); passivity with respect to {wrt_text}",
        run.ledger.n_steps, opts.method, opts.dt
    )
    .map_err(io)?;
    write!(out, "{report}").map_err(io)?;
    if let Some(e) = failure {
        // stdout alone must not read as a pass: the verdict covers only what was computed
        writeln!(
            out,
            "the run failed at t = {} s: the verdict above covers only the {} steps before it",
            run.final_time, run.ledger.n_steps
        )
        .map_err(io)?;
        return Err(CliError::Failed(format!(
            "the run failed: {e}\nthe ledger above covers the {} steps computed before it stopped",
            run.ledger.n_steps
        )));
    }
    if report.ok() {
        Ok(())
    } else {
        let findings: Vec<String> = report.findings.iter().map(ToString::to_string).collect();
        Err(CliError::Failed(format!("the audit failed: {}", findings.join("; "))))
    }
}
