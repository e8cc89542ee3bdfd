//! A command's failure and its exit code.

use std::path::Path;

use phs_model::Diagnostic;

use crate::{EXIT_FAILED, EXIT_INVALID, EXIT_OK};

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
pub(crate) fn io(e: std::io::Error) -> CliError {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CliError::BrokenPipe
    } else {
        CliError::Usage(format!("writing the output: {e}"))
    }
}

/// An error of an output path given by `option`.
pub(crate) fn path_error(option: &str, path: &Path, e: &std::io::Error) -> CliError {
    let why = match e.kind() {
        std::io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
        std::io::ErrorKind::NotFound => "its directory does not exist".to_owned(),
        _ => e.to_string(),
    };
    CliError::Usage(format!("{option} {}: {why}", path.display()))
}
