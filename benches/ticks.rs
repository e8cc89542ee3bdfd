//! The runtime's ticks, each timed alone: median, p99, p99.9 and maximum over 10⁶ ticks of
//! the 1-DOF energy-tank part (scenario A's measurements at 1 kHz, recorded from the
//! sampled-data closed loop), of a controller of stateful blocks (the velocity PI part:
//! a low-pass, an integrator, a rate limiter) and of the Cartesian energy-tank part on the
//! 2-link arm's tip (`arm2_cartesian_tank.toml`'s run, the arm apart, at 1 kHz). Each run of
//! 3000 ticks starts from a reset controller (the reset is not timed). Besides, the machine's
//! floor: two clock reads, and fixed computations about as long as the tank's tick and twice
//! as long. Run: `cargo bench --bench ticks`; it writes `target/ticks.json`, which
//! `python3 .ci/bench_tables.py` turns into the book's table.
#![allow(missing_docs)]

use std::path::PathBuf;
use std::time::Instant;

use phs::runtime::{ClosedLoop, Connection, ControllerOptions, Part};
use phs::solvers::Method;
use phs_testkit::joins::{CARTESIAN_ON_ARM2, PI_ON_MASS, TANK_ON_MASS};

const TICKS: usize = 1_000_000;
const RATE: f64 = 1000.0;

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models")
}

/// The controller's inputs over 3 s of the closed loop with the plant `plant` (a model file).
fn measurements(part: &Part, plant: &str, connections: &[Connection<'_>]) -> Vec<Vec<f64>> {
    let plant = phs::model::Model::from_file(&models().join(plant)).unwrap().compile().unwrap();
    let ctrl = part.controller(ControllerOptions::at(RATE)).unwrap();
    let cl =
        ClosedLoop::new(&plant, &plant.initial_state(), Method::DiscreteGradient, 1, ctrl, connections, 3000).unwrap();
    let (rec, run) = cl.run();
    run.unwrap();
    assert!(rec.faults.iter().all(|f| f.is_empty()));
    rec.inputs
}

/// Each tick's time (ns), `TICKS` of them.
fn time_ticks(part: &Part, inputs: &[Vec<f64>]) -> Vec<f64> {
    let mut ctrl = part.controller(ControllerOptions::at(RATE)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    let mut times = Vec::with_capacity(TICKS);
    while times.len() < TICKS {
        ctrl.reset().unwrap();
        for row in inputs {
            let start = Instant::now();
            let faults = ctrl.tick(row, &mut out);
            let ns = start.elapsed().as_nanos() as f64;
            assert!(faults.is_empty());
            times.push(ns);
            if times.len() == TICKS {
                break;
            }
        }
    }
    times
}

/// Prints a table row of the times `t` (sorted here) and returns it as JSON.
fn row(name: &str, t: &mut [f64]) -> String {
    t.sort_by(f64::total_cmp);
    let (med, p99, p999, max) = (quantile(t, 0.5), quantile(t, 0.99), quantile(t, 0.999), t[t.len() - 1]);
    println!("| {name} | {med:.0} ns | {p99:.0} ns | {p999:.0} ns | {max:.0} ns | {} |", t.len());
    format!(
        "{{\"controller\": \"{name}\", \"median_ns\": {med}, \"p99_ns\": {p99}, \"p999_ns\": {p999}, \"max_ns\": {max}, \"ticks\": {}}}",
        t.len()
    )
}

/// Dependent multiply-adds in the floor's busy row: about the energy-tank tick's median here
/// (the row is named `busy BUSY`, and the book's table says how many).
const BUSY: usize = 450;

/// `n` dependent multiply-adds (a chain the processor cannot overlap).
fn busy(n: usize) -> f64 {
    let mut x = std::hint::black_box(1.0f64);
    for _ in 0..n {
        x = x.mul_add(0.999_999_9, 1e-9);
    }
    x
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    // `cargo test --benches` runs benches once with `--bench` missing: a quick check only
    let quick = !std::env::args().any(|a| a == "--bench");
    let parts = [("energy_tank", TANK_ON_MASS), ("velocity_pi", PI_ON_MASS), ("cartesian_tank", CARTESIAN_ON_ARM2)];
    let mut json = Vec::new();
    println!("| controller | median | p99 | p99.9 | max | ticks |");
    println!("|---|---:|---:|---:|---:|---:|");
    if !quick {
        // the machine's own floor, timed as a tick is: nothing between the two clock reads, and
        // a fixed computation about as long as a tick and one twice as long (interrupts and the
        // hypervisor land in a window in proportion to its length, whatever runs in it)
        let floors =
            [("nothing".to_owned(), 0), (format!("busy {BUSY}"), BUSY), (format!("busy {}", 2 * BUSY), 2 * BUSY)];
        for (name, n) in floors {
            let mut t: Vec<f64> = (0..TICKS)
                .map(|_| {
                    let start = Instant::now();
                    std::hint::black_box(busy(n));
                    start.elapsed().as_nanos() as f64
                })
                .collect();
            json.push(row(&name, &mut t));
        }
    }
    for (name, joins) in parts {
        // a part that has a law samples it at each tick
        let mut model = phs::model::Model::from_file(&models().join(joins.part)).unwrap();
        phs::runtime::sample_law_at(&mut model, RATE).unwrap();
        let part = Part::from_model(&model).unwrap();
        let inputs = measurements(&part, joins.plant, &Connection::all(joins.ports, joins.signals));
        if quick {
            time_ticks_quick(&part, &inputs);
            continue;
        }
        let mut t = time_ticks(&part, &inputs);
        json.push(row(name, &mut t));
    }
    if !quick {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/ticks.json");
        std::fs::write(&path, format!("[{}]\n", json.join(",\n"))).unwrap();
        println!("wrote {}", path.display());
    }
}

/// A few ticks, checked, for `cargo test --benches`.
fn time_ticks_quick(part: &Part, inputs: &[Vec<f64>]) {
    let mut ctrl = part.controller(ControllerOptions::at(RATE)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    for row in &inputs[..100] {
        assert!(ctrl.tick(row, &mut out).is_empty());
    }
}
