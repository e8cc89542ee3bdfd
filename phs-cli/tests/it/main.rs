//! The `phs` command's tests, one binary: the commands run as a user runs them (the real
//! binary) and in-process, and the hostile-input suite (`tests/hostile/cases.toml`).

mod audit_verdicts;
mod commands;
mod generate;
mod hostile;
mod part_parameters;
mod replay;
mod safety;
mod sweep;
mod types;
