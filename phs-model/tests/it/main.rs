//! The tests of phs-model's behaviour, one binary: a module per subject.

mod model_errors;
mod model_hardening;
mod model_properties;
mod parameters;
mod probes;
mod requirements;
mod signal_ports;
