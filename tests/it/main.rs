//! The cross-crate and end-to-end tests, one binary (as nalgebra's `tests/lib.rs`): each module
//! is one subject. `allocations.rs` stays a binary of its own: it installs a counting global
//! allocator and reads the process's thread count, which other tests would disturb.

mod arms;
mod book;
mod book_control;
mod book_exercises;
mod cartesian_tank;
mod configuration;
mod constraints;
mod derivative_causality;
mod fields;
mod generated;
mod house;
mod identity;
mod model_files;
mod newton_iterations;
mod output_sinks;
mod readme;
mod sliding_gate;
mod stateful_blocks;
mod support;
mod tank_part;
mod tank_sizing;
