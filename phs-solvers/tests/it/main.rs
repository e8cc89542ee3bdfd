//! The tests of phs-solvers's behaviour, one binary: a module per subject.

mod conformance;
mod errors;
mod random_constraints;
mod random_fields;
mod trace_columns;
