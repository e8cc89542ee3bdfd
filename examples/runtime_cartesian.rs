//! The Cartesian energy-tank controller as it runs on a robot: the part file
//! (`parts/cartesian_tank_controller.toml`) ticked at 1 kHz on the tip of the 2-link arm of
//! `arm2_cartesian_tank.toml`, run apart (`runtime/arm2_plant.toml`) in the sampled-data closed
//! loop, then replayed from what that run recorded. Prints the controller's channels, where the
//! tip ended, the tank's lowest level, the largest power, how far the tank and the arm's energy
//! stray from the tank's first joule, and whether the replay matched bit for bit.
//!
//! Run: `cargo run --release --example runtime_cartesian`

use std::path::PathBuf;

use phs::runtime::{ClosedLoop, Connection, ControllerOptions, Part};
use phs::solvers::Method;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models");
    let rate = 1000.0;
    // ANCHOR: part
    let part = Part::from_file_with(&models.join("parts/cartesian_tank_controller.toml"), &[("law_rate", rate)])?;
    println!("inputs:  {:?}", part.input_names());
    println!("outputs: {:?}", part.output_names());
    // ANCHOR_END: part

    // ANCHOR: closed_loop
    // the simulated robot: the arm with its tip driven through two force ports, the path
    let plant = phs::model::Model::from_file(&models.join("runtime/arm2_plant.toml"))?.compile()?;
    let connections = [
        // each tip axis: the arm's tip velocity in, the controller's force out
        Connection::Port { plant: "drive_x.e", controller: "tip_x.f" },
        Connection::Port { plant: "drive_y.e", controller: "tip_y.f" },
        // what the law reads besides: the tip's position, the arm's kinetic energy, the path
        Connection::Signal { plant: "arm.tip.x", controller: "x" },
        Connection::Signal { plant: "arm.tip.y", controller: "y" },
        Connection::Signal { plant: "arm.energy.kinetic", controller: "kinetic" },
        Connection::Signal { plant: "path_x.value", controller: "x_d" },
        Connection::Signal { plant: "path_y.value", controller: "y_d" },
    ];
    let ctrl = part.controller(ControllerOptions::at(rate))?;
    let (rec, run) =
        ClosedLoop::new(&plant, &plant.initial_state(), Method::DiscreteGradient, 1, ctrl, &connections, 3000)?.run();
    let run = run.map_err(|f| f.error)?;
    // ANCHOR_END: closed_loop

    // the robot's loop fed with the recording: the same commands, and the budget each tick
    let mut ctrl = part.controller(ControllerOptions::at(rate))?;
    let mut out = vec![0.0; part.outputs().len()];
    let p_c = part.output_index("P_c").ok_or("no P_c")?;
    let kinetic = run.trace.column("arm.energy.kinetic").ok_or("no arm.energy.kinetic")?;
    let (mut identical, mut lowest, mut most_power, mut stray) = (true, f64::INFINITY, 0.0f64, 0.0f64);
    for ((measured, recorded), ke) in rec.inputs.iter().zip(&rec.outputs).zip(&kinetic) {
        let faults = ctrl.tick(measured, &mut out);
        if !faults.is_empty() {
            return Err(format!("faults {:?} at t = {} s", faults, ctrl.budget().time).into());
        }
        identical &= out.iter().zip(recorded).all(|(a, b)| a.to_bits() == b.to_bits());
        let b = ctrl.budget();
        lowest = lowest.min(b.stored);
        most_power = most_power.max(out[p_c]);
        // the loop is lossless: the tank and the arm (no gravity: its kinetic energy) hold 1 J
        stray = stray.max((b.stored + ke - 1.0).abs());
    }
    let last = rec.inputs.last().ok_or("no ticks")?;
    let at = |name: &str| part.input_index(name).map(|i| last[i]).ok_or(format!("no input {name}"));
    println!("the tip at ({:.6}, {:.6}) m after {} ticks", at("x")?, at("y")?, ctrl.budget().ticks);
    println!("the tank's lowest level {lowest:.6} J; P_c at most {most_power:.6} W");
    println!("H_tank + KE within {stray:.1e} J of 1 J at every tick");
    println!("the replay's commands equal the simulated run's bit for bit: {identical}");
    if !identical {
        return Err("the replay differs from the simulated run".into());
    }
    Ok(())
}
