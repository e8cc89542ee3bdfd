//! The energy-tank controller part and scenario A's plant, joined at a rate.

use std::path::PathBuf;

use phs_model::Model;
use phs_runtime::{ClosedLoop, Connection, ControllerOptions, Part, Recording};
use phs_solvers::{Method, SimulationResult, Trace};
use phs_testkit::joins::{CARTESIAN_ON_ARM2, TANK_ON_MASS};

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

/// Scenario A closed through the controller at `rate` for `seconds`, the plant stepped
/// `substeps` times a period.
pub fn scenario_a(
    part: &Part,
    plant: &phs_core::Phs,
    rate: f64,
    seconds: f64,
    substeps: usize,
) -> (Recording, SimulationResult<Trace>) {
    let ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
    let connections = Connection::all(TANK_ON_MASS.ports, TANK_ON_MASS.signals);
    let ticks = (seconds * rate).round() as usize;
    let cl =
        ClosedLoop::new(plant, &plant.initial_state(), Method::DiscreteGradient, substeps, ctrl, &connections, ticks)
            .unwrap_or_else(|e| panic!("{e}"));
    let (rec, run) = cl.run();
    (rec, run.unwrap_or_else(|f| panic!("{}", f.error)))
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

/// The 2-link arm's tip closed through the Cartesian controller at `rate` for `seconds`, the
/// arm stepped `substeps` times a period: the tip's force ports, the tip's position, the arm's
/// kinetic energy and the path.
pub fn arm_loop(
    part: &Part,
    plant: &phs_core::Phs,
    rate: f64,
    seconds: f64,
    substeps: usize,
) -> (Recording, SimulationResult<Trace>) {
    let ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
    let connections = Connection::all(CARTESIAN_ON_ARM2.ports, CARTESIAN_ON_ARM2.signals);
    let ticks = (seconds * rate).round() as usize;
    let cl =
        ClosedLoop::new(plant, &plant.initial_state(), Method::DiscreteGradient, substeps, ctrl, &connections, ticks)
            .unwrap_or_else(|e| panic!("{e}"));
    let (rec, run) = cl.run();
    (rec, run.unwrap_or_else(|f| panic!("{}", f.error)))
}
