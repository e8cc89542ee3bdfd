//! The paper's energy-tank controller reproduces its simulation (Tadele et al. 2014).

use phs_core::{BondGraph, compile};
use phs_elements::*;
use phs_scenarios::energy_tank::{Controller, RunOptions, Scenario, TankRun, run};
use phs_solvers::{Method, SignalMode, SimulationOptions, assert_passive, assert_power_balance, simulate};

fn col(r: &TankRun, name: &str) -> Vec<f64> {
    r.trace.column(name).unwrap_or_else(|| panic!("column {name}"))
}

fn scenario(s: Scenario) -> TankRun {
    run(&RunOptions::new(s)).unwrap_or_else(|e| panic!("{s}: {e}"))
}

#[test]
fn trace_has_the_paper_columns() {
    let r = scenario(Scenario::A);
    let header = r.trace.to_csv_string().lines().next().unwrap().to_owned();
    assert_eq!(
        header,
        "t,x,v,x_d,x_e,E_tot,P_c,k_c,b,F_c,u,s,H_tank,H_plant,H_total,residual,energy_limited,power_limited,tank_gated"
    );
    assert_eq!(r.trace.len(), 3001);
    let json = r.summary.to_json();
    for key in [
        "t_power_limit_first",
        "t_energy_limit_first",
        "max_E_tot",
        "max_P_c",
        "max_delivered_power",
        "min_k_c",
        "max_b",
        "final_position_error",
        "max_H_total_drift",
        "max_step_residual",
        "gated_steps",
        "dt",
        "integrator",
        "mode",
        "scenario",
    ] {
        assert!(json.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(json["scenario"], "a");
    assert_eq!(json["integrator"], "discrete-gradient");
    assert_eq!(json["mode"], "continuous");
}

#[test]
fn scenario_a_limits_hold_and_the_target_is_reached() {
    let r = scenario(Scenario::A);
    let p = phs_scenarios::energy_tank::Scenario::A.params();
    let (e, pc, kc, b) = (col(&r, "E_tot"), col(&r, "P_c"), col(&r, "k_c"), col(&r, "b"));
    for i in 0..e.len() {
        assert!(e[i] <= p.energy_limit + 1e-9, "row {i}: E_tot = {}", e[i]);
        assert!(pc[i] <= p.power_limit + 1e-9, "row {i}: P_c = {}", pc[i]);
    }
    let s = &r.summary;
    let (tp, te) =
        (s.t_power_limit_first.expect("power limit binds"), s.t_energy_limit_first.expect("energy limit binds"));
    assert!(tp < te, "the power limit binds first: {tp} s vs {te} s");
    // the limits bind, with equality
    assert!((s.max_e_tot - p.energy_limit).abs() < 1e-9 && (s.max_p_c - p.power_limit).abs() < 1e-9);
    assert!(s.min_k_c < 0.5 * p.stiffness && s.max_b > 1.5 * p.damping, "k_c {} b {}", s.min_k_c, s.max_b);
    // afterwards b returns to b_o and k_c to k_co (the whole last second)
    let n = kc.len();
    for i in n - 1000..n {
        assert_eq!(kc[i], p.stiffness, "row {i}");
        assert_eq!(b[i], p.damping, "row {i}");
    }
    let x = col(&r, "x");
    assert!((x[n - 1] - 1.0).abs() < 1e-6, "x(3 s) = {}", x[n - 1]);
    // lossless loop: H_tank + H_plant is conserved
    assert!(s.max_h_total_drift < 1e-12, "H_total drift {:e} J", s.max_h_total_drift);
    assert_power_balance(&r.result, 1e-12);
    assert_passive(&r.result);
    // the MTF routes energy between tank and plant and keeps none
    let mtf = &r.result.ledger.two_ports[0];
    assert_eq!(mtf.element, "ctrl.mtf");
    assert!(mtf.max_step_net < 1e-14, "{mtf:?}");
}

#[test]
#[ignore = "RK4 at 1e-5 s over 3 s is 3·10⁵ steps: run in release (`cargo test --release -- --ignored`)"]
fn discrete_gradient_at_1ms_agrees_with_rk4_at_10us() {
    let dg = scenario(Scenario::A);
    let rk = run(&RunOptions { method: Method::Rk4, dt: 1e-5, ..RunOptions::new(Scenario::A) }).unwrap();
    let (xd, xr) = (col(&dg, "x"), col(&rk, "x"));
    let (td, tr) = (col(&dg, "t"), col(&rk, "t"));
    let mut worst = 0.0f64;
    for (i, &t) in td.iter().enumerate() {
        let j = (t / 1e-5).round() as usize;
        assert!((tr[j] - t).abs() < 1e-9);
        worst = worst.max((xd[i] - xr[j]).abs());
    }
    eprintln!("max |x_DG − x_RK4| = {worst:e} m");
    assert!(worst < 1e-5, "max |x_DG − x_RK4| = {worst:e} m");
}

#[test]
fn sampled_mode_balances_and_reports_the_delivered_power() {
    let opts = RunOptions { mode: SignalMode::Sampled { rate: 1000.0 }, ..RunOptions::new(Scenario::A) };
    let r = run(&opts).unwrap();
    assert_power_balance(&r.result, 1e-12);
    assert!(r.summary.max_h_total_drift < 1e-12, "{:e}", r.summary.max_h_total_drift);
    let pc = opts.params.power_limit;
    // the commanded power respects the limit at the samples...
    assert!(r.summary.max_p_c <= pc + 1e-9);
    // ...the zero-order-hold force delivers a little more, and the summary says so
    let d = r.summary.max_delivered_power;
    assert!(d > pc && d < 1.02 * pc, "delivered {d} W");
    assert!((col(&r, "x").last().unwrap() - 1.0).abs() < 1e-6);
    // a slower controller (100 Hz) overshoots the limit further
    let slow = run(&RunOptions { mode: SignalMode::Sampled { rate: 100.0 }, ..opts.clone() }).unwrap();
    assert!(slow.summary.max_delivered_power > d, "{} vs {d}", slow.summary.max_delivered_power);
    assert_power_balance(&slow.result, 1e-12);
}

#[test]
fn small_tank_gates_and_never_drops_below_epsilon() {
    let r = scenario(Scenario::SmallTank);
    let p = Scenario::SmallTank.params();
    assert!(r.summary.gated_steps > 100, "the gate engages: {} steps", r.summary.gated_steps);
    let h = col(&r, "H_tank");
    let min = h.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(min >= p.epsilon - 1e-12, "H_tank fell to {min} < ε = {}", p.epsilon);
    let x = col(&r, "x");
    assert!((x.last().unwrap() - 1.0).abs() < 1e-6, "target reached: x(3) = {}", x.last().unwrap());
    assert!(r.summary.max_h_total_drift < 1e-12);
}

#[test]
fn damper_lost_runs_the_tank_dry_and_the_motion_stalls() {
    let r = scenario(Scenario::DamperLost);
    let p = Scenario::DamperLost.params();
    let h = col(&r, "H_tank");
    let min = h.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(min < p.epsilon + 1e-3 && min >= p.epsilon - 1e-12, "the tank runs dry: min H_tank = {min}");
    let (x, v) = (col(&r, "x"), col(&r, "v"));
    let n = x.len();
    assert!(x[n - 1] < 0.6, "the motion stalls short of the target: x(3) = {}", x[n - 1]);
    assert!(v[n - 1].abs() < 1e-3, "and comes to rest: v(3) = {}", v[n - 1]);
    // the ledger shows where the energy went: into the controller's damper
    let led = &r.result.ledger;
    let damper = led.dissipators.iter().find(|d| d.name == "ctrl.damper").expect("a damper in the ledger");
    let lost = led.initial_energy - led.final_energy();
    assert!((damper.energy - lost).abs() < 1e-12, "damper {} J vs lost {lost} J", damper.energy);
    assert!(damper.energy > 5.9, "{}", damper.energy);
    assert_power_balance(&r.result, 1e-12);
    assert_passive(&r.result);
}

#[test]
fn step_scenario_binds_the_energy_limit_at_once() {
    let r = scenario(Scenario::Step);
    assert_eq!(r.summary.t_energy_limit_first, Some(0.0));
    assert!(r.summary.max_e_tot <= 6.0 + 1e-9);
    assert!(r.summary.final_position_error.abs() < 1e-6);
}

#[test]
fn without_binding_limits_the_tank_controller_is_the_constant_impedance_controller() {
    let mut opts = RunOptions::new(Scenario::A);
    opts.params.energy_limit = 1e9;
    opts.params.power_limit = 1e9;
    opts.params.initial_tank_energy = 100.0;
    let tank = run(&opts).unwrap();
    assert_eq!(tank.summary.t_energy_limit_first, None);
    assert_eq!(tank.summary.t_power_limit_first, None);
    let constant = run(&RunOptions { controller: Controller::Constant, ..opts }).unwrap();
    let (a, b) = (col(&tank, "x"), col(&constant, "x"));
    let worst = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "max |x_tank − x_constant| = {worst:e}");
    let (fa, fb) = (col(&tank, "F_c"), col(&constant, "F_c"));
    let worst_f = fa.iter().zip(&fb).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(worst_f < 1e-9, "max |F_tank − F_constant| = {worst_f:e}");
    // the paper trace's F_c of the constant controller is the force its law block applied
    // (ImpedanceLaw::at, the one formula of both)
    let applied = constant.result.trace.column("ctrl.law.F").unwrap();
    let worst_law = fb.iter().zip(&applied).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(worst_law < 1e-12, "max |F_c − ctrl.law.F| = {worst_law:e}");
}

#[test]
fn the_controller_part_works_on_a_rotational_plant() {
    // the paper's experiment 1: a link of inertia 0.0069 kg m², E_max = 0.05 J, P_cmax = 0.1 W
    let params = TankParams {
        stiffness: 3.5,
        damping: 0.17,
        energy_limit: 0.05,
        power_limit: 0.1,
        initial_tank_energy: 0.05,
        epsilon: 0.001,
        gate_width: 0.001,
        plant_inertia: 0.0069,
        reference: Profile::minimum_jerk(0.0, 0.5, 0.5),
        ..TankParams::default()
    };
    let mut g = BondGraph::new();
    let w = g.add_one("w").unwrap();
    let link = g.add("link", Inertia::new(0.0069)).unwrap();
    g.bond(w, link).unwrap();
    let ctrl = g.add_subsystem("ctrl", EnergyTankController::new(params.clone()).graph().unwrap()).unwrap();
    g.bond(w, g.port_named(ctrl, "plant").unwrap()).unwrap();
    let sys = compile(&g).unwrap();
    assert_eq!(sys.state_names(), ["link.p", "ctrl.position.q", "ctrl.tank.s"]);
    let run =
        simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 4.0)).unwrap();
    let e = run.trace.column("ctrl.law.E_tot").unwrap();
    let pc = run.trace.column("ctrl.law.P_c").unwrap();
    assert!(e.iter().all(|&v| v <= params.energy_limit + 1e-9));
    assert!(pc.iter().all(|&v| v <= params.power_limit + 1e-9));
    let q = run.trace.column("ctrl.position.q").unwrap();
    assert!((q.last().unwrap() - 0.5).abs() < 1e-3, "angle {}", q.last().unwrap());
    assert_power_balance(&run, 1e-12);
    assert_passive(&run);
}

#[test]
fn invalid_parameters_name_the_parameter() {
    let bad = TankParams { initial_tank_energy: 0.001, epsilon: 0.01, ..TankParams::default() };
    let e = EnergyTankController::new(bad).graph().unwrap_err();
    assert!(e.to_string().contains("initial tank energy"), "{e}");
    let bad = TankParams { plant_inertia: -1.0, ..TankParams::default() };
    let e = EnergyTankController::new(bad).graph().unwrap_err();
    assert!(e.to_string().contains("plant inertia"), "{e}");
}

#[test]
fn the_example_outputs_are_written() {
    let opts = RunOptions::new(Scenario::A);
    let r = run(&opts).unwrap();
    let dir = std::env::temp_dir().join(format!("phs-tank-{}", std::process::id()));
    r.write_outputs(&dir, &opts.params).unwrap();
    let csv = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3002);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["max_E_tot"].as_f64().map(|e| e <= 6.0 + 1e-9), Some(true));
    for (file, needles) in [
        ("fig3_tracking.svg", &["x_d", "x_e", "t [s]"][..]),
        ("fig4_safety.svg", &["E_max", "P_cmax", "k_c", "H_tank"][..]),
    ] {
        let svg = std::fs::read_to_string(dir.join(file)).unwrap();
        assert!(svg.starts_with("<svg"), "{file}");
        for n in needles {
            assert!(svg.contains(n), "{file} lacks '{n}'");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
