//! The Cartesian energy-tank controller (`parts/cartesian_tank_controller.toml`) on the 2-link
//! arm of `arm2_cartesian_tank.toml` (`runtime/arm2_plant.toml`), run apart: a replay of the
//! measurements gives the commands bit for bit, the loop is lossless at every tick, and
//! the run is the coupled model with the law sampled at the rate, to round-off.

use phs_model::Model;
use phs_runtime::ControllerOptions;
use phs_solvers::{Method, SignalMode, Simulation, SimulationOptions};

use crate::support::{arm_loop, arm_plant, cartesian_part};

#[test]
fn a_replay_of_the_arms_measurements_gives_the_commands_bit_for_bit() {
    let plant = arm_plant();
    for (rate, substeps) in [(1000.0, 1), (100.0, 10)] {
        let part = cartesian_part(rate);
        let (rec, run) = arm_loop(&part, &plant, rate, 3.0, substeps);
        assert!(rec.faults.iter().all(|f| f.is_empty()), "{rate} Hz: {:?}", rec.faults.iter().find(|f| !f.is_empty()));
        let mut ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
        let mut out = vec![0.0; part.outputs().len()];
        for (k, (inputs, want)) in rec.inputs.iter().zip(&rec.outputs).enumerate() {
            assert!(ctrl.tick(inputs, &mut out).is_empty());
            for (i, (a, b)) in out.iter().zip(want).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "{rate} Hz, tick {k}, {}: {a} vs {b}", part.outputs()[i].name);
            }
            assert_eq!(ctrl.budget(), rec.budgets[k], "{rate} Hz, tick {k}: the budget");
        }
        // the tip reaches the path's end (0, 0.7) m
        let at = |name: &str| rec.inputs.last().unwrap()[part.input_index(name).unwrap()];
        let (x, y) = (at("x"), at("y"));
        assert!(x.abs() < 1e-2 && (y - 0.7).abs() < 1e-2, "{rate} Hz: the tip at ({x}, {y}) m");
        // the loop is lossless: at every tick the arm's energy (kinetic: no gravity) and the
        // tank's make the tank's first 1 J; and the controller's balance holds
        let kinetic = run.trace.column("arm.energy.kinetic").unwrap();
        // (the arm's trace has a row a step, `substeps` a tick)
        let ke = kinetic.iter().step_by(substeps);
        let worst = rec.budgets.iter().zip(ke).map(|(b, ke)| (b.stored + ke - 1.0).abs()).fold(0.0, f64::max);
        // measured: 6.4e-15 J at 1 kHz, 5.3e-15 J at 100 Hz
        assert!(worst < 1e-12, "{rate} Hz: H_tank + KE − 1 J up to {worst:e} J");
        let b = rec.budgets.last().unwrap();
        assert!(
            (b.stored - 1.0 - b.supplied + b.dissipated).abs() < 1e-12,
            "{rate} Hz: the controller's balance {b:?}"
        );
        // the tank gave energy to the arm on the way, and the power limit was met
        let least = rec.budgets.iter().map(|b| b.stored).fold(f64::INFINITY, f64::min);
        assert!(least < 0.99, "{rate} Hz: the tank's lowest level {least} J");
        let p_c = part.output_index("P_c").unwrap();
        let most = rec.outputs.iter().map(|o| o[p_c]).fold(f64::NEG_INFINITY, f64::max);
        assert!(most <= 1.0 + 1e-9, "{rate} Hz: P_c up to {most} W");
    }
}

#[test]
fn the_arms_sampled_data_run_is_the_coupled_model_sampled_at_the_rate() {
    let plant = arm_plant();
    for rate in [1000.0, 100.0] {
        let (rec, run) = arm_loop(&cartesian_part(rate), &plant, rate, 3.0, 1);
        let fixture =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/arm2_cartesian_tank_sampled.toml");
        let mut model = Model::from_file(&fixture).unwrap_or_else(|d| panic!("{d}"));
        model.set("law_rate", rate).unwrap();
        let sys = model.compile().unwrap();
        let opts = SimulationOptions {
            mode: SignalMode::Sampled { rate },
            ..SimulationOptions::new(Method::DiscreteGradient, 1.0 / rate, 3.0)
        };
        let coupled =
            Simulation::new(&sys, &sys.initial_state(), opts).unwrap().run().unwrap_or_else(|f| panic!("{}", f.error));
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
        // measured: 8.3e-16 m and 5.1e-15 J at 1 kHz, 2.8e-16 m and 6.7e-16 J at 100 Hz
        assert!(worst.0 < 1e-12 && worst.1 < 1e-12, "{rate} Hz: tip {:e} m, tank {:e} J apart", worst.0, worst.1);
    }
}
