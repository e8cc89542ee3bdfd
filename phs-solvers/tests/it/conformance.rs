//! The conformance harness: every integrator on every reference system.

use phs_core::{BondGraph, Phs};
use phs_core::{StorageKind, compile};
use phs_elements::*;
use phs_solvers::{Method, SignalMode, SimulationOptions, SolverError, assert_passive, assert_power_balance, simulate};
use phs_testkit::reference::{self, DcMotor};

struct Case {
    name: &'static str,
    sys: Phs,
    dt: f64,
    quadratic: bool,
}

fn cases() -> Vec<Case> {
    let c = |name, g: BondGraph, dt, quadratic| Case { name, sys: compile(&g).unwrap(), dt, quadratic };
    let mut msd = compile(&reference::mass_spring_damper(1.0, 100.0, 2.0, Profile::sine(1.0, 2.0)).unwrap()).unwrap();
    let _ = &mut msd;
    vec![
        Case { name: "mass-spring-damper", sys: msd, dt: 1e-3, quadratic: true },
        c("lossless oscillator", reference::lossless_oscillator(1.0, 4.0, 1.0, 0.0).unwrap(), 1e-2, true),
        c("hardening spring", reference::hardening_oscillator(1.0, 4.0, 50.0, 0.1, 0.8).unwrap(), 5e-3, false),
        c("pendulum", reference::pendulum(0.5, 0.8, 9.81, 2.5).unwrap(), 1e-2, false),
        c("driven RLC", reference::series_rlc(2.0, 0.1, 0.01, Profile::sine(5.0, 5.0)).unwrap(), 1e-3, true),
        c("DC motor", reference::dc_motor(DcMotor::default(), Profile::step(0.0, 12.0)).unwrap(), 1e-3, true),
        c("modulated lever", reference::modulated_lever().unwrap(), 1e-2, true),
    ]
}

#[test]
fn discrete_power_balance_holds_to_round_off() {
    for case in cases() {
        let mut methods = vec![Method::DiscreteGradient];
        if case.quadratic {
            methods.extend([Method::Midpoint, Method::Gauss2, Method::Gauss3]);
        }
        for m in methods {
            let opts = SimulationOptions::new(m, case.dt, 200.0 * case.dt);
            let run = simulate(&case.sys, &case.sys.initial_state(), opts)
                .unwrap_or_else(|e| panic!("{} with {m}: {e}", case.name));
            let audit = run.ledger.audit(1e-12);
            assert!(audit.balanced, "{} with {m}: residual {:e} relative", case.name, audit.max_rel_residual);
            assert_power_balance(&run, 1e-12);
            assert_passive(&run);
        }
    }
}

#[test]
fn modulated_elements_route_energy_without_keeping_any() {
    let sys = compile(&reference::modulated_lever().unwrap()).unwrap();
    for mode in [SignalMode::Continuous, SignalMode::Sampled { rate: 20.0 }] {
        let opts = SimulationOptions { mode, ..SimulationOptions::new(Method::DiscreteGradient, 1e-2, 4.0) };
        let run = simulate(&sys, &sys.initial_state(), opts).unwrap();
        let lever = &run.ledger.two_ports[0];
        assert_eq!(lever.element, "lever");
        assert!(lever.max_step_net < 1e-15, "{mode:?}: the MTF kept {:e} J in a step", lever.max_step_net);
        assert!(
            run.ledger.n_steps > 0 && run.ledger.max_abs_residual() < 1e-14,
            "{mode:?}: residual {:e}",
            run.ledger.max_abs_residual()
        );
        // the ratio really changes: the trace column of the signal varies
        let ratio = run.trace.column("law.ratio").unwrap();
        let (lo, hi) = ratio.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| (a.min(r), b.max(r)));
        assert!(hi - lo > 0.5, "{mode:?}: ratio range {lo}..{hi}");
        if let SignalMode::Sampled { .. } = mode {
            // held for 5 steps of 10 ms at 20 Hz
            assert_eq!(ratio[1], ratio[2]);
            assert_eq!(ratio[2], ratio[5]);
            assert_ne!(ratio[5], ratio[6]);
        }
    }
}

fn msd_error(method: Method, h: f64) -> f64 {
    let (m, k, b, q0, p0, t_end) = (1.0, 4.0, 0.4, 1.0, 0.0, 2.0);
    let sys = compile(&reference::damped_oscillator(m, k, b, q0, p0).unwrap()).unwrap();
    let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(method, h, t_end)).unwrap();
    let (q, p) = reference::mass_spring_damper_solution(m, k, b, q0, p0, t_end);
    let x = &run.final_state;
    ((x[0] - p).powi(2) + (x[1] - q).powi(2)).sqrt()
}

#[test]
fn observed_order_of_convergence_matches_the_nominal_order() {
    for (name, h) in reference::ORDER_TEST_STEPS {
        let method: Method = name.parse().unwrap();
        let (e1, e2) = (msd_error(method, h), msd_error(method, h / 2.0));
        let order = (e1 / e2).log2();
        let nominal = method.order() as f64;
        assert!(
            (order - nominal).abs() < 0.2,
            "{method}: observed order {order:.3} (errors {e1:e}, {e2:e}), nominal {nominal}"
        );
    }
}

#[test]
fn discrete_gradient_is_second_order_on_nonlinear_energies() {
    for (name, g, t_end, h) in [
        ("pendulum", reference::pendulum(0.5, 0.8, 9.81, 2.5).unwrap(), 2.0, 2e-2),
        ("hardening spring", reference::hardening_oscillator(1.0, 4.0, 50.0, 0.1, 0.8).unwrap(), 1.0, 1e-2),
    ] {
        let sys = compile(&g).unwrap();
        let x0 = sys.initial_state();
        let reference =
            simulate(&sys, &x0, SimulationOptions::new(Method::Gauss3, h / 16.0, t_end)).unwrap().final_state;
        let err = |h: f64| {
            let x =
                simulate(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient, h, t_end)).unwrap().final_state;
            x.iter().zip(&reference).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt()
        };
        let order = (err(h) / err(h / 2.0)).log2();
        assert!((order - 2.0).abs() < 0.2, "{name}: observed order {order:.3}");
    }
}

#[test]
fn explicit_euler_creates_energy_rk4_drifts_discrete_gradient_does_not() {
    let sys = compile(&reference::lossless_oscillator(1.0, 1.0, 1.0, 0.0).unwrap()).unwrap();
    let x0 = sys.initial_state();
    let h0 = sys.hamiltonian(&x0);
    let drift = |m: Method| {
        let run = simulate(&sys, &x0, SimulationOptions::new(m, 0.05, 100.0)).unwrap();
        (sys.hamiltonian(&run.final_state) - h0) / h0
    };
    let euler = drift(Method::Euler);
    assert!(euler > 100.0, "explicit Euler should create energy: relative change {euler}");
    let rk4 = drift(Method::Rk4);
    assert!(rk4 < -1e-8, "RK4 should drift (it loses energy on this oscillator): {rk4:e}");
    let dg = drift(Method::DiscreteGradient);
    assert!(dg.abs() < 1e-13, "discrete gradient drift {dg:e}");
    // and the audit says so
    let run = simulate(&sys, &x0, SimulationOptions::new(Method::Euler, 0.05, 100.0)).unwrap();
    let audit = run.ledger.audit(1e-12);
    assert!(!audit.passive && !audit.balanced, "{audit}");
    assert!(audit.to_string().contains("NOT passive"), "{audit}");
}

#[test]
#[ignore = "10⁶ steps: run in release (`cargo test --release -- --ignored`)"]
fn discrete_gradient_does_not_drift_over_a_million_steps() {
    let sys = compile(&reference::hardening_oscillator(1.0, 4.0, 10.0, 0.0, 1.0).unwrap()).unwrap();
    let x0 = sys.initial_state();
    let opts =
        SimulationOptions { decimation: 100_000, ..SimulationOptions::new(Method::DiscreteGradient, 1e-3, 1000.0) };
    let run = simulate(&sys, &x0, opts).unwrap();
    assert_eq!(run.stats.steps, 1_000_000);
    let h0 = sys.hamiltonian(&x0);
    let drift = (sys.hamiltonian(&run.final_state) - h0).abs() / h0;
    assert!(drift < 1e-10, "relative drift {drift:e} over 10⁶ steps");
}

#[test]
fn newton_failure_returns_the_partial_trace() {
    // a barrier energy H = −ln(1 − q²), defined for |q| < 1: a large step leaves the domain
    let barrier = NonlinearStorage::new(
        StorageKind::C,
        |q: f64| -(1.0 - q * q).ln(),
        |q: f64| 2.0 * q / (1.0 - q * q),
        |q: f64| (2.0 + 2.0 * q * q) / (1.0 - q * q).powi(2),
    )
    .with_initial(0.0);
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let m = g.add("mass", Mass::new(1.0).with_initial(3.0)).unwrap();
    let s = g.add("wall", barrier).unwrap();
    g.bond(v, m).unwrap();
    g.bond(v, s).unwrap();
    let sys = compile(&g).unwrap();
    let opts = SimulationOptions { max_iterations: 8, ..SimulationOptions::new(Method::DiscreteGradient, 0.05, 5.0) };
    let failure = simulate(&sys, &sys.initial_state(), opts).unwrap_err();
    match &failure.error {
        SolverError::NewtonFailed { time, step, residual, tolerance, iterations } => {
            assert!(*time > 0.0 && *step > 0, "fails after some steps: t = {time}, step {step}");
            assert!(*tolerance >= 1e-12 && *residual > *tolerance, "{residual} against {tolerance}");
            assert!(*iterations <= 8 && (residual.is_nan() || *residual > 1e-12));
        }
        other => panic!("expected a Newton failure, got {other}"),
    }
    let msg = failure.to_string();
    assert!(msg.contains("t = ") && msg.contains("residual") && msg.contains("tolerance of 1e-12"), "{msg}");
    // the partial result holds every step before the failure
    let steps_done = match failure.error {
        SolverError::NewtonFailed { step, .. } => step,
        _ => unreachable!(),
    };
    assert_eq!(failure.partial.trace.len(), steps_done + 1);
    assert_power_balance(&failure.partial, 1e-12);
}

#[test]
fn trace_csv_and_summary_json() {
    let sys = compile(&reference::mass_spring_damper(1.0, 100.0, 2.0, Profile::step(0.0, 1.0)).unwrap()).unwrap();
    let opts = SimulationOptions { decimation: 10, ..SimulationOptions::new(Method::DiscreteGradient, 1e-3, 0.1) };
    let run = simulate(&sys, &sys.initial_state(), opts).unwrap();
    assert_eq!(run.trace.len(), 11);
    let csv = run.trace.to_csv_string();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "t,mass.p,spring.q,force.e,force.f,H,dissipated,supplied,residual");
    let last: Vec<f64> = lines.last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(last, run.trace.last().unwrap());
    assert!((last[0] - 0.1).abs() < 1e-12);
    let json = run.summary_json();
    assert_eq!(json["integrator"], "discrete-gradient");
    assert_eq!(json["stats"]["steps"], 100);
    assert_eq!(json["balanced"], true);
    assert_eq!(json["ledger"]["dissipators"][0]["name"], "damper");
    // the energy supplied equals what was stored plus dissipated
    let (s, d, h) = (run.ledger.total_supplied(), run.ledger.total_dissipated(), run.ledger.final_energy());
    assert!((s - d - h).abs() < 1e-14, "S = {s}, D = {d}, H = {h}");
}

#[test]
fn method_names_round_trip() {
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>().unwrap(), m);
    }
    let e = "rk45".parse::<Method>().unwrap_err();
    assert!(e.to_string().contains("rk45") && e.to_string().contains("discrete-gradient"));
}

#[test]
fn expression_laws_equal_the_library_laws() {
    use phs_core::StorageKind;
    use std::collections::BTreeMap;
    let params: BTreeMap<String, f64> = [("k".to_owned(), 4.0), ("a".to_owned(), 50.0), ("c".to_owned(), 0.3)].into();
    let build = |expr: bool| {
        let mut g = BondGraph::new();
        let v = g.add_one("v").unwrap();
        let mass = g.add("mass", Mass::new(1.0)).unwrap();
        let spring = if expr {
            g.add(
                "spring",
                ExprStorage::new(StorageKind::C, "q", "0.5*k*q^2 + 0.25*a*q^4", &params).unwrap().with_initial(0.8),
            )
        } else {
            g.add("spring", HardeningSpring::new(4.0, 50.0).with_initial(0.8))
        }
        .unwrap();
        let drag = if expr {
            g.add("drag", ExprResistor::new("c*f*abs(f)", &params).unwrap())
        } else {
            g.add("drag", QuadraticDrag::new(0.3))
        }
        .unwrap();
        for e in [mass, spring, drag] {
            g.bond(v, e).unwrap();
        }
        compile(&g).unwrap()
    };
    let (a, b) = (build(true), build(false));
    let opts = SimulationOptions::new(Method::DiscreteGradient, 5e-3, 2.0);
    let (ra, rb) = (simulate(&a, &a.initial_state(), opts).unwrap(), simulate(&b, &b.initial_state(), opts).unwrap());
    let d = ra.final_state.iter().zip(&rb.final_state).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(d < 1e-12, "expression and library laws differ by {d:e}");
    assert_power_balance(&ra, 1e-12);
    assert!(a.describe().contains("0.5*k*q^2 + 0.25*a*q^4"));
}

#[test]
fn diffsol_bridge_matches_the_analytic_solution_and_the_discrete_gradient() {
    use phs_solvers::{AdaptiveMethod, AdaptiveOptions, simulate_adaptive};
    let (m, k, b, q0, p0) = (1.0, 4.0, 0.4, 1.0, 0.0);
    let sys = compile(&reference::damped_oscillator(m, k, b, q0, p0).unwrap()).unwrap();
    let times: Vec<f64> = (0..=8).map(|i| 0.25 * i as f64).collect();
    for method in [AdaptiveMethod::Bdf, AdaptiveMethod::Esdirk34, AdaptiveMethod::TrBdf2] {
        let opts = AdaptiveOptions { method, rtol: 1e-10, atol: 1e-12, ..AdaptiveOptions::default() };
        let r = simulate_adaptive(&sys, &sys.initial_state(), &times, opts).unwrap();
        let worst = times
            .iter()
            .zip(&r.states)
            .map(|(&t, x)| {
                let (q, p) = reference::mass_spring_damper_solution(m, k, b, q0, p0, t);
                (x[0] - p).abs().max((x[1] - q).abs())
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{method:?}: error {worst:e} after {} steps", r.steps);
        assert!(r.steps > 10);
    }
    // a nonlinear energy: BDF agrees with the discrete gradient at a small step
    let pend = compile(&reference::pendulum(0.5, 0.8, 9.81, 2.5).unwrap()).unwrap();
    let x0 = pend.initial_state();
    let r =
        simulate_adaptive(&pend, &x0, &[0.0, 1.0], AdaptiveOptions { rtol: 1e-10, atol: 1e-12, ..Default::default() })
            .unwrap();
    let dg = simulate(&pend, &x0, SimulationOptions::new(Method::Gauss3, 1e-3, 1.0)).unwrap().final_state;
    let d = r.states[1].iter().zip(&dg).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(d < 1e-6, "BDF vs Gauss 3: {d:e}");
    // bad input is an error, not a panic
    assert!(simulate_adaptive(&pend, &[0.0], &[0.0, 1.0], AdaptiveOptions::default()).is_err());
    assert!(simulate_adaptive(&pend, &x0, &[1.0, 0.5], AdaptiveOptions::default()).is_err());
}

/// The fourth-order discrete gradient's backward sub-step amplifies a damped mode whose rate
/// `λ` has `h λ` near `2/1.70 ≈ 1.17`: a mass on a stiff damper (`λ ≈ b/m`) at `h λ = 1.175`
/// fails after ten steps in a row whose dampers returned energy, with an error that says so,
/// instead of running on to 1e238 J; at `h λ = 0.5` the same model runs, balanced and passive.
#[test]
fn the_fourth_order_discrete_gradient_stops_where_its_backward_sub_step_amplifies() {
    let sys = compile(&reference::damped_oscillator(1.0, 4.0, 117.5, 1.0, 1.0).unwrap()).unwrap();
    let x0 = sys.initial_state();
    let failed = simulate(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient4, 0.01, 1.0)).unwrap_err();
    assert!(matches!(failed.error, SolverError::DampingAmplified { step: 9, .. }), "{}", failed.error);
    assert_eq!(failed.partial.trace.len(), 10, "the run keeps the rows computed before the failing step");
    let message = failed.error.to_string();
    assert!(message.contains("h·λ < 1") && message.contains("discrete-gradient"), "{message}");
    let run = simulate(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient4, 0.5 / 117.5, 1.0)).unwrap();
    assert_power_balance(&run, 1e-12);
    assert_passive(&run);
}

/// Far from that pole the composition still loses the step-by-step sign of the dissipation: its
/// three sub-steps' dissipation equals the exact one only to fourth order, so a step that
/// dissipates little can come out below zero. A driven mass–spring–damper started from rest
/// (`m = 2`, `k = 50`, `b = 1.5`, `h = 0.01 s`, `h λ = 0.0075`) dissipates −2.1e-10 J in its
/// first step (the integrators chapter quotes it): balanced, not passive, and the audit blames
/// the integrator; `discrete-gradient` on the same run is passive.
#[test]
fn the_fourth_order_discrete_gradient_can_dissipate_below_zero_in_a_step() {
    use phs_solvers::{AUDIT_TOLERANCE, Finding};
    let sys = compile(&reference::mass_spring_damper(2.0, 50.0, 1.5, Profile::sine(3.0, 1.0)).unwrap()).unwrap();
    let x0 = sys.initial_state();
    let run = simulate(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient4, 0.01, 2.0)).unwrap();
    let damper = &run.ledger.dissipators[0];
    assert!((damper.min_step - -2.1e-10).abs() < 0.05e-10, "{}", damper.min_step);
    let audit = run.ledger.audit(AUDIT_TOLERANCE);
    assert!(audit.balanced && !audit.passive);
    assert!(audit.findings.iter().any(|f| matches!(f, Finding::DissipatorReturned { by_integrator: true, .. })));
    let second = simulate(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient, 0.01, 2.0)).unwrap();
    assert_passive(&second);
}
