//! The cross-crate and end-to-end tests, one binary (as nalgebra's `tests/lib.rs`): each module
//! is one subject. `allocations.rs` stays a binary of its own: it installs a counting global
//! allocator and reads the process's thread count, which other tests would disturb.

mod audit_verdicts;
mod book;
mod book_exercises;
mod causality_strokes;
mod common;
mod conformance;
mod drawings;
mod energy_tank;
mod errors;
mod experiments;
mod identity;
mod matrices;
mod model_errors;
mod model_files;
mod model_hardening;
mod model_properties;
mod newton_iterations;
mod output_sinks;
mod part_parameters;
mod properties;
mod readme;
mod signal_ports;
mod stateful_blocks;
mod sweep;
mod tank_part;
mod trace_columns;
mod types;
