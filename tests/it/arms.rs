//! Robot arms (issue 27) against references computed here independently: the 2-link arm's
//! closed-form `M(q)` in Hamilton's equations integrated by a fine RK4; `M(q)` of the 7-DOF arm
//! and of random trees as the sum over links of `m J_vᵀ J_v + J_ωᵀ I J_ω` with Jacobians by
//! finite differences of the forward kinematics; the gravity torques and the Hessian by finite
//! differences of the energy and the gradient; and every run balanced per step and passive.

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use phs::core::Hamiltonian;
use phs::elements::arm::dynamics::{self, Work};
use phs::elements::arm::{Arm, ArmEnergy, Chain, urdf};
use phs::prelude::{BondGraph, compile};
use phs::solvers::{Method, SimulationOptions, SimulationResult, assert_passive, assert_power_balance, simulate};
use phs_testkit::arms::random_chain;
use phs_testkit::random::Xorshift;

use crate::support::{at_times, col, rk4, run};

const ARM7: &str = include_str!("../../examples/models/arm7.urdf");

/// The 2-link arm's Hamilton equations by hand, `q₂` relative, with the closed form
/// `M = [[a + 2b cos q₂, d + b cos q₂], [d + b cos q₂, d]]` and `∂M/∂q₂ = −b sin q₂ [[2, 1], [1, 0]]`.
fn two_link(s: &[f64; 4]) -> [f64; 4] {
    let (m, l, g) = (1.0, 0.5, 9.81);
    let (lc, i) = (l / 2.0, m * l * l / 12.0);
    let (a, b, d) = (m * lc * lc + i + m * (l * l + lc * lc) + i, m * l * lc, m * lc * lc + i);
    let [q1, q2, p1, p2] = *s;
    let (m11, m12, m22) = (a + 2.0 * b * q2.cos(), d + b * q2.cos(), d);
    let det = m11 * m22 - m12 * m12;
    let (v1, v2) = ((m22 * p1 - m12 * p2) / det, (m11 * p2 - m12 * p1) / det);
    let dv1 = g * (m * lc * q1.cos() + m * (l * q1.cos() + lc * (q1 + q2).cos()));
    let dv2 = g * m * lc * (q1 + q2).cos();
    [v1, v2, -dv1, -(b * q2.sin() * v1 * (v1 + v2) + dv2)]
}

#[test]
fn the_vertical_two_link_arm_follows_its_closed_form_equations() {
    let times = [0.25, 0.5, 1.0, 2.0];
    let reference = rk4(two_link, [0.3, 0.5, 0.0, 0.0], 2.0, 200_000, &times);
    let r = run("arm2_vertical.toml", Method::DiscreteGradient, 1e-3, 2.0);
    assert_power_balance(&r, 1e-12);
    let got = at_times(&r, ["arm.body.q1", "arm.body.q2"], &times);
    for ((t, g), e) in times.iter().zip(&got).zip(&reference) {
        let err = (g[0] - e[0]).abs().max((g[1] - e[1]).abs());
        // second order at dt = 1 ms (measured: 8.9e-5 rad at 2 s; 8.9e-7 at 0.1 ms)
        assert!(err < 2e-4, "t = {t}: q = {g:?}, reference {:?} (error {err:e})", &e[..2]);
    }
    let h = col(&r, "H");
    let drift = h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-12 * h[0], "energy drift {drift:e} J of {} J", h[0]);
    // the URDF of the same arm, and its list of joints in a model file, give the same trace,
    // number for number
    let u = run("arm2_vertical_urdf.toml", Method::DiscreteGradient, 1e-3, 2.0);
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/arm2_vertical_joints.toml");
    let m = phs::model::Model::from_file(&path).unwrap_or_else(|d| panic!("{d}"));
    let l = m.simulate().unwrap_or_else(|e| panic!("{e}"));
    for name in ["arm.body.q1", "arm.body.q2", "arm.body.p_q1", "arm.body.p_q2", "H"] {
        assert_eq!(col(&r, name), col(&u, name), "{name}: the URDF");
        assert_eq!(col(&u, name), col(&l, name), "{name}: the list of joints");
    }
}

/// Each link's centre of mass and rotation at `q`.
fn frames(chain: &Chain, q: &[f64]) -> Vec<(Vector3<f64>, Matrix3<f64>)> {
    let mut w = Work::<f64>::new(chain.dof());
    dynamics::kinematics(chain, q, &mut w);
    (0..chain.dof())
        .map(|i| {
            let r = Matrix3::from_fn(|a, b| w.rot[i].0[a][b]);
            (Vector3::from(w.pos[i].re()) + r * Vector3::from(chain.joints[i].link.com), r)
        })
        .collect()
}

/// `M(q) = Σ mᵢ J_vᵢᵀ J_vᵢ + J_ωᵢᵀ Iᵢ J_ωᵢ`, the Jacobians by fourth-order central differences
/// of the forward kinematics (`J_ω` from `Ṙ Rᵀ`), step 1e-3: truncation and round-off both
/// near 1e-13.
fn mass_by_jacobians(chain: &Chain, q: &[f64]) -> Vec<f64> {
    let n = chain.dof();
    let h = 1e-3;
    let at = frames(chain, q);
    let shifted = |k: usize, s: f64| {
        let mut x = q.to_vec();
        x[k] += s;
        frames(chain, &x)
    };
    // columns[k][link] = (J_v, J_ω) of that link for joint k
    let columns: Vec<Vec<(Vector3<f64>, Vector3<f64>)>> = (0..n)
        .map(|k| {
            let (a, b, c, d) = (shifted(k, -2.0 * h), shifted(k, -h), shifted(k, h), shifted(k, 2.0 * h));
            (0..n)
                .map(|l| {
                    let v = (a[l].0 - 8.0 * b[l].0 + 8.0 * c[l].0 - d[l].0) / (12.0 * h);
                    let rdot = (a[l].1 - 8.0 * b[l].1 + 8.0 * c[l].1 - d[l].1) / (12.0 * h);
                    let s = rdot * at[l].1.transpose();
                    (v, Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)]))
                })
                .collect()
        })
        .collect();
    let mut m = vec![0.0; n * n];
    for (l, j) in chain.joints.iter().enumerate() {
        let r = at[l].1;
        let i_w = r * Matrix3::from_fn(|a, b| j.link.inertia[a][b]) * r.transpose();
        for a in 0..n {
            for b in 0..n {
                let ((va, wa), (vb, wb)) = (columns[a][l], columns[b][l]);
                m[a * n + b] += j.link.mass * va.dot(&vb) + wa.dot(&(i_w * wb));
            }
        }
    }
    m
}

fn assert_mass_matrix(chain: &Chain, q: &[f64], what: &str) {
    let n = chain.dof();
    let m = ArmEnergy::new(Arc::new(chain.clone())).mass_matrix(q);
    let want = mass_by_jacobians(chain, q);
    let scale = want.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for (k, (x, y)) in m.iter().zip(&want).enumerate() {
        assert!((x - y).abs() < 1e-10 * scale, "{what}: M[{}, {}] = {x}, independently {y}", k / n, k % n);
    }
    let mut w = Work::<f64>::new(n);
    dynamics::kinematics(chain, q, &mut w);
    dynamics::mass_matrix(chain, &mut w);
    assert!(dynamics::factor(&mut w), "{what}: M(q) is not positive definite");
    for a in 0..n {
        for b in 0..n {
            assert_eq!(m[a * n + b], m[b * n + a], "{what}: symmetric");
        }
    }
}

#[test]
fn the_seven_joint_arm_has_the_mass_matrix_of_its_link_jacobians() {
    let chain = urdf::parse(ARM7, Some("flange"), [0.0; 3]).unwrap();
    assert_eq!(chain.dof(), 7);
    let mut r = Xorshift::new(3);
    for k in 0..5 {
        let q: Vec<f64> = (0..7).map(|_| r.uniform(-2.5, 2.5)).collect();
        assert_mass_matrix(&chain, &q, &format!("arm7, configuration {k}"));
    }
}

#[test]
fn random_trees_have_the_mass_matrix_of_their_link_jacobians() {
    let mut r = Xorshift::new(7);
    for n in [1, 2, 4, 7, 9] {
        let chain = random_chain(&mut r, n);
        for k in 0..3 {
            let q: Vec<f64> = (0..n).map(|_| r.uniform(-2.0, 2.0)).collect();
            assert_mass_matrix(&chain, &q, &format!("{n} joints, configuration {k}"));
        }
    }
}

/// `∇H` against central differences of `H`, and `∇²H` against central differences of `∇H`.
fn assert_derivatives(e: &ArmEnergy, x: &[f64], what: &str) {
    let dim = x.len();
    let (mut g, mut hh) = (vec![0.0; dim], vec![0.0; dim * dim]);
    e.gradient(x, &mut g);
    e.hessian(x, &mut hh);
    let d = 1e-6;
    for i in 0..dim {
        let (mut a, mut b) = (x.to_vec(), x.to_vec());
        a[i] += d;
        b[i] -= d;
        let fd = (e.energy(&a) - e.energy(&b)) / (2.0 * d);
        assert!((g[i] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "{what}: ∂H/∂x{i} = {}, by differences {fd}", g[i]);
        let (mut ga, mut gb) = (vec![0.0; dim], vec![0.0; dim]);
        e.gradient(&a, &mut ga);
        e.gradient(&b, &mut gb);
        for j in 0..dim {
            let fd = (ga[j] - gb[j]) / (2.0 * d);
            let got = hh[j + i * dim];
            assert!((got - fd).abs() < 1e-5 * (1.0 + fd.abs()), "{what}: ∂²H/∂x{i}∂x{j} = {got}, by differences {fd}");
            assert_eq!(got, hh[i + j * dim], "{what}: symmetric");
        }
    }
}

#[test]
fn gravity_torques_and_the_hessian_are_the_derivatives_of_the_energy() {
    let arm7 = ArmEnergy::new(Arc::new(urdf::parse(ARM7, None, [0.0; 3]).unwrap()));
    let mut r = Xorshift::new(11);
    // at rest, ∂H/∂q is the gravity torque ∂V/∂q
    let mut x: Vec<f64> = (0..7).map(|_| r.uniform(-2.0, 2.0)).chain([0.0; 7]).collect();
    assert_derivatives(&arm7, &x, "arm7 at rest");
    x[7..].iter_mut().for_each(|p| *p = r.uniform(-1.0, 1.0));
    assert_derivatives(&arm7, &x, "arm7 moving");
    for n in [1, 3, 10] {
        let e = ArmEnergy::new(Arc::new(random_chain(&mut r, n)));
        let x: Vec<f64> = (0..2 * n).map(|_| r.uniform(-1.5, 1.5)).collect();
        assert_derivatives(&e, &x, &format!("a random tree of {n} joints"));
    }
}

#[test]
fn the_tip_jacobian_is_the_derivative_of_the_tip_position() {
    let mut r = Xorshift::new(5);
    let e = ArmEnergy::new(Arc::new(random_chain(&mut r, 6)));
    let q: Vec<f64> = (0..6).map(|_| r.uniform(-2.0, 2.0)).collect();
    let (_, jac) = e.tip(&q);
    let d = 1e-6;
    for k in 0..6 {
        let (mut a, mut b) = (q.clone(), q.clone());
        a[k] += d;
        b[k] -= d;
        let (xa, xb) = (e.tip(&a).0, e.tip(&b).0);
        for ax in 0..3 {
            let fd = (xa[ax] - xb[ax]) / (2.0 * d);
            assert!((jac[ax * 6 + k] - fd).abs() < 1e-8, "∂x{ax}/∂q{k}: {} vs {fd}", jac[ax * 6 + k]);
        }
    }
}

/// `arm`'s part compiled alone with a spring on each tip port, simulated `steps` steps of `dt`.
fn simulate_arm(arm: &Arm, tip_spring: f64, dt: f64, steps: usize) -> SimulationResult {
    let mut g = BondGraph::new();
    let part = arm.add_to(&mut g, "arm").unwrap();
    if let Some(t) = &arm.chain().tip {
        for &axis in &t.axes {
            let axis = ["x", "y", "z"][axis];
            let s = g.add(&format!("spring_{axis}"), phs::elements::Spring::new(tip_spring)).unwrap();
            g.bond(g.port_named(part, &format!("tip_{axis}")).unwrap(), s).unwrap();
        }
    }
    let sys = compile(&g).unwrap();
    let opts = SimulationOptions { dt, t_end: dt * steps as f64, ..SimulationOptions::default() };
    simulate(&sys, &sys.initial_state(), opts).unwrap_or_else(|f| panic!("{}", f.error))
}

#[test]
fn random_arms_balance_every_step_and_are_passive() {
    let mut r = Xorshift::new(17);
    for n in [1, 2, 3, 5] {
        let chain = random_chain(&mut r, n);
        let q0: Vec<f64> = (0..n).map(|_| r.uniform(-1.0, 1.0)).collect();
        let v0: Vec<f64> = (0..n).map(|_| r.uniform(-1.0, 1.0)).collect();
        let damping: Vec<f64> = (0..n).map(|_| r.uniform(0.0, 0.5)).collect();
        let arm = Arm::new(chain).unwrap().with_initial(&q0, &v0).with_damping(&damping);
        let res = simulate_arm(&arm, 30.0, 1e-3, 50);
        assert_power_balance(&res, 1e-10);
        assert_passive(&res);
        let worst = res.ledger.max_abs_residual();
        assert!(worst < 1e-12 * res.ledger.energy_scale(), "{n} joints: a step's residual {worst:e} J");
        // the energy through the arm's ports, port by port: its three tip axes
        let arm = res.ledger.subsystems.iter().find(|s| s.instance == "arm").expect("the arm's part");
        let ports: Vec<&str> = arm.through.iter().map(|p| p.port.as_str()).collect();
        assert_eq!(ports, ["tip_x", "tip_y", "tip_z"]);
        let sum: f64 = arm.through.iter().map(|p| p.supplied).sum();
        assert!((sum - arm.supplied).abs() <= 1e-12 * res.ledger.energy_scale(), "{sum} vs {}", arm.supplied);
    }
}

#[test]
fn the_seven_joint_arm_with_joint_damping_closes_its_ledger() {
    let chain = urdf::parse(ARM7, Some("flange"), [0.0; 3]).unwrap();
    let q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];
    let arm = Arm::new(chain).unwrap().with_initial(&q0, &[0.0; 7]).with_damping(&[0.5; 7]);
    let res = simulate_arm(&arm, 100.0, 1e-3, 100);
    assert_power_balance(&res, 1e-10);
    assert_passive(&res);
    // the ledger books each joint's damper on its own row, and they took energy
    let table = res.ledger.table();
    for k in 1..=7 {
        assert!(table.contains(&format!("arm.joint{k}_damping")), "joint{k}'s damper in\n{table}");
    }
    assert!(res.ledger.total_dissipated() > 0.0);
    // and the arm's kinetic and potential energy beside its whole, at the start and the end
    let body = res.ledger.storage.iter().find(|s| s.element == "arm.body").expect("the arm's storage");
    let names: Vec<&str> = body.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["kinetic", "potential"]);
    let (kinetic, potential) = (&body.parts[0], &body.parts[1]);
    assert_eq!(kinetic.initial, 0.0, "released at rest");
    assert!(kinetic.last > 0.0);
    for (whole, sum) in
        [(body.initial, kinetic.initial + potential.initial), (body.last, kinetic.last + potential.last)]
    {
        assert!((whole - sum).abs() < 1e-12 * whole.abs(), "H = {whole}, T + V = {sum}");
    }
    assert!(table.contains("  kinetic") && table.contains("  potential"), "{table}");
}

#[test]
#[ignore = "10⁴–10⁵ steps of a 7-joint arm: run in release (`cargo test --release -- --ignored`)"]
fn long_free_motion_keeps_the_energy_and_converges_at_second_order() {
    // the 7-DOF arm falls and swings for 10 s: the energy stays at round-off per step
    let r = run("arm7.toml", Method::DiscreteGradient, 1e-3, 10.0);
    let h = col(&r, "H");
    let drift = h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max);
    let per_step = r.stats.newton_iterations as f64 / r.stats.steps as f64;
    println!("arm7: 10 s at 1 ms, energy drift {drift:.3e} J of {:.6} J, {per_step:.2} Newton iterations a step", h[0]);
    // each step's residual is round-off of the energy scale; over 10⁴ steps they add up to a
    // few 1e-12 of it (measured 2.6e-12 with the midpoint Hessian in Newton's matrix, 4.3e-13
    // with the exact slope of the discrete gradient)
    assert!(r.ledger.max_abs_residual() < 1e-12 * r.ledger.energy_scale());
    assert!(drift < 1e-11 * h[0].abs().max(1.0), "drift {drift:e}");
    // the 2-link arm for 100 s
    let r = run("arm2_vertical.toml", Method::DiscreteGradient, 1e-3, 100.0);
    let h = col(&r, "H");
    let drift = h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max);
    println!("arm2: 100 s at 1 ms, energy drift {drift:.3e} J of {:.6} J", h[0]);
    // 10⁵ steps of round-off (measured 3.4e-11 of the energy with the midpoint Hessian in
    // Newton's matrix, 2.9e-12 with the exact slope of the discrete gradient: 3e-17 a step)
    assert!(r.ledger.max_abs_residual() < 1e-12 * r.ledger.energy_scale());
    assert!(drift < 1e-10 * h[0], "drift {drift:e}");
    // and its error at 2 s falls as dt²
    let times = [2.0];
    let reference = rk4(two_link, [0.3, 0.5, 0.0, 0.0], 2.0, 400_000, &times);
    let mut errors = Vec::new();
    for dt in [1e-3, 1e-4] {
        let r = run("arm2_vertical.toml", Method::DiscreteGradient, dt, 2.0);
        let g = at_times(&r, ["arm.body.q1", "arm.body.q2"], &times)[0];
        errors.push((g[0] - reference[0][0]).abs().max((g[1] - reference[0][1]).abs()));
    }
    println!("arm2: error at 2 s {:.3e} rad (1 ms), {:.3e} rad (0.1 ms)", errors[0], errors[1]);
    assert!(errors[1] < errors[0] / 50.0, "{errors:?}");
}

/// With `joint_signals = true` an arm's joints are signals a controller in the model reads:
/// `arm.joints.q1` is the state `q1`, `arm.joints.q1_velocity` its rate `M(q)⁻¹ p`; without it,
/// a link that tries `arm.q1` is told how.
#[test]
fn an_arms_joints_are_signals_when_asked() {
    let arm = "[[element]]\nname = \"arm\"\ntype = \"arm\"\nlengths = [0.5, 0.5]\nmasses = [1.0, 1.0]\n\
               initial = [0.3, 0.5]\nenergy_columns = false\n";
    let observer = "\n[[element]]\nname = \"obs\"\ntype = \"expression_block\"\ninputs = [\"q\", \"v\"]\n\
                    outputs = { q_seen = \"q\", v_seen = \"v\" }\n\n[[link]]\nfrom = \"arm.joints.q2\"\nto = \"obs.q\"\n\n\
                    [[link]]\nfrom = \"arm.joints.q2_velocity\"\nto = \"obs.v\"\n";
    let text = format!("{arm}joint_signals = true\n{observer}");
    let sys = phs::model::Model::from_toml(&text, "joints.toml").unwrap().compile().unwrap();
    let r = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-4, 0.05)).unwrap();
    let (q, seen, v) = (col(&r, "arm.body.q2"), col(&r, "obs.q_seen"), col(&r, "obs.v_seen"));
    assert_eq!(q, seen);
    // the velocity against the positions' central difference (second order in dt)
    for k in 1..q.len() - 1 {
        let fd = (q[k + 1] - q[k - 1]) / 2e-4;
        assert!((v[k] - fd).abs() < 1e-5 * (1.0 + fd.abs()), "step {k}: {} against {fd}", v[k]);
    }
    let bad = format!("{arm}{}", observer.replace("arm.joints.q2\"", "arm.q2\""));
    let e = phs::model::Model::from_toml(&bad, "bad.toml").unwrap().compile().unwrap_err().to_string();
    assert!(e.contains("'q2' is not a quantity of 'arm'") && e.contains("joint_signals = true"), "{e}");
}
