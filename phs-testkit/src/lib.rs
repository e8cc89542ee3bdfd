//! # phs-testkit: what the tests, examples, benchmarks and the book share
//!
//! A low crate (it depends on `phs-core` and `phs-elements` only), so that every crate above
//! can test against the same systems, as diffsol keeps its test models beside the solvers:
//!
//! * [`reference`](mod@reference): small systems with known matrices, some with analytic
//!   solutions, on which the conformance tests run every integrator, and the large reference
//!   networks (chains and stars, as graphs and as model files) that the scale benchmarks use;
//! * [`fixtures`]: model-file fixtures as macros expanding to string literals
//!   ([`mass_on_junction!`], [`tank_law_locals!`], [`tank_law_outputs!`]);
//! * [`measure`]: a counting allocator and a switch that keeps freed memory in the process,
//!   for the benchmarks and the examples that measure;
//! * [`joins`]: how the runtime's example plants and controller parts are joined.
#![warn(missing_docs)]

pub mod arms;
pub mod fixtures;
pub mod joins;
pub mod measure;
pub mod random;
pub mod reference;
