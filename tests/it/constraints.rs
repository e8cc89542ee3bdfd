//! Holonomic constraints (issue 29): port-Hamiltonian DAEs whose multipliers do no work over
//! any step. The Cartesian pendulum against the exact period of the nonlinear pendulum; the
//! four-particle benchmark of Kinon, Morandin and Schulze against an independent reference (an
//! index-1 formulation integrated by RK4 with projection, `examples/reference/four_particles.py`,
//! whose output is committed); the refusals of an inconsistent start, of a singular constraint
//! and of a method that does not solve constraints.

use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{Method, SimulationOptions, SolverError, assert_power_balance, simulate};

use phs_testkit::reference::{crossing_period, pendulum_period};

use crate::support::{col, run};

/// The largest `|x² + y² − L²|` over the nodes.
fn rod_residual(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| (a * a + b * b - 1.0).abs()).fold(0.0, f64::max)
}

#[test]
fn the_cartesian_pendulum_has_the_exact_period_to_second_order_and_keeps_its_rod() {
    let exact = pendulum_period(1.0, 9.81, std::f64::consts::FRAC_PI_2);
    let mut errors = Vec::new();
    for dt in [1e-2, 1e-3] {
        let r = run("pendulum_cartesian.toml", Method::DiscreteGradient, dt, 5.0);
        assert_power_balance(&r, 1e-12);
        let (x, y, px) = (col(&r, "mass.x"), col(&r, "mass.y"), col(&r, "mass.px"));
        assert!(rod_residual(&x, &y) <= 1e-12, "dt = {dt}: |x|² − L² reached {:e}", rod_residual(&x, &y));
        let err = (crossing_period(&col(&r, "t"), &x, &px).unwrap() - exact) / exact;
        errors.push(err);
    }
    // measured: 1.121e-4 at 10 ms, 1.121e-6 at 1 ms
    assert!(errors[0].abs() < 1.2e-4 && errors[1].abs() < 1.2e-6, "period errors {errors:?}");
    let order = (errors[0] / errors[1]).log10();
    assert!((order - 2.0).abs() < 0.05, "observed order {order} from {errors:?}");
}

#[test]
fn the_rods_multiplier_is_its_tension_three_times_the_weight_at_the_bottom() {
    // the force on the mass is −λ ∇̄g = −2λ (x, y): the tension is 2λL, which from rest at 90°
    // is 3 m g at the bottom (energy: m v² = 2 m g L there)
    let r = run("pendulum_cartesian.toml", Method::DiscreteGradient, 1e-3, 1.0);
    let lambda = col(&r, "mass.rod.lambda");
    let peak = 2.0 * lambda.iter().cloned().fold(0.0, f64::max);
    assert!((peak - 3.0 * 9.81).abs() < 1e-3 * 3.0 * 9.81, "peak tension {peak} N");
    let g = col(&r, "mass.rod.g");
    assert!(g.iter().all(|v| v.abs() <= 1e-12), "the trace's residual column");
}

#[test]
fn the_midpoint_rule_keeps_the_rod_too() {
    let r = run("pendulum_cartesian.toml", Method::Midpoint, 1e-2, 5.0);
    assert_power_balance(&r, 1e-12);
    assert!(rod_residual(&col(&r, "mass.x"), &col(&r, "mass.y")) <= 1e-12);
}

/// 100 periods at 10 ms: 23 700 steps (release: `cargo test --release -- --ignored`).
#[test]
#[ignore = "long: run in release"]
fn the_cartesian_pendulum_keeps_its_energy_over_a_hundred_periods() {
    let exact = pendulum_period(1.0, 9.81, std::f64::consts::FRAC_PI_2);
    let r = run("pendulum_cartesian.toml", Method::DiscreteGradient, 1e-2, 100.0 * exact);
    assert_power_balance(&r, 1e-12);
    let h = col(&r, "H");
    let drift = h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max) / h[0];
    assert!(drift < 1e-12, "relative energy drift {drift:e}");
    assert!(rod_residual(&col(&r, "mass.x"), &col(&r, "mass.y")) <= 1e-12);
}

/// The double pendulum two ways (issue 26 §5): in Cartesian coordinates with two rods as
/// constraints, and as the field of angles and momenta. Both are second order in different
/// coordinates: their angles differ by the step's error (measured: at most 1.0e-4 and 2.0e-4 rad
/// over the 2 s at 1 ms; at 2 s, 3.9e-5 and 1.2e-4 rad at 1 ms, 3.9e-7 and 1.2e-6 at 0.1 ms), and
/// both balance to round-off.
#[test]
fn the_double_pendulum_in_cartesian_coordinates_follows_the_field_of_angles() {
    let cart = run("double_pendulum_cartesian.toml", Method::DiscreteGradient, 1e-3, 2.0);
    let field = run("double_pendulum.toml", Method::DiscreteGradient, 1e-3, 2.0);
    assert_power_balance(&cart, 1e-12);
    assert_power_balance(&field, 1e-12);
    let (x1, y1, x2, y2) =
        (col(&cart, "masses.x1"), col(&cart, "masses.y1"), col(&cart, "masses.x2"), col(&cart, "masses.y2"));
    let (t1, t2) = (col(&field, "arm.theta1"), col(&field, "arm.theta2"));
    let mut worst = 0.0f64;
    for k in 0..t1.len() {
        let a1 = x1[k].atan2(-y1[k]);
        let a2 = (x2[k] - x1[k]).atan2(-(y2[k] - y1[k]));
        worst = worst.max((a1 - t1[k]).abs()).max((a2 - t2[k]).abs());
    }
    assert!(worst < 3e-4, "the angles differ by {worst:e} rad");
    for c in ["masses.rod1.g", "masses.rod2.g"] {
        assert!(col(&cart, c).iter().all(|g| g.abs() <= 1e-12), "{c}");
    }
}

/// The reference's samples: `(t, H, positions)`.
fn reference() -> Vec<(f64, f64, Vec<f64>)> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/reference/four_particles.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let q = s["q"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect();
            (s["t"].as_f64().unwrap(), s["H"].as_f64().unwrap(), q)
        })
        .collect()
}

#[test]
fn the_four_particles_follow_the_independent_reference_and_their_links_hold() {
    let r = run("four_particles.toml", Method::DiscreteGradient, 1e-2, 10.0);
    assert_power_balance(&r, 1e-12);
    let t = col(&r, "t");
    let h = col(&r, "H");
    let names: Vec<String> = (0..4).flat_map(|i| ["x", "y", "z"].map(|a| format!("frame.q{i}{a}"))).collect();
    let q: Vec<Vec<f64>> = names.iter().map(|n| col(&r, n)).collect();
    // the links at every node
    let mut worst = 0.0f64;
    for k in 0..t.len() {
        for (i, j) in [(0, 1), (2, 3)] {
            let d2: f64 = (0..3).map(|a| (q[3 * j + a][k] - q[3 * i + a][k]).powi(2)).sum();
            worst = worst.max((d2 - 1.0).abs());
        }
    }
    assert!(worst <= 1e-12, "a link's |d|² − 1 reached {worst:e}");
    // H falls only by what the damper takes: measured H(10 s) = 0.678806 J, the reference's
    // 0.678834 J (dt² = 1e-4: the step's error, 4e-5 of H; 3e-7 at dt = 1 ms)
    for (ts, hs, qs) in reference() {
        let k = t.iter().position(|&u| (u - ts).abs() < 1e-9).unwrap();
        assert!((h[k] - hs).abs() < 5e-5, "t = {ts}: H = {} against {hs}", h[k]);
        let dq = (0..12).map(|c| (q[c][k] - qs[c]).abs()).fold(0.0, f64::max);
        assert!(dq < 3e-4, "t = {ts}: positions off by {dq:e}");
    }
    assert!(h.windows(2).all(|w| w[1] <= w[0] + 1e-14), "the energy rose in a step");
}

/// The example's text with `old` replaced by `new` (a variant of the example model).
fn variant(file: &str, old: &str, new: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models").join(file);
    let src = std::fs::read_to_string(path).unwrap();
    assert!(src.contains(old), "{file} has no `{old}`");
    src.replace(old, new)
}

#[test]
fn an_inconsistent_start_is_refused_with_the_constraint_and_the_values() {
    // off the rod: refused when the element is built, at the element's `constraints`
    let src = variant("pendulum_cartesian.toml", "initial = [\"L\", 0, 0, 0]", "initial = [0.9, 0, 0, 0]");
    let msg =
        Model::from_toml(&src, "pendulum_off.toml").and_then(|m| m.compile().map(|_| ())).unwrap_err().to_string();
    for part in ["pendulum_off.toml:", "'mass'", "'rod'", "x^2 + y^2 - L^2 = 0", "g = -1.900e-1", "x = 0.9"] {
        assert!(msg.contains(part), "no `{part}` in: {msg}");
    }
    // on the rod, moving off it: refused before the first step
    let m =
        Model::from_file(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/pendulum_cartesian.toml"))
            .unwrap();
    let sys = m.compile().unwrap();
    let mut x0 = sys.initial_state();
    x0[2] = 0.5; // p_x: along the rod
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-2, 1.0);
    let f = simulate(&sys, &x0, opts).unwrap_err();
    let msg = f.error.to_string();
    assert!(matches!(f.error, SolverError::InconsistentStart { .. }), "{msg}");
    for part in ["'mass.rod'", "moves off it", "∇g·ẋ = 1.000e0", "mass.px = 0.5"] {
        assert!(msg.contains(part), "no `{part}` in: {msg}");
    }
    // a tangential velocity is consistent
    x0[2] = 0.0;
    x0[3] = 0.5;
    assert!(simulate(&sys, &x0, opts).is_ok());
}

#[test]
fn a_singular_constraint_and_a_method_that_cannot_solve_constraints_are_refused() {
    let src = variant(
        "pendulum_cartesian.toml",
        "constraints = { rod = \"x^2 + y^2 - L^2\" }",
        "constraints = { rod = \"x^2 + y^2 - L^2\", again = \"2*(x^2 + y^2 - L^2)\" }",
    );
    let msg = Model::from_toml(&src, "twice.toml").and_then(|m| m.compile().map(|_| ())).unwrap_err().to_string();
    for part in ["twice.toml:", "'mass'", "'rod', 'again'", "singular"] {
        assert!(msg.contains(part), "no `{part}` in: {msg}");
    }
    let m =
        Model::from_file(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/pendulum_cartesian.toml"))
            .unwrap();
    let sys = m.compile().unwrap();
    for method in [Method::Gauss2, Method::Rk4, Method::DiscreteGradient4] {
        let f = simulate(&sys, &sys.initial_state(), SimulationOptions::new(method, 1e-2, 1.0)).unwrap_err();
        let msg = f.error.to_string();
        assert!(msg.contains("'mass.rod', index 3") && msg.contains("discrete-gradient or midpoint"), "{msg}");
    }
}

/// Newton's cost a step, pinned (counts, not times): the dense matrix of differences is kept
/// across steps while Newton converges fast with it, and each step starts from the last one's
/// increment. Measured: pendulum 4.9 iterations, 16.9 evaluations, 0.98 factorizations a step;
/// four particles 6.7, 19.2, 0.44 (26 unknowns: a refresh costs 26 evaluations); the
/// capacitors 2.0, 3.0, 0.01.
#[test]
fn a_constrained_step_takes_a_few_newton_iterations() {
    for (file, most) in
        [("pendulum_cartesian.toml", 20.0), ("four_particles.toml", 25.0), ("parallel_capacitors.toml", 4.0)]
    {
        let r = run(file, Method::DiscreteGradient, 1e-2, 2.0);
        let s = r.stats;
        let per_step = |k: usize| k as f64 / s.steps as f64;
        let (iters, evals) = (per_step(s.newton_iterations), per_step(s.evaluations));
        eprintln!(
            "{file}: {iters:.2} iterations, {evals:.1} evaluations, {:.2} factorizations a step",
            per_step(s.factorizations)
        );
        assert!(iters <= 8.0 && evals <= most, "{file}: {iters} iterations, {evals} evaluations a step");
    }
}
