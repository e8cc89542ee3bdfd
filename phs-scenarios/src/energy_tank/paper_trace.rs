//! The paper trace: the paper's quantities, one row per step, and the [`Summary`] of a run,
//! derived from the simulation's trace of the closed loop.

use phs_core::Phs;
use phs_elements::controllers::{ImpedanceLaw, ImpedanceOutputs};
use phs_solvers::{SimulationResult, Trace, columns};
use serde::Serialize;

use super::{Controller, ControllerNames, LoopNames, RunError, RunOptions, Scenario, column};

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
