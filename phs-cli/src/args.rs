//! The command line: the subcommands and their options (clap), and the values parsed by the
//! library's own names (integrators, signal modes).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use phs_model::did_you_mean;
use phs_solvers::{AUDIT_TOLERANCE, Method, SignalMode, SolverError};

/// Port-Hamiltonian models: check, simulate, audit and draw them.
///
/// Exit codes: 0 success; 1 the audit, the simulation or a replayed tick failed; 2 bad usage, an
/// invalid model or an unreadable log (the message names the file, line and column).
#[derive(Debug, Parser)]
#[command(
    name = "phs",
    version,
    about,
    after_help = "Exit codes: 0 success; 1 the audit, the simulation or a replayed tick failed; 2 bad usage, \
                  an invalid model or an unreadable log (the message names the file, line and column).\nModel format: the book's chapter \"The model-file format\" (mdbook serve book), `phs types`, and examples/models/."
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
    /// Write the model's step as a Rust module with no dependency and no allocation: the
    /// discrete gradient at the model's dt (or --dt) written out, with a ledger that books
    /// each storage, dissipator and input every step. For small models with a constant
    /// structure (see the book's chapter "Generated code"); others are refused, naming the
    /// element that stops them.
    Generate {
        /// The model file (TOML).
        model: PathBuf,
        #[allow(missing_docs)]
        #[command(flatten)]
        sim: SimArgs,
        /// Write the module here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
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
    /// Tick a controller part on recorded measurements, as the robot's loop runs it
    /// (phs::runtime): one CSV row of its outputs, faults and energy budget (stored, supplied,
    /// dissipated, the last period's power, the unbooked work, Newton's iterations) per row of
    /// the log; exits with 1 when a tick faulted. Without --inputs, lists the controller's
    /// inputs and outputs.
    Replay {
        /// The part file (TOML): a model whose power ports and signal inputs are left open.
        part: PathBuf,
        /// Ticks per second (Hz): one row of the log is one tick.
        #[arg(long, allow_hyphen_values = true, value_parser = finite_number)]
        rate: f64,
        /// The log (CSV, `-` for standard input, or a FIFO): `#` comments, a header naming the
        /// columns, one row per tick; the controller's inputs are found by name and must hold
        /// numbers, other columns are not parsed. A bad row stops the replay (exit 2) and keeps
        /// the rows before it in the output.
        #[arg(long)]
        inputs: Option<PathBuf>,
        /// Write the rows here instead of stdout: a file through a temporary file renamed into
        /// place when the log ends, a FIFO or a device as each row is made.
        #[arg(long, requires = "inputs")]
        out: Option<PathBuf>,
        /// Set a part parameter: NAME=VALUE. Repeatable. A part that declares `law_rate` (the
        /// energy-tank parts: their law's sampling rate) has it at --rate unless set here.
        #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
        set: Vec<String>,
        /// Newton's iteration cap per solve of a tick's step (default 50; at most 1000: a
        /// tick's work is bounded).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000))]
        max_iterations: Option<u32>,
    },
    /// Safety limits from tables the user supplies.
    Safety {
        #[allow(missing_docs)]
        #[command(subcommand)]
        command: SafetyCommand,
    },
}

/// The subcommands of `phs safety`.
#[derive(Debug, Subcommand)]
pub enum SafetyCommand {
    /// Per body region of a table (region, k, m_H, F; ISO/TS 15066 Annex A style, as formulas):
    /// the reduced mass μ = (1/m_H + 1/m_R)⁻¹, the energy limit E = F²/(2k) that bounds an energy
    /// tank's E_max, and the speed limit v_max = F/√(μ k). The table must say where its numbers
    /// come from in a `#` comment; examples/safety/body_regions.csv shows the format (its numbers
    /// are illustrative, not for certification).
    #[command(after_help = "Example: phs simulate model.toml $(phs safety limits regions.csv --robot-mass 4 \
                      --region hand --set ctrl.E_max) sets the tank's E_max to the hand's energy limit.")]
    Limits {
        /// The table (CSV): `#` comments stating the numbers' source, the header
        /// `region,k,m_H,F` (any order), one row per region; k in N/m, m_H in kg, F in N.
        table: PathBuf,
        /// The robot's effective mass m_R (kg).
        #[arg(long, value_name = "M_R", allow_hyphen_values = true, value_parser = finite_number)]
        robot_mass: f64,
        /// Only this region.
        #[arg(long, value_name = "NAME")]
        region: Option<String>,
        /// Print only `--set PARAM=E`, E the region's energy limit in full precision, for
        /// `phs simulate`'s and `phs check`'s --set (needs --region); repeatable (`--set E_max
        /// --set H0`: the limit and a tank that starts at it).
        #[arg(long, value_name = "PARAM", requires = "region")]
        set: Vec<String>,
    },
}

/// A number that is finite as written: `1e400` is refused by its text, not as `inf`.
fn finite_number(text: &str) -> Result<f64, String> {
    let shown: String = text.chars().take(40).flat_map(char::escape_debug).collect();
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) if v.is_infinite() && text.bytes().any(|b| b.is_ascii_digit()) => {
            Err(format!("must be a finite number, not '{shown}' (beyond the largest 64-bit float)"))
        }
        _ => Err(format!("must be a finite number, not '{shown}'")),
    }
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
    /// Newton's iteration limit per step of an implicit integrator (default the file's
    /// `max_iterations`, or 50).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub max_iterations: Option<u32>,
    /// Set a parameter without editing the file: NAME=VALUE for the model's own, PART.NAME=VALUE
    /// for an instance's (any depth: outer.inner.NAME). Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}
