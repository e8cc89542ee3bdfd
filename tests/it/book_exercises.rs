//! The exercises of the book (`book/src/exercises.md`): every solution runs, and the answer the
//! chapter states is what the run gives.

use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{Method, SimulationOptions, SimulationResult, assert_power_balance, simulate};

use crate::support::{book_model as model, col, last, run_book_model as run};

#[path = "../../examples/book_exercises.rs"]
#[allow(dead_code)]
mod example;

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

fn example_model(name: &str) -> Model {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models").join(name);
    Model::from_file(&file).unwrap_or_else(|d| panic!("{d}"))
}

/// Exercise 6: H(x0) = m g l (1 − cos 0.1) = 0.049009 J, the largest ω = √(2H/I) = 0.4428 rad/s.
#[test]
fn exercise_6_the_pendulums_energy_at_the_start() {
    let model = example_model("pendulum.toml");
    let sys = model.compile().unwrap();
    let h = sys.hamiltonian(&sys.initial_state());
    assert!((h - 2.0 * 9.81 * 0.5 * (1.0 - 0.1f64.cos())).abs() < 1e-12 && (h - 0.049009).abs() < 1e-6, "{h}");
    let r = model.simulate().unwrap();
    let omega = col(&r, "joint.p").iter().map(|p| (p / 0.5).abs()).fold(0.0, f64::max);
    assert!((omega - (2.0 * h / 0.5).sqrt()).abs() < 1e-4 && (omega - 0.4428).abs() < 1e-4, "{omega}");
}

/// Exercise 7: J = [[0, −1], [1, 0]], R = [[b, 0], [0, 0]], G = [[1], [0]].
#[test]
fn exercise_7_j_r_and_g_by_hand() {
    let sys = example_model("mass_spring_damper.toml").compile().unwrap();
    assert_eq!(sys.state_names(), ["mass.p", "spring.q"]);
    let m = sys.matrices_at_initial().unwrap();
    assert_eq!(m.interconnection.to_rows(), [[0.0, -1.0], [1.0, 0.0]]);
    assert_eq!(m.dissipation.to_rows(), [[2.0, 0.0], [0.0, 0.0]]);
    assert_eq!(m.input.to_rows(), [[1.0], [0.0]]);
}

/// Exercise 8: at resonance the current is V/R = 2.5 A and the mean power V²/2R = 6.25 W.
#[test]
fn exercise_8_the_rlc_at_resonance() {
    let (current, power) = crate::support::rlc_current_and_power(5.0);
    assert!((current - 2.5).abs() < 1e-3 && (power - 6.25).abs() < 5e-3, "{current} A, {power} W");
    assert!((1.0 / (2.0 * std::f64::consts::PI * (0.1f64 * 0.01).sqrt()) - 5.03).abs() < 5e-3);
}

/// Exercise 9: ω = K V/(Ra bm + K²) = 1.1988 rad/s, i = bm ω/K.
#[test]
fn exercise_9_the_dc_motors_steady_speed() {
    let mut model = example_model("dc_motor.toml");
    model.simulation.get_or_insert_with(Default::default).t_end = Some(10.0);
    let r = model.simulate().unwrap();
    let omega = last(&r, "rotor.p") / 0.01;
    let expected = 0.01 * 12.0 / (1.0 * 0.1 + 0.01 * 0.01);
    assert!((omega - expected).abs() < 1e-6 && (expected - 1.1988).abs() < 1e-4, "{omega}");
    let current = last(&r, "armature_l.p") / 0.5;
    assert!((current - 0.1 * omega / 0.01).abs() < 1e-4, "{current}");
}

/// Exercise 10: p₁ + p₂ = 1 on every row (a Casimir), H = 0.5 J.
#[test]
fn exercise_10_the_total_momentum_is_a_casimir() {
    let r = run("solutions/two_masses.toml");
    let (p1, p2, h) = (col(&r, "mass1.p"), col(&r, "mass2.p"), col(&r, "H"));
    assert!(p1.iter().zip(&p2).all(|(a, b)| (a + b - 1.0).abs() < 1e-12));
    assert!(h.iter().all(|h| (h - 0.5).abs() < 1e-12));
    assert!(p2.iter().any(|p| *p > 0.5), "the momentum does move from one mass to the other");
}

/// Exercise 11: 3.333 V on both, 0.03333 J dissipated whatever R.
#[test]
fn exercise_11_two_capacitors_lose_the_same_whatever_the_resistor() {
    for (resistance, t_end) in [(10.0, 0.2), (100.0, 2.0)] {
        let mut model = model("solutions/two_capacitors.toml");
        model.set("R", resistance).unwrap();
        model.simulation.as_mut().unwrap().t_end = Some(t_end);
        let r = model.simulate().unwrap();
        assert_power_balance(&r, 1e-12);
        let (v1, v2) = (last(&r, "c1.q") / 1e-3, last(&r, "c2.q") / 2e-3);
        assert!((v1 - 10.0 / 3.0).abs() < 1e-9 && (v2 - 10.0 / 3.0).abs() < 1e-9, "{v1} {v2}");
        let lost = last(&r, "dissipated");
        assert!((lost - 0.5 * (2e-6 / 3e-3) * 100.0).abs() < 1e-9, "R = {resistance}: {lost}");
    }
}

/// Exercise 12: passive with respect to the source, not closed.
#[test]
fn exercise_12_passive_with_respect_to_the_source_only() {
    use phs::solvers::{AUDIT_TOLERANCE, Finding};
    let r = example_model("series_rlc.toml").simulate().unwrap();
    assert!(r.ledger.audit(AUDIT_TOLERANCE).ok());
    let closed = r.ledger.audit_wrt(AUDIT_TOLERANCE, &[]).unwrap();
    assert!(!closed.passive);
    assert!(closed.findings.iter().any(|f| matches!(f, Finding::Supplied { input, .. } if input == "source.e")));
}

/// Exercise 13: 3.93 J reaches the equilibrium 0.92184 rad, 3.92 J and 3.85 J run dry short of it.
#[test]
fn exercise_13_the_smallest_tank_for_the_pendulum() {
    let settle = |h0: f64| crate::tank_sizing::pendulum(h0).0;
    let (a, b, c) = (settle(3.85), settle(3.92), settle(3.93));
    assert!((a - 0.91246).abs() < 1e-5 && (b - 0.92144).abs() < 1e-5 && (c - 0.92184).abs() < 1e-5, "{a} {b} {c}");
    assert!((settle(6.0) - c).abs() < 1e-9);
}

/// Exercise 14: the orders 2 and 4 from two steps against the exact solution.
#[test]
fn exercise_14_the_measured_orders() {
    let (gamma, omega) = (0.2f64, (4.0f64 - 0.04).sqrt());
    let exact = (-gamma * 2.0).exp() * ((omega * 2.0).cos() + gamma / omega * (omega * 2.0).sin());
    let error = |method: Method, dt: f64| {
        let model = model("solutions/damped_oscillator.toml");
        let sys = model.compile().unwrap();
        let opts = SimulationOptions { method, dt, ..model.simulation_options().unwrap() };
        let r = simulate(&sys, &sys.initial_state(), opts).unwrap();
        (last(&r, "spring.q") - exact).abs()
    };
    for (method, order) in [(Method::DiscreteGradient, 2.0), (Method::DiscreteGradient4, 4.0)] {
        let measured = (error(method, 0.01) / error(method, 0.005)).log2();
        assert!((measured - order).abs() < 0.05, "{method}: {measured}");
    }
}

/// Exercise 15: joined directly, the projection books the same 0.03333 J as an impulse.
#[test]
fn exercise_15_the_projection_loses_what_the_resistor_dissipated() {
    let r = run("solutions/capacitors_joined.toml");
    let impulse = r.ledger.dissipators.iter().find(|d| d.name.contains("impulse")).map(|d| d.energy);
    let lost = last(&r, "dissipated");
    assert!((lost - 1.0 / 30.0).abs() < 1e-12, "{lost} {impulse:?}");
    assert!(
        (last(&r, "c1.q") / 1e-3 - 10.0 / 3.0).abs() < 1e-12 && (last(&r, "c2.q") / 2e-3 - 10.0 / 3.0).abs() < 1e-12
    );
}
