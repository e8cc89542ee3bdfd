//! The paper's reference scenarios for the energy-tank controller (Tadele, de Vries and
//! Stramigioli 2014), shared by `examples/energy_tank.rs`, the tests and the book.
//!
//! A 1 kg mass (`mass`, on the junction `v`) driven by a controller part (`ctrl`): the
//! [`EnergyTankController`] or, for comparison, the constant [`ImpedanceController`].
//! Scenario A of the book's chapter on the paper (`book/src/paper.md`): `k_co = 100 N/m`, `b_o = 20 N·s/m`, `E_max = 6 J`,
//! `P_cmax = 4 W`, a minimum-jerk move 0 → 1 m in 0.5 s, `H_tank(0) = 6 J`, `ε = 0.01 J`, 3 s.

use std::fmt;
use std::str::FromStr;

use phs_core::{BondGraph, ElementId, Phs, PhsError, compile};
use phs_elements::controllers::{ImpedanceHandle, ImpedanceLaw, ImpedanceOutputs, TankHandle};
use phs_elements::{DamperEnergy, EnergyTankController, ImpedanceController, Mass, Profile, TankParams};
use phs_solvers::{
    Method, MissingColumn, SignalMode, SimulationFailure, SimulationOptions, SimulationResult, Trace, columns, simulate,
};
use serde::Serialize;

use crate::experiments::WorldNames;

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
            Scenario::Exp1 | Scenario::Exp1Friction | Scenario::Exp2 | Scenario::Head => {
                crate::experiments::params(self)
            }
        }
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

impl FromStr for Controller {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "tank" => Ok(Controller::Tank),
            "constant" => Ok(Controller::Constant),
            _ => Err(format!("unknown controller '{s}'; expected tank or constant")),
        }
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

/// The closed loop: the plant mass and the controller part (for the experiments, the graph of
/// [`crate::experiments::closed_loop`]).
pub fn closed_loop(opts: &RunOptions) -> Result<BondGraph, PhsError> {
    build_closed_loop(opts).map(|c| c.graph)
}

/// [`closed_loop`] with the names of its quantities.
pub fn build_closed_loop(opts: &RunOptions) -> Result<ClosedLoop, PhsError> {
    if opts.scenario.is_experiment() {
        return crate::experiments::closed_loop(opts);
    }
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

/// The names of the paper trace's columns ([`COLUMNS`]) and of the columns the experiments add
/// ([`crate::experiments::extend_trace`]).
pub mod column {
    /// Time (s).
    pub const T: &str = "t";
    /// Plant position (m or rad).
    pub const X: &str = "x";
    /// Plant velocity.
    pub const V: &str = "v";
    /// Reference.
    pub const X_D: &str = "x_d";
    /// Error `x_d − x`.
    pub const X_E: &str = "x_e";
    /// `E_tot` (J).
    pub const E_TOT: &str = "E_tot";
    /// `P_c` (W).
    pub const P_C: &str = "P_c";
    /// `k_c`.
    pub const K_C: &str = "k_c";
    /// `b`.
    pub const B: &str = "b";
    /// `F_c`.
    pub const F_C: &str = "F_c";
    /// MTF ratio.
    pub const U: &str = "u";
    /// Tank state.
    pub const S: &str = "s";
    /// Tank energy (J).
    pub const H_TANK: &str = "H_tank";
    /// Plant energy (J).
    pub const H_PLANT: &str = "H_plant";
    /// Their sum (J).
    pub const H_TOTAL: &str = "H_total";
    /// The step's residual (J).
    pub const RESIDUAL: &str = "residual";
    /// Energy limit flag.
    pub const ENERGY_LIMITED: &str = "energy_limited";
    /// Power limit flag.
    pub const POWER_LIMITED: &str = "power_limited";
    /// Gate flag.
    pub const TANK_GATED: &str = "tank_gated";
    /// Experiments: the force the controller exerts.
    pub const F_APPLIED: &str = "F_applied";
    /// Experiments: `F_applied ẋ` (W).
    pub const P_CTRL: &str = "P_ctrl";
    /// Experiments: the rate of the plant's kinetic energy (W).
    pub const P_PLANT: &str = "P_plant";
    /// `exp1-friction`: the friction torque.
    pub const TAU_FRICTION: &str = "tau_friction";
    /// `exp2`: the penetration.
    pub const DELTA: &str = "delta";
    /// `exp2`: the contact torque.
    pub const TAU_CONTACT: &str = "tau_contact";
    /// `exp2`: 1 in contact.
    pub const IN_CONTACT: &str = "in_contact";
    /// `exp2`: the push torque.
    pub const TAU_PUSH: &str = "tau_push";
    /// `head`: head position (m).
    pub const X_HEAD: &str = "x_head";
    /// `head`: head velocity (m/s).
    pub const V_HEAD: &str = "v_head";
    /// `head`: contact force (N).
    pub const F_CONTACT: &str = "F_contact";
    /// `head`: head acceleration (m/s²).
    pub const A_HEAD: &str = "a_head";
    /// `head`: head acceleration (g).
    pub const A_HEAD_G: &str = "a_head_g";
    /// `head`: power into the head (W).
    pub const P_HEAD: &str = "P_head";
    /// `head`: power through the head's port (W).
    pub const P_HEAD_PORT: &str = "P_head_port";
}

/// The columns of the paper trace, in order.
pub const COLUMNS: [&str; 19] = {
    use column::*;
    [
        T,
        X,
        V,
        X_D,
        X_E,
        E_TOT,
        P_C,
        K_C,
        B,
        F_C,
        U,
        S,
        H_TANK,
        H_PLANT,
        H_TOTAL,
        RESIDUAL,
        ENERGY_LIMITED,
        POWER_LIMITED,
        TANK_GATED,
    ]
};

/// The summary of a run (what `summary.json` holds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario.
    pub scenario: Scenario,
    /// Controller.
    pub controller: Controller,
    /// Integrator name.
    pub integrator: String,
    /// `continuous` or `sampled`.
    pub mode: String,
    /// Controller rate (Hz) in sampled mode.
    pub rate: Option<f64>,
    /// Step (s).
    pub dt: f64,
    /// First time the power limit binds (s).
    pub t_power_limit_first: Option<f64>,
    /// First time the energy limit binds (s).
    pub t_energy_limit_first: Option<f64>,
    /// Largest `E_tot` (J).
    pub max_e_tot: f64,
    /// Largest commanded `P_c` (W).
    pub max_p_c: f64,
    /// Largest step-averaged power actually delivered to the plant, `ΔH_plant / dt` (W).
    pub max_delivered_power: f64,
    /// Smallest `k_c`.
    pub min_k_c: f64,
    /// Largest `b`.
    pub max_b: f64,
    /// `x(t_end) − x_d(t_end)` (m).
    pub final_position_error: f64,
    /// Largest `|H_total(t) − H_total(0)|` (J).
    pub max_h_total_drift: f64,
    /// Largest per-step `|ΔH + D − S|` (J).
    pub max_step_residual: f64,
    /// Recorded steps with the empty-tank gate closed.
    pub gated_steps: usize,
    /// Lowest tank energy (J).
    pub min_h_tank: f64,
    /// Energy dissipated by the controller's damper (J; the damper-lost variant).
    pub dissipated: f64,
    /// Energy supplied from outside (J; the constant controller's actuator).
    pub supplied: f64,
    /// The safety metrics of the experiments (`None` for the reference scenarios).
    pub safety: Option<crate::experiments::SafetyMetrics>,
}

impl Summary {
    /// The JSON object of `summary.json`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut json = serde_json::json!({
            "scenario": self.scenario,
            "controller": self.controller,
            "integrator": self.integrator,
            "mode": self.mode,
            "rate": self.rate,
            "dt": self.dt,
            "t_power_limit_first": self.t_power_limit_first,
            "t_energy_limit_first": self.t_energy_limit_first,
            "max_E_tot": self.max_e_tot,
            "max_P_c": self.max_p_c,
            "max_delivered_power": self.max_delivered_power,
            "min_k_c": self.min_k_c,
            "max_b": self.max_b,
            "final_position_error": self.final_position_error,
            "max_H_total_drift": self.max_h_total_drift,
            "max_step_residual": self.max_step_residual,
            "gated_steps": self.gated_steps,
            "min_H_tank": self.min_h_tank,
            "dissipated": self.dissipated,
            "supplied": self.supplied,
        });
        if let (Some(m), Some(obj)) = (&self.safety, json.as_object_mut())
            && let Ok(serde_json::Value::Object(extra)) = serde_json::to_value(m)
        {
            obj.extend(extra);
        }
        json
    }
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct TankRun {
    /// The compiled closed loop.
    pub system: Phs,
    /// The full simulation result (trace with every model column, ledger).
    pub result: SimulationResult,
    /// The paper trace with [`COLUMNS`].
    pub trace: Trace,
    /// The summary.
    pub summary: Summary,
    /// The names of the loop's quantities.
    pub names: LoopNames,
}

/// What can go wrong.
#[derive(Debug)]
pub enum RunError {
    /// The model did not build or compile.
    Model(PhsError),
    /// The simulation failed (with the partial result).
    Simulation(Box<SimulationFailure>),
    /// A column the paper trace is made from is not in the simulation's trace.
    MissingColumn(MissingColumn),
    /// The ledger has no entry for a part, input or dissipator the metrics read.
    MissingLedgerEntry {
        /// The entry's name.
        name: String,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Model(e) => write!(f, "model: {e}"),
            RunError::Simulation(e) => write!(f, "simulation: {e}"),
            RunError::MissingColumn(e) => write!(f, "trace: {e}"),
            RunError::MissingLedgerEntry { name } => write!(f, "ledger: no entry for '{name}'"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<MissingColumn> for RunError {
    fn from(e: MissingColumn) -> Self {
        RunError::MissingColumn(e)
    }
}

impl From<PhsError> for RunError {
    fn from(e: PhsError) -> Self {
        RunError::Model(e)
    }
}

/// Builds, compiles and simulates a scenario, and derives the paper trace and summary.
pub fn run(opts: &RunOptions) -> Result<TankRun, RunError> {
    let ClosedLoop { graph, names } = build_closed_loop(opts)?;
    let system = compile(&graph)?;
    let x0 = system.initial_state();
    let sim = SimulationOptions { mode: opts.mode, ..SimulationOptions::new(opts.method, opts.dt, opts.t_end) };
    let result = simulate(&system, &x0, sim).map_err(RunError::Simulation)?;
    let (trace, summary) = paper_trace(opts, &names, &system, &result)?;
    Ok(TankRun { system, result, trace, summary, names })
}

/// The paper's columns from a simulation trace of the closed loop `names` describes
/// (compiled into `sys`). Every column it reads must be in the trace: a missing one is an
/// error naming it (the constant controller has no tank, so its `u`, `s` and gate are 0).
pub fn paper_trace(
    opts: &RunOptions,
    names: &LoopNames,
    sys: &Phs,
    result: &SimulationResult,
) -> Result<(Trace, Summary), RunError> {
    let p = &opts.params;
    let tr = &result.trace;
    let col = |name: &str| tr.require_values(name);
    let t = col(columns::TIME)?;
    let nrows = t.len();
    let zeros = vec![0.0; nrows];
    let mom = col(&names.plant)?;
    let x = col(names.controller.position())?;
    let v: Vec<f64> = mom.iter().map(|p0| p0 / p.plant_inertia).collect();
    // the law's outputs as the controller computed them (held between samples in sampled mode)
    let (tank, s, u, gated, law_cols) = match &names.controller {
        ControllerNames::Tank(h) => {
            let c = h.try_map(|n| tr.require(n), |n| tr.require(n))?;
            let law: Vec<Vec<f64>> = c.law.as_array().iter().map(|&&id| tr.values(id)).collect();
            (true, tr.values(c.tank), tr.values(c.u), tr.values(c.tank_gated), law)
        }
        ControllerNames::Constant(_) => (false, zeros.clone(), zeros.clone(), zeros.clone(), Vec::new()),
    };
    let mut law_rows = Vec::with_capacity(nrows);
    let constant_law = ImpedanceLaw::from(p);
    for i in 0..nrows {
        let mut out = [0.0; 11];
        if tank {
            for (k, c) in law_cols.iter().enumerate() {
                out[k] = c[i];
            }
        } else {
            let ImpedanceOutputs { force: f, reference: xd, error: xe } = constant_law.at(t[i], x[i], v[i]);
            let e_tot = 0.5 * p.stiffness * xe * xe + 0.5 * p.plant_inertia * v[i] * v[i];
            out = [f, f, xd, xe, e_tot, f * v[i], p.stiffness, p.damping, 0.0, 0.0, 0.0];
        }
        law_rows.push(out);
    }
    let residual = col(columns::RESIDUAL)?;
    let mut out = Trace::new(COLUMNS.iter().map(|c| (*c).to_owned()).collect());
    let mut summary = Summary {
        scenario: opts.scenario,
        controller: opts.controller,
        integrator: opts.method.name().to_owned(),
        mode: opts.mode.name().into(),
        rate: opts.mode.rate(),
        dt: opts.dt,
        t_power_limit_first: None,
        t_energy_limit_first: None,
        max_e_tot: f64::NEG_INFINITY,
        max_p_c: f64::NEG_INFINITY,
        max_delivered_power: f64::NEG_INFINITY,
        min_k_c: f64::INFINITY,
        max_b: f64::NEG_INFINITY,
        final_position_error: 0.0,
        max_h_total_drift: 0.0,
        max_step_residual: result.ledger.max_abs_residual(),
        gated_steps: 0,
        min_h_tank: f64::INFINITY,
        dissipated: result.ledger.total_dissipated(),
        supplied: result.ledger.total_supplied(),
        safety: None,
    };
    let mut h_total0 = 0.0;
    let mut h_plant_prev = 0.0;
    for i in 0..nrows {
        let l = &law_rows[i];
        let h_tank = 0.5 * s[i] * s[i];
        let h_plant = 0.5 * mom[i] * mom[i] / p.plant_inertia;
        let h_total = h_tank + h_plant;
        if i == 0 {
            h_total0 = h_total;
        } else {
            let dt = t[i] - t[i - 1];
            summary.max_delivered_power = summary.max_delivered_power.max((h_plant - h_plant_prev) / dt);
        }
        h_plant_prev = h_plant;
        let row = [
            t[i],
            x[i],
            v[i],
            l[2],
            l[3],
            l[4],
            l[5],
            l[6],
            l[7],
            l[1],
            u[i],
            s[i],
            h_tank,
            h_plant,
            h_total,
            residual[i],
            l[8],
            l[9],
            gated[i],
        ];
        out.push(&row);
        if l[9] > 0.5 && summary.t_power_limit_first.is_none() {
            summary.t_power_limit_first = Some(t[i]);
        }
        if l[8] > 0.5 && summary.t_energy_limit_first.is_none() {
            summary.t_energy_limit_first = Some(t[i]);
        }
        summary.max_e_tot = summary.max_e_tot.max(l[4]);
        summary.max_p_c = summary.max_p_c.max(l[5]);
        summary.min_k_c = summary.min_k_c.min(l[6]);
        summary.max_b = summary.max_b.max(l[7]);
        summary.max_h_total_drift = summary.max_h_total_drift.max((h_total - h_total0).abs());
        summary.gated_steps += usize::from(gated[i] > 0.5);
        if tank {
            summary.min_h_tank = summary.min_h_tank.min(h_tank);
        }
        if i + 1 == nrows {
            summary.final_position_error = x[i] - l[2];
        }
    }
    if !tank {
        summary.min_h_tank = 0.0;
    }
    if opts.scenario.is_experiment() {
        let (extended, metrics) = crate::experiments::extend_trace(opts, names, sys, result, out)?;
        summary.safety = Some(metrics);
        return Ok((extended, summary));
    }
    Ok((out, summary))
}

impl TankRun {
    /// Writes `trace.csv`, `summary.json`, `fig3_tracking.svg` and `fig4_safety.svg` into
    /// `dir` (created if missing).
    pub fn write_outputs(&self, dir: &std::path::Path, params: &TankParams) -> Result<(), Box<dyn std::error::Error>> {
        use phs::plot::{Panel, Series, write_svg};
        std::fs::create_dir_all(dir)?;
        let mut csv = Vec::new();
        self.trace.write_csv(&mut csv)?;
        phs::files::write_atomic(&dir.join("trace.csv"), &csv)?;
        let mut summary = self.summary.to_json();
        phs_solvers::unsigned_zeros(&mut summary);
        phs::files::write_atomic(&dir.join("summary.json"), serde_json::to_string_pretty(&summary)?.as_bytes())?;
        use column::*;
        let c = |name: &str| self.trace.require_values(name);
        let t = c(T)?;
        let (xd, x, xe) = (c(X_D)?, c(X)?, c(X_E)?);
        let s = |name, values| Series { name, values };
        write_svg(
            &dir.join("fig3_tracking.svg"),
            (800, 480),
            (1, 1),
            &t,
            &[Panel {
                title: "Fig. 3 — tracking: desired x_d, actual x, error x_e",
                y_label: "position [m]",
                series: vec![s("x_d", &xd), s("x", &x), s("x_e", &xe)],
                limits: vec![],
            }],
        )?;
        let cols: Vec<Vec<f64>> =
            [E_TOT, P_C, K_C, B, F_C, H_TANK, H_PLANT, H_TOTAL].into_iter().map(c).collect::<Result<_, _>>()?;
        let panel = |title, y_label, series, limits| Panel { title, y_label, series, limits };
        write_svg(
            &dir.join("fig4_safety.svg"),
            (1000, 900),
            (3, 2),
            &t,
            &[
                panel("E_tot (eq. 7)", "energy [J]", vec![s("E_tot", &cols[0])], vec![("E_max", params.energy_limit)]),
                panel("P_c (eq. 9)", "power [W]", vec![s("P_c", &cols[1])], vec![("P_cmax", params.power_limit)]),
                panel("stiffness k_c (eq. 8)", "k_c [N/m]", vec![s("k_c", &cols[2])], vec![]),
                panel("damping b (eq. 10)", "b [N·s/m]", vec![s("b", &cols[3])], vec![]),
                panel("force F_c (eq. 11)", "F_c [N]", vec![s("F_c", &cols[4])], vec![]),
                panel(
                    "energies",
                    "energy [J]",
                    vec![s("H_tank", &cols[5]), s("H_plant", &cols[6]), s("H_total", &cols[7])],
                    vec![],
                ),
            ],
        )?;
        Ok(())
    }
}
