//! The energy-tank controller as it runs on a robot: the part file ticked at 1 kHz, first in
//! the sampled-data closed loop with scenario A's plant (the simulated robot), then replayed
//! from the measurements that run recorded, as the robot's loop would feed them. Prints the
//! controller's channels, the budget at the end and whether the replay matched bit for bit.
//!
//! Run: `cargo run --release --example runtime_loop` (`-- --log FILE` also writes the
//! measurements as the log that `phs replay` reads).

use std::path::PathBuf;

use phs::runtime::{ClosedLoop, Connection, ControllerOptions, Part};
use phs::solvers::Method;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // `--log FILE`: the measurements also as the log that `phs replay` reads
    let args: Vec<String> = std::env::args().skip(1).collect();
    let log = match &args[..] {
        [] => None,
        [flag, path] if flag == "--log" => Some(path.clone()),
        _ => return Err(format!("usage: runtime_loop [--log FILE], not {args:?}").into()),
    };
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models");
    // ANCHOR: part
    // the part audited in simulation, its law sampled at the tick rate
    let rate = 1000.0;
    let part = Part::from_file_with(&models.join("parts/energy_tank_controller.toml"), &[("law_rate", rate)])?;
    println!("inputs:  {:?}", part.input_names());
    println!("outputs: {:?}", part.output_names());
    // ANCHOR_END: part

    // ANCHOR: closed_loop
    // the simulated robot: scenario A's mass with an open force port, and its reference
    let plant = phs::model::Model::from_file(&models.join("runtime/mass_plant.toml"))?.compile()?;
    let connections = [
        Connection::Port { plant: "drive.e", controller: "plant.f" },
        Connection::Signal { plant: "reference.value", controller: "x_d" },
    ];
    let ctrl = part.controller(ControllerOptions::at(rate))?;
    let (rec, run) =
        ClosedLoop::new(&plant, &plant.initial_state(), Method::DiscreteGradient, 1, ctrl, &connections, 3000)?.run();
    let run = run.map_err(|f| f.error)?;
    // ANCHOR_END: closed_loop
    if let Some(path) = &log {
        rec.write_inputs(&part, std::io::BufWriter::new(std::fs::File::create(path)?))?;
        println!("wrote the measurements of {} ticks to {path}", rec.inputs.len());
    }

    // ANCHOR: robot_loop
    // the robot's loop: every millisecond, read the encoders, tick, apply minus the port's effort
    let mut ctrl = part.controller(ControllerOptions::at(rate))?;
    let force = part.output_index("plant.e").ok_or("no plant.e")?;
    let mut out = vec![0.0; part.outputs().len()];
    let (mut identical, mut lowest, mut most_power) = (true, f64::INFINITY, 0.0f64);
    for (measured, recorded) in rec.inputs.iter().zip(&rec.outputs) {
        let faults = ctrl.tick(measured, &mut out); // [velocity, position, x_d]
        if !faults.is_empty() {
            return Err(format!("faults {:?} at t = {} s", faults, ctrl.budget().time).into());
        }
        let _command = -out[force]; // the force on the robot, held until the next tick
        identical &= out.iter().zip(recorded).all(|(a, b)| a.to_bits() == b.to_bits());
        // the energy budget, each tick: what a robot logs
        let b = ctrl.budget();
        lowest = lowest.min(b.stored);
        most_power = most_power.max(-b.last_power);
    }
    let b = ctrl.budget();
    println!(
        "after {} ticks: the tank at {:.6} J (lowest {lowest:.6} J), at most {most_power:.6} W to the robot, \
         last residual {:.1e} J",
        b.ticks,
        ctrl.storage_energy(1),
        b.last_residual
    );
    // ANCHOR_END: robot_loop
    println!("the replay's commands equal the simulated run's bit for bit: {identical}");
    println!(
        "energy into the plant through its port: {:.3e} J (the controller's: {:.3e} J)",
        run.ledger.total_supplied(),
        b.supplied
    );
    if !identical {
        return Err("the replay differs from the simulated run".into());
    }
    Ok(())
}
