//! What setting a run up costs, the compile excluded: `Simulation::new` (the checks of the
//! start, each energy's bounded-below probe, the Newton matrix's pattern and its symbolic
//! factorization, the ledger) and the first step (the numeric factorization), timed once each,
//! for a chain of N masses with linear or hardening springs (the `steps` bench's chains).
//!
//! Run: `cargo run --release --example setup_cost -- hardening 100000` (or `linear`).

use std::time::Instant;

use phs::core::compile;
use phs::solvers::{Method, Simulation, SimulationOptions};
use phs_testkit::reference::{chain, hardening_chain};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: setup_cost linear|hardening N";
    let n: usize = args.get(1).ok_or(usage)?.parse()?;
    let p0: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.5).collect();
    let graph = match args.first().map(String::as_str) {
        Some("linear") => chain(n, 1.0, 100.0, 0.5, &p0)?,
        Some("hardening") => hardening_chain(n, 1.0, 100.0, 1e4, 0.5, &p0)?,
        _ => return Err(usage.into()),
    };
    let t = Instant::now();
    let sys = compile(&graph)?;
    println!("compile:          {:.3} s", t.elapsed().as_secs_f64());
    let opts = SimulationOptions {
        decimation: usize::MAX / 2,
        ..SimulationOptions::new(Method::DiscreteGradient, 1e-3, 2e-3)
    };
    let t = Instant::now();
    let mut sim = Simulation::new(&sys, &sys.initial_state(), opts)?;
    println!("Simulation::new:  {:.3} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    sim.step()?;
    println!("the first step:   {:.3} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    sim.step()?;
    println!("the second step:  {:.3} s", t.elapsed().as_secs_f64());
    Ok(())
}
