//! The runtime's example loops (the energy-tank parts on their plants), joined at a rate, and
//! the coupled models they are compared with.

use std::path::PathBuf;

use phs_model::Model;
use phs_runtime::{ClosedLoop, Connection, ControllerOptions, Part, Recording};
use phs_solvers::{Method, SignalMode, Simulation, SimulationOptions, SimulationResult, Trace};
use phs_testkit::joins::{CARTESIAN_ON_ARM2, Joins, TANK_ON_MASS};

pub fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/models")
}

/// The energy-tank controller part with its law sampled at `rate`.
pub fn tank_part(rate: f64) -> Part {
    Part::from_file_with(&models().join(TANK_ON_MASS.part), &[("law_rate", rate)]).unwrap_or_else(|e| panic!("{e}"))
}

pub fn plant() -> phs_core::Phs {
    Model::from_file(&models().join(TANK_ON_MASS.plant)).unwrap_or_else(|e| panic!("{e}")).compile().unwrap()
}

/// `part` on `plant`, joined as `joins` says, at `rate` for `seconds`, the plant stepped
/// `substeps` times a period.
pub fn closed_loop(
    joins: &Joins,
    part: &Part,
    plant: &phs_core::Phs,
    rate: f64,
    seconds: f64,
    substeps: usize,
) -> (Recording, SimulationResult<Trace>) {
    let ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
    let connections = Connection::all(joins.ports, joins.signals);
    let ticks = (seconds * rate).round() as usize;
    let cl =
        ClosedLoop::new(plant, &plant.initial_state(), Method::DiscreteGradient, substeps, ctrl, &connections, ticks)
            .unwrap_or_else(|e| panic!("{e}"));
    let (rec, run) = cl.run();
    (rec, run.unwrap_or_else(|f| panic!("{}", f.error)))
}

/// Scenario A closed through the 1-DOF tank part (see [`closed_loop`]).
pub fn scenario_a(
    part: &Part,
    plant: &phs_core::Phs,
    rate: f64,
    seconds: f64,
    substeps: usize,
) -> (Recording, SimulationResult<Trace>) {
    closed_loop(&TANK_ON_MASS, part, plant, rate, seconds, substeps)
}

/// The coupled model `file` (plant and controller in one model, under `examples/models/`) with
/// its `ctrl.law_rate` and its blocks sampled at `rate`, stepped once a period for 3 s.
pub fn coupled(file: &str, rate: f64) -> SimulationResult {
    let mut model = Model::from_file(&models().join(file)).unwrap_or_else(|d| panic!("{d}"));
    model.set("ctrl.law_rate", rate).unwrap();
    let sys = model.compile().unwrap();
    let opts = SimulationOptions {
        mode: SignalMode::Sampled { rate },
        ..SimulationOptions::new(Method::DiscreteGradient, 1.0 / rate, 3.0)
    };
    Simulation::new(&sys, &sys.initial_state(), opts).unwrap().run().unwrap_or_else(|f| panic!("{}", f.error))
}

/// The Cartesian energy-tank controller part with its law sampled at `rate` and a tank of `h0`
/// joules (its other parameters' defaults are `arm2_cartesian_tank.toml`'s values).
pub fn cartesian_part(rate: f64, h0: f64) -> Part {
    Part::from_file_with(&models().join(CARTESIAN_ON_ARM2.part), &[("law_rate", rate), ("H0", h0)])
        .unwrap_or_else(|e| panic!("{e}"))
}

pub fn arm_plant() -> phs_core::Phs {
    Model::from_file(&models().join(CARTESIAN_ON_ARM2.plant)).unwrap_or_else(|e| panic!("{e}")).compile().unwrap()
}
