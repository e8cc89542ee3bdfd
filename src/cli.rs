//! The `phs` command: check, simulate, audit and draw model files.
//!
//! Kept in the library (the binary only calls [`main`]) so that tests drive it in-process.
//!
//! Nothing here may panic on what a user types: no `unwrap`, `expect` or unchecked indexing
//! (the lints below enforce it).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::string_slice, clippy::panic)]

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};
use phs_core::Phs;
use phs_solvers::{
    AUDIT_TOLERANCE, Columns, CsvSink, Discard, JsonLinesSink, Method, Schedule, SignalMode, Simulation,
    SimulationOptions, SimulationResult, Sink, SolverError, Tee, Thinned,
};

use crate::files::OutputFile;
use crate::model::{Diagnostic, Model, did_you_mean};

/// Exit code: success.
pub const EXIT_OK: u8 = 0;
/// Exit code: the audit failed (balance or passivity) or the simulation failed.
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad usage, or the model file is invalid (a diagnostic was printed).
pub const EXIT_INVALID: u8 = 2;

/// Port-Hamiltonian models: check, simulate, audit and draw them.
///
/// Exit codes: 0 success; 1 the audit or the simulation failed; 2 bad usage or an invalid
/// model (the message names the file, line and column).
#[derive(Debug, Parser)]
#[command(
    name = "phs",
    version,
    about,
    after_help = "Exit codes: 0 success; 1 the audit or the simulation failed; 2 bad usage or an invalid model \
                  (the message names the file, line and column).\nModel format: the book's chapter \"The model-file format\" (mdbook serve book), `phs types`, and examples/models/."
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a model and print the compiled system: states and energies, inputs and
    /// outputs, the equations with their (symbolic) coefficients, J, R, G at the initial state,
    /// the compiler's decisions, the planned steps, and warnings (a storage whose energy is not
    /// bounded below).
    Check {
        /// The model file (TOML).
        model: PathBuf,
        #[allow(missing_docs)]
        #[command(flatten)]
        sim: SimArgs,
    },
    /// Simulate a model and stream its trace (CSV, or JSON lines) to stdout or a file. A run
    /// that fails keeps the rows computed until then (exit 1).
    Simulate {
        /// The model file (TOML).
        model: PathBuf,
        #[allow(missing_docs)]
        #[command(flatten)]
        sim: SimArgs,
        /// Write the trace here instead of stdout (through a temporary file renamed into place).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The trace's format (default: jsonl for an --out ending in .jsonl, else csv).
        #[arg(long, value_enum)]
        format: Option<Format>,
        /// Also draw the selected columns (or the states) against time into this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Only these trace columns (comma separated; `t` is always first).
        #[arg(long, value_delimiter = ',')]
        columns: Vec<String>,
    },
    /// Simulate and print the energy ledger per element and the passivity verdict; exits with
    /// 1 when the balance residual exceeds the tolerance or passivity fails (for CI jobs).
    Audit {
        /// The model file (TOML).
        model: PathBuf,
        #[allow(missing_docs)]
        #[command(flatten)]
        sim: SimArgs,
        /// Relative tolerance of the checks (of the run's energy scale).
        #[arg(long, default_value_t = AUDIT_TOLERANCE, allow_hyphen_values = true)]
        tolerance: f64,
        /// Passivity with respect to these inputs only (comma separated): energy supplied by
        /// any other input counts as created.
        #[arg(long, value_delimiter = ',', conflicts_with = "closed")]
        ports: Vec<String>,
        /// Closed-loop check: nothing may be supplied from outside (passivity w.r.t. no port).
        #[arg(long)]
        closed: bool,
    },
    /// List every element type of model files with its fields (unit, default or required),
    /// power ports, signal inputs and outputs, and states; or describe one type.
    Types {
        /// One type (e.g. `spring`, `energy_tank_controller`).
        name: Option<String>,
    },
    /// Run a model over every combination of parameter values, in parallel on all cores, and
    /// write one CSV row per run (parameters, energies, audit verdict, metrics); exits with 1
    /// when a run failed or its audit did. `--shard I/N` runs one slice, for cluster array jobs.
    Sweep {
        /// The model file (TOML).
        model: PathBuf,
        #[allow(missing_docs)]
        #[command(flatten)]
        sim: SimArgs,
        /// NAME=START:STEP:END or NAME=V1,V2,… (a model parameter or PART.NAME); repeatable, the
        /// last varies fastest.
        #[arg(long = "grid", required = true, allow_hyphen_values = true)]
        grids: Vec<String>,
        /// A trace column summarised per run: COLUMN:max|min|maxabs|final|mean; repeatable.
        #[arg(long = "metric")]
        metrics: Vec<String>,
        /// Write the table here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only the I-th (0-based) of N contiguous slices of the runs; shard 0 writes the
        /// header, so the shards' outputs concatenated in order are the whole table.
        #[arg(long)]
        shard: Option<String>,
        /// Threads (default: all cores).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
    },
    /// Draw the bond graph as the textbooks do (`I: mass`, `0`/`1` junctions, half arrows in
    /// the power direction, causal strokes from the compiler's causality assignment, parts as
    /// boxes): Graphviz DOT to stdout by default, SVG rendered without Graphviz with --format svg
    /// or an --out ending in .svg. A model whose causality fails is still drawn, the culprit
    /// in red.
    Graph {
        /// The model file (TOML).
        model: PathBuf,
        /// Write here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The drawing's format (default: svg for an --out ending in .svg, else dot).
        #[arg(long, value_enum)]
        format: Option<GraphFormat>,
        /// Number the bonds.
        #[arg(long)]
        numbers: bool,
        /// Name the junctions.
        #[arg(long)]
        names: bool,
        /// Annotate the bonds with their effort and flow names (e₁, f₁, …).
        #[arg(long)]
        annotate: bool,
        /// Draw parts as clusters of their own bond graph: all of them (recursively) without a
        /// value, else only the instances named, by path (`--expand ctrl,ctrl.inner`; a part
        /// inside another expands the outer one too). Write the names after the model or as
        /// `--expand=NAMES`.
        #[arg(long, value_name = "NAMES", num_args = 0..=1, value_delimiter = ',', default_missing_value = "")]
        expand: Option<Vec<String>>,
    },
}

/// Drawing formats of `phs graph`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GraphFormat {
    /// Graphviz DOT.
    Dot,
    /// SVG, laid out and rendered by phs.
    Svg,
}

/// Trace formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object per row.
    Jsonl,
}

/// A command-line value parsed by the type's own [`FromStr`](std::str::FromStr) (the one the
/// model files use), with its accepted `names` shown in `--help` and a "did you mean" from them
/// in the error: `--integrator eulr: unknown integrator 'eulr'; expected one of: …; did you
/// mean 'euler'?`.
#[derive(Debug, Clone, Copy)]
pub struct NamedValue<T> {
    names: &'static [&'static str],
    parse: fn(&str) -> Result<T, SolverError>,
}

impl NamedValue<Method> {
    /// An integrator, by [`Method::NAMES`].
    pub fn method() -> Self {
        NamedValue { names: &Method::NAMES, parse: str::parse }
    }
}

impl NamedValue<SignalMode> {
    /// A signal mode, by [`SignalMode::NAMES`] (`sampled` at [`SignalMode::DEFAULT_RATE`] until a
    /// rate is given).
    pub fn mode() -> Self {
        NamedValue { names: &SignalMode::NAMES, parse: str::parse }
    }
}

impl<T: Clone + Send + Sync + 'static> clap::builder::TypedValueParser for NamedValue<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let text = value.to_string_lossy();
        (self.parse)(&text).map_err(|e| {
            let flag = arg.and_then(clap::Arg::get_long).map_or(String::new(), |l| format!("--{l} "));
            let hint = did_you_mean(&text, self.names.iter().copied());
            clap::Error::raw(clap::error::ErrorKind::InvalidValue, format!("{flag}{text}: {e}{hint}\n")).with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = clap::builder::PossibleValue> + '_>> {
        Some(Box::new(self.names.iter().map(|n| clap::builder::PossibleValue::new(*n))))
    }
}

/// Overrides of the model's `[simulation]` settings.
#[derive(Debug, Args, Clone, Default)]
pub struct SimArgs {
    /// End time (s).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Step (s).
    #[arg(long, allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Integrator.
    #[arg(long, value_parser = NamedValue::method())]
    pub integrator: Option<Method>,
    /// Signal blocks: inside every evaluation of the scheme (continuous) or at a rate with
    /// zero-order hold (sampled: --rate, default the file's or 1 kHz).
    #[arg(long, value_parser = NamedValue::mode())]
    pub mode: Option<SignalMode>,
    /// Controller rate in sampled mode (Hz); implies --mode sampled.
    #[arg(long, allow_hyphen_values = true)]
    pub rate: Option<f64>,
    /// Set a parameter without editing the file: NAME=VALUE for the model's own, PART.NAME=VALUE
    /// for an instance's (any depth: outer.inner.NAME). Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

/// A failure of a command, printed to stderr.
#[derive(Debug)]
pub enum CliError {
    /// The model is invalid.
    Model(Box<Diagnostic>),
    /// The run failed (simulation error, audit verdict).
    Failed(String),
    /// Bad usage (unknown column, bad option value) or I/O.
    Usage(String),
    /// The reader of stdout went away (`phs simulate m.toml | head`): stop quietly.
    BrokenPipe,
}

impl CliError {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            CliError::Failed(_) => EXIT_FAILED,
            CliError::Model(_) | CliError::Usage(_) => EXIT_INVALID,
            CliError::BrokenPipe => EXIT_OK,
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::Model(d) => write!(f, "{d}"),
            CliError::Failed(m) | CliError::Usage(m) => write!(f, "error: {m}"),
            CliError::BrokenPipe => Ok(()),
        }
    }
}

impl From<Box<Diagnostic>> for CliError {
    fn from(d: Box<Diagnostic>) -> Self {
        CliError::Model(d)
    }
}

/// An error writing to `out` (stdout): a closed pipe ends quietly.
fn io(e: std::io::Error) -> CliError {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CliError::BrokenPipe
    } else {
        CliError::Usage(format!("writing the output: {e}"))
    }
}

/// An error of an output path given by `option`.
fn path_error(option: &str, path: &Path, e: &std::io::Error) -> CliError {
    let why = match e.kind() {
        std::io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
        std::io::ErrorKind::NotFound => "its directory does not exist".to_owned(),
        _ => e.to_string(),
    };
    CliError::Usage(format!("{option} {}: {why}", path.display()))
}

/// Runs the CLI with `args` (including the program name), writing results to `out`.
pub fn run(args: impl IntoIterator<Item = String>, out: &mut dyn Write) -> Result<(), CliError> {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                write!(out, "{e}").map_err(io)?;
                return Ok(());
            }
            return Err(CliError::Usage(e.to_string().trim_start_matches("error: ").trim_end().to_owned()));
        }
    };
    match cli.command {
        Command::Check { model, sim } => check(&model, &sim, out),
        Command::Simulate { model, sim, out: path, format, plot, columns } => {
            simulate_cmd(&model, &sim, Outputs { csv: path, format, plot }, &columns, out)
        }
        Command::Audit { model, sim, tolerance, ports, closed } => {
            audit(&model, &sim, tolerance, Passivity::from_args(ports, closed), out)
        }
        Command::Types { name } => types(name.as_deref(), out),
        Command::Sweep { model, sim, grids, metrics, out: path, shard, jobs } => {
            sweep(&model, &sim, SweepArgs { grids, metrics, path, shard, jobs }, out)
        }
        Command::Graph { model, out: path, format, numbers, names, annotate, expand } => {
            let expand = match expand {
                None => crate::draw::Expand::None,
                Some(v) if v.iter().all(|n| n.is_empty()) => crate::draw::Expand::All,
                Some(v) => crate::draw::Expand::Only(v.into_iter().filter(|n| !n.is_empty()).collect()),
            };
            let opts = crate::draw::DrawOptions { numbers, names, annotate, expand, ..Default::default() };
            graph(&model, path, format, opts, out)
        }
    }
}

/// Set by the first Ctrl-C (or SIGTERM/SIGHUP): the run in progress stops at the next step and
/// keeps what it computed. A second one ends the process at once.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The `phs` binary's entry point.
pub fn main() -> std::process::ExitCode {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    // a bug must not dump a model file (or anything long) into the terminal
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let short: String = msg.chars().take(300).collect();
        let more = if short.len() < msg.len() { "…" } else { "" };
        let at = info.location().map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        eprintln!("internal error (a bug in phs; please report it with the input): {short}{more}{at}");
    }));
    let mut stdout = std::io::stdout().lock();
    let r = run(std::env::args(), &mut stdout).and_then(|()| stdout.flush().map_err(io));
    match r {
        Ok(()) => std::process::ExitCode::from(EXIT_OK),
        Err(e) => {
            if !matches!(e, CliError::BrokenPipe) {
                eprintln!("{e}");
            }
            std::process::ExitCode::from(e.code())
        }
    }
}

fn load(path: &Path, a: &SimArgs) -> Result<(Model, Phs), CliError> {
    let mut model = Model::from_file(path)?;
    for s in &a.set {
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
    let sys = model.compile()?;
    Ok((model, sys))
}

/// The files a model was read from (itself first, then every file it includes).
fn inputs_of(model: &Model, path: &Path) -> Vec<PathBuf> {
    let mut v = vec![path.to_path_buf()];
    v.extend(model.sources());
    v
}

fn check(path: &Path, a: &SimArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (model, sys) = load(path, a)?;
    let opts = options(&model, a)?;
    let plan = opts.schedule().map_err(|e| CliError::Usage(e.to_string()))?;
    model.block_clock(&sys, &opts)?;
    let name = model.name.clone().unwrap_or_else(|| path.display().to_string());
    writeln!(out, "model '{name}': {} states, {} inputs, {} signals", sys.n_states(), sys.n_inputs(), sys.n_signals())
        .map_err(io)?;
    write!(out, "{}", sys.describe()).map_err(io)?;
    let x0 = sys.initial_state();
    writeln!(out, "H(x0) = {:e} J", sys.hamiltonian(&x0)).map_err(io)?;
    let mats = sys.matrices_at_initial().map_err(|e| CliError::Failed(e.to_string()))?;
    if sys.n_states() <= 12 {
        let names = sys.state_names();
        for (label, m) in [("J", &mats.interconnection), ("R", &mats.dissipation), ("G", &mats.input)] {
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
    for u in sys.unbounded_storages() {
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

fn short_step_note(plan: &Schedule) -> String {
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
fn options(model: &Model, a: &SimArgs) -> Result<SimulationOptions, CliError> {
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
    match (a.mode, a.rate) {
        (Some(SignalMode::Continuous), Some(r)) => {
            return Err(CliError::Usage(format!("--rate {r:?}: applies to --mode sampled, not continuous")));
        }
        (Some(SignalMode::Continuous), None) => o.mode = SignalMode::Continuous,
        (_, Some(rate)) => o.mode = SignalMode::Sampled { rate },
        // the file's rate, or SignalMode::DEFAULT_RATE (what "sampled" parses to)
        (Some(sampled), None) if o.mode == SignalMode::Continuous => o.mode = sampled,
        _ => {}
    }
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
enum Stop {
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
fn drive<S: Sink>(mut sim: Simulation<'_, S>) -> (SimulationResult<S>, Option<Stop>) {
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
fn setup_error(model: &Model, from_file: bool, dt: f64, e: SolverError) -> CliError {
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
        SolverError::InvalidBlockRate { .. } => match model.locate_solver_error(&e, dt) {
            Some(d) => CliError::Model(Box::new(d)),
            None => CliError::Usage(e.to_string()),
        },
        SolverError::InvalidOption { .. } | SolverError::TraceTooLarge { .. } => CliError::Usage(e.to_string()),
        // the first rows go out at set-up: a reader that is already gone ends the run quietly
        SolverError::Output { kind: std::io::ErrorKind::BrokenPipe, .. } => CliError::BrokenPipe,
        _ => CliError::Failed(e.to_string()),
    }
}

/// Where `phs simulate` writes.
struct Outputs {
    csv: Option<PathBuf>,
    format: Option<Format>,
    plot: Option<PathBuf>,
}

fn simulate_cmd(
    path: &Path,
    a: &SimArgs,
    outputs: Outputs,
    columns: &[String],
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let (model, sys) = load(path, a)?;
    let opts = options(&model, a)?;
    let dt = opts.dt;
    let from_file: Vec<String> = model.simulation.as_ref().and_then(|s| s.columns.clone()).unwrap_or_default();
    let file_columns = columns.is_empty() && !from_file.is_empty();
    let columns = if columns.is_empty() { from_file } else { columns.to_vec() };
    let selection = if columns.is_empty() { Columns::All } else { Columns::Only(columns.clone()) };
    // every output path is checked before the run
    let mut named: Vec<(&str, &Path)> = Vec::new();
    if let Some(p) = &outputs.csv {
        named.push(("--out", p));
    }
    if let Some(p) = &outputs.plot {
        named.push(("--plot", p));
    }
    crate::files::check_outputs(&named, &inputs_of(&model, path)).map_err(CliError::Usage)?;
    let csv_file =
        outputs.csv.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--out", p, &e))).transpose()?;
    let plot_file =
        outputs.plot.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--plot", p, &e))).transpose()?;
    let format = outputs.format.unwrap_or(match &outputs.csv {
        Some(p) if p.extension().is_some_and(|e| e == "jsonl") => Format::Jsonl,
        _ => Format::Csv,
    });
    let writer: Box<dyn Write + '_> = match &csv_file {
        Some(f) => Box::new(f.writer().map_err(|e| path_error("--out", f.path(), &e))?),
        None => Box::new(&mut *out),
    };
    let rows: Box<dyn Sink + '_> = match format {
        Format::Csv => Box::new(CsvSink::new(writer)),
        Format::Jsonl => Box::new(JsonLinesSink::new(writer)),
    };
    let plotted: Vec<String> =
        if columns.is_empty() { sys.state_names() } else { columns.iter().filter(|c| *c != "t").cloned().collect() };
    let plotted: Vec<String> = plotted.into_iter().take(8).collect();
    let sink = Tee(rows, Thinned::new(plotted.clone(), 4000));
    let sim = Simulation::with_sink(&sys, &sys.initial_state(), opts, &selection, sink)
        .map_err(|(e, _)| setup_error(&model, file_columns, dt, e))?;
    if sim.schedule().has_short_last_step() {
        eprintln!("note: {}", short_step_note(sim.schedule()));
    }
    let (result, failure) = drive(sim);
    let Tee(rows, thinned) = result.trace;
    let n_rows = rows.rows();
    drop(rows);
    if let Some(Stop::Failed(SolverError::Output { kind: std::io::ErrorKind::BrokenPipe, .. })) = &failure
        && csv_file.is_none()
    {
        return Err(CliError::BrokenPipe);
    }
    let written_to = match &outputs.csv {
        Some(p) => p.display().to_string(),
        None => "stdout".to_owned(),
    };
    if let Some(f) = csv_file {
        f.commit().map_err(|e| path_error("--out", outputs.csv.as_deref().unwrap_or(path), &e))?;
    }
    if let Some(f) = plot_file {
        let trace = thinned.into_trace();
        let missing = |e: phs_solvers::MissingColumn| CliError::Failed(e.to_string());
        let t = trace.require_values(phs_solvers::columns::TIME).map_err(missing)?;
        let data: Vec<(String, Vec<f64>)> = trace
            .names()
            .iter()
            .skip(1)
            .map(|n| trace.require_values(n).map(|c| (n.clone(), c)))
            .collect::<Result<_, _>>()
            .map_err(missing)?;
        let panels: Vec<crate::plot::Panel<'_>> = data
            .iter()
            .map(|(n, d)| crate::plot::Panel {
                title: n,
                y_label: n,
                series: vec![crate::plot::Series { name: n, values: d }],
                limits: vec![],
            })
            .collect();
        let grid_rows = panels.len().div_ceil(2).max(1);
        let svg = crate::plot::render_svg((1000, 300 * grid_rows as u32), (grid_rows, 2), &t, &panels)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        let plot_path = f.path().to_owned();
        f.writer()
            .and_then(|mut w| w.write_all(svg.as_bytes()).and_then(|()| w.flush()))
            .and_then(|()| f.commit())
            .map_err(|e| path_error("--plot", &plot_path, &e))?;
    }
    match failure {
        None => Ok(()),
        Some(e) => Err(CliError::Failed(format!(
            "{e}\nthe run stopped at t = {} s after {} steps; {n_rows} rows up to there were written to {written_to} \
             (partial)",
            result.final_time, result.stats.steps
        ))),
    }
}

fn types(name: Option<&str>, out: &mut dyn Write) -> Result<(), CliError> {
    use crate::model::TYPES;
    match name {
        None => {
            let w = TYPES.iter().map(|t| t.name.len()).max().unwrap_or(1);
            for t in TYPES {
                writeln!(out, "{:<w$}  {}", t.name, t.summary).map_err(io)?;
            }
            writeln!(out, "\n`phs types NAME` gives a type's fields, ports, signals and states.").map_err(io)?;
        }
        Some(n) => {
            let Some(t) = crate::model::types::find(n) else {
                let hint = did_you_mean(n, TYPES.iter().map(|t| t.name));
                return Err(CliError::Usage(format!("no element type '{n}'{hint}; `phs types` lists them")));
            };
            write!(out, "{}", crate::model::types::describe(t)).map_err(io)?;
        }
    }
    Ok(())
}

/// The arguments of `phs sweep` besides the model and the simulation options.
struct SweepArgs {
    grids: Vec<String>,
    metrics: Vec<String>,
    path: Option<PathBuf>,
    shard: Option<String>,
    jobs: usize,
}

fn sweep(path: &Path, a: &SimArgs, s: SweepArgs, out: &mut dyn Write) -> Result<(), CliError> {
    use crate::sweep::{Grid, Metric, Shard, Sweep};
    let grids = s
        .grids
        .iter()
        .map(|g| Grid::parse(g).map_err(|e| CliError::Usage(format!("--grid {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let metrics = s
        .metrics
        .iter()
        .map(|m| Metric::parse(m).map_err(|e| CliError::Usage(format!("--metric {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let shard = s.shard.as_deref().map(|t| Shard::parse(t).map_err(|e| CliError::Usage(format!("--shard {e}"))));
    let shard = shard.transpose()?.unwrap_or(Shard { index: 0, count: 1 });
    let (model, _) = load(path, a)?;
    let options = options(&model, a)?;
    let sweep = Sweep { model, grids, metrics, options };
    sweep.check().map_err(CliError::Usage)?;
    let total = sweep.total().map_err(CliError::Usage)?;
    let range = shard.range(total);
    if let Some(p) = &s.path {
        crate::files::check_outputs(&[("--out", p)], &inputs_of(&sweep.model, path)).map_err(CliError::Usage)?;
    }
    let file = s.path.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--out", p, &e))).transpose()?;
    let n = range.len();
    let show = std::io::stderr().is_terminal() && n > 1;
    let progress = |done: usize| {
        if show {
            eprint!(
                "
{done}/{n} runs"
            );
        }
    };
    let rows = sweep.run(range, s.jobs, &progress).map_err(CliError::Failed)?;
    if show {
        eprintln!();
    }
    let mut text = Vec::new();
    if shard.index == 0 {
        text.extend_from_slice(sweep.header().as_bytes());
        text.push(b'\n');
    }
    sweep.write_rows(&rows, &mut text).map_err(io)?;
    match file {
        Some(f) => {
            let p = f.path().to_owned();
            f.writer()
                .and_then(|mut w| w.write_all(&text).and_then(|()| w.flush()))
                .and_then(|()| f.commit())
                .map_err(|e| path_error("--out", &p, &e))?
        }
        None => out.write_all(&text).map_err(io)?,
    }
    let bad: Vec<String> =
        rows.iter().filter(|r| r.status != "ok" || !r.passive || !r.balanced).map(|r| r.index.to_string()).collect();
    if bad.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "{} of {n} runs failed or did not pass the audit (index {})",
            bad.len(),
            bad.iter().take(20).cloned().collect::<Vec<_>>().join(", ")
        )))
    }
}

/// Which inputs `phs audit` counts as ports.
enum Passivity {
    All,
    Closed,
    Ports(Vec<String>),
}

impl Passivity {
    fn from_args(ports: Vec<String>, closed: bool) -> Self {
        if closed {
            Passivity::Closed
        } else if ports.is_empty() {
            Passivity::All
        } else {
            Passivity::Ports(ports)
        }
    }
}

fn audit(path: &Path, a: &SimArgs, tolerance: f64, wrt: Passivity, out: &mut dyn Write) -> Result<(), CliError> {
    // below 1e-16 of the energy scale no floating-point run can be judged: f64 resolution
    if !(1e-16..1.0).contains(&tolerance) {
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
    let inputs: Vec<&str> = run.ledger.inputs.iter().map(|i| i.name.as_str()).collect();
    let (report, wrt_text) = match &wrt {
        Passivity::All => (
            run.ledger.audit(tolerance),
            if inputs.is_empty() {
                "all inputs (none)".to_owned()
            } else {
                format!("all inputs ({})", inputs.join(", "))
            },
        ),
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
        run.stats.steps, opts.method, opts.dt
    )
    .map_err(io)?;
    write!(out, "{report}").map_err(io)?;
    if let Some(e) = failure {
        return Err(CliError::Failed(format!(
            "the run failed: {e}\nthe ledger above covers the {} steps computed before it stopped",
            run.stats.steps
        )));
    }
    if report.ok() {
        Ok(())
    } else {
        let findings: Vec<String> = report.findings.iter().map(ToString::to_string).collect();
        Err(CliError::Failed(format!("the audit failed: {}", findings.join("; "))))
    }
}

/// The paths of the parts of `g`, recursively (`ctrl`, `ctrl.inner`).
fn part_paths(g: &phs_core::BondGraph, prefix: &str, out: &mut Vec<String>) {
    for (_, name, el) in g.elements() {
        if let phs_core::ElementKind::Subsystem(sub) = &el.kind {
            let path = format!("{prefix}{name}");
            out.push(path.clone());
            part_paths(sub, &format!("{path}."), out);
        }
    }
}

fn graph(
    path: &Path,
    file: Option<PathBuf>,
    format: Option<GraphFormat>,
    opts: crate::draw::DrawOptions,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let model = Model::from_file(path)?;
    if let Some(p) = &file {
        crate::files::check_outputs(&[("--out", p)], &inputs_of(&model, path)).map_err(CliError::Usage)?;
    }
    let target = file.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--out", p, &e))).transpose()?;
    let g = model.graph()?;
    if let crate::draw::Expand::Only(names) = &opts.expand {
        for n in names {
            if g.subsystem_at(n).is_none() {
                let mut parts = Vec::new();
                part_paths(&g, "", &mut parts);
                let known = if parts.is_empty() {
                    "it has none".to_owned()
                } else {
                    format!("its parts: {}", parts.join(", "))
                };
                return Err(CliError::Usage(format!("--expand: '{n}' is not a part of the model ({known})")));
            }
        }
    }
    // boxes show the model file's type (`energy_tank_controller`, `gain`)
    let opts = opts.with_types_of(&model, &g);
    let causality = match phs_core::causality(&g) {
        Ok(c) => {
            for p in &c.problems {
                eprintln!("warning: {} (drawn in red)", p.error);
            }
            Some(c)
        }
        Err(e) => {
            eprintln!("warning: no causal strokes: {e}");
            None
        }
    };
    let svg = match format {
        Some(f) => f == GraphFormat::Svg,
        None => file.as_ref().is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"))),
    };
    let title = model.name.as_deref().unwrap_or("model");
    let s = if svg {
        crate::draw::svg(title, &g, causality.as_ref(), &opts)
    } else {
        crate::draw::dot(title, &g, causality.as_ref(), &opts)
    };
    match target {
        Some(f) => {
            let p = f.path().to_owned();
            f.writer()
                .and_then(|mut w| w.write_all(s.as_bytes()).and_then(|()| w.flush()))
                .and_then(|()| f.commit())
                .map_err(|e| path_error("--out", &p, &e))?
        }
        None => out.write_all(s.as_bytes()).map_err(io)?,
    }
    Ok(())
}
