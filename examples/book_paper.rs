//! The book's paper chapter: the energy-tank impedance controller of Tadele, de Vries and
//! Stramigioli (2014) as one library part around a 1 kg mass, scenario A. Its headline claims,
//! checked by `tests/it/book.rs`: the power limit binds before the energy limit (the order the
//! paper describes), both limits hold, the target is reached, and the closed loop is lossless
//! to round-off (`H_tank + H_plant` constant, nothing supplied from outside).
//!
//! Run: `cargo run --release --example book_paper`

use phs::prelude::*;
use phs::solvers::{Method, SimulationOptions, SimulationResult, assert_no_external_supply, simulate};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// What scenario A shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Findings {
    /// First time the power limit binds (s).
    pub power_limit_first: f64,
    /// First time the energy limit binds (s).
    pub energy_limit_first: f64,
    /// Largest `E_tot` (J) and `P_c` (W).
    pub max_e_tot: f64,
    /// Largest commanded power (W).
    pub max_p_c: f64,
    /// `|x(3 s) − 1 m|`.
    pub final_error: f64,
    /// Largest `|H(t) − H(0)|` of the closed loop (J).
    pub energy_drift: f64,
}

/// Builds and runs scenario A.
pub fn scenario_a() -> Res<(SimulationResult, Findings)> {
    // ANCHOR: part
    // the paper's parameters: k_co = 100 N/m, b_o = 20 N·s/m, E_max = 6 J, P_cmax = 4 W,
    // a minimum-jerk move 0 → 1 m in 0.5 s, a 6 J tank, ε = 0.01 J
    let params = TankParams {
        // the plant and the task
        plant_inertia: 1.0,
        reference: Profile::minimum_jerk(0.0, 1.0, 0.5),
        // the impedance law and its limits
        stiffness: 100.0,
        damping: 20.0,
        energy_limit: 6.0,
        power_limit: 4.0,
        // the tank
        initial_tank_energy: 6.0,
        epsilon: 0.01,
        ..TankParams::default()
    };
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let mass = g.add("mass", Mass::new(1.0))?;
    g.bond(v, mass)?;
    // tank + MTF + computational unit, one reusable part with the power port `plant`
    let ctrl = g.add_subsystem("ctrl", EnergyTankController::new(params).graph()?)?;
    g.bond(v, g.port_named(ctrl, "plant")?)?;
    let sys = compile(&g)?;
    let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 3.0))?;
    assert_no_external_supply(&run); // a closed, lossless loop: nothing comes from outside
    // ANCHOR_END: part
    let col = |n: &str| run.trace.column(n).ok_or_else(|| format!("no column {n}"));
    let (t, h) = (col("t")?, col("H")?);
    let first = |flag: &[f64]| flag.iter().position(|&f| f > 0.5).map(|k| t[k]);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let x = col("ctrl.position.q")?;
    let findings = Findings {
        power_limit_first: first(&col("ctrl.law.power_limited")?).ok_or("the power limit never binds")?,
        energy_limit_first: first(&col("ctrl.law.energy_limited")?).ok_or("the energy limit never binds")?,
        max_e_tot: max(&col("ctrl.law.E_tot")?),
        max_p_c: max(&col("ctrl.law.P_c")?),
        final_error: (x[x.len() - 1] - 1.0).abs(),
        energy_drift: h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max),
    };
    Ok((run, findings))
}

fn main() -> Res<()> {
    let (run, f) = scenario_a()?;
    println!("{} rows; {f:#?}", run.trace.len());
    Ok(())
}
