//! The chapter *Interconnection and control* (`book/src/control.md`) and its two exercises
//! (16 and 17 of `book/src/exercises.md`): every model runs, and every number the chapter and
//! the solutions quote is what the run gives, to the rounding they are quoted at.

use std::f64::consts::PI;
use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{AUDIT_TOLERANCE, SimulationResult, assert_passive, assert_power_balance};

use crate::support::{book_model as model, col, last, run_book_model as run};

/// The pendulum and the controller of the chapter: m g l = 9.81 J, I = m l² = 0.5 kg·m².
const MGL: f64 = 2.0 * 9.81 * 0.5;
const INERTIA: f64 = 0.5;
const K_P: f64 = 10.0;
const B: f64 = 4.0;

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// A storage's energy at the start and at the end, from the ledger.
fn stored(r: &SimulationResult, element: &str) -> (f64, f64) {
    let s = r.ledger.storage.iter().find(|s| s.element == element).unwrap_or_else(|| panic!("no storage {element}"));
    (s.initial, s.last)
}

fn dissipated(r: &SimulationResult, element: &str) -> f64 {
    r.ledger.dissipators.iter().find(|d| d.name == element).unwrap_or_else(|| panic!("no dissipator {element}")).energy
}

/// The energy supplied to the controller part `ctrl` through its port (+ into the part).
fn through_port(r: &SimulationResult) -> f64 {
    let s = r.ledger.subsystems.iter().find(|s| s.instance == "ctrl").expect("the part ctrl");
    assert_eq!(s.through.len(), 1);
    assert_eq!(s.through[0].port, "plant");
    s.through[0].supplied
}

/// The largest |ξ − q − c| over the trace, with c its value on the first row.
fn casimir_drift(r: &SimulationResult) -> (f64, f64) {
    let (q, xi) = (col(r, "gravity.q"), col(r, "ctrl.xi.q"));
    let c = xi[0] - q[0];
    (c, q.iter().zip(&xi).map(|(q, xi)| (xi - q - c).abs()).fold(0.0, f64::max))
}

/// Section "Joining two port-Hamiltonian systems gives one": J has the two written blocks and
/// the coupling −G₁G₂ᵀ, G₂G₁ᵀ; R is block-diagonal; H = H₁ + H₂ = 0.5 J; after 20 s the left
/// system holds 0.263 J, the right 0.033 J, the damper took 0.204 J, and they add up to 0.5 J.
#[test]
fn two_systems_joined_port_to_port_are_one() {
    let m = model("control/coupled_oscillators.toml");
    let sys = m.compile().unwrap();
    assert_eq!(sys.state_names(), ["left.q", "left.p", "right.q", "right.p"]);
    let mm = sys.matrices_at_initial().unwrap();
    let j = mm.interconnection.to_rows();
    assert_eq!(j, [[0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0], [0.0, 0.0, 1.0, 0.0]]);
    for a in 0..4 {
        for b in 0..4 {
            assert_eq!(j[a][b], -j[b][a], "J skew at ({a}, {b})");
        }
    }
    assert_eq!(
        mm.dissipation.to_rows(),
        [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.2]]
    );
    assert!(mm.input.to_rows().iter().all(|row| row.is_empty()), "no input is left over");
    assert_eq!(sys.hamiltonian(&sys.initial_state()), 0.5);

    let r = run("control/coupled_oscillators.toml");
    assert_eq!(last(&r, "t"), 20.0);
    assert!(col(&r, "supplied").iter().all(|s| *s == 0.0), "closed: nothing supplied");
    let (left, right, damper) = (stored(&r, "left").1, stored(&r, "right").1, dissipated(&r, "right"));
    eprintln!("coupled oscillators after 20 s: left {left} J, right {right} J, damper {damper} J");
    assert!((left - 0.263).abs() < 5e-4, "{left}");
    assert!((right - 0.033).abs() < 5e-4, "{right}");
    assert!((damper - 0.204).abs() < 5e-4, "{damper}");
    assert!((left + right + damper - 0.5).abs() < 1e-12, "{}", left + right + damper);
    assert!(r.ledger.audit(AUDIT_TOLERANCE).ok());
}

/// The pendulum's numbers the chapter derives by hand: m g l sin q* = 8.92 N·m, ζ = 0.894,
/// b/2I = 4 s⁻¹, ω_d = 2 rad/s, the overshoot 2 e^{−2π} at π/ω_d = 1.571 s.
#[test]
fn the_closed_loops_hand_numbers() {
    assert!((MGL * 2.0f64.sin() - 8.92).abs() < 5e-3);
    assert!((B / (2.0 * (K_P * INERTIA).sqrt()) - 0.894).abs() < 5e-4);
    assert_eq!(B / (2.0 * INERTIA), 4.0);
    assert_eq!((K_P / INERTIA - (B / (2.0 * INERTIA)).powi(2)).sqrt(), 2.0);
    assert!((MGL * (1.0 - 2.0f64.cos()) - 13.892).abs() < 5e-4);
    assert!((PI / 2.0 - 1.571).abs() < 5e-4);
}

/// Section "Energy shaping of a pendulum": the compiled structure and its Casimir.
#[test]
fn the_shaping_loop_has_the_casimir_xi_minus_q() {
    let sys = model("control/pendulum_shaping.toml").compile().unwrap();
    assert_eq!(sys.state_names(), ["joint.p", "gravity.q", "ctrl.xi.q"]);
    let mm = sys.matrices_at_initial().unwrap();
    let (j, r) = (mm.interconnection.to_rows(), mm.dissipation.to_rows());
    assert_eq!(j, [[0.0, -1.0, -1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
    assert_eq!(r, [[B, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
    assert!(mm.input.to_rows().iter().all(|row| row.is_empty()), "a closed loop");
    assert_eq!(sys.hamiltonian(&sys.initial_state()), 20.0);
    // ∇C = (0, −1, 1): ∇Cᵀ (J − R) = 0, and there is no G
    let grad_c = [0.0, -1.0, 1.0];
    for col in 0..3 {
        let v: f64 = (0..3).map(|row| grad_c[row] * (j[row][col] - r[row][col])).sum();
        assert_eq!(v, 0.0, "column {col}");
    }
    // the controller alone: one state and one input, its port's flow
    let alone = model("control/shaping_controller.toml").compile().unwrap();
    assert_eq!(alone.state_names(), ["xi.q"]);
    let r = run("control/shaping_controller.toml");
    assert!(r.trace.names().iter().any(|n| n == "plant.f"), "{:?}", r.trace.names());
    assert!(col(&r, "xi.q").iter().all(|x| *x == 0.0), "nothing moves");
}

/// H_c ≥ −2 m g l = −19.62 J, and the audit's probe accepts it as bounded below.
#[test]
fn the_controllers_energy_is_bounded_below_here() {
    let sys = model("control/pendulum_shaping.toml").compile().unwrap();
    assert!(sys.unbounded_storages().is_empty(), "{:?}", sys.unbounded_storages());
    let h_c = |xi: f64| sys.hamiltonian(&[0.0, 0.0, xi]);
    assert!((h_c(2.0) + 13.892).abs() < 5e-4, "H_c(q*) = {}", h_c(2.0));
    let lowest = (-4000..=4000).map(|k| h_c(k as f64 * 1e-3 * 10.0)).fold(f64::INFINITY, f64::min);
    assert!((-2.0 * MGL..0.0).contains(&lowest), "min H_c = {lowest}");
    assert!((2.0 * MGL - 19.62).abs() < 1e-12);
    let r = run("control/pendulum_shaping.toml");
    assert!(r.ledger.unbounded.is_empty());
}

/// The bullets of the section: the target, the overshoot, the linear oscillator, the Casimir,
/// the shaped energy, the audit and the ledger.
#[test]
fn the_pendulum_goes_to_the_target_and_the_books_balance() {
    let r = run("control/pendulum_shaping.toml");
    let (t, q, p, h) = (col(&r, "t"), col(&r, "gravity.q"), col(&r, "joint.p"), col(&r, "H"));
    assert_eq!(t[t.len() - 1], 8.0);
    let q_star = 2.0;
    // the target, to 1e-12
    let err = last(&r, "gravity.q") - q_star;
    assert!(err.abs() < 1e-12, "q(8 s) − q* = {err:e}");
    // the overshoot: 2.0037 rad at 1.571 s, the linear oscillator's 2 e^{−2π}
    let peak = max(&q);
    let at = t[q.iter().position(|&x| x == peak).unwrap()];
    eprintln!("largest angle {peak} rad at {at} s");
    assert!((peak - 2.0037).abs() < 5e-5, "{peak}");
    assert!((peak - (q_star + q_star * (-2.0 * PI).exp())).abs() < 1e-5, "{peak}");
    assert!((at - 1.571).abs() < 5e-4, "{at}");
    // the linear oscillator I q̈ + b q̇ + k_p (q − q*) = 0 from rest at 0: decay 4, frequency 2
    let (gamma, omega) = (B / (2.0 * INERTIA), 2.0);
    let linear =
        |t: f64| q_star - q_star * (-gamma * t).exp() * ((omega * t).cos() + gamma / omega * (omega * t).sin());
    let dev = t.iter().zip(&q).map(|(t, q)| (q - linear(*t)).abs()).fold(0.0, f64::max);
    eprintln!("largest difference from the linear oscillator {dev:e} rad");
    assert!(dev < 2e-6, "{dev:e}");
    // the Casimir ξ − q at its initial value 0 on every row
    let (c, drift) = casimir_drift(&r);
    assert_eq!(c, 0.0);
    assert!(drift < 1e-12, "{drift:e}");
    // H is the shaped energy H_d, which never rises
    let h_d: Vec<f64> =
        q.iter().zip(&p).map(|(q, p)| p * p / (2.0 * INERTIA) + 0.5 * K_P * (q - q_star).powi(2)).collect();
    let gap = h_d.iter().zip(&h).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(gap < 1e-13, "|H_d − H| = {gap:e}");
    let rise = h_d.windows(2).map(|w| w[1] - w[0]).fold(f64::NEG_INFINITY, f64::max);
    assert!(rise <= 1e-13, "H_d rose by {rise:e}");
    // the audit: balanced and passive, with respect to nothing as well (a closed loop)
    let audit = r.ledger.audit(AUDIT_TOLERANCE);
    assert!(audit.ok(), "{audit}");
    assert!(audit.max_rel_residual < 1e-15, "{}", audit.max_rel_residual);
    assert!(r.ledger.audit_wrt(AUDIT_TOLERANCE, &[]).unwrap().ok());
    assert_passive(&r);
    // the ledger: ctrl.xi 20 J → −13.892 J, the damper 20.000 J, gravity 13.892 J, the port 13.892 J
    let (xi0, xi_end) = stored(&r, "ctrl.xi");
    assert_eq!(xi0, 20.0);
    assert!((xi_end + 13.892).abs() < 5e-4, "{xi_end}");
    let damper = dissipated(&r, "ctrl.damping");
    assert!((damper - 20.0).abs() < 5e-4 && (damper - last(&r, "dissipated")).abs() < 1e-12, "{damper}");
    let gravity = stored(&r, "gravity").1;
    assert!((gravity - MGL * (1.0 - 2.0f64.cos())).abs() < 1e-9 && (gravity - 13.892).abs() < 5e-4, "{gravity}");
    assert!(stored(&r, "joint").1.abs() < 1e-12, "the kinetic energy is gone");
    let port = through_port(&r);
    assert!((port + gravity).abs() < 1e-9, "the port gave the plant {} J", -port);
    // H_plant + H_c fell from 20 J to 0 by what the damper dissipated
    assert!(last(&r, "H").abs() < 1e-12, "{}", last(&r, "H"));
    assert!((h[0] - last(&r, "H") - damper).abs() < 1e-12);
}

/// Exercise 16: upright, q* = π: ctrl.xi 49.348 J → −19.620 J, the damper 49.348 J, gravity
/// 19.620 J, −19.620 J through the port (68.968 J paid by the controller in all).
#[test]
fn exercise_16_the_energy_bill_of_raising_the_pendulum() {
    let r = run("solutions/upright_shaping.toml");
    let half_k_pi2 = 0.5 * K_P * PI * PI;
    assert!((half_k_pi2 - 49.348).abs() < 5e-4);
    let (xi0, xi_end) = stored(&r, "ctrl.xi");
    assert!((xi0 - half_k_pi2).abs() < 1e-9, "{xi0}");
    assert!((xi_end + 2.0 * MGL).abs() < 1e-6 && (xi_end + 19.620).abs() < 5e-4, "{xi_end}");
    let damper = dissipated(&r, "ctrl.damping");
    assert!((damper - half_k_pi2).abs() < 1e-6, "{damper}");
    let gravity = stored(&r, "gravity").1;
    assert!((gravity - 2.0 * MGL).abs() < 1e-6, "{gravity}");
    assert!((through_port(&r) + 2.0 * MGL).abs() < 1e-6, "{}", through_port(&r));
    assert!((xi0 - xi_end - 68.968).abs() < 5e-4, "{}", xi0 - xi_end);
    assert!((last(&r, "gravity.q") - PI).abs() < 1e-12, "{}", last(&r, "gravity.q"));
    assert!(r.ledger.audit(AUDIT_TOLERANCE).ok());
    // the damper's share does not depend on b
    let mut m = model("solutions/upright_shaping.toml");
    m.set("b", 3.0).unwrap();
    let r = m.simulate().unwrap();
    assert!((dissipated(&r, "ctrl.damping") - half_k_pi2).abs() < 1e-6, "{}", dissipated(&r, "ctrl.damping"));
}

/// Exercise 17: ξ(0) = 0.5 rad: the Casimir stays 0.5, the pendulum rests at 1.4415 rad, where
/// m g l (sin(q + 0.5) − sin q) = k_p (q + 0.5 − 2), 0.5585 rad short of the target.
#[test]
fn exercise_17_the_controller_started_in_the_wrong_place() {
    let r = run("solutions/offset_controller.toml");
    let (c, drift) = casimir_drift(&r);
    assert_eq!(c, 0.5);
    assert!(drift < 1e-12, "{drift:e}");
    let balance = |q: f64| MGL * ((q + 0.5).sin() - q.sin()) - K_P * (q + 0.5 - 2.0);
    let (mut lo, mut hi) = (0.0, 2.0);
    assert!(balance(lo) > 0.0 && balance(hi) < 0.0);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if balance(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let q_end = last(&r, "gravity.q");
    eprintln!("offset controller: rests at {q_end} rad, torque balance at {lo} rad");
    assert!((q_end - lo).abs() < 1e-9, "{q_end} against {lo}");
    assert!((q_end - 1.4415).abs() < 1e-4 && (last(&r, "ctrl.xi.q") - 1.9415).abs() < 1e-4, "{q_end}");
    assert!((2.0 - q_end - 0.5585).abs() < 1e-4);
    // the balance's slope bound: 2 m g l sin 0.25 = 4.85 N·m/rad < k_p, so one root only
    assert!((2.0 * MGL * 0.25f64.sin() - 4.85).abs() < 5e-3);
    assert!(r.ledger.audit(AUDIT_TOLERANCE).ok());
}

/// "What the controller's energy means": the controller shaped against a hardening spring,
/// H_c = −50 ξ⁴/4 + k_p (ξ − q*)²/2, runs but is reported not bounded below and not passive.
#[test]
fn a_controller_energy_without_a_lower_bound_is_not_certified() {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("book/src/models/control/shaping_controller.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let law = "H = \"-m*g*l*(1 - cos(q)) + 0.5*k_p*(q - q_star)^2\"";
    assert!(text.contains(law));
    let text = text.replace(law, "H = \"-0.25*50*q^4 + 0.5*k_p*(q - q_star)^2\"");
    let m = Model::from_toml(&text, "shaping_controller.toml").unwrap_or_else(|d| panic!("{d}"));
    let sys = m.compile().unwrap_or_else(|d| panic!("{d}"));
    let unbounded = sys.unbounded_storages();
    assert_eq!(unbounded.len(), 1, "{unbounded:?}");
    assert_eq!(unbounded[0].element, "xi");
    let r = m.simulate().unwrap();
    assert_power_balance(&r, 1e-12);
    let audit = r.ledger.audit(AUDIT_TOLERANCE);
    assert!(audit.balanced && !audit.passive, "{audit}");
    assert!(
        audit
            .findings
            .iter()
            .any(|f| matches!(f, phs::solvers::Finding::NotBoundedBelow { element, .. } if element == "xi"))
    );
}
