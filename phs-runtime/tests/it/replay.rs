//! The measurements of a sampled-data run, fed to a fresh controller, give that run's commands
//! bit for bit; the run's energy balances across the interface; and it is the coupled model
//! (tank_part_mass.toml with the law sampled at the rate) to round-off.

use phs_runtime::ControllerOptions;

use crate::support::{coupled, plant, scenario_a, tank_part};

#[test]
fn a_replay_of_the_measurements_gives_the_commands_bit_for_bit() {
    let plant = plant();
    for (rate, substeps) in [(1000.0, 1), (100.0, 10)] {
        let part = tank_part(rate);
        let (rec, run) = scenario_a(&part, &plant, rate, 3.0, substeps);
        assert!(rec.faults.iter().all(|f| f.is_empty()), "{rate} Hz: {:?}", rec.faults.iter().find(|f| !f.is_empty()));
        let mut ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
        let mut out = vec![0.0; part.outputs().len()];
        for (k, (inputs, want)) in rec.inputs.iter().zip(&rec.outputs).enumerate() {
            let faults = ctrl.tick(inputs, &mut out);
            assert!(faults.is_empty());
            for (i, (a, b)) in out.iter().zip(want).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "{rate} Hz, tick {k}, {}: {a} vs {b}", part.outputs()[i].name);
            }
            assert_eq!(ctrl.budget(), rec.budgets[k], "{rate} Hz, tick {k}: the budget");
        }
        // the target is reached, and every joule that left the tank reached the plant
        let x = rec.inputs.last().unwrap()[part.input_index("plant.f.integral").unwrap()];
        assert!((x - 1.0).abs() < 1e-2, "{rate} Hz: x(3 s) = {x}");
        let b = rec.budgets.last().unwrap();
        let plant_supplied = run.ledger.total_supplied();
        assert!(
            (plant_supplied + b.supplied).abs() < 1e-12,
            "{rate} Hz: plant {plant_supplied} J, controller {} J",
            b.supplied
        );
        assert!(
            (b.stored - 6.0 - b.supplied + b.dissipated).abs() < 1e-12,
            "{rate} Hz: the controller's balance {b:?}"
        );
    }
}

#[test]
fn the_sampled_data_run_is_the_coupled_model_sampled_at_the_rate() {
    let plant = plant();
    for rate in [1000.0, 100.0] {
        let part = tank_part(rate);
        let (rec, run) = scenario_a(&part, &plant, rate, 3.0, 1);
        // the coupled model: plant and controller in one step, the law sampled at the rate
        let coupled = coupled("tank_part_mass.toml", rate);
        let (p_cosim, p_coupled) = (run.trace.column("mass.p").unwrap(), coupled.trace.column("mass.p").unwrap());
        let s = coupled.trace.column("ctrl.tank.s").unwrap();
        let mut worst: (f64, f64) = (0.0, 0.0);
        for k in 0..rec.budgets.len() {
            worst.0 = worst.0.max((p_cosim[k] - p_coupled[k]).abs());
            worst.1 = worst.1.max((rec.budgets[k].stored - 0.5 * s[k] * s[k]).abs());
        }
        eprintln!("{rate} Hz: the momentum {:.1e} kg·m/s, the tank {:.1e} J apart", worst.0, worst.1);
        assert!(
            worst.0 < 1e-12 && worst.1 < 1e-12,
            "{rate} Hz: momentum {:e} kg·m/s, tank {:e} J apart",
            worst.0,
            worst.1
        );
    }
}

/// A controller borrows nothing: it outlives the part it was made from and runs on a thread of
/// its own (a robot's control thread), with the same commands bit for bit.
#[test]
fn a_controller_outlives_its_part_and_runs_on_another_thread() {
    let (rate, plant) = (100.0, plant());
    let part = tank_part(rate);
    let (rec, _) = scenario_a(&part, &plant, rate, 1.0, 1);
    let names = part.output_names().iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
    let mut ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
    drop(part);
    let inputs = rec.inputs.clone();
    let (outputs, budgets) = std::thread::spawn(move || {
        let mut out = vec![0.0; ctrl.part().outputs().len()];
        let mut outputs = Vec::new();
        let mut budgets = Vec::new();
        for i in &inputs {
            assert!(ctrl.tick(i, &mut out).is_empty());
            outputs.push(out.clone());
            budgets.push(ctrl.budget());
        }
        (outputs, budgets)
    })
    .join()
    .unwrap();
    assert_eq!(outputs.len(), rec.outputs.len());
    for (k, (got, want)) in outputs.iter().zip(&rec.outputs).enumerate() {
        for (i, (a, b)) in got.iter().zip(want).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "tick {k}, {}: {a} vs {b}", names[i]);
        }
        assert_eq!(budgets[k], rec.budgets[k], "tick {k}");
    }
}
