//! The Cartesian energy-tank controller (`parts/cartesian_tank_controller.toml`) on the 2-link
//! arm of `arm2_cartesian_tank.toml` (`runtime/arm2_plant.toml`), run apart: a replay of the
//! measurements gives the commands bit for bit, the loop is lossless at every tick, both limits
//! act, a tank that runs dry stops paying at ε, and the run is the coupled model with the law
//! sampled at the rate, to round-off.

use phs_runtime::{ControllerOptions, Faults, Part};
use phs_testkit::joins::CARTESIAN_ON_ARM2;

use crate::support::{arm_plant, cartesian_part, closed_loop, coupled};

/// Every output and budget of a fresh controller fed `rec`'s inputs equals the recorded ones.
fn assert_replays(part: &Part, rate: f64, rec: &phs_runtime::Recording) {
    let mut ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    for (k, (inputs, want)) in rec.inputs.iter().zip(&rec.outputs).enumerate() {
        assert_eq!(ctrl.tick(inputs, &mut out), rec.faults[k], "{rate} Hz, tick {k}: the faults");
        for (i, (a, b)) in out.iter().zip(want).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "{rate} Hz, tick {k}, {}: {a} vs {b}", part.outputs()[i].name);
        }
        assert_eq!(ctrl.budget(), rec.budgets[k], "{rate} Hz, tick {k}: the budget");
    }
}

#[test]
fn a_replay_of_the_arms_measurements_gives_the_commands_bit_for_bit() {
    let plant = arm_plant();
    for (rate, substeps) in [(1000.0, 1), (100.0, 10)] {
        let part = cartesian_part(rate, 1.0);
        let (rec, run) = closed_loop(&CARTESIAN_ON_ARM2, &part, &plant, rate, 3.0, substeps);
        assert!(rec.faults.iter().all(|f| f.is_empty()), "{rate} Hz: {:?}", rec.faults.iter().find(|f| !f.is_empty()));
        assert_replays(&part, rate, &rec);
        // the tip reaches the path's end (0, 0.7) m
        let at = |name: &str| rec.inputs.last().unwrap()[part.input_index(name).unwrap()];
        let (x, y) = (at("x"), at("y"));
        assert!(x.abs() < 1e-2 && (y - 0.7).abs() < 1e-2, "{rate} Hz: the tip at ({x}, {y}) m");
        // the loop is lossless (no gravity, no joint friction, the law's damping paid back into
        // the tank): at every tick the arm's energy (kinetic) and the tank's make the tank's
        // initial 1 J; and the controller's balance holds
        let kinetic = run.trace.column("arm.energy.kinetic").unwrap();
        // (the arm's trace has a row a step, `substeps` a tick)
        let ke = kinetic.iter().step_by(substeps);
        let worst = rec.budgets.iter().zip(ke).map(|(b, ke)| (b.stored + ke - 1.0).abs()).fold(0.0, f64::max);
        eprintln!("{rate} Hz: H_tank + KE within {worst:.1e} J of 1 J");
        assert!(worst < 1e-12, "{rate} Hz: H_tank + KE − 1 J up to {worst:e} J");
        let b = rec.budgets.last().unwrap();
        assert!(
            (b.stored - 1.0 - b.supplied + b.dissipated).abs() < 1e-12,
            "{rate} Hz: the controller's balance {b:?}"
        );
        // the tank paid for the motion, and both limits acted: the stiffness lowered below
        // k_co = 100 N/m (energy) and the damping raised above b_o = 20 N·s/m (power)
        let least = rec.budgets.iter().map(|b| b.stored).fold(f64::INFINITY, f64::min);
        assert!(least < 0.9, "{rate} Hz: the tank's lowest level {least} J");
        let column = |name: &str| -> Vec<f64> {
            let i = part.output_index(name).unwrap();
            rec.outputs.iter().map(|o| o[i]).collect()
        };
        let k_c = column("k_c").into_iter().fold(f64::INFINITY, f64::min);
        let b_max = column("b").into_iter().fold(0.0, f64::max);
        assert!(k_c < 50.0 && b_max > 20.5, "{rate} Hz: k_c down to {k_c} N/m, b up to {b_max} N·s/m");
    }
}

/// A tank of 0.05 J (ε = 0.01 J) runs dry on the way: the gate closes, the tank never goes
/// below ε by more than round-off, and the replay still gives every command bit for bit. A
/// period in which the gate closed is `OVERDRAWN`: the force held over it did more work than
/// the tank paid, and the budget's `unbooked` counts it, so that the tank, the arm and the
/// unbooked work still add up to the tank's initial 0.05 J at every tick.
#[test]
fn a_tank_that_runs_dry_stops_paying_at_epsilon() {
    let plant = arm_plant();
    let rate = 1000.0;
    let part = cartesian_part(rate, 0.05);
    let (rec, run) = closed_loop(&CARTESIAN_ON_ARM2, &part, &plant, rate, 3.0, 1);
    assert_replays(&part, rate, &rec);
    let least = rec.budgets.iter().map(|b| b.stored).fold(f64::INFINITY, f64::min);
    assert!(least > 0.01 - 1e-12 && least < 0.0101, "the tank's lowest level {least} J");
    assert!(
        rec.faults.iter().all(|f| f.contains_only(Faults::OVERDRAWN)),
        "{:?}",
        rec.faults.iter().find(|f| !f.is_empty())
    );
    let overdrawn = rec.faults.iter().filter(|f| f.contains(Faults::OVERDRAWN)).count();
    let kinetic = run.trace.column("arm.energy.kinetic").unwrap();
    let worst =
        rec.budgets.iter().zip(&kinetic).map(|(b, ke)| (b.stored + ke + b.unbooked - 0.05).abs()).fold(0.0, f64::max);
    let b = rec.budgets.last().unwrap();
    eprintln!(
        "a 0.05 J tank: lowest {least} J, {overdrawn} ticks overdrawn, {:.3e} J unbooked; H_tank + KE + unbooked within {worst:.1e} J of 0.05 J",
        b.unbooked
    );
    assert!(overdrawn > 0 && b.unbooked < -1e-4, "{overdrawn} ticks overdrawn, {} J unbooked", b.unbooked);
    assert!(worst < 1e-12, "H_tank + KE + unbooked − 0.05 J up to {worst:e} J");
    assert!((b.stored - 0.05 - b.supplied + b.dissipated).abs() < 1e-12, "the controller's balance {b:?}");
}

#[test]
fn the_arms_sampled_data_run_is_the_coupled_model_sampled_at_the_rate() {
    let plant = arm_plant();
    for rate in [1000.0, 100.0] {
        // one arm step a period: the coupled model's step is the period too
        let (rec, run) = closed_loop(&CARTESIAN_ON_ARM2, &cartesian_part(rate, 1.0), &plant, rate, 3.0, 1);
        let coupled = coupled("arm2_cartesian_tank.toml", rate);
        let tank = coupled.trace.column("ctrl.H_tank").unwrap();
        let mut worst: (f64, f64) = (0.0, 0.0);
        for name in ["arm.tip.x", "arm.tip.y"] {
            let (a, b) = (run.trace.column(name).unwrap(), coupled.trace.column(name).unwrap());
            for k in 0..rec.budgets.len() {
                worst.0 = worst.0.max((a[k] - b[k]).abs());
            }
        }
        for k in 0..rec.budgets.len() {
            worst.1 = worst.1.max((rec.budgets[k].stored - tank[k]).abs());
        }
        eprintln!("{rate} Hz: the tip {:.1e} m, the tank {:.1e} J apart", worst.0, worst.1);
        assert!(worst.0 < 1e-12 && worst.1 < 1e-12, "{rate} Hz: tip {:e} m, tank {:e} J apart", worst.0, worst.1);
    }
}
