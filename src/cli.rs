//! The `phs` command: check, simulate, audit and draw model files.
//!
//! Kept in the library (the binary only calls [`main`]) so that tests drive it in-process.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};
use phs_core::{ElementKind, JunctionKind, Phs};
use phs_solvers::{Method, SignalMode, Simulation, SimulationOptions, SimulationResult, Trace};

use crate::model::{Diagnostic, Model, nearest};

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
                  (the message names the file, line and column).\nModel format: see the phs::model docs and examples/models/."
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
    /// and the compiler's decisions.
    Check {
        /// The model file (TOML).
        model: PathBuf,
    },
    /// Simulate a model and write its trace as CSV (stdout by default).
    Simulate {
        /// The model file (TOML).
        model: PathBuf,
        #[allow(missing_docs)]
        #[command(flatten)]
        sim: SimArgs,
        /// Write the trace here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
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
        /// Relative tolerance of the per-step balance residual.
        #[arg(long, default_value_t = 1e-12)]
        tolerance: f64,
    },
    /// Write the bond graph in Graphviz DOT (stdout by default): bonds with their direction,
    /// junction kinds, signal links dashed.
    Graph {
        /// The model file (TOML).
        model: PathBuf,
        /// Write here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Overrides of the model's `[simulation]` settings.
#[derive(Debug, Args, Clone)]
pub struct SimArgs {
    /// End time (s).
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Step (s).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Integrator: discrete-gradient, midpoint, gauss2, gauss3, rk4, euler.
    #[arg(long)]
    pub integrator: Option<String>,
    /// Signal blocks: continuous or sampled.
    #[arg(long)]
    pub mode: Option<String>,
    /// Controller rate in sampled mode (Hz).
    #[arg(long)]
    pub rate: Option<f64>,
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
}

impl CliError {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            CliError::Failed(_) => EXIT_FAILED,
            CliError::Model(_) | CliError::Usage(_) => EXIT_INVALID,
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::Model(d) => write!(f, "{d}"),
            CliError::Failed(m) | CliError::Usage(m) => write!(f, "error: {m}"),
        }
    }
}

impl From<Box<Diagnostic>> for CliError {
    fn from(d: Box<Diagnostic>) -> Self {
        CliError::Model(d)
    }
}

fn io(e: impl std::fmt::Display) -> CliError {
    CliError::Usage(e.to_string())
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
        Command::Check { model } => check(&model, out),
        Command::Simulate { model, sim, out: path, plot, columns } => {
            simulate_cmd(&model, &sim, path, plot, &columns, out)
        }
        Command::Audit { model, sim, tolerance } => audit(&model, &sim, tolerance, out),
        Command::Graph { model, out: path } => graph(&model, path, out),
    }
}

/// The `phs` binary's entry point.
pub fn main() -> std::process::ExitCode {
    let mut stdout = std::io::stdout().lock();
    match run(std::env::args(), &mut stdout) {
        Ok(()) => std::process::ExitCode::from(EXIT_OK),
        Err(e) => {
            eprintln!("{e}");
            std::process::ExitCode::from(e.code())
        }
    }
}

fn load(path: &Path) -> Result<(Model, Phs), CliError> {
    let model = Model::from_file(path)?;
    let sys = model.compile()?;
    Ok((model, sys))
}

fn check(path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let (model, sys) = load(path)?;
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
    writeln!(out, "ok").map_err(io)?;
    Ok(())
}

fn options(model: &Model, a: &SimArgs) -> Result<SimulationOptions, CliError> {
    let mut o = model.simulation_options()?;
    if let Some(t) = a.t_end {
        o.t_end = t;
    }
    if let Some(dt) = a.dt {
        o.dt = dt;
    }
    if let Some(name) = &a.integrator {
        o.method = name.parse::<Method>().map_err(|e| CliError::Usage(e.to_string()))?;
    }
    match a.mode.as_deref() {
        None => {}
        Some("continuous") => o.mode = SignalMode::Continuous,
        // the file's rate, or 1 kHz, unless --rate says otherwise (below)
        Some("sampled") if o.mode == SignalMode::Continuous => o.mode = SignalMode::Sampled { rate: 1000.0 },
        Some("sampled") => {}
        Some(m) => return Err(CliError::Usage(format!("unknown mode '{m}': expected continuous or sampled"))),
    }
    if let (Some(rate), SignalMode::Sampled { .. }) = (a.rate, o.mode) {
        o.mode = SignalMode::Sampled { rate };
    }
    Ok(o)
}

/// Runs a simulation, with a progress bar on stderr when it is a terminal.
fn run_sim(sys: &Phs, opts: SimulationOptions) -> Result<SimulationResult, CliError> {
    let mut sim = Simulation::new(sys, &sys.initial_state(), opts).map_err(|e| CliError::Failed(e.to_string()))?;
    let total = ((opts.t_end - opts.t_start) / opts.dt).ceil().max(1.0) as usize;
    let show = std::io::stderr().is_terminal() && total >= 20_000;
    let mut last = 0;
    while !sim.is_finished() {
        if let Err(e) = sim.step() {
            let partial = sim.finish();
            return Err(CliError::Failed(format!("{e} ({} rows computed)", partial.trace.len())));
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
    Ok(sim.finish())
}

fn select(trace: &Trace, columns: &[String]) -> Result<Trace, CliError> {
    if columns.is_empty() {
        return Ok(trace.clone());
    }
    let mut names = vec!["t".to_owned()];
    let mut idx = vec![0usize];
    for c in columns {
        if c == "t" {
            continue;
        }
        let Some(i) = trace.column_index(c) else {
            let hint = nearest(c, trace.names().iter().map(String::as_str))
                .map_or(String::new(), |n| format!(" (did you mean '{n}'?)"));
            return Err(CliError::Usage(format!(
                "no column '{c}' in the trace{hint}; columns: {}",
                trace.names().join(", ")
            )));
        };
        names.push(c.clone());
        idx.push(i);
    }
    let mut t = Trace::new(names);
    let mut row = vec![0.0; idx.len()];
    for r in 0..trace.len() {
        let src = trace.row(r);
        for (k, &i) in idx.iter().enumerate() {
            row[k] = src[i];
        }
        t.push(&row);
    }
    Ok(t)
}

fn simulate_cmd(
    path: &Path,
    a: &SimArgs,
    csv: Option<PathBuf>,
    plot: Option<PathBuf>,
    columns: &[String],
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let (model, sys) = load(path)?;
    let opts = options(&model, a)?;
    let run = run_sim(&sys, opts)?;
    let from_file: Vec<String> = model.simulation.as_ref().and_then(|s| s.columns.clone()).unwrap_or_default();
    let columns = if columns.is_empty() { &from_file[..] } else { columns };
    let trace = select(&run.trace, columns)?;
    match csv {
        Some(p) => trace.write_csv(std::io::BufWriter::new(std::fs::File::create(&p).map_err(io)?)).map_err(io)?,
        None => trace.write_csv(&mut *out).map_err(io)?,
    }
    if let Some(p) = plot {
        let t = trace.column("t").unwrap_or_default();
        let names: Vec<String> = if columns.is_empty() { sys.state_names() } else { trace.names()[1..].to_vec() };
        let data: Vec<Vec<f64>> = names.iter().map(|n| run.trace.column(n).unwrap_or_default()).collect();
        let panels: Vec<crate::plot::Panel<'_>> = names
            .iter()
            .zip(&data)
            .take(8)
            .map(|(n, d)| crate::plot::Panel {
                title: n,
                y_label: n,
                series: vec![crate::plot::Series { name: n, values: d }],
                limits: vec![],
            })
            .collect();
        let rows = panels.len().div_ceil(2).max(1);
        crate::plot::write_svg(&p, (1000, 300 * rows as u32), (rows, 2), &t, &panels).map_err(io)?;
    }
    Ok(())
}

fn audit(path: &Path, a: &SimArgs, tolerance: f64, out: &mut dyn Write) -> Result<(), CliError> {
    let (model, sys) = load(path)?;
    let opts = options(&model, a)?;
    let run = run_sim(&sys, opts)?;
    let report = run.ledger.audit(tolerance);
    writeln!(out, "{} steps of {} (dt = {} s)", run.stats.steps, opts.method, opts.dt).map_err(io)?;
    write!(out, "{report}").map_err(io)?;
    if report.ok() {
        Ok(())
    } else {
        Err(CliError::Failed(format!("the audit failed: {}", report.violations.join("; "))))
    }
}

fn dot_id(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

fn graph(path: &Path, file: Option<PathBuf>, out: &mut dyn Write) -> Result<(), CliError> {
    let model = Model::from_file(path)?;
    let g = model.graph()?;
    let mut s = String::new();
    s.push_str(&format!(
        "digraph {} {{\n  rankdir=LR;\n  node [fontname=\"Helvetica\"];\n",
        dot_id(model.name.as_deref().unwrap_or("model"))
    ));
    for (_, name, el) in g.elements() {
        let (shape, label) = match &el.kind {
            ElementKind::Junction(JunctionKind::Zero) => ("circle", "0".to_owned()),
            ElementKind::Junction(JunctionKind::One) => ("circle", "1".to_owned()),
            ElementKind::Block(_) => ("box", format!("{name}\\n(block)")),
            ElementKind::Subsystem(_) => ("box3d", format!("{name}\\n({})", el.type_name)),
            ElementKind::Port(_) => ("cds", format!("{name}\\n(port)")),
            _ => ("plaintext", format!("{name}\\n{}", el.type_name)),
        };
        s.push_str(&format!("  {} [shape={shape}, label=\"{label}\"];\n", dot_id(name)));
    }
    for b in g.bonds() {
        let (from, to) = (g.name(b.from).unwrap_or("?"), g.name(b.to).unwrap_or("?"));
        s.push_str(&format!(
            "  {} -> {} [arrowhead=lnormal, taillabel=\"{}\", headlabel=\"{}\"];\n",
            dot_id(from),
            dot_id(to),
            b.from_port,
            b.to_port
        ));
    }
    for l in g.links() {
        let (from, to) = (g.name(l.from).unwrap_or("?"), g.name(l.to).unwrap_or("?"));
        s.push_str(&format!(
            "  {} -> {} [style=dashed, label=\"{} → {}\"];\n",
            dot_id(from),
            dot_id(to),
            l.quantity,
            l.input
        ));
    }
    s.push_str("}\n");
    match file {
        Some(p) => std::fs::write(p, s).map_err(io)?,
        None => out.write_all(s.as_bytes()).map_err(io)?,
    }
    Ok(())
}
