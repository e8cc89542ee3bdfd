//! The paper's reference scenarios for the energy-tank controller (Tadele, de Vries and
//! Stramigioli 2014), shared by `examples/energy_tank.rs`, the tests and the book.
//!
//! A 1 kg mass (`mass`, on the junction `v`) driven by a controller part (`ctrl`): the
//! [`EnergyTankController`](phs_elements::EnergyTankController) or, for comparison, the constant
//! [`ImpedanceController`](phs_elements::ImpedanceController).
//! Scenario A of the book's chapter on the paper (`book/src/paper.md`): `k_co = 100 N/m`,
//! `b_o = 20 N·s/m`, `E_max = 6 J`, `P_cmax = 4 W`, a minimum-jerk move 0 → 1 m in 0.5 s,
//! `H_tank(0) = 6 J`, `ε = 0.01 J`, 3 s.
//!
//! The module is split by facet; every item is re-exported here (the trace's column names are
//! the module [`column`](mod@column)):
//!
//! * this file: the [`Scenario`]s, the [`Controller`] choice and the [`RunOptions`];
//! * `closed_loop.rs`: the reference scenarios' closed loop, the controller part and the names
//!   of the loop's quantities ([`LoopNames`], [`WorldNames`]);
//! * `error.rs`: the [`RunError`] of a run (of a reference scenario or an experiment);
//! * `column.rs` and `paper_trace.rs`: the paper trace's columns ([`COLUMNS`]) and its
//!   [`Summary`], derived from the simulation's trace ([`paper_trace`]);
//! * `run.rs`: [`build_closed_loop`] (the reference loop or an experiment's world), [`run`] and its
//!   [`TankRun`].
//!
//! The experiments ([`crate::experiments`]) build on this module's closed loop and error and are
//! called from `run.rs` and `paper_trace.rs` only, so the files import each other without a loop.
//! * `figures.rs`: the output files and the layout of the paper's Figs. 3 and 4
//!   ([`TankRun::write_outputs`]).

mod closed_loop;
pub mod column;
mod error;
mod figures;
mod paper_trace;
mod run;

pub(crate) use closed_loop::state_of;
pub use closed_loop::{CONTROLLER, ClosedLoop, ControllerNames, LoopNames, WorldNames, controller, controller_part};
pub use error::RunError;
pub use paper_trace::{COLUMNS, Summary, paper_trace};
pub use run::{TankRun, build_closed_loop, closed_loop, run};

use std::fmt;
use std::str::FromStr;

use phs_elements::{DamperEnergy, Profile, TankParams};
use phs_solvers::{Method, SignalMode};
use serde::Serialize;

/// Link inertia of the paper's experiments (kg·m²).
pub const LINK_INERTIA: f64 = 0.0069;

/// Smooth-gate width (J) of the scenarios in which the tank runs low: at least `dt·P_cmax/2`
/// for `dt` up to 5 ms, so that the tank never falls below `ε` (the paper's hard gate would
/// undershoot by up to `dt·P/2`).
pub const SMOOTH_GATE: f64 = 0.01;

/// The shipped scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// Scenario A: minimum-jerk move, the power limit binds first, then the energy limit.
    #[default]
    A,
    /// A 1 m step in `x_d`: the energy limit binds from `t = 0`.
    Step,
    /// A small tank (`H_tank(0) = 0.3 J`, `ε = 0.05 J`): the empty-tank gate engages
    /// (smooth, width [`SMOOTH_GATE`]).
    SmallTank,
    /// The damping energy is lost instead of returned to the tank: the tank runs dry
    /// (smooth gate, width [`SMOOTH_GATE`]).
    DamperLost,
    /// The paper's experiment 1: free motion of a rotational joint (see [`crate::experiments`]).
    Exp1,
    /// Experiment 1 with viscous and smoothed Coulomb joint friction.
    Exp1Friction,
    /// The paper's experiment 2: a soft obstacle at 0.6 rad, then a human push.
    Exp2,
    /// A head impact: scenario A's plant and controller hit a head on a neck.
    Head,
}

impl Scenario {
    /// Every scenario.
    pub const ALL: [Scenario; 8] = [
        Scenario::A,
        Scenario::Step,
        Scenario::SmallTank,
        Scenario::DamperLost,
        Scenario::Exp1,
        Scenario::Exp1Friction,
        Scenario::Exp2,
        Scenario::Head,
    ];

    /// The experiments of [`crate::experiments`] (with obstacles, friction, a head), as
    /// opposed to the reference scenarios on the 1 kg mass.
    pub fn is_experiment(self) -> bool {
        matches!(self, Scenario::Exp1 | Scenario::Exp1Friction | Scenario::Exp2 | Scenario::Head)
    }

    /// The default simulated time (s).
    pub fn t_end(self) -> f64 {
        match self {
            Scenario::Exp1 | Scenario::Exp1Friction => 4.0,
            Scenario::Exp2 => 6.0,
            Scenario::Head => 2.0,
            _ => 3.0,
        }
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::A => "a",
            Scenario::Step => "step",
            Scenario::SmallTank => "small-tank",
            Scenario::DamperLost => "damper-lost",
            Scenario::Exp1 => "exp1",
            Scenario::Exp1Friction => "exp1-friction",
            Scenario::Exp2 => "exp2",
            Scenario::Head => "head",
        }
    }

    /// The controller parameters of the scenario.
    pub fn params(self) -> TankParams {
        let base = TankParams::default();
        match self {
            Scenario::A => base,
            Scenario::Step => TankParams { reference: Profile::step(0.0, 1.0), ..base },
            Scenario::SmallTank => {
                TankParams { initial_tank_energy: 0.3, epsilon: 0.05, gate_width: SMOOTH_GATE, ..base }
            }
            Scenario::DamperLost => TankParams { damper: DamperEnergy::Lost, gate_width: SMOOTH_GATE, ..base },
            Scenario::Exp1 | Scenario::Exp1Friction | Scenario::Exp2 | Scenario::Head => experiment_params(self),
        }
    }
}

/// The controller parameters of the paper's experiments (scenario A's for `head`).
fn experiment_params(s: Scenario) -> TankParams {
    let exp1 = TankParams {
        stiffness: 3.5,
        damping: 0.17,
        energy_limit: 0.05,
        power_limit: 0.1,
        epsilon: 0.001,
        initial_tank_energy: 0.05,
        plant_inertia: LINK_INERTIA,
        reference: Profile::minimum_jerk(0.0, 1.0, 0.5),
        ..TankParams::default()
    };
    match s {
        Scenario::Exp2 => TankParams { energy_limit: 0.075, power_limit: 0.15, initial_tank_energy: 0.075, ..exp1 },
        Scenario::Head => TankParams::default(),
        _ => exp1,
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scenario {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Scenario::ALL.into_iter().find(|x| x.name() == s).ok_or_else(|| {
            format!(
                "unknown scenario '{s}'; expected one of: a, step, small-tank, damper-lost, exp1, exp1-friction, \
                     exp2, head"
            )
        })
    }
}

/// Which controller drives the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Controller {
    /// The energy- and power-limited tank controller.
    #[default]
    Tank,
    /// The constant-parameter impedance controller (no tank, no limits).
    Constant,
}

impl Controller {
    /// The command-line name (`tank`, `constant`), which [`FromStr`] parses.
    pub fn name(self) -> &'static str {
        match self {
            Controller::Tank => "tank",
            Controller::Constant => "constant",
        }
    }
}

impl FromStr for Controller {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Controller::Tank, Controller::Constant]
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| format!("unknown controller '{s}'; expected tank or constant"))
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Scenario.
    pub scenario: Scenario,
    /// Controller parameters (by default those of the scenario).
    pub params: TankParams,
    /// Controller.
    pub controller: Controller,
    /// Integrator.
    pub method: Method,
    /// Continuous or sampled (with its rate).
    pub mode: SignalMode,
    /// Step (s).
    pub dt: f64,
    /// End time (s).
    pub t_end: f64,
}

impl RunOptions {
    /// The scenario with its parameters, the discrete gradient at 1 ms, continuous mode, for
    /// the scenario's [`t_end`](Scenario::t_end) (3 s for the reference scenarios).
    pub fn new(scenario: Scenario) -> Self {
        Self {
            scenario,
            params: scenario.params(),
            controller: Controller::Tank,
            method: Method::DiscreteGradient,
            mode: SignalMode::Continuous,
            dt: 1e-3,
            t_end: scenario.t_end(),
        }
    }
}
