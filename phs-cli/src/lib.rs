//! # phs-cli: the `phs` command
//!
//! `phs check | simulate | audit | graph | sweep | types | replay | safety`: check, simulate,
//! audit, draw and sweep model files, tick a controller part on recorded measurements, and
//! compute safety limits from a table. Kept in the library (the binary only calls [`main`]) so
//! that tests drive it in-process with [`run`].
//!
//! * [`args`]: the command line (clap); [`run`] dispatches each subcommand to its file in
//!   `commands/`, one per subcommand;
//! * `run.rs`: what the subcommands share (loading with `--set`, the options, driving a run
//!   with progress and Ctrl-C);
//! * [`files`]: output files written whole or not at all, never over an input;
//! * [`sweep`]: parameter grids run on all cores, or one shard for a cluster's array job;
//! * [`limits`]: body-region limits (energy and speed) from a table, for `phs safety limits`;
//! * `measurements.rs`: a log of measurements read row by row, for `phs replay`; `csv.rs`:
//!   the fields of a CSV line with their columns, shared with [`limits`].
//!
//! Nothing here may panic on what a user types: no `unwrap`, `expect` or unchecked indexing
//! (the lints below enforce it).
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::string_slice, clippy::panic)]

pub mod args;
mod commands;
mod csv;
mod error;
pub mod files;
pub mod limits;
mod measurements;
mod run;
pub mod sweep;

use std::io::Write;

use clap::Parser;

pub use args::{Cli, Command, Format, GraphFormat, NamedValue, SafetyCommand, SimArgs};
pub use error::CliError;
use error::io;
pub use run::Stop;

/// Exit code: success.
pub const EXIT_OK: u8 = 0;
/// Exit code: the audit failed (balance or passivity) or the simulation failed.
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad usage, or the model file is invalid (a diagnostic was printed).
pub const EXIT_INVALID: u8 = 2;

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
    // `--out -` is standard output, as no `--out` is
    let stdout_dash = |p: Option<std::path::PathBuf>| p.filter(|p| p.as_os_str() != "-");
    match cli.command {
        Command::Check { model, sim } => commands::check::check(&model, &sim, out),
        Command::Generate { model, sim, out: path } => {
            commands::generate::generate(&model, &sim, stdout_dash(path), out)
        }
        Command::Simulate { model, sim, out: path, format, plot, columns } => commands::simulate::simulate_cmd(
            &model,
            &sim,
            commands::simulate::Outputs { csv: stdout_dash(path), format, plot },
            &columns,
            out,
        ),
        Command::Audit { model, sim, tolerance, ports, closed } => {
            commands::audit::audit(&model, &sim, tolerance, commands::audit::Passivity::from_args(ports, closed), out)
        }
        Command::Types { name } => commands::types::types(name.as_deref(), out),
        Command::Sweep { model, sim, grids, metrics, out: path, shard, jobs } => {
            let path = stdout_dash(path);
            commands::sweep::sweep(&model, &sim, commands::sweep::SweepArgs { grids, metrics, path, shard, jobs }, out)
        }
        Command::Graph { model, out: path, format, numbers, names, annotate, expand } => {
            let expand = match expand {
                None => phs_draw::Expand::None,
                Some(v) if v.iter().all(|n| n.is_empty()) => phs_draw::Expand::All,
                Some(v) => phs_draw::Expand::Only(v.into_iter().filter(|n| !n.is_empty()).collect()),
            };
            let opts = phs_draw::DrawOptions { numbers, names, annotate, expand, ..Default::default() };
            commands::graph::graph(&model, stdout_dash(path), format, opts, out)
        }
        Command::Replay { part, rate, inputs, out: path, set, max_iterations } => {
            let a = commands::replay::ReplayArgs { rate, inputs, out: stdout_dash(path), set, max_iterations };
            commands::replay::replay(&part, a, out)
        }
        Command::Safety { command: SafetyCommand::Limits { table, robot_mass, region, set } } => {
            commands::safety::limits(&table, robot_mass, region.as_deref(), &set, out)
        }
    }
}

/// Set by the first Ctrl-C (or SIGTERM/SIGHUP): the run in progress stops at the next step and
/// keeps what it computed. A second one ends the process at once.
pub(crate) static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The `phs` binary's entry point.
pub fn main() -> std::process::ExitCode {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
            // the second: end now, but leave what was written at the paths asked for
            for target in files::rescue_pending() {
                eprintln!("interrupted again: what was written so far is in {}", target.display());
            }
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
