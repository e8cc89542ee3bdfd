//! The velocity PI part of stateful blocks on scenario A's mass: it tracks its `v_d` with the
//! runtime's signs (the plant driven by minus the port's effort), its budget counts the energy
//! through its port, not what its own source supplies, and the loop is the model in one piece
//! (`pi_part_mass.toml`) sampled at the rate.

use phs_runtime::ControllerOptions;
use phs_testkit::joins::PI_ON_MASS;

use crate::support::{closed_loop, models, plant};

#[test]
fn the_velocity_pi_tracks_its_reference_and_books_its_port() {
    let path = models().join(PI_ON_MASS.part);
    let part = phs_runtime::Part::from_file(&path).unwrap();
    let plant = plant();
    for (rate, substeps) in [(1000.0, 1), (100.0, 10)] {
        let (rec, run) = closed_loop(&PI_ON_MASS, &part, &plant, rate, 3.0, substeps);
        assert!(rec.faults.iter().all(|f| f.is_empty()), "{rate} Hz");
        // v_d is the minimum-jerk reference's value: 0 → 1 over 0.5 s, then 1
        let v = run.trace.column("mass.p").unwrap();
        let v_end = *v.last().unwrap();
        assert!((v_end - 1.0).abs() < 1e-3, "{rate} Hz: v(3 s) = {v_end}");
        // the force on the plant is the signal output F: minus the port's effort
        let (e, f) = (part.output_index("plant.e").unwrap(), part.output_index("F").unwrap());
        assert!(rec.outputs.iter().all(|o| o[e] == -o[f]), "{rate} Hz");
        assert!(rec.outputs.iter().any(|o| o[f] > 1.0), "{rate} Hz: the force pushes forward");
        // what the plant got through its port is what the controller's ports gave, up to the
        // last tick's time (the plant's run goes one period further)
        let b = rec.budgets.last().unwrap();
        let plant_supplied = run.trace.column("supplied").unwrap()[(rec.budgets.len() - 1) * substeps];
        eprintln!("{rate} Hz: v(3 s) = {v_end}, to the plant {plant_supplied} J, the ports {} J", b.supplied);
        assert!(plant_supplied > 0.4, "{rate} Hz: {plant_supplied} J");
        assert!((plant_supplied + b.supplied).abs() < 1e-9 * plant_supplied, "{rate} Hz: {b:?} vs {plant_supplied} J");
        // and it is the part on the mass in one model (pi_part_mass.toml), sampled at the rate
        let model = phs_model::Model::from_file(&models().join("pi_part_mass.toml")).unwrap();
        let sys = model.compile().unwrap();
        let opts = phs_solvers::SimulationOptions {
            mode: phs_solvers::SignalMode::Sampled { rate },
            ..phs_solvers::SimulationOptions::new(phs_solvers::Method::DiscreteGradient, 1.0 / rate, 3.0)
        };
        let one = phs_solvers::simulate(&sys, &sys.initial_state(), opts).unwrap_or_else(|f| panic!("{}", f.error));
        let p_one = one.trace.column("mass.p").unwrap();
        let worst = (0..rec.budgets.len()).map(|k| (v[k * substeps] - p_one[k]).abs()).fold(0.0, f64::max);
        eprintln!("{rate} Hz: the momentum {worst:.1e} kg·m/s from the model in one piece");
        assert!(worst < 1e-12, "{rate} Hz: {worst:e}");
    }
}

#[test]
fn a_controller_refuses_what_it_cannot_tick() {
    let part = crate::support::tank_part(1000.0);
    for n in [0, phs_runtime::MAX_ITERATIONS + 1] {
        let e = part.controller(ControllerOptions { max_iterations: n, ..ControllerOptions::at(1000.0) }).unwrap_err();
        assert!(e.to_string().contains(&format!("max_iterations = {n}: must be 1 to 1000")), "{e}");
    }
    assert!(part.controller(ControllerOptions { max_iterations: 1000, ..ControllerOptions::at(1000.0) }).is_ok());
    for m in [phs_solvers::Method::Euler, phs_solvers::Method::Rk4] {
        let e = part.controller(ControllerOptions { method: Some(m), ..ControllerOptions::at(1000.0) }).unwrap_err();
        assert!(e.to_string().contains("does not keep this part's energy balance"), "{e}");
    }
    // a closed model has nothing to measure
    let closed = phs_runtime::Part::from_file(&models().join("energy_tank_a.toml")).unwrap();
    let e = closed.controller(ControllerOptions::at(1000.0)).unwrap_err();
    assert!(e.to_string().contains("no open power port"), "{e}");
}

#[test]
fn the_budget_before_the_first_tick_is_the_parts_initial_energy() {
    let part = crate::support::tank_part(1000.0);
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let b = ctrl.budget();
    assert!((b.stored - 6.0).abs() < 1e-12 && b.ticks == 0 && b.supplied == 0.0, "{b:?}");
    let mut out = vec![0.0; part.outputs().len()];
    ctrl.tick(&[0.0, 0.0, 0.1], &mut out);
    ctrl.tick(&[0.1, 1e-4, 0.1], &mut out);
    ctrl.reset().unwrap();
    assert_eq!(ctrl.budget(), b);
}
