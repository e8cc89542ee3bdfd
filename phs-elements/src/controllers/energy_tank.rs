//! The energy-tank impedance controller (Tadele et al. 2014, eqs. (7)–(14)).
//!
//! ```text
//!            ┌──────────── law (sampled or continuous) ────────────┐
//!  x, ẋ ────►│ (8) k_c for E_tot ≤ E_max, (10) b for P_c ≤ P_cmax, │──F──► driver ──u──┐
//!            │ (11) F_c = k_c x_e − b ẋ                            │   (continuous)    │
//!            └─────────────────────────────────────────────────────┘                   ▼
//!  plant ──► port ─► 1 (ẋ) ──► MTF (ratio u) ──► tank  H = s²/2        u = −F/s, or 0 when
//!                    │                                                   the tank is empty (14)
//!                    └─► position (zero-energy C: x = ∫ẋ)
//! ```
//!
//! The MTF is oriented plant side on port 0, tank side on port 1, so that its causality
//! multiplies by the ratio: `ṡ = u ẋ` and the force on the plant is `−u s = F`; a zero ratio
//! (the gate) is harmless. The closed loop is lossless (`H_tank + H_plant` constant) however `u`
//! varies, because the MTF is power-conserving; the tank is debited exactly the work done on
//! the plant, in continuous and in sampled mode.
//!
//! Decisions the paper leaves open (numbers refer to the decisions listed in the book, `book/src/paper.md`):
//! 1. (8) is tested as `k_co x_e² > 2 E_max − m ẋ²` (no 0/0 at `x_e = 0`);
//! 2. `k_c` is clamped to `[0, k_co]`; the output `k_clamped` says when stiffness alone cannot
//!    enforce the limit (kinetic energy already above `E_max`);
//! 3. (10) only raises `b` and only limits positive power (braking power refills the tank);
//! 4. evaluation order (8) → (10) with the new `k_c` → (11) → (13)/(14);
//! 5. `u = −F/s`; positive `P_c` discharges the tank;
//! 6. `u = 0` when `s = 0` (an empty tank can move no power either way);
//! 7. with [`DamperEnergy::Lost`] the damping force comes from a real (modulated) damper and
//!    its energy leaves the loop; the tank pays only the spring part;
//! 9. the gate (14) is a switch σ ∈ [0, 1] each step solves for ([`TankDriver`]): the tank
//!    stays at or above `ε`, and at `ε`, with a load pulling the plant back, the gate holds it
//!    (Filippov's meaning of "no power from an empty tank", the limit of the options below);
//!    or, as options, a latch with hysteresis (once closed it opens again when `H_tank` exceeds
//!    `ε + hysteresis` or the power turns negative) or a smooth ramp of width `δ` above `ε`
//!    (see [`TankParams::gate_width`]);
//! 8. an optional upper bound on the tank blocks power *into* a full tank.

use phs_core::{BondGraph, Measure, PhsError, SignalBlock, SignalContext, SignalError, TimeFunction, Variable};

use super::handle::{LAW_OUTPUTS, PartGraph, TankHandle, TankLawSignals, signal_of, state_of};
use crate::dissipation::ModulatedDamper;
use crate::profile::Profile;
use crate::registry::{Build, FieldError, FieldReader, NONE, TypeDecl, opt, profile, req};
use crate::stateful::{HysteresisLatch, elapsed, floor_margin};
use crate::storage::{Displacement, EnergyTank};
use crate::two_ports::ModulatedTransformer;

/// What happens to the energy of the controller's damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DamperEnergy {
    /// The whole force, damping included, goes through the tank: braking refills it (the
    /// paper's eq. (12), lossless).
    #[default]
    ReturnedToTank,
    /// The damping is a real damper whose energy is lost; the tank pays the spring part.
    Lost,
}

/// Parameters of the [`EnergyTankController`].
#[derive(Debug, Clone, PartialEq)]
pub struct TankParams {
    /// Nominal stiffness `k_co` (N/m or N·m/rad).
    pub stiffness: f64,
    /// Nominal damping `b_o` (N·s/m or N·m·s/rad).
    pub damping: f64,
    /// Energy limit `E_max` on `E_tot = ½ k_c x_e² + ½ m ẋ²` (J).
    pub energy_limit: f64,
    /// Power limit `P_cmax` on `P_c = F_c ẋ` (W).
    pub power_limit: f64,
    /// Empty-tank threshold `ε` (J).
    pub epsilon: f64,
    /// Initial tank energy (J), must exceed `ε`.
    pub initial_tank_energy: f64,
    /// Optional upper bound of the tank (J): no power flows into a tank holding this much.
    pub tank_upper_bound: Option<f64>,
    /// Damping energy returned to the tank or lost.
    pub damper: DamperEnergy,
    /// Hysteresis of the empty-tank gate (J, ≥ 0): `> 0` makes the gate a latch that opens
    /// again above `ε + hysteresis` (see [`TankDriver`]); `0` (with `gate_width = 0`) is the
    /// default switch, which needs none.
    pub gate_hysteresis: f64,
    /// Width of a smooth gate (J, ≥ 0): with `δ > 0` the power towards the plant is scaled by
    /// `clamp((H_tank − ε)/δ, 0, 1)` instead of gated at `ε`. In the discrete-gradient scheme
    /// the tank then never falls below `ε` as long as `δ ≥ dt·P/2` (with `P ≤ P_cmax` while the
    /// power limit acts). `0` (with `gate_hysteresis = 0`) is the default switch, which lands on
    /// `ε` exactly and holds a load there ([`TankDriver`]).
    pub gate_width: f64,
    /// The plant's mass or inertia `m` used in `E_tot` (kg or kg·m²).
    pub plant_inertia: f64,
    /// The plant's initial position `x(0)` (m or rad).
    pub initial_position: f64,
    /// The desired trajectory `x_d(t)`.
    pub reference: Profile,
}

impl Default for TankParams {
    /// The paper's simulation parameters with scenario A (`book/src/paper.md`).
    fn default() -> Self {
        Self {
            stiffness: 100.0,
            damping: 20.0,
            energy_limit: 6.0,
            power_limit: 4.0,
            epsilon: 0.01,
            initial_tank_energy: 6.0,
            tank_upper_bound: None,
            damper: DamperEnergy::ReturnedToTank,
            gate_hysteresis: 0.0,
            gate_width: 0.0,
            plant_inertia: 1.0,
            initial_position: 0.0,
            reference: Profile::minimum_jerk(0.0, 1.0, 0.5),
        }
    }
}

/// A parameter error; `field` is the [`TankParams`] field, which is also the key of a model
/// file's `energy_tank_controller`.
fn bad(element: &str, parameter: &str, field: &str, value: f64, requirement: &str) -> PhsError {
    PhsError::NonPhysicalParameter {
        element: element.to_owned(),
        parameter: parameter.to_owned(),
        value,
        requirement: requirement.to_owned(),
        field: Some(field.to_owned()),
    }
}

impl TankParams {
    /// Checks the parameters; errors name the parameter.
    pub fn validate(&self, name: &str) -> Result<(), PhsError> {
        let pos = |p: &str, f: &str, v: f64| {
            if v > 0.0 && v.is_finite() { Ok(()) } else { Err(bad(name, p, f, v, "must be finite and > 0")) }
        };
        let nonneg = |p: &str, f: &str, v: f64| {
            if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(bad(name, p, f, v, "must be finite and >= 0")) }
        };
        nonneg("stiffness k_co", "stiffness", self.stiffness)?;
        nonneg("damping b_o", "damping", self.damping)?;
        if self.energy_limit.is_nan() || self.energy_limit <= 0.0 {
            let e = self.energy_limit;
            return Err(bad(name, "energy limit E_max", "energy_limit", e, "must be > 0 (may be infinite)"));
        }
        if self.power_limit.is_nan() || self.power_limit <= 0.0 {
            let p = self.power_limit;
            return Err(bad(name, "power limit P_cmax", "power_limit", p, "must be > 0 (may be infinite)"));
        }
        pos("epsilon", "epsilon", self.epsilon)?;
        nonneg("gate hysteresis", "gate_hysteresis", self.gate_hysteresis)?;
        nonneg("gate width", "gate_width", self.gate_width)?;
        pos("plant inertia m", "plant_inertia", self.plant_inertia)?;
        if !self.initial_position.is_finite() {
            return Err(bad(name, "initial position", "initial_position", self.initial_position, "must be finite"));
        }
        if !self.initial_tank_energy.is_finite() || self.initial_tank_energy <= self.epsilon {
            let h = self.initial_tank_energy;
            return Err(bad(name, "initial tank energy", "initial_tank_energy", h, "must be finite and > epsilon"));
        }
        if let Some(ub) = self.tank_upper_bound
            && (ub.is_nan() || ub <= self.initial_tank_energy)
        {
            return Err(bad(name, "tank upper bound", "tank_upper_bound", ub, "must exceed the initial tank energy"));
        }
        self.reference
            .validate()
            .map_err(|v| bad(name, &format!("reference {}", v.parameter), "reference", v.value, &v.requirement))
    }
}

/// The computational unit: eqs. (7)–(11).
///
/// Inputs `x` (plant position), `v` (plant velocity); outputs `F_tank` (the force the tank
/// must deliver: `F_c`, or its spring part when the damping is lost), `F_c`, `x_d`, `x_e`,
/// `E_tot`, `P_c`, `k_c`, `b`, `energy_limited`, `power_limited`, `k_clamped` (flags 0/1).
#[derive(Debug, Clone)]
pub struct TankLaw {
    /// Parameters.
    pub params: TankParams,
}

impl TankLaw {
    /// Evaluates the law at `(t, x, ẋ)`, writing the [`LAW_OUTPUTS`].
    pub fn law(&self, t: f64, x: f64, v: f64, out: &mut [f64]) {
        let p = &self.params;
        let m = p.plant_inertia;
        let xd = p.reference.value(t);
        let xe = xd - x;
        let kinetic2 = m * v * v; // 2 × kinetic energy
        // (8): k_co x_e² > 2 E_max − m ẋ² ⇔ E_tot(k_co) > E_max
        let (mut kc, energy_limited) = if p.stiffness * xe * xe > 2.0 * p.energy_limit - kinetic2 {
            ((2.0 * p.energy_limit - kinetic2) / (xe * xe), 1.0)
        } else {
            (p.stiffness, 0.0)
        };
        let mut clamped = 0.0;
        if kc.is_nan() || kc < 0.0 {
            kc = 0.0;
            clamped = 1.0;
        } else if kc > p.stiffness {
            kc = p.stiffness;
        }
        // (10) with the new k_c: only positive power above P_cmax raises b
        let p0 = (kc * xe - p.damping * v) * v;
        let (b, power_limited) =
            if p0 > p.power_limit { ((kc * xe * v - p.power_limit) / (v * v), 1.0) } else { (p.damping, 0.0) };
        // (11)
        let fc = kc * xe - b * v;
        let f_tank = match p.damper {
            DamperEnergy::ReturnedToTank => fc,
            DamperEnergy::Lost => kc * xe,
        };
        let values = [
            f_tank,
            fc,
            xd,
            xe,
            0.5 * kc * xe * xe + 0.5 * kinetic2,
            fc * v,
            kc,
            b,
            energy_limited,
            power_limited,
            clamped,
        ];
        out[..values.len()].copy_from_slice(&values);
    }
}

impl SignalBlock for TankLaw {
    fn inputs(&self) -> Vec<String> {
        vec!["x".into(), "v".into()]
    }
    fn outputs(&self) -> Vec<String> {
        LAW_OUTPUTS.iter().map(|s| (*s).to_owned()).collect()
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        self.law(ctx.time, ctx.inputs[0], ctx.inputs[1], out);
        Ok(())
    }
}

/// The tank interface, eqs. (13)–(14): `u = −σ F/s`, with the gate σ ∈ [0, 1] of eq. (14)
/// (no power from an empty tank), or `u = 0` when a bounded tank is full and the power would
/// flow into it. A continuous block: in sampled mode it converts the held force into a ratio at
/// every evaluation, so the plant sees a zero-order-hold *force*.
///
/// The gate is, by [`TankParams`]:
/// - by default a **switch** each step solves for (see `phs_core::signal`, *Switches*, and
///   [`FloorGate`](crate::FloorGate), whose margin it shares): σ = 1 while the tank stays above
///   `ε`, and at `ε` the largest σ that takes no energy from it. The tank lands on `ε` exactly
///   and never goes below it; with a load pulling the plant back, σ is what holds it at rest
///   (Filippov's solution on the sliding surface `F ẋ = 0`, where the latch below has none);
/// - with `gate_width > 0`, a ramp `σ = clamp((H_tank − ε)/width, 0, 1)` while the power flows
///   towards the plant (the regularised gate: the switch is its limit as the width goes to 0);
/// - with `gate_hysteresis > 0`, the latch of [`HysteresisLatch`] (closed below `ε` while the
///   power flows towards the plant, open again above `ε + hysteresis`): the paper's reading,
///   which under a load has no implicit step at the floor.
///
/// Inputs `F`, `v`, `s`; outputs `u`, `tank_gated` (1 while the gate reduces or stops the
/// power), `tank_full`; state `[latch, σ, H_tank at the last commit, time there]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TankDriver {
    /// `ε` (J).
    pub epsilon: f64,
    /// Gate hysteresis (J): > 0 for the latch.
    pub hysteresis: f64,
    /// Smooth-gate width (J): > 0 for the ramp.
    pub width: f64,
    /// Optional tank upper bound (J).
    pub upper_bound: Option<f64>,
}

impl TankDriver {
    /// The gate is the switch (neither a ramp nor a latch).
    fn is_switch(&self) -> bool {
        self.width <= 0.0 && self.hysteresis <= 0.0
    }

    /// The factor applied to the force (0 = gate closed, 1 = open) and the full flag.
    fn gate(&self, f: f64, v: f64, s: f64, state: &[f64]) -> (f64, bool) {
        let h = 0.5 * s * s;
        let towards_plant = f * v > 0.0;
        let beta = if self.is_switch() {
            state[1]
        } else if !towards_plant {
            1.0
        } else if self.width > 0.0 {
            ((h - self.epsilon) / self.width).clamp(0.0, 1.0)
        } else {
            // the latch with hysteresis, armed while the power flows towards the plant (the
            // branch above releases it otherwise)
            let latch = HysteresisLatch::new(self.epsilon, self.hysteresis);
            if latch.is_on(h, true, state[0] > 0.5) { 0.0 } else { 1.0 }
        };
        let full = self.upper_bound.is_some_and(|ub| h >= ub && f * v < 0.0);
        (beta, full)
    }
}

impl SignalBlock for TankDriver {
    fn inputs(&self) -> Vec<String> {
        vec!["F".into(), "v".into(), "s".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["u".into(), "tank_gated".into(), "tank_full".into()]
    }
    fn continuous(&self) -> bool {
        true
    }
    fn state_len(&self) -> usize {
        4
    }
    fn init_state(&self, state: &mut [f64]) {
        state.copy_from_slice(&[0.0, 1.0, f64::NAN, f64::NAN]);
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        let (f, v, s) = (ctx.inputs[0], ctx.inputs[1], ctx.inputs[2]);
        let (beta, full) = self.gate(f, v, s, ctx.state);
        out[0] = if full || s == 0.0 { 0.0 } else { -beta * f / s };
        out[1] = f64::from(u8::from(beta < 1.0));
        out[2] = f64::from(u8::from(full));
        Ok(())
    }
    fn commit(&self, time: f64, inputs: &[f64], state: &mut [f64]) {
        let s = inputs[2];
        if !self.is_switch() {
            let (beta, _) = self.gate(inputs[0], inputs[1], s, state);
            state[0] = f64::from(u8::from(beta < 1.0));
        }
        state[2] = 0.5 * s * s;
        state[3] = time;
    }
    fn switch_slot(&self) -> Option<usize> {
        self.is_switch().then_some(1)
    }
    fn switch_margin(&self, time: f64, inputs: &[f64], state: &[f64]) -> f64 {
        let (f, v, s) = (inputs[0], inputs[1], inputs[2]);
        floor_margin(0.5 * s * s, state[2], self.epsilon, elapsed(time, state[3]), state[1], f * v)
    }
}

/// The energy-tank controller as one part: a subsystem with the port `plant`.
///
/// Inside: `v` (1-junction, the plant velocity), `position` (its integral), `mtf`, `tank`,
/// the blocks `law` ([`TankLaw`]) and `driver` ([`TankDriver`]), and with
/// [`DamperEnergy::Lost`] a modulated `damper`. Signals appear as `ctrl.law.E_tot`, …
#[derive(Debug, Clone)]
pub struct EnergyTankController {
    /// Parameters.
    pub params: TankParams,
}

impl EnergyTankController {
    /// A controller with these parameters.
    pub fn new(params: TankParams) -> Self {
        Self { params }
    }

    /// The subsystem graph (checks the parameters first).
    pub fn graph(&self) -> Result<BondGraph, PhsError> {
        self.part().map(|p| p.graph)
    }

    /// The subsystem graph and the [`TankHandle`] naming its states and signals (relative to
    /// the part; [`TankHandle::at`] places them under the instance path).
    pub fn part(&self) -> Result<PartGraph<TankHandle>, PhsError> {
        let p = &self.params;
        p.validate("energy tank controller")?;
        let mut g = BondGraph::new();
        let port = g.add_port("plant", Variable::Flow)?;
        let v = g.add_one("v")?;
        let position = g.add("position", Displacement::new(p.initial_position))?;
        let mtf = g.add("mtf", ModulatedTransformer)?;
        let tank = g.add("tank", EnergyTank::new(p.initial_tank_energy))?;
        g.bond(port, v)?;
        g.bond(v, position)?;
        g.bond(v, mtf.port(0))?;
        g.bond(mtf.port(1), tank)?;
        let law = g.add_block("law", TankLaw { params: p.clone() })?;
        let driver = g.add_block(
            "driver",
            TankDriver {
                epsilon: p.epsilon,
                hysteresis: p.gate_hysteresis,
                width: p.gate_width,
                upper_bound: p.tank_upper_bound,
            },
        )?;
        g.link(Measure::state(position), law, "x")?;
        g.link(Measure::flow(v), law, "v")?;
        g.link(Measure::output(law, "F_tank"), driver, "F")?;
        g.link(Measure::flow(v), driver, "v")?;
        g.link(Measure::state(tank), driver, "s")?;
        g.link(Measure::output(driver, "u"), mtf, "ratio")?;
        if p.damper == DamperEnergy::Lost {
            let damper = g.add("damper", ModulatedDamper)?;
            g.bond(v, damper)?;
            g.link(Measure::output(law, "b"), damper, "damping")?;
        }
        let handle = TankHandle {
            tank: state_of(&g, tank)?,
            position: state_of(&g, position)?,
            law: TankLawSignals::try_from_outputs(|o| signal_of(&g, law, o))?,
            u: signal_of(&g, driver, "u")?,
            tank_gated: signal_of(&g, driver, "tank_gated")?,
            tank_full: signal_of(&g, driver, "tank_full")?,
        };
        Ok(PartGraph { graph: g, handle })
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// The energy-tank controller part of model files.
pub(crate) const TYPES: &[TypeDecl] = &[TypeDecl {
    name: "energy_tank_controller",
    summary: "the paper's energy- and power-limited impedance controller as one part (Tadele et al. 2014)",
    fields: &[
        req("stiffness", "N/m or N·m/rad", "nominal stiffness k_co"),
        req("damping", "N·s/m or N·m·s/rad", "nominal damping b_o"),
        req("energy_limit", "J", "E_max on E_tot = ½ k_c x_e² + ½ m ẋ²"),
        req("power_limit", "W", "P_cmax on P_c = F_c ẋ"),
        req("epsilon", "J", "empty-tank threshold ε"),
        req("initial_tank_energy", "J", "H_tank(0), > ε"),
        opt("tank_upper_bound", "J", "none", "no power flows into a tank holding this much"),
        opt("damper", "", "\"returned\"", "\"returned\" (to the tank, the paper's eq. 12) or \"lost\""),
        opt(
            "gate_hysteresis",
            "J",
            "0",
            "> 0: the gate is a latch with this hysteresis (0: the switch the step solves for)",
        ),
        opt("gate_width", "J", "0", "> 0: a smooth gate of this width (0: the switch the step solves for)"),
        req("plant_inertia", "kg or kg·m²", "the plant's m used in E_tot"),
        opt("initial_position", "m or rad", "0", "the plant's initial position"),
        profile("reference", "m or rad"),
    ],
    ports: &["plant"],
    inputs: NONE,
    outputs: &["*"],
    states: &["position.q", "tank.s"],
    example: "stiffness = 100.0\ndamping = 20.0\nenergy_limit = 6.0\npower_limit = 4.0\nepsilon = 0.01\n\
                  initial_tank_energy = 6.0\nplant_inertia = 1.0\nreference = 1.0",
    build: Build::Element(build_tank_controller),
}];

/// `energy_tank_controller`: the part from its parameters; a parameter it refuses is placed at
/// the field it came from.
fn build_tank_controller(r: &dyn FieldReader, g: &mut BondGraph) -> Result<phs_core::ElementId, FieldError> {
    let damper = match r.text("damper")?.as_deref() {
        None | Some("returned") => DamperEnergy::ReturnedToTank,
        Some("lost") => DamperEnergy::Lost,
        Some(o) => {
            return Err(FieldError::invalid("damper", format!("damper must be \"returned\" or \"lost\", not '{o}'")));
        }
    };
    let p = TankParams {
        stiffness: r.num("stiffness")?,
        damping: r.num("damping")?,
        energy_limit: r.num("energy_limit")?,
        power_limit: r.num("power_limit")?,
        epsilon: r.num("epsilon")?,
        initial_tank_energy: r.num("initial_tank_energy")?,
        tank_upper_bound: r.opt_num("tank_upper_bound")?,
        damper,
        gate_hysteresis: r.num_or("gate_hysteresis", 0.0)?,
        gate_width: r.num_or("gate_width", 0.0)?,
        plant_inertia: r.num("plant_inertia")?,
        initial_position: r.num_or("initial_position", 0.0)?,
        reference: r.profile("reference")?,
    };
    let sub = EnergyTankController::new(p).graph().map_err(|e| match e {
        e @ PhsError::NonPhysicalParameter { .. } => FieldError::Part(Box::new(e)),
        e => FieldError::Graph(Box::new(e)),
    })?;
    Ok(g.add_subsystem(r.name(), sub)?)
}
