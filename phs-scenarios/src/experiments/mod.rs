//! The paper's experiments (Tadele et al. 2014, Sec. IV-B, Figs. 6–10) and a head impact, with
//! the safety metrics of [`crate::safety`], for the tank controller and the constant impedance
//! controller it is compared with.
//!
//! Every scenario starts at rest at 0 with the tank at `H0`, follows the minimum-jerk reference
//! `x_d = x_goal (10τ³ − 15τ⁴ + 6τ⁵)`, `τ = clamp(t/T, 0, 1)`, and uses the tank controller of
//! [`phs_elements::EnergyTankController`] in continuous mode (damper power returned to the tank,
//! hard gate at `ε`) unless an option says otherwise.
//!
//! | scenario | plant | controller | world | time |
//! |---|---|---|---|---|
//! | `exp1` | link `J = 0.0069 kg·m²` | `k_co = 3.5`, `b_o = 0.17`, `E_max = 0.05 J`, `P_cmax = 0.1 W`, `H0 = 0.05 J`, `ε = 0.001 J`; `x_goal = 1 rad`, `T = 0.5 s` | free | 4 s |
//! | `exp1-friction` | as `exp1` | as `exp1` | joint friction `0.005 ω + 0.01 tanh(ω/0.01)` N·m | 4 s |
//! | `exp2` | as `exp1` | as `exp1` but `E_max = H0 = 0.075 J`, `P_cmax = 0.15 W` | obstacle at `0.6 rad`: `½·5·max(0, δ)²`, Hunt–Crossley `1·max(0, δ)·ω`; push: half-sine `−0.3 N·m` from 3 s for 0.5 s | 6 s |
//! | `head` | mass `1 kg` | scenario A (`k_co = 100`, `b_o = 20`, `E_max = H0 = 6 J`, `P_cmax = 4 W`, `ε = 0.01 J`; `x_goal = 1 m`, `T = 0.5 s`) | head `4 kg` at `0.5 m` on a neck `500 N/m`, `30 N·s/m`; contact `2·10⁴ N/m`, no damping | 2 s |
//!
//! Element names (and so trace columns and ledger entries): `link` (or `mass`), `w` (or `v`),
//! `ctrl`, `friction`, `obstacle` (a [`UnilateralContact`] part: `obstacle.contact.delta`,
//! `obstacle.damper`, `obstacle.law.force`), `push` (an effort source), `contact` and `head`
//! (a [`Head`] part: `head.mass.p`, `head.neck.q`, `head.neck_damper`).
//!
//! The energy into the obstacle and the head and the energy from the human are read from the
//! ledger (the energy through the parts' ports, booked with the scheme's discrete port pair),
//! not recomputed from the trace.

mod report;

pub use report::{Comparison, ComparisonRow, compare, fixed6};

use phs_core::{BondGraph, Phs, PhsError, TimeFunction};
use phs_elements::{EffortSource, Friction, Head, Inertia, Mass, Profile, TankParams, UnilateralContact};
use phs_solvers::{Ledger, SimulationResult, Trace};
use serde::Serialize;

pub use crate::energy_tank::WorldNames;
use crate::energy_tank::{
    CONTROLLER, ClosedLoop, ControllerNames, LoopNames, RunError, RunOptions, Scenario, column, controller, state_of,
};
use crate::safety;

/// Link inertia of the paper's experiments (kg·m²).
pub use crate::energy_tank::LINK_INERTIA;
/// Joint friction of `exp1-friction`: viscous (N·m·s/rad), Coulomb (N·m), smoothing (rad/s).
pub const FRICTION: (f64, f64, f64) = (0.005, 0.01, 0.01);
/// The obstacle of `exp2`: position (rad), stiffness (N·m/rad), Hunt–Crossley (N·m·s/rad²).
pub const OBSTACLE: (f64, f64, f64) = (0.6, 5.0, 1.0);
/// The human push of `exp2`: start (s), duration (s), amplitude (N·m).
pub const PUSH: (f64, f64, f64) = (3.0, 0.5, -0.3);
/// The head: mass (kg), rest position (m), neck stiffness (N/m), neck damping (N·s/m).
pub const HEAD: (f64, f64, f64, f64) = (4.0, 0.5, 500.0, 30.0);
/// Contact stiffness robot → head (N/m).
pub const HEAD_CONTACT: f64 = 2e4;

/// The controller parameters of an experiment (scenario A's for `head`): [`Scenario::params`].
pub fn params(s: Scenario) -> TankParams {
    s.params()
}

/// The push torque of `exp2`.
pub fn push_profile() -> Profile {
    Profile::half_sine(PUSH.0, PUSH.1, PUSH.2)
}

/// The closed loop of an experiment.
pub fn closed_loop(opts: &RunOptions) -> Result<ClosedLoop, PhsError> {
    let p = &opts.params;
    let mut g = BondGraph::new();
    let (junction, plant) = if opts.scenario == Scenario::Head {
        let v = g.add_one("v")?;
        (v, g.add("mass", Mass::new(p.plant_inertia))?)
    } else {
        let w = g.add_one("w")?;
        (w, g.add("link", Inertia::new(p.plant_inertia))?)
    };
    g.bond(junction, plant)?;
    let plant = state_of(&g, plant)?;
    let (part, ctrl) = controller(opts)?;
    let c = g.add_subsystem(CONTROLLER, part)?;
    g.bond(junction, g.port_named(c, "plant")?)?;
    let mut world = WorldNames::default();
    match opts.scenario {
        Scenario::Exp1Friction => {
            let f = g.add("friction", Friction::new(FRICTION.0, FRICTION.1, FRICTION.2))?;
            g.bond(junction, f)?;
            world.friction = g.name(f).map(str::to_owned);
        }
        Scenario::Exp2 => {
            let (at, k, c) = OBSTACLE;
            let obstacle = UnilateralContact::ground(k, at - p.initial_position).with_damping(c).rotational();
            let part = obstacle.part()?;
            let o = g.add_subsystem("obstacle", part.graph)?;
            g.bond(junction, g.port_named(o, "a")?)?;
            let push = g.add("push", EffortSource::new(push_profile()))?;
            g.bond(push, junction)?;
            let instance = g.name(o).unwrap_or_default().to_owned();
            world.obstacle = Some((instance.clone(), part.handle.at(&instance)));
            world.push = g.name(push).map(str::to_owned);
        }
        Scenario::Head => {
            let (m, at, k, b) = HEAD;
            let contact = UnilateralContact::between(HEAD_CONTACT, at - p.initial_position).part()?;
            let c = g.add_subsystem("contact", contact.graph)?;
            let head = Head { mass: m, neck_stiffness: k, neck_damping: b }.part()?;
            let h = g.add_subsystem("head", head.graph)?;
            g.bond(junction, g.port_named(c, "a")?)?;
            g.bond(g.port_named(c, "b")?, g.port_named(h, "impact")?)?;
            world.contact = g.name(c).map(|c| contact.handle.at(c));
            world.head = g.name(h).map(|h| (h.to_owned(), head.handle.at(h)));
        }
        _ => {}
    }
    let names = LoopNames { plant, controller_instance: CONTROLLER.to_owned(), controller: ctrl.at(CONTROLLER), world };
    Ok(ClosedLoop { graph: g, names })
}

/// The safety metrics of a run (what `summary.json` adds for the experiments). Energies are
/// from the ledger; powers, forces and errors from the trace. `None` where the scenario has
/// no such thing (no head, no obstacle, ...).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SafetyMetrics {
    /// Energy into the obstacle through its port (J).
    pub energy_into_obstacle: Option<f64>,
    /// Energy the human's push supplied (J; + into the robot).
    pub energy_from_human: Option<f64>,
    /// Work on the head through its port (J).
    pub work_on_head: Option<f64>,
    /// Energy the controller delivered to the plant through its port (J; its tank's drop, or
    /// the constant controller's actuator work).
    pub energy_from_controller: f64,
    /// Energy lost in the joint friction (J).
    pub friction_loss: Option<f64>,
    /// Energy lost in the contact's Hunt–Crossley damping (J).
    pub contact_loss: Option<f64>,
    /// Largest contact force or torque (N or N·m).
    pub peak_contact_force: Option<f64>,
    /// Largest power into the head's body, `m_h a v_h` (W, HIP-like).
    pub peak_head_power: Option<f64>,
    /// Largest power through the head's port (head + neck), `F_contact v_h` (W).
    pub peak_head_port_power: Option<f64>,
    /// HIC over 15 ms.
    #[serde(rename = "HIC15")]
    pub hic15: Option<f64>,
    /// HIC over 36 ms.
    #[serde(rename = "HIC36")]
    pub hic36: Option<f64>,
    /// Largest head acceleration (g).
    pub peak_head_acceleration_g: Option<f64>,
    /// Number of separate contact phases (impacts).
    pub impacts: Option<usize>,
    /// Time in contact (s).
    pub contact_time: Option<f64>,
    /// Largest `|x_d − x|` (m or rad).
    pub max_tracking_error: f64,
    /// Largest power from the controller into the plant, `F ẋ` (W).
    pub max_controller_power: f64,
    /// Largest rate of change of the plant's kinetic energy (W): what reaches the body.
    pub max_plant_power: f64,
    /// Time with the energy limit binding (s).
    pub time_energy_limited: f64,
    /// Time with the power limit binding (s).
    pub time_power_limited: f64,
    /// Time with the empty-tank gate reducing the power (s).
    pub time_tank_gated: f64,
    /// Tank energy at the end (J; 0 for the constant controller).
    pub final_tank_energy: f64,
}

/// Adds the experiment's columns to the paper trace and computes its [`SafetyMetrics`].
///
/// Added columns: `F_applied` (the force the controller actually exerts: `−u s`, or the
/// constant law's `F`), `P_ctrl = F_applied ẋ`, `P_plant` (the rate of the plant's kinetic
/// energy, from the net force), and per scenario `tau_friction`; `delta`, `tau_contact`,
/// `in_contact`, `tau_push`; `x_head`, `v_head`, `F_contact`, `a_head`, `a_head_g`, `P_head`,
/// `P_head_port`.
///
/// Every column and ledger entry it reads must be there: a missing one is an error naming it.
pub fn extend_trace(
    opts: &RunOptions,
    names: &LoopNames,
    sys: &Phs,
    result: &SimulationResult,
    paper: Trace,
) -> Result<(Trace, SafetyMetrics), RunError> {
    let raw = &result.trace;
    let n = paper.len();
    let col = |name: &str| raw.require_values(name);
    let pcol = |name: &str| paper.require_values(name);
    let (t, v) = (pcol(column::T)?, pcol(column::V)?);
    let f_applied: Vec<f64> = match &names.controller {
        ControllerNames::Tank(h) => {
            let (u, s) = (col(&h.u)?, col(&h.tank)?);
            u.iter().zip(&s).map(|(u, s)| -u * s).collect()
        }
        ControllerNames::Constant(h) => col(&h.force)?,
    };
    let led = &result.ledger;
    let world = &names.world;
    let mut headers: Vec<String> = paper.names().to_vec();
    let mut extra: Vec<(String, Vec<f64>)> = Vec::new();
    let mut net = f_applied.clone();
    let mut m = SafetyMetrics {
        energy_into_obstacle: None,
        energy_from_human: None,
        work_on_head: None,
        energy_from_controller: -part_energy(led, &names.controller_instance)?,
        friction_loss: None,
        contact_loss: None,
        peak_contact_force: None,
        peak_head_power: None,
        peak_head_port_power: None,
        hic15: None,
        hic36: None,
        peak_head_acceleration_g: None,
        impacts: None,
        contact_time: None,
        max_tracking_error: safety::peak_abs(&t, &pcol(column::X_E)?).0,
        max_controller_power: 0.0,
        max_plant_power: 0.0,
        time_energy_limited: safety::time_where(&t, &pcol(column::ENERGY_LIMITED)?),
        time_power_limited: safety::time_where(&t, &pcol(column::POWER_LIMITED)?),
        time_tank_gated: safety::time_where(&t, &pcol(column::TANK_GATED)?),
        final_tank_energy: pcol(column::H_TANK)?.last().copied().unwrap_or(0.0),
    };
    let contact_stats = |flag: &[f64]| {
        let impacts = flag.windows(2).filter(|w| w[0] <= 0.5 && w[1] > 0.5).count() + usize::from(flag[0] > 0.5);
        (impacts, safety::time_where(&t, flag))
    };
    match opts.scenario {
        Scenario::Exp1Friction => {
            let (b, tc, vs) = FRICTION;
            let tau: Vec<f64> = v.iter().map(|w| b * w + tc * (w / vs).tanh()).collect();
            for i in 0..n {
                net[i] -= tau[i];
            }
            let friction = world.friction.as_deref().ok_or_else(|| missing("friction"))?;
            m.friction_loss = Some(dissipated(sys, led, friction)?);
            extra.push((column::TAU_FRICTION.into(), tau));
        }
        Scenario::Exp2 => {
            let (instance, obstacle) = world.obstacle.as_ref().ok_or_else(|| missing("obstacle"))?;
            let damped = obstacle.damped.as_ref().ok_or_else(|| missing("the obstacle's damping"))?;
            let delta = col(&obstacle.delta)?;
            let force = col(&damped.force)?;
            let in_contact = col(&damped.in_contact)?;
            let push: Vec<f64> = t.iter().map(|&ti| push_profile().value(ti)).collect();
            for i in 0..n {
                net[i] += push[i] - force[i];
            }
            let push_source = world.push.as_deref().ok_or_else(|| missing("push"))?;
            m.energy_into_obstacle = Some(part_energy(led, instance)?);
            m.energy_from_human = Some(supplied(sys, led, push_source)?);
            m.contact_loss = Some(dissipated(sys, led, &damped.damper)?);
            m.peak_contact_force = Some(safety::peak(&t, &force).0);
            let (impacts, time) = contact_stats(&in_contact);
            (m.impacts, m.contact_time) = (Some(impacts), Some(time));
            extra.extend([
                (column::DELTA.into(), delta),
                (column::TAU_CONTACT.into(), force),
                (column::IN_CONTACT.into(), in_contact),
                (column::TAU_PUSH.into(), push),
            ]);
        }
        Scenario::Head => {
            let (mh, at, kn, bn) = HEAD;
            let (instance, head) = world.head.as_ref().ok_or_else(|| missing("head"))?;
            let contact = world.contact.as_ref().ok_or_else(|| missing("contact"))?;
            let (q, ph, delta) = (col(&head.neck)?, col(&head.momentum)?, col(&contact.delta)?);
            let x_head: Vec<f64> = q.iter().map(|q| at + q).collect();
            let safety::HeadSignals {
                force,
                velocity: v_head,
                acceleration: a,
                acceleration_g: a_g,
                power: p_head,
                port_power: p_port,
            } = safety::head_signals(&delta, &ph, &q, HEAD_CONTACT, (mh, kn, bn));
            let flag: Vec<f64> = delta.iter().map(|d| f64::from(u8::from(*d > 0.0))).collect();
            for i in 0..n {
                net[i] -= force[i];
            }
            m.work_on_head = Some(part_energy(led, instance)?);
            m.peak_contact_force = Some(safety::peak(&t, &force).0);
            m.peak_head_power = Some(safety::peak(&t, &p_head).0);
            m.peak_head_port_power = Some(safety::peak(&t, &p_port).0);
            m.hic15 = Some(safety::hic(&t, &a_g, 0.015).value);
            m.hic36 = Some(safety::hic(&t, &a_g, 0.036).value);
            m.peak_head_acceleration_g = Some(safety::peak_abs(&t, &a_g).0);
            let (impacts, time) = contact_stats(&flag);
            (m.impacts, m.contact_time) = (Some(impacts), Some(time));
            extra.extend([
                (column::X_HEAD.into(), x_head),
                (column::V_HEAD.into(), v_head),
                (column::F_CONTACT.into(), force),
                (column::A_HEAD.into(), a),
                (column::A_HEAD_G.into(), a_g),
                (column::P_HEAD.into(), p_head),
                (column::P_HEAD_PORT.into(), p_port),
            ]);
        }
        _ => {}
    }
    let p_ctrl: Vec<f64> = (0..n).map(|i| f_applied[i] * v[i]).collect();
    let p_plant: Vec<f64> = (0..n).map(|i| net[i] * v[i]).collect();
    m.max_controller_power = safety::peak(&t, &p_ctrl).0;
    m.max_plant_power = safety::peak(&t, &p_plant).0;
    extra.splice(
        0..0,
        [(column::F_APPLIED.into(), f_applied), (column::P_CTRL.into(), p_ctrl), (column::P_PLANT.into(), p_plant)],
    );
    headers.extend(extra.iter().map(|(k, _)| k.clone()));
    let mut out = Trace::new(headers);
    let mut row = Vec::new();
    for i in 0..n {
        row.clear();
        row.extend_from_slice(paper.row(i));
        row.extend(extra.iter().map(|(_, c)| c[i]));
        out.push(&row);
    }
    Ok((out, m))
}

fn missing(name: &str) -> RunError {
    RunError::MissingLedgerEntry { name: name.to_owned() }
}

/// Energy into the part `instance` through its ports, from the ledger.
fn part_energy(ledger: &Ledger, instance: &str) -> Result<f64, RunError> {
    safety::subsystem_energy(ledger, instance).ok_or_else(|| missing(instance))
}

/// Energy dissipated by `element`: the ledger's dissipators are in the system's order, so the
/// id resolved once indexes them.
fn dissipated(sys: &Phs, ledger: &Ledger, element: &str) -> Result<f64, RunError> {
    let id = sys.require_dissipator(element)?;
    ledger.dissipators.get(id.index()).map(|d| d.energy).ok_or_else(|| missing(element))
}

/// Energy supplied by the source `element` (its input), as [`dissipated`].
fn supplied(sys: &Phs, ledger: &Ledger, element: &str) -> Result<f64, RunError> {
    let id = sys.require_input(element)?;
    ledger.inputs.get(id.index()).map(|i| i.energy).ok_or_else(|| missing(element))
}
