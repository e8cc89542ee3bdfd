//! Derivative causality compiled, not refused (issue 29): parallel capacitors against
//! `1 − e^(−t/3)`, kept as a constraint and solved out; an inconsistent start refused or
//! projected with its loss booked, against charge conservation; two rigidly joined masses
//! against the hand-merged model, to round-off when eliminated and to Newton's tolerance when
//! kept.

use std::path::PathBuf;

use phs::core::{ConstraintMode, compile_with};
use phs::model::Model;
use phs::solvers::{
    Method, SimulationOptions, SimulationResult, SolverError, StartMode, assert_power_balance, simulate,
};

use crate::support::col;

fn example(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(file)
}

/// The model at `file` compiled with `mode` and run with its own options, changed by `change`.
fn run(
    file: &str,
    mode: ConstraintMode,
    change: impl FnOnce(&mut SimulationOptions, &mut Vec<f64>),
) -> SimulationResult {
    let m = Model::from_file(&example(file)).unwrap_or_else(|d| panic!("{d}"));
    let sys = compile_with(&m.graph().unwrap(), mode).unwrap();
    let mut opts = m.simulation_options().unwrap();
    let mut x0 = sys.initial_state();
    change(&mut opts, &mut x0);
    simulate(&sys, &x0, opts).unwrap_or_else(|f| panic!("{file}: {}", f.error))
}

#[test]
fn parallel_capacitors_charge_as_one_of_the_summed_capacitance() {
    for mode in [ConstraintMode::Keep, ConstraintMode::Eliminate] {
        let r = run("examples/models/parallel_capacitors.toml", mode, |_, _| {});
        assert_power_balance(&r, 1e-12);
        let (t, q1, q2) = (col(&r, "t"), col(&r, "C1.q"), col(&r, "C2.q"));
        let mut err = 0.0f64;
        for k in 0..t.len() {
            let (v1, v2) = (q1[k] / 1.0, q2[k] / 2.0);
            assert!((v1 - v2).abs() <= 1e-14, "{mode:?}: v1 − v2 = {:e} at t = {}", v1 - v2, t[k]);
            err = err.max((v1 - (1.0 - (-t[k] / 3.0).exp())).abs());
        }
        // the midpoint rule's error at dt = 10 ms on τ = 3 s: measured 3.4e-7
        assert!(err < 5e-7, "{mode:?}: largest error against 1 − e^(−t/3): {err:e}");
    }
    // every method runs the eliminated ODE
    let r = run("examples/models/parallel_capacitors.toml", ConstraintMode::Eliminate, |o, _| o.method = Method::Rk4);
    let v = col(&r, "C1.q");
    assert!((v[v.len() - 1] - (1.0 - (-10.0f64 / 3.0).exp())).abs() < 1e-9);
}

#[test]
fn an_inconsistent_start_between_capacitors_is_refused_or_projected_conserving_charge() {
    let file = "examples/models/parallel_capacitors.toml";
    let m = Model::from_file(&example(file)).unwrap();
    let sys = m.compile().unwrap();
    let mut x0 = sys.initial_state();
    x0[0] = 1.0; // v1 = 1 V, v2 = 0
    let opts = m.simulation_options().unwrap();
    let f = simulate(&sys, &x0, opts).unwrap_err();
    assert!(matches!(f.error, SolverError::InconsistentStart { .. }), "{}", f.error);
    let msg = f.error.to_string();
    for part in ["'C2'", "'C2.constraint'", "C1.q = 1", "C2.q = 0", "start = \"project\""] {
        assert!(msg.contains(part), "no `{part}` in: {msg}");
    }
    // projected: the charge 1 C spreads over 3 F, v = 1/3 V, and ½·1·1² − ½·3·(1/3)² = 1/3 J is
    // booked as dissipated at the start
    for mode in [ConstraintMode::Keep, ConstraintMode::Eliminate] {
        let r = run(file, mode, |o, x| {
            o.start = StartMode::Project;
            x[0] = 1.0;
        });
        assert_power_balance(&r, 1e-12);
        let (q1, q2) = (col(&r, "C1.q"), col(&r, "C2.q"));
        assert!((q1[0] - 1.0 / 3.0).abs() < 1e-15 && (q2[0] - 2.0 / 3.0).abs() < 1e-15, "{} {}", q1[0], q2[0]);
        let impulse = r.ledger.dissipators.iter().find(|d| d.name.contains("impulse")).expect("the impulse's entry");
        assert!((impulse.energy - 1.0 / 3.0).abs() < 1e-15, "{mode:?}: loss {}", impulse.energy);
        assert!(impulse.name.starts_with("C2.constraint"), "{}", impulse.name);
        assert!((r.ledger.initial_energy - 0.5).abs() < 1e-15);
        assert!((col(&r, "dissipated")[0] - 1.0 / 3.0).abs() < 1e-15);
        // from there on, the voltage relaxes to 1 V with τ = 3 s from 1/3 V
        let t = col(&r, "t");
        let k = t.len() - 1;
        let expect = 1.0 - (2.0 / 3.0) * (-t[k] / 3.0).exp();
        assert!((q1[k] - expect).abs() < 5e-7, "{mode:?}: v(10 s) = {} against {expect}", q1[k]);
    }
}

#[test]
fn rigidly_joined_masses_move_as_the_hand_merged_mass() {
    let merged = run("tests/fixtures/rigid_pair_merged.toml", ConstraintMode::Keep, |_, _| {});
    let body = col(&merged, "body.p");
    let spring = col(&merged, "spring.q");
    for (mode, tol) in [(ConstraintMode::Eliminate, 1e-14), (ConstraintMode::Keep, 1e-13)] {
        let r = run("tests/fixtures/rigid_pair.toml", mode, |_, _| {});
        assert_power_balance(&r, 1e-12);
        let (p1, p2, q) = (col(&r, "m1.p"), col(&r, "m2.p"), col(&r, "spring.q"));
        let mut worst = 0.0f64;
        for k in 0..p1.len() {
            worst = worst.max((p1[k] + p2[k] - body[k]).abs()).max((q[k] - spring[k]).abs());
            // both at the same speed
            assert!((p1[k] / 1.0 - p2[k] / 2.0).abs() <= 1e-14, "{mode:?}: the speeds differ");
        }
        assert!(worst <= tol, "{mode:?}: {worst:e} from the merged model");
        // the ledger still books each mass by name
        assert!(r.ledger.storage.iter().any(|s| s.element == "m2" && s.last > 0.0));
    }
}

/// A measurement of what a multiplier carries (a probe of the current into `C2`) reads the
/// multiplier's value when it is solved out, as when it is kept.
#[test]
fn a_probe_of_a_solved_out_multiplier_reads_its_value() {
    let src = std::fs::read_to_string(example("examples/models/parallel_capacitors.toml")).unwrap();
    let probe = |extra: &str| {
        let text = src.replace("probes = [\"node.effort\"]", &format!("probes = [\"C2.flow\"]\n{extra}"));
        let m = Model::from_toml(&text, "caps.toml").unwrap();
        let sys = m.compile().unwrap();
        let r = simulate(&sys, &sys.initial_state(), m.simulation_options().unwrap()).unwrap();
        (col(&r, "C2.flow"), col(&r, "C2.q"), col(&r, "t"))
    };
    let (kept, _, _) = probe("");
    let (solved, q2, t) = probe("constraints = \"eliminate\"");
    for k in 1..kept.len() {
        assert!((kept[k] - solved[k]).abs() <= 1e-10, "t = {}: {} kept, {} solved out", t[k], kept[k], solved[k]);
    }
    // and it is the current into C2: its charge's rate, (2/3) e^(−t/3) A at the step's midpoint
    let k = 100;
    let rate = (q2[k] - q2[k - 1]) / (t[k] - t[k - 1]);
    assert!((solved[k] - rate).abs() < 1e-3 * rate.abs(), "{} against {rate}", solved[k]);
}
