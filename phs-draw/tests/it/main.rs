//! The tests of phs-draw's behaviour, one binary: a module per subject.

mod drawings;
