//! The tests of phs-scenarios's behaviour, one binary: a module per subject.

mod energy_tank;
mod experiments;
