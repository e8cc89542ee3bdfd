//! # phs: port-Hamiltonian systems in Rust
//!
//! Compose physical systems and controllers from energy-storing, energy-dissipating and
//! energy-routing parts as a bond graph (or write a PHS directly), compile them into
//! `ẋ = (J − R)∇H + G u, y = Gᵀ∇H` with `J` skew and `R ⪰ 0`, and simulate them with integrators
//! that keep the energy balance exact.
//!
//! This crate is what a user adds to `Cargo.toml`. It re-exports the workspace's libraries:
//! [`core`] (graph, compiler, compiled system), [`elements`] (the element library),
//! [`solvers`] (integrators, simulation, energy ledger), [`model`] (model files) and
//! [`runtime`] (a part run as a controller at a fixed rate);
//! `use phs::prelude::*;` brings the everyday names into scope. It compiles no command-line,
//! plotting or threading crate.
//!
//! **The other products** are crates of their own, each with its own dependencies:
//! `phs-draw` (bond-graph drawings and SVG figures), `phs-cli` (the `phs` command, its output
//! files and sweeps) and `phs-scenarios` (the energy-tank paper's scenarios, experiments,
//! safety metrics and figures, and the reference systems the tests, examples, benchmarks and
//! the book share). `ARCHITECTURE.md` at the repository's root draws how they depend on each
//! other.
//!
//! **The book.** *Port-Hamiltonian modelling with phs*, an mdBook in the repository's `book/`
//! directory, teaches the modelling, the integrators, the energy audit and the energy-tank
//! paper with runnable examples; serve it with `mdbook serve book` from the repository root.
//! Its Rust listings are compiled by `cargo test` (examples under `examples/`, and the chapters
//! with inline code as doctests of this crate), and its figures come from
//! `cargo run --release --example book_figures -- book/src`.
//!
//! ```
//! use phs::prelude::*;
//! let mut g = BondGraph::new();
//! let v = g.add_one("v")?;
//! let mass = g.add("mass", Mass::new(2.0).with_initial(1.0))?;
//! let spring = g.add("spring", Spring::new(8.0))?;
//! g.bond(v, mass)?;
//! g.bond(v, spring)?;
//! let sys = compile(&g)?;
//! let x0 = sys.initial_state();
//! assert_eq!(sys.hamiltonian(&x0), 0.25); // p²/2m = 1/4 J
//! # Ok::<(), PhsError>(())
//! ```
#![forbid(unsafe_code)]

pub use phs_core as core;
pub use phs_elements as elements;
pub use phs_solvers as solvers;

pub use phs_model as model;

pub use phs_runtime as runtime;

/// The everyday names.
pub mod prelude {
    pub use phs_core::{
        BondGraph, DirectPhs, ElementId, Interconnection, Matrix, Measure, Phs, PhsError, PhsMatrices, QuadraticEnergy,
        SignalBlock, SignalContext, SignalError, SparseMatrix, Variable, compile,
    };
    pub use phs_elements::*;
}

/// The book's chapters with inline Rust, compiled and run as doctests of this crate: every
/// ```` ```rust ```` block of these files is a test (`tests/book.rs` checks that no other
/// chapter has inline Rust).
#[cfg(doctest)]
pub mod book {
    #[doc = include_str!("../book/src/bond_graphs.md")]
    pub struct BondGraphs;
    #[doc = include_str!("../book/src/signals.md")]
    pub struct Signals;
    #[doc = include_str!("../book/src/energy_audit_tests.md")]
    pub struct EnergyAuditTests;
    #[doc = include_str!("../book/src/scale.md")]
    pub struct LargeModels;
}
