//! One model stepped many times with nothing else around it: the program `.ci/step_profile.py`
//! runs under callgrind (twice, with two step counts, so that set-up cancels) to say where a
//! small model's step goes: the integrator, the evaluation, the signal blocks, the linear
//! algebra, the ledger, the loop and the sink.
//!
//! Run: `cargo run --release --example step_profile -- CASE STEPS`, with CASE one of
//! `linear1`, `linear10`, `hardening1`, `hardening10` (the `steps` bench's chains),
//! `scenario_a` (its closed loop), `scenario_a_recorded` (the same, every row kept in memory),
//! `tick` (the 1-DOF tank part ticked at 1 kHz by the runtime, its law sampled at each tick,
//! on the measurements of the ticks bench: scenario A's closed loop, replayed every 3000 ticks
//! from a reset), `cartesian_tick` (the same for the Cartesian tank part on the 2-link arm's
//! tip). Prints the final state's bits, so that two builds can be checked to compute
//! the same numbers, and (on stderr) each case's evaluations, Newton iterations and
//! factorizations a step (a tick's, for the ticks).

use std::path::Path;

use phs::core::{Phs, compile};
use phs::runtime::{ClosedLoop, Connection, ControllerOptions, Part};
use phs::solvers::{Method, Simulation, SimulationOptions, Statistics};
use phs_testkit::joins::{CARTESIAN_ON_ARM2, Joins, TANK_ON_MASS};
use phs_testkit::reference::{chain, hardening_chain};

const DT: f64 = 1e-3;

fn chain_of(n: usize, hardening: bool) -> Result<Phs, Box<dyn std::error::Error>> {
    // the steps bench's chains: 1 kg, 100 N/m (and 10⁴ N/m³), 0.5 N·s/m
    let p0: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.5).collect();
    let g = if hardening { hardening_chain(n, 1.0, 100.0, 1e4, 0.5, &p0)? } else { chain(n, 1.0, 100.0, 0.5, &p0)? };
    Ok(compile(&g)?)
}

fn simulate(sys: &Phs, steps: usize, record: bool) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    let opts = SimulationOptions {
        decimation: if record { 1 } else { usize::MAX / 2 },
        max_trace_bytes: usize::MAX,
        ..SimulationOptions::new(Method::DiscreteGradient, DT, steps as f64 * DT)
    };
    let mut sim = Simulation::new(sys, &sys.initial_state(), opts)?;
    while sim.step()? {}
    let run = sim.finish();
    eprintln!("{} steps: {} a step", run.stats.steps, work(&run.stats, run.stats.steps));
    Ok(run.final_state)
}

/// The evaluations, Newton iterations and factorizations of `stats`, each divided by `n`.
fn work(stats: &Statistics, n: usize) -> String {
    let n = n.max(1) as f64;
    format!(
        "{:.2} evaluations, {:.2} Newton iterations, {:.2} factorizations",
        stats.evaluations as f64 / n,
        stats.newton_iterations as f64 / n,
        stats.factorizations as f64 / n
    )
}

/// `steps` ticks of the part of `joins` (its law sampled at 1 kHz) on the measurements of the
/// ticks bench: the part against its plant in the sampled-data loop for 3 s, then its recorded
/// inputs replayed, from a reset every 3000 ticks. Returns the last tick's outputs.
fn tick(root: &Path, joins: &Joins, steps: usize) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    let models = root.join("examples/models");
    let part = Part::from_file_with(&models.join(joins.part), &[("law_rate", 1.0 / DT)])?;
    let plant = phs::model::Model::from_file(&models.join(joins.plant))?.compile()?;
    let connections = Connection::all(joins.ports, joins.signals);
    let ctrl = part.controller(ControllerOptions::at(1.0 / DT))?;
    let start = plant.initial_state();
    let (rec, run) = ClosedLoop::new(&plant, &start, Method::DiscreteGradient, 1, ctrl, &connections, 3000)?.run();
    run.map_err(|f| f.error)?;
    let mut ctrl = part.controller(ControllerOptions::at(1.0 / DT))?;
    let mut outputs = vec![0.0; part.outputs().len()];
    // the statistics restart with each reset: divided by the ticks since the last one
    let mut since_reset = 0;
    for k in 0..steps {
        if k % rec.inputs.len() == 0 {
            ctrl.reset()?;
            since_reset = 0;
        }
        ctrl.tick(&rec.inputs[k % rec.inputs.len()], &mut outputs);
        since_reset += 1;
    }
    eprintln!("{since_reset} ticks since the last reset: {} a tick", work(ctrl.statistics(), since_reset));
    Ok(outputs)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: step_profile CASE STEPS";
    let case = args.first().ok_or(usage)?.as_str();
    let steps: usize = args.get(1).ok_or(usage)?.parse()?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario_a = || phs::model::Model::from_file(&root.join("examples/models/energy_tank_a.toml"))?.compile();
    let state = match case {
        "linear1" => simulate(&chain_of(1, false)?, steps, false)?,
        "linear10" => simulate(&chain_of(10, false)?, steps, false)?,
        "hardening1" => simulate(&chain_of(1, true)?, steps, false)?,
        "hardening10" => simulate(&chain_of(10, true)?, steps, false)?,
        "scenario_a" => simulate(&scenario_a()?, steps, false)?,
        "scenario_a_recorded" => simulate(&scenario_a()?, steps, true)?,
        "tick" => tick(root, &TANK_ON_MASS, steps)?,
        "cartesian_tick" => tick(root, &CARTESIAN_ON_ARM2, steps)?,
        _ => return Err(format!("unknown case '{case}'; {usage}").into()),
    };
    println!("{:?}", state.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    Ok(())
}
