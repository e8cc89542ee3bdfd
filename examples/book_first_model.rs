//! The book's first model (chapter 3): the mass–spring–damper of
//! `examples/models/mass_spring_damper.toml`, built in Rust with the same names, compiled,
//! simulated and audited. Its headline claim, checked by `tests/it/book.rs`: the Rust model and
//! the file compile to the same J, R and G and give the same trace, bit for bit.
//!
//! Run: `cargo run --example book_first_model`

use phs::model::Model;
use phs::prelude::*;
use phs::solvers::{Method, SimulationOptions, SimulationResult, assert_passive, assert_power_balance, simulate};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

// ANCHOR: build
/// The mass–spring–damper against a wall, pushed by a 1 N step force.
pub fn build() -> Result<BondGraph, PhsError> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?; // the common velocity: a 1-junction
    let force = g.add("force", EffortSource::new(Profile::step(0.0, 1.0)))?;
    let mass = g.add("mass", Mass::new(1.0))?; // m = 1 kg
    let spring = g.add("spring", Spring::new(100.0))?; // k = 100 N/m
    let damper = g.add("damper", Damper::new(2.0))?; // b = 2 N·s/m
    g.bond(force, v)?; // power flows from the source into the junction
    for e in [mass, spring, damper] {
        g.bond(v, e)?; // … and from the junction into each element
    }
    Ok(g)
}
// ANCHOR_END: build

/// Compiles and simulates the Rust model; returns its matrices and run.
pub fn run_rust() -> Res<(PhsMatrices, SimulationResult)> {
    // ANCHOR: compile
    let sys = compile(&build()?)?; // ẋ = (J − R)∇H + G u
    let m = sys.matrices_at_initial()?;
    assert_eq!(sys.state_names(), ["mass.p", "spring.q"]);
    assert_eq!(m.interconnection.to_rows(), [[0.0, -1.0], [1.0, 0.0]]); // J
    assert_eq!(m.dissipation.to_rows(), [[2.0, 0.0], [0.0, 0.0]]); // R: the damper acts on ṗ
    assert_eq!(m.input.to_rows(), [[1.0], [0.0]]); // G: the force pushes the mass
    // ANCHOR_END: compile
    // ANCHOR: simulate
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 2.0);
    let run = simulate(&sys, &sys.initial_state(), opts)?;
    assert_power_balance(&run, 1e-12); // ΔH + D − S = 0 to round-off at every step
    assert_passive(&run); // nothing released more energy than it received
    let q = run.trace.column("spring.q").expect("a state column");
    println!("spring extension at t = 2 s: {:.4} m (static value F/k = 0.01 m)", q[q.len() - 1]);
    // ANCHOR_END: simulate
    Ok((m, run))
}

/// The same from the file.
pub fn run_file() -> Res<(PhsMatrices, SimulationResult)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/mass_spring_damper.toml");
    // ANCHOR: file
    let model = Model::from_file(&path)?; // errors point at a line and column
    let sys = model.compile()?;
    let run = simulate(&sys, &sys.initial_state(), model.simulation_options()?)?;
    // ANCHOR_END: file
    Ok((sys.matrices_at_initial()?, run))
}

fn main() -> Res<()> {
    let (m_rust, run_rust) = run_rust()?;
    let (m_file, run_file) = run_file()?;
    assert_eq!(m_rust, m_file);
    assert_eq!(run_rust.trace, run_file.trace);
    println!("the Rust model and the file agree: same J, R, G and the same {} trace rows", run_rust.trace.len());
    Ok(())
}
