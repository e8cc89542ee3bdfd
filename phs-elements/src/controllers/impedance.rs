//! The constant-parameter impedance controller `F = k (x_d − x) − b ẋ`, applied by a force
//! source: no tank and no limits. Its energy comes from outside (the ledger books it as
//! supplied through `actuator.e`); it is the baseline of the paper's Fig. 8.

use phs_core::{BondGraph, Measure, PhsError, SignalBlock, SignalContext, SignalError, TimeFunction, Variable};

use super::handle::{ImpedanceHandle, PartGraph, signal_of, state_of};
use crate::controllers::TankParams;
use crate::profile::Profile;
use crate::registry::{Build, FieldError, NONE, TypeDecl, opt, profile, req};
use crate::sources::ModulatedEffortSource;
use crate::storage::Displacement;

/// `F = k (x_d(t) − x) − b v`; inputs `x`, `v`; outputs `F`, `x_d`, `x_e`.
#[derive(Debug, Clone)]
pub struct ImpedanceLaw {
    /// Stiffness.
    pub stiffness: f64,
    /// Damping.
    pub damping: f64,
    /// `x_d(t)`.
    pub reference: Profile,
}

impl SignalBlock for ImpedanceLaw {
    fn inputs(&self) -> Vec<String> {
        vec!["x".into(), "v".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["F".into(), "x_d".into(), "x_e".into()]
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        let l = self.at(ctx.time, ctx.inputs[0], ctx.inputs[1]);
        out[0] = l.force;
        out[1] = l.reference;
        out[2] = l.error;
        Ok(())
    }
}

/// The constant controller the tank controller is compared with: its nominal stiffness `k_co`,
/// damping `b_o` and reference, without tank or limits.
impl From<&TankParams> for ImpedanceLaw {
    fn from(p: &TankParams) -> Self {
        ImpedanceLaw { stiffness: p.stiffness, damping: p.damping, reference: p.reference.clone() }
    }
}

/// The values of the [`ImpedanceLaw`] at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceOutputs {
    /// `F = k x_e − b v`.
    pub force: f64,
    /// `x_d(t)`.
    pub reference: f64,
    /// `x_e = x_d − x`.
    pub error: f64,
}

impl ImpedanceLaw {
    /// The law at time `t`, position `x` and velocity `v`: the one formula of the block and of
    /// whoever recomputes it from a trace (`phs_scenarios::energy_tank`'s paper columns).
    pub fn at(&self, t: f64, x: f64, v: f64) -> ImpedanceOutputs {
        let reference = self.reference.value(t);
        let error = reference - x;
        ImpedanceOutputs { force: self.stiffness * error - self.damping * v, reference, error }
    }
}

/// The impedance controller as a subsystem with the port `plant`: `v` (1-junction),
/// `position`, an `actuator` (MSe) and the block `law`.
#[derive(Debug, Clone)]
pub struct ImpedanceController {
    /// The law.
    pub law: ImpedanceLaw,
    /// The plant's initial position.
    pub initial_position: f64,
}

impl ImpedanceController {
    /// The subsystem graph.
    pub fn graph(&self) -> Result<BondGraph, PhsError> {
        self.part().map(|p| p.graph)
    }

    /// The subsystem graph and the [`ImpedanceHandle`] naming its states and signals.
    pub fn part(&self) -> Result<PartGraph<ImpedanceHandle>, PhsError> {
        let mut g = BondGraph::new();
        let port = g.add_port("plant", Variable::Flow)?;
        let v = g.add_one("v")?;
        let position = g.add("position", Displacement::new(self.initial_position))?;
        let actuator = g.add("actuator", ModulatedEffortSource)?;
        g.bond(port, v)?;
        g.bond(v, position)?;
        g.bond(actuator, v)?;
        let law = g.add_block("law", self.law.clone())?;
        g.link(Measure::state(position), law, "x")?;
        g.link(Measure::flow(v), law, "v")?;
        g.link(Measure::output(law, "F"), actuator, "value")?;
        let handle = ImpedanceHandle {
            position: state_of(&g, position)?,
            force: signal_of(&g, law, "F")?,
            x_d: signal_of(&g, law, "x_d")?,
            x_e: signal_of(&g, law, "x_e")?,
        };
        Ok(PartGraph { graph: g, handle })
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// The constant impedance controller part of model files.
pub(crate) const TYPES: &[TypeDecl] = &[TypeDecl {
    name: "impedance_controller",
    summary: "constant-parameter impedance controller F = k (x_d − x) − b ẋ as one part",
    fields: &[
        req("stiffness", "N/m or N·m/rad", "stiffness k"),
        req("damping", "N·s/m or N·m·s/rad", "damping b"),
        profile("reference", "m or rad"),
        opt("initial_position", "m or rad", "0", "the plant's initial position"),
    ],
    ports: &["plant"],
    inputs: NONE,
    outputs: &["*"],
    states: &["position.q"],
    example: "stiffness = 100.0\ndamping = 20.0\nreference = 1.0",
    build: Build::Element(|r, g| {
        // the controller itself takes any gains; an active law is not a model value
        let gain = |key: &str, what: &str| {
            FieldError::check_with(key, r.num(key)?, |v| phs_core::ParameterViolation::non_negative(what, v))
        };
        let c = ImpedanceController {
            law: ImpedanceLaw {
                stiffness: gain("stiffness", "stiffness k [N/m]")?,
                damping: gain("damping", "damping b [N·s/m]")?,
                reference: r.profile("reference")?,
            },
            initial_position: r.num_or("initial_position", 0.0)?,
        };
        Ok(g.add_subsystem(r.name(), c.graph()?)?)
    }),
}];
