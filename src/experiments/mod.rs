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

pub use report::{Comparison, ComparisonRow, compare};

use phs_core::{BondGraph, PhsError, TimeFunction};
use phs_elements::{EffortSource, Friction, Head, Inertia, Mass, Profile, TankParams, UnilateralContact};
use phs_solvers::{SimulationResult, Trace};
use serde::Serialize;

use crate::energy_tank::{Controller, RunOptions, Scenario, controller_part};
use crate::safety::{self, G};

/// Link inertia of the paper's experiments (kg·m²).
pub const LINK_INERTIA: f64 = 0.0069;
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

/// The controller parameters of an experiment (scenario A's for `head`).
pub fn params(s: Scenario) -> TankParams {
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

/// The push torque of `exp2`.
pub fn push_profile() -> Profile {
    Profile::half_sine(PUSH.0, PUSH.1, PUSH.2)
}

/// The closed loop of an experiment.
pub fn closed_loop(opts: &RunOptions) -> Result<BondGraph, PhsError> {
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
    let c = g.add_subsystem("ctrl", controller_part(opts)?)?;
    g.bond(junction, g.port_named(c, "plant")?)?;
    match opts.scenario {
        Scenario::Exp1Friction => {
            let f = g.add("friction", Friction::new(FRICTION.0, FRICTION.1, FRICTION.2))?;
            g.bond(junction, f)?;
        }
        Scenario::Exp2 => {
            let (at, k, c) = OBSTACLE;
            let obstacle = UnilateralContact::ground(k, at - p.initial_position).with_damping(c).rotational();
            let o = g.add_subsystem("obstacle", obstacle.graph()?)?;
            g.bond(junction, g.port_named(o, "a")?)?;
            let push = g.add("push", EffortSource::new(push_profile()))?;
            g.bond(push, junction)?;
        }
        Scenario::Head => {
            let (m, at, k, b) = HEAD;
            let contact = UnilateralContact::between(HEAD_CONTACT, at - p.initial_position);
            let c = g.add_subsystem("contact", contact.graph()?)?;
            let head = Head { mass: m, neck_stiffness: k, neck_damping: b };
            let h = g.add_subsystem("head", head.graph()?)?;
            g.bond(junction, g.port_named(c, "a")?)?;
            g.bond(g.port_named(c, "b")?, g.port_named(h, "impact")?)?;
        }
        _ => {}
    }
    Ok(g)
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
pub fn extend_trace(opts: &RunOptions, result: &SimulationResult, paper: Trace) -> (Trace, SafetyMetrics) {
    let raw = &result.trace;
    let n = paper.len();
    let zeros = vec![0.0; n];
    let col = |name: &str| raw.column(name).unwrap_or_else(|| zeros.clone());
    let pcol = |name: &str| paper.column(name).unwrap_or_else(|| zeros.clone());
    let (t, v) = (pcol("t"), pcol("v"));
    let tank = opts.controller == Controller::Tank;
    let f_applied: Vec<f64> = if tank {
        let (u, s) = (col("ctrl.driver.u"), col("ctrl.tank.s"));
        u.iter().zip(&s).map(|(u, s)| -u * s).collect()
    } else {
        col("ctrl.law.F")
    };
    let mut names: Vec<String> = paper.names().to_vec();
    let mut extra: Vec<(String, Vec<f64>)> = Vec::new();
    let mut net = f_applied.clone();
    let mut m = SafetyMetrics {
        energy_into_obstacle: None,
        energy_from_human: None,
        work_on_head: None,
        energy_from_controller: -safety::subsystem_energy(&result.ledger, "ctrl").unwrap_or(0.0),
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
        max_tracking_error: safety::peak_abs(&t, &pcol("x_e")).0,
        max_controller_power: 0.0,
        max_plant_power: 0.0,
        time_energy_limited: safety::time_where(&t, &pcol("energy_limited")),
        time_power_limited: safety::time_where(&t, &pcol("power_limited")),
        time_tank_gated: safety::time_where(&t, &pcol("tank_gated")),
        final_tank_energy: pcol("H_tank").last().copied().unwrap_or(0.0),
    };
    let led = &result.ledger;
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
            m.friction_loss = safety::dissipated_energy(led, "friction");
            extra.push(("tau_friction".into(), tau));
        }
        Scenario::Exp2 => {
            let delta = col("obstacle.contact.delta");
            let force = col("obstacle.law.force");
            let in_contact = col("obstacle.law.in_contact");
            let push: Vec<f64> = t.iter().map(|&ti| push_profile().value(ti)).collect();
            for i in 0..n {
                net[i] += push[i] - force[i];
            }
            m.energy_into_obstacle = safety::subsystem_energy(led, "obstacle");
            m.energy_from_human = safety::input_energy(led, "push.e");
            m.contact_loss = safety::dissipated_energy(led, "obstacle.damper");
            m.peak_contact_force = Some(safety::peak(&t, &force).0);
            let (impacts, time) = contact_stats(&in_contact);
            (m.impacts, m.contact_time) = (Some(impacts), Some(time));
            extra.extend([
                ("delta".into(), delta),
                ("tau_contact".into(), force),
                ("in_contact".into(), in_contact),
                ("tau_push".into(), push),
            ]);
        }
        Scenario::Head => {
            let (mh, at, kn, bn) = HEAD;
            let (q, ph, delta) = (col("head.neck.q"), col("head.mass.p"), col("contact.contact.delta"));
            let x_head: Vec<f64> = q.iter().map(|q| at + q).collect();
            let v_head: Vec<f64> = ph.iter().map(|p| p / mh).collect();
            let force: Vec<f64> = delta.iter().map(|d| HEAD_CONTACT * d.max(0.0)).collect();
            let a: Vec<f64> = (0..n).map(|i| (force[i] - kn * q[i] - bn * v_head[i]) / mh).collect();
            let a_g: Vec<f64> = a.iter().map(|a| a / G).collect();
            let p_head: Vec<f64> = (0..n).map(|i| mh * a[i] * v_head[i]).collect();
            let p_port: Vec<f64> = (0..n).map(|i| force[i] * v_head[i]).collect();
            let flag: Vec<f64> = delta.iter().map(|d| f64::from(u8::from(*d > 0.0))).collect();
            for i in 0..n {
                net[i] -= force[i];
            }
            m.work_on_head = safety::subsystem_energy(led, "head");
            m.peak_contact_force = Some(safety::peak(&t, &force).0);
            m.peak_head_power = Some(safety::peak(&t, &p_head).0);
            m.peak_head_port_power = Some(safety::peak(&t, &p_port).0);
            m.hic15 = Some(safety::hic(&t, &a_g, 0.015).value);
            m.hic36 = Some(safety::hic(&t, &a_g, 0.036).value);
            m.peak_head_acceleration_g = Some(safety::peak_abs(&t, &a_g).0);
            let (impacts, time) = contact_stats(&flag);
            (m.impacts, m.contact_time) = (Some(impacts), Some(time));
            extra.extend([
                ("x_head".into(), x_head),
                ("v_head".into(), v_head),
                ("F_contact".into(), force),
                ("a_head".into(), a),
                ("a_head_g".into(), a_g),
                ("P_head".into(), p_head),
                ("P_head_port".into(), p_port),
            ]);
        }
        _ => {}
    }
    let p_ctrl: Vec<f64> = (0..n).map(|i| f_applied[i] * v[i]).collect();
    let p_plant: Vec<f64> = (0..n).map(|i| net[i] * v[i]).collect();
    m.max_controller_power = safety::peak(&t, &p_ctrl).0;
    m.max_plant_power = safety::peak(&t, &p_plant).0;
    extra.splice(0..0, [("F_applied".into(), f_applied), ("P_ctrl".into(), p_ctrl), ("P_plant".into(), p_plant)]);
    names.extend(extra.iter().map(|(k, _)| k.clone()));
    let mut out = Trace::new(names);
    let mut row = Vec::new();
    for i in 0..n {
        row.clear();
        row.extend_from_slice(paper.row(i));
        row.extend(extra.iter().map(|(_, c)| c[i]));
        out.push(&row);
    }
    (out, m)
}
