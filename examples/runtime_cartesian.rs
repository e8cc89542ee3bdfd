//! The Cartesian energy-tank controller as it runs on a robot: the part file
//! (`parts/cartesian_tank_controller.toml`) ticked at 1 kHz on the tip of the 2-link arm of
//! `arm2_cartesian_tank.toml`, run apart (`runtime/arm2_plant.toml`) in the sampled-data closed
//! loop, then replayed from what that run recorded. Prints the controller's channels, where the
//! tip is at the last tick, the tank's level (and its lowest), the largest power (the law's at
//! the samples, and over a period), how far the tank and the arm's energy stray from the tank's
//! initial 1 J, and whether the replay matched bit for bit.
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

    // ANCHOR: robot_loop
    // the robot's loop fed with the recording: the same commands, and the budget each tick
    let mut ctrl = part.controller(ControllerOptions::at(rate))?;
    let mut out = vec![0.0; part.outputs().len()];
    let output = |name: &str| part.output_index(name).ok_or(format!("no output {name}"));
    let (e_x, e_y, p_c) = (output("tip_x.e")?, output("tip_y.e")?, output("P_c")?);
    let kinetic = run.trace.column("arm.energy.kinetic").ok_or("no arm.energy.kinetic")?;
    let (mut identical, mut lowest, mut planned, mut delivered, mut stray) =
        (true, f64::INFINITY, 0.0f64, 0.0f64, 0.0f64);
    for ((measured, recorded), ke) in rec.inputs.iter().zip(&rec.outputs).zip(&kinetic) {
        let faults = ctrl.tick(measured, &mut out);
        if !faults.is_empty() {
            return Err(format!("faults {:?} at t = {} s", faults, ctrl.budget().time).into());
        }
        // the force on the tip, held until the next tick (in joint torques: Jᵀ(q) times it)
        let _command = [-out[e_x], -out[e_y]];
        identical &= out.iter().zip(recorded).all(|(a, b)| a.to_bits() == b.to_bits());
        let b = ctrl.budget();
        lowest = lowest.min(b.stored);
        planned = planned.max(out[p_c]);
        delivered = delivered.max(-b.last_power);
        // the loop is lossless: the tank and the arm (no gravity: its kinetic energy) hold 1 J
        stray = stray.max((b.stored + ke - 1.0).abs());
    }
    // ANCHOR_END: robot_loop
    let last = rec.inputs.last().ok_or("no ticks")?;
    let at = |name: &str| part.input_index(name).map(|i| last[i]).ok_or(format!("no input {name}"));
    let b = ctrl.budget();
    println!("at the last tick (t = {:.3} s): the tip at ({:.6}, {:.6}) m", b.time, at("x")?, at("y")?);
    println!("the tank at {:.6} J (lowest {lowest:.6} J), the arm's kinetic energy {:.1e} J", b.stored, at("kinetic")?);
    println!("P_c at most {planned:.6} W at the samples; the power over a period at most {delivered:.6} W");
    println!("H_tank + KE within {stray:.1e} J of 1 J at every tick");
    println!("the replay's commands equal the simulated run's bit for bit: {identical}");
    if !identical {
        return Err("the replay differs from the simulated run".into());
    }
    Ok(())
}
