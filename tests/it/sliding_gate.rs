//! The tank runs dry while it holds a load (issue 25 §1): a pendulum raised by the tank
//! controller (`examples/models/pendulum_tank.toml`) empties its 2 J tank near 0.9 s while
//! gravity pulls back. The gate (14) is a switch each step solves for: the run goes on, the
//! tank lands on ε and never goes below it, the bob is held at rest, and every step's energy
//! balance is exact; with the file part and the built-in one alike, continuous and sampled, and
//! for every initial tank of a sweep. The release-only test shows the trajectory converging as
//! dt → 0 and the regularised gate tending to it as its width goes to 0.

use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{SimulationResult, assert_power_balance};

const EPSILON: f64 = 0.01;

fn path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn run(rel: &str, set: &[(&str, f64)], t_end: f64, dt: f64) -> SimulationResult {
    let mut m = Model::from_file(&path(rel)).unwrap_or_else(|d| panic!("{d}"));
    for (k, v) in set {
        m.set(k, *v).unwrap_or_else(|e| panic!("{e}"));
    }
    let mut opts = m.simulation_options().unwrap();
    opts.t_end = t_end;
    opts.dt = dt;
    let sys = m.compile().unwrap_or_else(|d| panic!("{d}"));
    phs::solvers::simulate(&sys, &sys.initial_state(), opts).unwrap_or_else(|f| panic!("{}", f.error))
}

fn col(r: &SimulationResult, name: &str) -> Vec<f64> {
    r.trace.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// The run's promises: the step balance to round-off, the tank at or above ε (and so above
/// zero), the gate engaged; returns the rows where the tank sits at ε.
fn check_floor(r: &SimulationResult, what: &str) -> usize {
    assert_power_balance(r, 1e-12);
    let h: Vec<f64> = col(r, "ctrl.tank.s").iter().map(|s| 0.5 * s * s).collect();
    let lowest = h.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest >= EPSILON * (1.0 - 1e-12), "{what}: H_tank = {lowest} below ε");
    let at_floor = h.iter().filter(|h| **h <= EPSILON * (1.0 + 1e-8)).count();
    assert!(at_floor > 0, "{what}: the tank never reached ε");
    at_floor
}

#[test]
fn the_pendulum_is_held_when_the_tank_runs_dry() {
    // the floor the checks use is the part instance's, read from the model
    let m = Model::from_file(&path("examples/models/pendulum_tank.toml")).unwrap();
    assert_eq!(m.param("ctrl.epsilon"), Some(EPSILON));
    assert_eq!(m.param("I"), Some(0.5), "I = m l²");
    let r = run("examples/models/pendulum_tank.toml", &[], 1.5, 1e-3);
    let at_floor = check_floor(&r, "file part");
    let (t, q, p) = (col(&r, "t"), col(&r, "gravity.q"), col(&r, "joint.p"));
    // from 1.1 s on the bob is at rest where the tank ran out, short of the reference
    let held = t.iter().position(|&t| t >= 1.1).unwrap();
    for i in held..t.len() {
        assert!((q[i] - q[held]).abs() < 1e-9, "t = {}: q = {} moved from {}", t[i], q[i], q[held]);
        assert!(p[i].abs() < 1e-9, "t = {}: momentum {}", t[i], p[i]);
    }
    assert!(q[held] > 0.6 && q[held] < 0.7, "held at {}", q[held]);
    // the held force balances gravity: −u·s = m g l sin q (the tank does no work on a held load)
    let (u, s) = (col(&r, "ctrl.u"), col(&r, "ctrl.tank.s"));
    let last = t.len() - 1;
    let gravity = 2.0 * 9.81 * 0.5 * q[last].sin();
    assert!((-u[last] * s[last] - gravity).abs() < 1e-6 * gravity, "{} vs {gravity}", -u[last] * s[last]);
    assert!(at_floor > 500, "the tank sits at ε from about 0.9 s ({at_floor} rows)");
}

#[test]
fn the_built_in_part_takes_the_same_steps() {
    let file = run("examples/models/pendulum_tank.toml", &[], 1.2, 1e-3);
    let built_in = run("tests/fixtures/pendulum_tank_built_in.toml", &[], 1.2, 1e-3);
    check_floor(&built_in, "built-in part");
    for c in ["gravity.q", "joint.p", "ctrl.tank.s"] {
        assert_eq!(col(&file, c), col(&built_in, c), "{c}");
    }
}

#[test]
fn the_sampled_law_holds_the_pendulum_too() {
    for rate in [100.0, 1000.0] {
        let r = run("examples/models/pendulum_tank.toml", &[("ctrl.law_rate", rate)], 1.5, 1e-3);
        check_floor(&r, &format!("law sampled at {rate} Hz"));
        let p = col(&r, "joint.p");
        assert!(p[p.len() - 1].abs() < 1e-9, "{rate} Hz: the bob comes to rest ({})", p[p.len() - 1]);
    }
}

#[test]
fn a_sweep_over_the_initial_tank_completes_every_run() {
    let mut out = Vec::new();
    let model = path("examples/models/pendulum_tank.toml");
    let args = [
        "phs",
        "sweep",
        model.to_str().unwrap(),
        "--t-end",
        "1.2",
        "--grid",
        "H0=0.25,0.5,1,1.5,2,3",
        "--metric",
        "ctrl.tank.s:min",
        "--jobs",
        "2",
    ];
    phs_cli::run(args.iter().map(|s| (*s).to_owned()), &mut out).unwrap_or_else(|e| panic!("{e}"));
    let table = String::from_utf8(out).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (status, s_min) = (
        header.iter().position(|h| *h == "status").unwrap(),
        header.iter().position(|h| *h == "min(ctrl.tank.s)").unwrap(),
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    for row in rows {
        assert_eq!(row[status], "ok", "{row:?}");
        let s: f64 = row[s_min].parse().unwrap();
        assert!(0.5 * s * s >= EPSILON * (1.0 - 1e-12), "{row:?}");
    }
}

/// Release only (`cargo test --release -- --ignored`): the hold angle converges as dt → 0 at
/// second order, and the regularised gate (`tests/fixtures/parts/…_regularised.toml`, widths
/// w in J and W) tends to the switch's trajectory as w → 0 (at first order). The numbers are
/// those of `cargo run --release --example sliding_gate`.
#[test]
#[ignore = "release: 330k steps"]
fn the_trajectory_converges_as_dt_and_the_regularisation_go_to_zero() {
    let q = |rel: &str, set: &[(&str, f64)], dt: f64| {
        let r = run(rel, set, 3.0, dt);
        let (t, q) = (col(&r, "t"), col(&r, "gravity.q"));
        // on the 1 ms grid
        let every = (1e-3 / dt).round() as usize;
        (0..t.len()).step_by(every).map(|i| q[i]).collect::<Vec<f64>>()
    };
    let fine = q("examples/models/pendulum_tank.toml", &[], 1e-5);
    let dist = |a: &[f64]| a.iter().zip(&fine).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let e3 = dist(&q("examples/models/pendulum_tank.toml", &[], 1e-3));
    let e4 = dist(&q("examples/models/pendulum_tank.toml", &[], 1e-4));
    eprintln!("switch: max |Δq| against dt = 0.01 ms: dt = 1 ms {e3:e}, 0.1 ms {e4:e}");
    assert!(e3 < 5e-5 && e4 < 1e-6 && e3 / e4 > 30.0, "{e3:e} {e4:e}");
    let reg = "tests/fixtures/pendulum_tank_regularised.toml";
    let r3 = dist(&q(reg, &[("ctrl.w_H", 1e-3), ("ctrl.w_P", 1e-3)], 1e-5));
    let r4 = dist(&q(reg, &[("ctrl.w_H", 1e-4), ("ctrl.w_P", 1e-4)], 1e-5));
    eprintln!("regularised gate at dt = 0.01 ms: max |Δq| against the switch: w = 1e-3 {r3:e}, 1e-4 {r4:e}");
    assert!(r3 < 2e-4 && r4 < 2e-5 && r3 / r4 > 5.0, "{r3:e} {r4:e}");
}
