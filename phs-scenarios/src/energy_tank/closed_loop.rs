//! The closed loop of a scenario: the plant and the controller part, and the names of the
//! quantities the trace and ledger readers use.

use phs_core::{BondGraph, ElementId, PhsError};
use phs_elements::controllers::{ImpedanceHandle, ImpedanceLaw, TankHandle};
use phs_elements::{ContactHandle, EnergyTankController, HeadHandle, ImpedanceController, Mass};

use super::{Controller, RunOptions};

/// The instance name of the controller part in every closed loop.
pub const CONTROLLER: &str = "ctrl";

/// The controller's quantities, named as the compiled closed loop calls them (from the
/// part's handle, placed at [`CONTROLLER`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerNames {
    /// The energy-tank controller.
    Tank(Box<TankHandle>),
    /// The constant impedance controller.
    Constant(ImpedanceHandle),
}

impl ControllerNames {
    /// The names when the part is embedded as `instance`.
    pub fn at(&self, instance: &str) -> Self {
        match self {
            ControllerNames::Tank(h) => ControllerNames::Tank(Box::new(h.at(instance))),
            ControllerNames::Constant(h) => ControllerNames::Constant(h.at(instance)),
        }
    }
    /// The plant position the controller integrates.
    pub fn position(&self) -> &str {
        match self {
            ControllerNames::Tank(h) => &h.position,
            ControllerNames::Constant(h) => &h.position,
        }
    }
}

/// What the trace and ledger readers need to know about a closed loop, from the parts that
/// built it: no reader spells a column name.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopNames {
    /// The plant's momentum state.
    pub plant: String,
    /// The controller's instance path.
    pub controller_instance: String,
    /// The controller's quantities.
    pub controller: ControllerNames,
    /// The experiment's world (friction, obstacle, push, head), empty for the reference
    /// scenarios.
    pub world: WorldNames,
}

/// A closed loop and the names of its quantities.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// The graph.
    pub graph: BondGraph,
    /// Its names.
    pub names: LoopNames,
}

/// The names of an experiment's world, from the elements and parts that built it (empty for
/// the reference scenarios).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WorldNames {
    /// `exp1-friction`: the joint friction (a dissipator).
    pub friction: Option<String>,
    /// `exp2`: the obstacle's instance path and its quantities.
    pub obstacle: Option<(String, ContactHandle)>,
    /// `exp2`: the human push (an effort source element).
    pub push: Option<String>,
    /// `head`: the robot–head contact's quantities.
    pub contact: Option<ContactHandle>,
    /// `head`: the head's instance path and its states.
    pub head: Option<(String, HeadHandle)>,
}

/// The reference scenarios' closed loop: the plant mass on the junction `v` and the controller
/// part (the experiments build theirs in [`crate::experiments::closed_loop`]; [`build_closed_loop`]
/// chooses).
///
/// [`build_closed_loop`]: super::build_closed_loop
pub(crate) fn reference_loop(opts: &RunOptions) -> Result<ClosedLoop, PhsError> {
    let p = &opts.params;
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let mass = g.add("mass", Mass::new(p.plant_inertia))?;
    g.bond(v, mass)?;
    let plant = state_of(&g, mass)?;
    let (part, controller) = controller(opts)?;
    let c = g.add_subsystem(CONTROLLER, part)?;
    g.bond(v, g.port_named(c, "plant")?)?;
    let names = LoopNames {
        plant,
        controller_instance: CONTROLLER.to_owned(),
        controller: controller.at(CONTROLLER),
        world: WorldNames::default(),
    };
    Ok(ClosedLoop { graph: g, names })
}

/// The compiled name of the state of `element` in `g`.
pub(crate) fn state_of(g: &BondGraph, element: ElementId) -> Result<String, PhsError> {
    g.state_name(element, 0)
        .ok_or_else(|| PhsError::UnknownElement { name: format!("{} (a state)", g.name(element).unwrap_or("?")) })
}

/// The controller part of `opts` (tank or constant), with its port `plant`.
pub fn controller_part(opts: &RunOptions) -> Result<BondGraph, PhsError> {
    controller(opts).map(|(g, _)| g)
}

/// The controller part of `opts` and its quantities (relative to the part).
pub fn controller(opts: &RunOptions) -> Result<(BondGraph, ControllerNames), PhsError> {
    let p = &opts.params;
    Ok(match opts.controller {
        Controller::Tank => {
            let part = EnergyTankController::new(p.clone()).part()?;
            (part.graph, ControllerNames::Tank(Box::new(part.handle)))
        }
        Controller::Constant => {
            let part =
                ImpedanceController { law: ImpedanceLaw::from(p), initial_position: p.initial_position }.part()?;
            (part.graph, ControllerNames::Constant(part.handle))
        }
    })
}
