//! Structure that depends on the configuration (issue 26 §3): a transformer whose ratio is an
//! expression of a state, `examples/models/crank_spring.toml`. Against the same mechanism
//! reduced to one degree of freedom by hand, `H = p²/2J + ½ k (l sin θ)²`, integrated by RK4
//! at a step 100× finer; the balance is exact per step, and the slider stays where the crank
//! puts it.

use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{SignalMode, SimulationResult, assert_power_balance};

const J: f64 = 0.05;
const L: f64 = 0.2;
const K: f64 = 200.0;

fn run(mode: SignalMode) -> SimulationResult {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/crank_spring.toml");
    let m = Model::from_file(&path).unwrap_or_else(|d| panic!("{d}"));
    let mut opts = m.simulation_options().unwrap();
    opts.mode = mode;
    let sys = m.compile().unwrap_or_else(|d| panic!("{d}"));
    phs::solvers::simulate(&sys, &sys.initial_state(), opts).unwrap_or_else(|f| panic!("{}", f.error))
}

/// θ(t) of the reduced system at `t_end`, by RK4 with `steps` steps.
fn reduced(t_end: f64, steps: usize) -> f64 {
    let f = |[th, p]: [f64; 2]| [p / J, -K * L * th.sin() * L * th.cos()];
    let h = t_end / steps as f64;
    let mut x = [0.3, J * 8.0];
    for _ in 0..steps {
        let k1 = f(x);
        let k2 = f([x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]]);
        let k3 = f([x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]]);
        let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x[0]
}

#[test]
fn a_crank_modulated_by_its_angle_moves_as_the_reduced_mechanism() {
    let r = run(SignalMode::Continuous);
    assert_power_balance(&r, 1e-12);
    let (t, th, x) =
        (r.trace.column("t").unwrap(), r.trace.column("angle.q").unwrap(), r.trace.column("spring.q").unwrap());
    for s in [0.5, 1.0, 2.0] {
        let k = t.iter().position(|&u| (u - s).abs() < 1e-9).unwrap();
        let e = reduced(s, (s * 1e5) as usize);
        assert!((th[k] - e).abs() < 1e-4, "t = {s}: θ = {} against {e}", th[k]);
    }
    // the slider's spring, integrated from l cos θ θ̇, stays at l sin θ: the ratio is evaluated
    // at each step's midpoint, so the two agree to O(h²) over the run
    let gap = th.iter().zip(&x).map(|(a, b)| (L * a.sin() - b).abs()).fold(0.0, f64::max);
    assert!(gap < 1e-6, "slider {gap:e} m off l sin θ");
    let h = r.trace.column("H").unwrap();
    assert!(h.iter().all(|v| (v - h[0]).abs() < 1e-13 * h[0]), "energy conserved to round-off");
    // the ratio is kinematics: a sampled run evaluates it continuously, and matches
    let sampled = run(SignalMode::Sampled { rate: 100.0 });
    assert_eq!(sampled.trace.column("angle.q").unwrap(), th);
    assert_eq!(r.trace.column("crank.ratio").unwrap().first().copied(), Some(L * 0.3f64.cos()));
}
