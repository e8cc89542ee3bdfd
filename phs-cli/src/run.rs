//! What the subcommands share: loading a model with `--set`, the options with the command line's
//! overrides, driving a run with a progress bar and Ctrl-C, and the errors of setting one up.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use phs_core::Phs;
use phs_model::{Model, did_you_mean};
use phs_solvers::{Schedule, Simulation, SimulationOptions, SimulationResult, Sink, SolverError};

use crate::INTERRUPTED;
use crate::args::SimArgs;
use crate::error::CliError;

pub(crate) fn load(path: &Path, a: &SimArgs) -> Result<(Model, Phs), CliError> {
    load_with_columns(path, a, &[])
}

/// [`load`], recording the efforts and flows that `columns` (`--columns`) names as probes.
pub(crate) fn load_with_columns(path: &Path, a: &SimArgs, columns: &[String]) -> Result<(Model, Phs), CliError> {
    let mut model = Model::from_file(path)?;
    apply_sets(&mut model, &a.set)?;
    let sys = model.compile_with_columns(columns).map_err(|d| {
        // a probe only the command line named has no place in the file: report it at the flag
        if d.message.contains("(named by the run's columns)") {
            let message = d.message.replace(" (named by the run's columns)", "");
            let help = d.help.as_deref().map_or(String::new(), |h| format!(" ({h})"));
            CliError::Usage(format!("--columns: {message}{help}"))
        } else {
            CliError::from(d)
        }
    })?;
    Ok((model, sys))
}

/// Sets each `--set NAME=VALUE` of `sets` on `model` (the model's own parameter, or an
/// instance's: `ctrl.E_max`).
pub(crate) fn apply_sets(model: &mut Model, sets: &[String]) -> Result<(), CliError> {
    for s in sets {
        let Some((name, value)) = s.split_once('=') else {
            return Err(CliError::Usage(format!(
                "--set {s}: write NAME=VALUE (e.g. --set k=100, --set ctrl.E_max=0.05)"
            )));
        };
        let v: f64 = value.trim().parse().map_err(|_| {
            let hint = value
                .chars()
                .find_map(|c| phs_elements::expression::ascii_lookalike(c).map(|a| (c, a)))
                .map_or(String::new(), |(c, a)| format!(" ('{c}' (U+{:04X}) is not '{a}')", c as u32));
            CliError::Usage(format!("--set {s}: '{}' is not a number{hint}", value.trim()))
        })?;
        model.set(name.trim(), v).map_err(|e| CliError::Usage(format!("--set {s}: {e}")))?;
    }
    Ok(())
}

/// The files a model was read from (itself first, then every file it includes).
pub(crate) fn inputs_of(model: &Model, path: &Path) -> Vec<PathBuf> {
    let mut v = vec![path.to_path_buf()];
    v.extend(model.sources());
    v
}

pub(crate) fn short_step_note(plan: &Schedule) -> String {
    format!(
        "t_end − t_start = {} s is not a whole number of steps of dt = {} s: the last step is {} s (ends at t_end)",
        plan.t_end - plan.t_start,
        plan.dt,
        plan.last_step
    )
}

/// The model's `[simulation]` with the command line's overrides, checked by the one
/// validation the library uses ([`SimulationOptions::schedule`]); a bad value names the flag
/// that set it, or its place in the file.
pub(crate) fn options(model: &Model, a: &SimArgs) -> Result<SimulationOptions, CliError> {
    let mut o = model.simulation_options()?;
    if let Some(t) = a.t_end {
        o.t_end = t;
    }
    if let Some(dt) = a.dt {
        o.dt = dt;
    }
    if let Some(m) = a.integrator {
        o.method = m;
    }
    if let Some(n) = a.max_iterations {
        o.max_iterations = n as usize;
    }
    o.mode = o
        .mode
        .overridden(a.mode, a.rate)
        .map_err(|r| CliError::Usage(format!("--rate {r:?}: applies to --mode sampled, not continuous")))?;
    if let Err(e) = o.schedule() {
        let SolverError::InvalidOption { option, value, reason } = &e else {
            return Err(CliError::Usage(e.to_string()));
        };
        // the flag that set the value, with that value; a combination (the file's dt with
        // --t-end, say) names the flag that was given; a value from the file is shown at its place
        let given = |f: &'static str, v: Option<f64>| v.map(|v| (f, format!("{v:?}")));
        let flag = match option.as_str() {
            "dt" => given("--dt", a.dt),
            "t_end" => given("--t-end", a.t_end),
            "rate" => given("--rate", a.rate).or(a.mode.map(|_| ("--mode", "sampled".to_owned()))),
            _ => None,
        }
        .or_else(|| given("--t-end", a.t_end))
        .or_else(|| given("--dt", a.dt));
        return Err(match flag {
            Some((f, v)) if v == *value || !matches!(f, "--dt" | "--t-end") => {
                CliError::Usage(format!("{f} {v}: {reason}"))
            }
            Some((f, v)) => CliError::Usage(format!("{f} {v}: with {option} = {value}, {reason}")),
            None => match model.simulation_diag(option, &format!("{option} = {value}: {reason}")) {
                Some(d) => CliError::Model(Box::new(d)),
                None => CliError::Usage(format!("{option} = {value}: {reason}")),
            },
        });
    }
    Ok(o)
}

/// Why a run stopped before its end.
pub enum Stop {
    /// A step (or the output) failed.
    Failed(SolverError),
    /// Ctrl-C or a termination signal.
    Interrupted,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Failed(e) => write!(f, "{e}"),
            Stop::Interrupted => f.write_str("interrupted"),
        }
    }
}

/// Runs `sim` to the end (or to an interrupt), with a progress bar on stderr when it is a
/// terminal; returns what was computed and why it stopped early, if it did.
pub(crate) fn drive<S: Sink>(mut sim: Simulation<'_, S>) -> (SimulationResult<S>, Option<Stop>) {
    let total = sim.schedule().steps.max(1);
    if total > 100_000_000 {
        eprintln!(
            "note: {total} steps of dt = {:?} s: this will take a while (Ctrl-C stops the run and keeps what it \
             computed)",
            sim.schedule().dt
        );
    }
    let show = std::io::stderr().is_terminal() && total >= 20_000;
    let mut last = 0;
    while !sim.is_finished() {
        let stop = if INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed) {
            Some(Stop::Interrupted)
        } else {
            sim.step().err().map(Stop::Failed)
        };
        if let Some(stop) = stop {
            if show {
                eprintln!();
            }
            return (sim.finish(), Some(stop));
        }
        if show {
            let pct = 100 * sim.steps_taken() / total;
            if pct != last {
                last = pct;
                eprint!("\r[{:<50}] {pct:>3}%", "=".repeat(pct / 2));
            }
        }
    }
    if show {
        eprintln!();
    }
    match sim.try_finish() {
        Ok(r) => (r, None),
        Err(f) => (f.partial, Some(Stop::Failed(f.error))),
    }
}

/// A set-up error: bad columns are the user's (exit 2), the rest a failed run.
pub(crate) fn setup_error(model: &Model, from_file: bool, dt: f64, e: SolverError) -> CliError {
    match &e {
        SolverError::UnknownColumn { name, columns } => {
            let hint = did_you_mean(name, columns.iter().map(String::as_str));
            let msg = format!("no column '{name}' in the trace{hint}; columns: {}", columns.join(", "));
            match from_file.then(|| model.simulation_diag("columns", &msg)).flatten() {
                Some(d) => CliError::Model(Box::new(d)),
                None => CliError::Usage(format!("--columns: {msg}")),
            }
        }
        SolverError::UnknownInput { name, inputs } => {
            let hint = did_you_mean(name, inputs.iter().map(String::as_str));
            CliError::Usage(format!("--ports: {e}{hint}"))
        }
        SolverError::InvalidBlockRate { .. }
        | SolverError::InconsistentStart { .. }
        | SolverError::ConstraintsNeedMethod { .. } => match model.locate_solver_error(&e, dt) {
            Some(d) => CliError::Model(Box::new(d)),
            None => CliError::Usage(e.to_string()),
        },
        SolverError::InvalidOption { .. } | SolverError::TraceTooLarge { .. } => CliError::Usage(e.to_string()),
        // the first rows go out at set-up: a reader that is already gone ends the run quietly
        SolverError::Output { kind: std::io::ErrorKind::BrokenPipe, .. } => CliError::BrokenPipe,
        _ => CliError::Failed(e.to_string()),
    }
}
