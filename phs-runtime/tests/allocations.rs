//! A tick allocates nothing: the energy-tank controller ticked through scenario A's
//! measurements (recorded first), every tick counted on this thread (the harness's other
//! threads allocate when they like and are not counted).

use std::path::PathBuf;

use phs_runtime::{ClosedLoop, Connection, ControllerOptions, Part, Recording};
use phs_solvers::Method;
use phs_testkit::joins::{CARTESIAN_ON_ARM2, Joins, TANK_ON_MASS};
use phs_testkit::measure::{ThreadCountingAllocator, allocations_in};

#[global_allocator]
static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;

/// The part of `joins` (its law sampled at 1 kHz) and what its closed loop recorded over
/// `ticks` ticks: the measurements the counted ticks are fed.
fn recorded(joins: &Joins, ticks: usize) -> (Part, Recording) {
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/models");
    let part = Part::from_file_with(&models.join(joins.part), &[("law_rate", 1000.0)]).unwrap();
    let plant = phs_model::Model::from_file(&models.join(joins.plant)).unwrap().compile().unwrap();
    let connections = Connection::all(joins.ports, joins.signals);
    let ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let cl = ClosedLoop::new(&plant, &plant.initial_state(), Method::DiscreteGradient, 1, ctrl, &connections, ticks)
        .unwrap();
    let (rec, run) = cl.run();
    run.unwrap();
    (part, rec)
}

#[test]
fn ticks_do_not_allocate() {
    let (part, rec) = recorded(&TANK_ON_MASS, 1500);
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    // a second controller, commanding 10 N after a tick and a step, for the failure's path
    let mut failing = part.controller(ControllerOptions::at(1000.0)).unwrap();
    for _ in 0..2 {
        assert!(failing.tick(&[0.0, 0.0, 0.1], &mut out).is_empty());
    }
    let (faults, n) = allocations_in(|| {
        let mut any = 0;
        for inputs in &rec.inputs {
            any |= ctrl.tick(inputs, &mut out).bits();
            // the budget and a storage's energy, as a robot's log reads them each tick
            let _ = (ctrl.budget(), ctrl.storage_energy(1));
        }
        // and a non-finite measurement's path
        any |= ctrl.tick(&[f64::NAN, 0.0, 0.0], &mut out).bits();
        any
    });
    assert_eq!(faults, 1, "the non-finite input was met");
    assert_eq!(n, 0, "{n} allocations in {} ticks", rec.inputs.len() + 1);
    // the tick whose step fails (10 N held while the port moves 10³⁰⁰ m in a millisecond: the
    // tank cannot pay it) keeps its error, whose message names the element: that allocates,
    // once; the latched ticks after it do not
    let (fault, n) = allocations_in(|| failing.tick(&[0.0, 1e300, 0.1], &mut out));
    assert!(fault.contains(phs_runtime::Faults::STEP_FAILED) && n <= 4, "{fault:?}: {n} allocations");
    let (fault, n) = allocations_in(|| failing.tick(&[0.0, 0.0, 0.1], &mut out));
    assert_eq!((fault, n), (phs_runtime::Faults::LATCHED, 0));
}

/// The Cartesian energy-tank controller (`parts/cartesian_tank_controller.toml`) ticked through
/// the 2-link arm's measurements: no allocation either.
#[test]
fn cartesian_ticks_do_not_allocate() {
    let (part, rec) = recorded(&CARTESIAN_ON_ARM2, 1000);
    let mut ctrl = part.controller(ControllerOptions::at(1000.0)).unwrap();
    let mut out = vec![0.0; part.outputs().len()];
    let (faults, n) = allocations_in(|| {
        let mut any = 0;
        for inputs in &rec.inputs {
            any |= ctrl.tick(inputs, &mut out).bits();
            let _ = ctrl.budget();
        }
        any
    });
    assert_eq!(faults, 0);
    assert_eq!(n, 0, "{n} allocations in {} ticks", rec.inputs.len());
}
