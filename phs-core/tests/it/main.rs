//! The tests of phs-core's behaviour, one binary: a module per subject.

mod causality_strokes;
mod matrices;
mod properties;
