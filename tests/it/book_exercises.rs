//! The exercises of the book (`book/src/exercises.md`): every solution runs, and the answer the
//! chapter states is what the run gives.

use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{Method, SimulationOptions, SimulationResult, assert_power_balance, simulate};

#[path = "../../examples/book_exercises.rs"]
#[allow(dead_code)]
mod example;

fn model(path: &str) -> Model {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("book/src/models").join(path);
    Model::from_file(&file).unwrap_or_else(|d| panic!("{d}"))
}

fn run(path: &str) -> SimulationResult {
    let r = model(path).simulate().unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_power_balance(&r, 1e-12);
    r
}

fn last(r: &SimulationResult, name: &str) -> f64 {
    let v = r.trace.column(name).unwrap_or_else(|| panic!("no column {name}: {:?}", r.trace.names()));
    v[v.len() - 1]
}

/// Exercise 1: q → F/k = 0.01 m; the force did F·q = 0.01 J of work, half of it is in the
/// spring, the damper took the other half.
#[test]
fn exercise_1_the_damped_step_settles_at_f_over_k() {
    let r = run("solutions/damped_step.toml");
    let q = last(&r, "spring.q");
    assert!((q - 0.01).abs() < 1e-8, "q(15 s) = {q}");
    let (supplied, dissipated) = (last(&r, "supplied"), last(&r, "dissipated"));
    assert!((supplied - 0.01).abs() < 1e-8, "supplied {supplied}");
    assert!((dissipated - 0.005).abs() < 1e-8, "dissipated {dissipated}");
}

/// Exercise 2: the cosh spring's step balance is exact with the discrete gradient, not with
/// the midpoint rule (H is not quadratic).
#[test]
fn exercise_2_the_expression_storage_passes_the_audit() {
    let r = run("solutions/cosh_spring.toml");
    let dg = r.ledger.audit(1e-12).max_rel_residual;
    let m = model("solutions/cosh_spring.toml");
    let sys = m.compile().unwrap();
    let mid = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::Midpoint, 1e-2, 10.0)).unwrap();
    let mid = mid.ledger.audit(1e-12).max_rel_residual;
    eprintln!("cosh spring: discrete gradient {dg:e}, midpoint {mid:e}");
    assert!(dg < 1e-13, "{dg}");
    assert!(mid > 1e-8, "{mid}");
}

/// Exercise 3: the rigid gear compiles to a constraint; kept (the DAE), solved out, and lumped
/// by hand, the load turns at 0.5 rad/s after 1 s: to round-off when eliminated (1e-13 after
/// 1000 steps), to the
/// Newton tolerance with the constraint kept.
#[test]
fn exercise_3_the_rigid_gear_as_a_constraint_eliminated_and_lumped() {
    let geared = model("constraints/geared_load.toml");
    let sys = geared.compile().unwrap();
    assert_eq!(sys.constraints().len(), 1);
    assert_eq!(sys.constraints()[0].element, "load");
    let lumped = last(&run("solutions/geared_load.toml"), "load.p") / 0.2;
    assert!((lumped - 0.5).abs() < 1e-12, "ω_load(1 s) = {lumped}");
    let opts = geared.simulation_options().unwrap();
    let kept = simulate(&sys, &sys.initial_state(), opts).unwrap();
    assert_power_balance(&kept, 1e-12);
    let omega = |r: &SimulationResult| last(r, "load.p") / 0.1;
    assert!((omega(&kept) - 0.5).abs() < 1e-12, "kept: ω_load(1 s) = {}", omega(&kept));
    let g = geared.graph().unwrap();
    let solved = phs::core::compile_with(&g, phs::core::ConstraintMode::Eliminate).unwrap();
    for method in [Method::DiscreteGradient, Method::Rk4] {
        let r = simulate(&solved, &solved.initial_state(), SimulationOptions { method, ..opts }).unwrap();
        assert!((omega(&r) - lumped).abs() < 1e-13, "{method}: ω_load(1 s) = {} against {lumped}", omega(&r));
        // the rotor follows at n = 0.1: its speed is ten times the load's
        let ratio = last(&r, "rotor.p") / 1e-3 / omega(&r);
        assert!((ratio - 10.0).abs() < 1e-12, "{method}: ω_m/ω_l = {ratio}");
    }
}

/// Exercise 4: 2.46 W at k_co = 25 N/m, P_cmax = 4 W from 50 N/m on; E_tot reaches E_max in
/// every run and never exceeds it.
#[test]
fn exercise_4_peak_power_against_stiffness() {
    let rows = example::peak_power_sweep(&[25.0, 50.0, 100.0, 200.0, 400.0]).unwrap();
    for &(k, p, e) in &rows {
        eprintln!("k_co = {k}: max P_c {p}, max E_tot {e}");
        assert!(p <= 4.0 * (1.0 + 1e-9) && e <= 6.0 * (1.0 + 1e-9), "{k}: {p} {e}");
    }
    assert!((rows[0].1 - 2.46).abs() < 5e-3, "the softest controller peaks at 2.46 W: {rows:?}");
    assert!(rows[1..].iter().all(|r| r.1 > 4.0 * (1.0 - 1e-9)), "from k_co = 50 the limit binds: {rows:?}");
    assert!(rows.iter().all(|r| r.2 > 6.0 * (1.0 - 1e-9)), "E_tot reaches E_max in every run: {rows:?}");
}

/// Exercise 5: the audit of the chain.
#[test]
fn exercise_5_the_chain_audit() {
    let (lost, dampers) = example::audit_chain().unwrap();
    assert!(lost > 0.0 && (lost - dampers).abs() < 1e-12);
}
