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

/// The two-link arm's Hamilton equations reduced by hand: `H = T(q₂, p) + ½ k |x(q) − x_r|²`,
/// `T = (M₂₂ p₁² − 2 M₁₂ p₁ p₂ + M₁₁ p₂²)/(2D)` (point masses at the links' ends), the tip
/// `x(q) = (l₁ cos q₁ + l₂ cos(q₁+q₂), l₁ sin q₁ + l₂ sin(q₁+q₂))`.
fn arm2(s: &[f64; 4]) -> [f64; 4] {
    let (m1, m2, l1, l2, k, xr, yr) = (1.0, 1.0, 0.5, 0.4, 50.0, 0.6, 0.2);
    let [q1, q2, p1, p2] = *s;
    let (c2, s2) = (q2.cos(), q2.sin());
    let m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
    let m12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
    let m22 = m2 * l2 * l2;
    let d = m11 * m22 - m12 * m12;
    let n = m22 * p1 * p1 - 2.0 * m12 * p1 * p2 + m11 * p2 * p2;
    let (dm11, dm12) = (-2.0 * m2 * l1 * l2 * s2, -m2 * l1 * l2 * s2);
    let dn = -2.0 * dm12 * p1 * p2 + dm11 * p2 * p2;
    let dd = dm11 * m22 - 2.0 * m12 * dm12;
    let dt_dq2 = (dn * d - n * dd) / (2.0 * d * d);
    let (x, y) = (l1 * q1.cos() + l2 * (q1 + q2).cos(), l1 * q1.sin() + l2 * (q1 + q2).sin());
    let (fx, fy) = (k * (x - xr), k * (y - yr));
    // ∂V/∂q = J(q)ᵀ F
    let j = [[-l1 * q1.sin() - l2 * (q1 + q2).sin(), -l2 * (q1 + q2).sin()], [x, l2 * (q1 + q2).cos()]];
    let j10 = l1 * q1.cos() + l2 * (q1 + q2).cos();
    let dv1 = j[0][0] * fx + j10 * fy;
    let dv2 = j[0][1] * fx + j[1][1] * fy;
    [(m22 * p1 - m12 * p2) / d, (m11 * p2 - m12 * p1) / d, -dv1, -(dt_dq2 + dv2)]
}

#[test]
fn a_two_link_arm_through_its_jacobian_moves_as_the_reduced_mechanism() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/arm2_tip_spring.toml");
    let m = Model::from_file(&path).unwrap_or_else(|d| panic!("{d}"));
    let sys = m.compile().unwrap_or_else(|d| panic!("{d}"));
    let r = phs::solvers::simulate(&sys, &sys.initial_state(), m.simulation_options().unwrap())
        .unwrap_or_else(|f| panic!("{}", f.error));
    assert_power_balance(&r, 1e-12);
    let col = |n: &str| r.trace.column(n).unwrap_or_else(|| panic!("{n}"));
    let (t, q1, q2) = (col("t"), col("arm.q1"), col("arm.q2"));
    // RK4 at 10 µs
    let mut x = [0.3, 0.8, 0.0, 0.0];
    let h = 1e-5;
    let mut worst = 0.0f64;
    for k in 1..=300_000 {
        let k1 = arm2(&x);
        let a = |s: f64, d: &[f64; 4]| std::array::from_fn::<f64, 4, _>(|i| x[i] + s * d[i]);
        let k2 = arm2(&a(h / 2.0, &k1));
        let k3 = arm2(&a(h / 2.0, &k2));
        let k4 = arm2(&a(h, &k3));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        if k % 100 == 0 {
            let row = k / 100;
            assert!((t[row] - k as f64 * h).abs() < 1e-9);
            worst = worst.max((q1[row] - x[0]).abs()).max((q2[row] - x[1]).abs());
        }
    }
    eprintln!("arm2: joint angles {worst:e} rad off the reduced reference over 3 s");
    assert!(worst < 1e-4, "joint angles {worst:e} rad off the reduced reference over 3 s");
    // the tip springs, integrated from J(q) q̇, stay where the arm's tip is
    let (sx, sy) = (col("spring_x.q"), col("spring_y.q"));
    let gap = (0..t.len())
        .map(|i| {
            let x = 0.5 * q1[i].cos() + 0.4 * (q1[i] + q2[i]).cos() - 0.6;
            let y = 0.5 * q1[i].sin() + 0.4 * (q1[i] + q2[i]).sin() - 0.2;
            (sx[i] - x).abs().max((sy[i] - y).abs())
        })
        .fold(0.0, f64::max);
    eprintln!("arm2: tip springs {gap:e} m off the tip");
    assert!(gap < 2e-6, "tip springs {gap:e} m off the tip");
}
