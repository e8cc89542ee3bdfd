//! Newton's work per step, pinned so that a regression in the Newton matrix, its refresh policy
//! or the linear step shows as a failing count rather than as a slower run.
//!
//! - A linear model: one factorization for the run, one solve and one evaluation per step (the
//!   midpoint solved for in one go, then checked).
//! - The energy-tank controller (scenario A, signals that read the states): the Newton matrix
//!   includes how the signals depend on the state (finite-difference columns), and each step
//!   starts from the last one's rate, so Newton needs about one and a half iterations per step.
//! - One junction with 10⁶ bonds: the residual's round-off floor grows with the longest sum, and
//!   Newton still converges (release only).

use phs::core::compile;
use phs::solvers::{DENSE_LIMIT, Method, SignalMode, Simulation, SimulationOptions};
use phs_scenarios::energy_tank::{RunOptions, Scenario, run};
use phs_testkit::reference::{chain, star};

#[test]
fn a_linear_step_is_one_solve_and_one_evaluation() {
    for masses in [20, DENSE_LIMIT] {
        let sys = compile(&chain(masses, 1.0, 100.0, 0.5, &[0.1, -0.2, 0.3]).unwrap()).unwrap();
        for method in [Method::DiscreteGradient, Method::Midpoint] {
            let opts = SimulationOptions::new(method, 1e-3, 0.2);
            let mut sim = Simulation::new(&sys, &sys.initial_state(), opts).unwrap();
            while sim.step().unwrap() {}
            let run = sim.finish();
            let s = run.stats;
            assert_eq!(s.steps, 200);
            assert_eq!(s.factorizations, 1, "{method}, {masses} masses: {s:?}");
            assert_eq!(s.newton_iterations, s.steps, "{method}, {masses} masses: {s:?}");
            // the first step evaluates at x before its Newton step; later steps solve first
            assert_eq!(s.evaluations, s.steps + 1, "{method}, {masses} masses: {s:?}");
        }
    }
}

/// A source charging a capacitor through a resistor in conductance form (`i = (u − e_C)/R`): the
/// input matrix carries `1/R` (it carried `R`, and every step then needed a second iteration).
#[test]
fn a_driven_circuit_with_a_conductance_resistor_steps_in_one_solve() {
    use phs::elements::{Capacitor, EffortSource, Profile, Resistor};
    let mut g = phs::core::BondGraph::new();
    let i = g.add_one("i").unwrap();
    let s = g.add("source", EffortSource::new(Profile::sine(5.0, 5.0))).unwrap();
    let r = g.add("resistor", Resistor::new(2.0)).unwrap();
    let c = g.add("capacitor", Capacitor::new(0.01)).unwrap();
    g.bond(s, i).unwrap();
    g.bond(i, r).unwrap();
    g.bond(i, c).unwrap();
    let sys = compile(&g).unwrap();
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 0.2);
    let mut sim = Simulation::new(&sys, &sys.initial_state(), opts).unwrap();
    while sim.step().unwrap() {}
    let s = sim.finish().stats;
    assert_eq!((s.factorizations, s.newton_iterations), (1, s.steps), "{s:?}");
}

/// Two dampers in a resistive loop (behind gyrators, loop gain about 14). With the loop left
/// open in the Newton matrix, Newton converged linearly (a factor 0.65 per iteration at 1 ms)
/// and a step stopped with "Newton did not converge"; the flow Jacobian now closes the loop
/// (`phs-core/src/system/loops.rs`), so each step converges in a few iterations at 1 ms and
/// balances to round-off.
#[test]
fn a_resistive_loop_converges_in_a_few_iterations_at_one_millisecond() {
    let model =
        phs::model::Model::from_toml(include_str!("../fixtures/resistive_loop_gyrators.toml"), "loop.toml").unwrap();
    let sys = model.compile().unwrap();
    assert!(sys.has_resistive_loops());
    let x0 = sys.initial_state();
    let run = phs::solvers::simulate(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient, 1e-3, 0.02)).unwrap();
    phs::solvers::assert_power_balance(&run, 1e-12);
    let per_step = run.stats.newton_iterations as f64 / run.stats.steps as f64;
    eprintln!("{per_step} iterations a step");
    assert!(per_step <= 2.0, "{per_step} Newton iterations a step");
    // and the example model, a loop of gain 14 behind a light mass
    let r = crate::support::run("resistive_loop.toml", Method::DiscreteGradient, 1e-3, 0.5);
    phs::solvers::assert_power_balance(&r, 1e-12);
    let per_step = r.stats.newton_iterations as f64 / r.stats.steps as f64;
    eprintln!("{per_step} iterations a step (resistive_loop.toml)");
    assert!(per_step <= 2.0, "{per_step} Newton iterations a step");
}

#[test]
fn the_tank_controller_converges_in_one_and_a_half_iterations_at_most() {
    // measured: 1.37 (continuous) and 1.05 (sampled) iterations per step, each step starting
    // from the last one's rate; 1.78 and 1.44 from the state, and 3.73 and 1.77 with the signal
    // coupling left out of the matrix
    for (mode, max_per_step) in [(SignalMode::Continuous, 1.45), (SignalMode::Sampled { rate: 1000.0 }, 1.15)] {
        let mut opts = RunOptions::new(Scenario::A);
        opts.mode = mode;
        let r = run(&opts).unwrap();
        let s = r.result.stats;
        assert_eq!(s.steps, 3000);
        let per_step = s.newton_iterations as f64 / s.steps as f64;
        assert!(per_step <= max_per_step, "{mode:?}: {per_step:.3} iterations per step ({s:?})");
        assert!(per_step >= 1.0, "{mode:?}: every step of a nonlinear model iterates ({s:?})");
        // one refresh per step (quadratic convergence keeps the balance at round-off); each
        // refresh evaluates once per coupled state (four here) for its finite differences
        assert!(s.factorizations <= s.steps, "{mode:?}: {s:?}");
        // measured: 5.37 and 4.05
        let evals = s.evaluations as f64 / s.steps as f64;
        assert!(evals <= 5.5, "{mode:?}: {evals:.2} evaluations per step ({s:?})");
    }
}

#[test]
#[ignore = "a junction with 10⁶ bonds: run in release (`cargo test --release -- --ignored`)"]
fn a_junction_with_a_million_bonds_converges() {
    let sys = compile(&star(1_000_000, 1.0, 0.1).unwrap()).unwrap();
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 5e-3);
    let mut sim = Simulation::new(&sys, &sys.initial_state(), opts).unwrap();
    while sim.step().expect("Newton converges at the round-off floor of a 10⁶-term sum") {}
    let run = sim.finish();
    assert_eq!(run.stats.newton_iterations, run.stats.steps);
    let audit = run.ledger.audit(1e-10);
    assert!(audit.balanced, "{audit}");
}

#[test]
fn a_state_decaying_into_subnormals_keeps_converging() {
    // critically damped (k = 2500, b = 100 = 2√(km)): x ∝ e^{−50 t}, below 1e-308 (subnormal)
    // by t = 15 s, where a residual relative to |x| alone would stall above the tolerance
    let sys = compile(&phs_testkit::reference::damped_oscillator(1.0, 2500.0, 100.0, 1.0, 0.0).unwrap()).unwrap();
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-2, 20.0);
    let run = phs::solvers::simulate(&sys, &sys.initial_state(), opts).expect("no Newton failure");
    let x = &run.final_state;
    assert!(x.iter().all(|v| v.abs() < 1e-300), "the state decayed: {x:?}");
    assert_eq!(run.stats.steps, 2000);
}

/// A field (one energy of four states, non-separable): Newton's matrix holds the exact slope of
/// Gonzalez's discrete gradient, each step starts from the last step's rate (`x + h f`, O(h²)
/// from the solution) and solves to a hundredth of the tolerance: 2.00 iterations a step on both
/// pendulums at 1 ms (2.19 on the double pendulum with the midpoint Hessian, 3.05 and 2.34 when
/// each step also started from `x`), one factorization a step.
#[test]
fn a_field_converges_in_about_two_iterations_from_the_last_rate() {
    for (file, most) in [("double_pendulum.toml", 2.3), ("cart_pendulum.toml", 2.1)] {
        let r = crate::support::run(file, Method::DiscreteGradient, 1e-3, 0.5);
        let s = &r.stats;
        let per_step = s.newton_iterations as f64 / s.steps as f64;
        eprintln!("{file}: {per_step:.3} Newton iterations a step");
        assert!((2.0..=most).contains(&per_step), "{file}: {per_step:.3} iterations per step ({s:?})");
        assert_eq!(s.factorizations, s.steps, "{file}: {s:?}");
    }
}
