//! The paper's experiments (exp1, exp1-friction, exp2) and the head impact: limits, energy
//! ledger, contact numerics, safety metrics, model files.

use std::sync::OnceLock;

use phs_core::{BondGraph, SignalBlock, SignalContext, compile};
use phs_elements::*;
use phs_model::Model;
use phs_scenarios::energy_tank::{Controller, RunOptions, Scenario, TankRun, run};
use phs_scenarios::experiments::{Comparison, compare};
use phs_scenarios::safety;
use phs_solvers::{Method, SignalMode, SimulationOptions, assert_passive, assert_power_balance, simulate};

const EXPERIMENTS: [Scenario; 4] = [Scenario::Exp1, Scenario::Exp1Friction, Scenario::Exp2, Scenario::Head];

fn comparison(s: Scenario) -> &'static Comparison {
    static RUNS: [OnceLock<Comparison>; 4] = [OnceLock::new(), OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let k = EXPERIMENTS.iter().position(|x| *x == s).expect("an experiment");
    RUNS[k].get_or_init(|| compare(&RunOptions::new(s)).unwrap_or_else(|e| panic!("{s}: {e}")))
}

fn col(r: &TankRun, name: &str) -> Vec<f64> {
    r.trace.column(name).unwrap_or_else(|| panic!("column {name}"))
}

fn metrics(r: &TankRun) -> &phs_scenarios::experiments::SafetyMetrics {
    r.summary.safety.as_ref().expect("an experiment has safety metrics")
}

#[test]
fn the_limits_hold_at_every_step_through_the_contact_and_the_push() {
    for s in EXPERIMENTS {
        let r = &comparison(s).tank;
        let p = s.params();
        let (e, pc, h) = (col(r, "E_tot"), col(r, "P_c"), col(r, "H_tank"));
        for i in 0..e.len() {
            // the limited branches hold with equality: ≤ limit + 1e-9 (round-off of (8) and (10))
            assert!(e[i] <= p.energy_limit + 1e-9, "{s} row {i}: E_tot = {}", e[i]);
            assert!(pc[i] <= p.power_limit + 1e-9, "{s} row {i}: P_c = {}", pc[i]);
            // the hard gate may undershoot ε by at most dt·P_cmax/2 within a step
            assert!(h[i] >= p.epsilon - 0.5 * 1e-3 * p.power_limit, "{s} row {i}: H_tank = {}", h[i]);
        }
        assert!((r.summary.max_e_tot - p.energy_limit).abs() < 1e-9, "{s}: the energy limit binds");
        assert!((r.summary.max_p_c - p.power_limit).abs() < 1e-9, "{s}: the power limit binds");
        // and the constant controller exceeds both: the limits are what makes the difference
        let c = &comparison(s).constant.summary;
        assert!(c.max_e_tot > 1.5 * p.energy_limit && c.max_p_c > 2.0 * p.power_limit, "{s}: {c:?}");
    }
}

#[test]
fn the_ledger_balances_and_the_port_energies_come_from_it() {
    for s in EXPERIMENTS {
        for r in [&comparison(s).tank, &comparison(s).constant] {
            let led = &r.result.ledger;
            // tank + plant + obstacle + head energies, friction, contact and neck losses, and
            // what the inputs (the human; the constant controller's actuator) supplied
            let stored: f64 = led.storage.iter().map(|e| e.last - e.initial).sum();
            let residual = stored + led.total_dissipated() - led.total_supplied();
            let scale = led.energy_scale();
            assert!(
                residual.abs() <= 1e-10 * scale,
                "{s} {:?}: residual {residual:e} of {scale:e} J",
                r.summary.controller
            );
            assert_power_balance(&r.result, 1e-12);
            if r.summary.controller == Controller::Tank {
                // (the constant controller's actuator is an active source inside its part)
                assert_passive(&r.result);
            }
            let m = metrics(r);
            for (part, value) in [("obstacle", m.energy_into_obstacle), ("head", m.work_on_head)] {
                let sub = led.subsystems.iter().find(|x| x.instance == part);
                assert_eq!(sub.map(|x| x.supplied), value, "{s}: {part} energy is the ledger's");
                if let Some(sub) = sub {
                    // what went in through the port is what the part stored and dissipated
                    let inside = sub.stored_change + sub.dissipated;
                    assert!((sub.supplied - inside).abs() <= 1e-10 * scale, "{s}: {part} {sub:?}");
                    assert!(sub.supplied > 0.0, "{s}: {part} took energy");
                }
            }
            assert_eq!(m.energy_from_human, led.inputs.iter().find(|i| i.name == "push.e").map(|i| i.energy));
            assert_eq!(m.friction_loss, led.dissipators.iter().find(|d| d.name == "friction").map(|d| d.energy));
        }
    }
}

#[test]
fn the_discrete_gradient_balances_every_step_across_the_contact_kink() {
    // a mass thrown at a stiff one-sided wall (with and without Hunt–Crossley damping): every
    // step that touches down or lifts off straddles the kink of ½ k max(0, δ)²
    for damping in [0.0, 50.0] {
        let mut g = BondGraph::new();
        let v = g.add_one("v").unwrap();
        let m = g.add("mass", Mass::new(1.0).with_initial(2.0)).unwrap();
        g.bond(v, m).unwrap();
        let wall = UnilateralContact::ground(1e4, 0.1).with_damping(damping);
        let w = g.add_subsystem("wall", wall.graph().unwrap()).unwrap();
        g.bond(v, g.port_named(w, "a").unwrap()).unwrap();
        let spring = g.add("spring", Spring::new(20.0)).unwrap(); // pulls it back for more hits
        g.bond(v, spring).unwrap();
        let sys = compile(&g).unwrap();
        for method in [Method::DiscreteGradient, Method::DiscreteGradient4, Method::Midpoint] {
            let r = simulate(&sys, &sys.initial_state(), SimulationOptions::new(method, 1e-3, 3.0)).unwrap();
            let delta = r.trace.column("wall.contact.delta").unwrap();
            let touches = delta.windows(2).filter(|w| (w[0] > 0.0) != (w[1] > 0.0)).count();
            assert!(touches >= 4, "the mass hits the wall repeatedly ({touches} crossings)");
            if method != Method::Midpoint {
                let worst = r.ledger.max_abs_residual() / r.ledger.energy_scale();
                assert!(worst <= 1e-12, "c = {damping}, {method}: worst step residual {worst:e} (relative)");
                assert_passive(&r);
            } else {
                // implicit midpoint on a non-quadratic storage: only O(h³) per step at the kink
                let worst = r.ledger.max_abs_residual() / r.ledger.energy_scale();
                assert!(worst > 1e-9, "midpoint is not exact on the kinked storage ({worst:e})");
            }
            if damping == 0.0 && method != Method::Midpoint {
                let h = r.trace.column("H").unwrap();
                let drift = h.iter().map(|x| (x - h[0]).abs()).fold(0.0, f64::max);
                assert!(drift <= 1e-12 * h[0], "lossless bounces keep the energy: drift {drift:e} J");
            }
        }
    }
}

#[test]
fn the_fourth_order_discrete_gradient_keeps_the_limits_and_the_balance_at_the_head() {
    let p = Scenario::Head.params();
    for controller in [Controller::Tank, Controller::Constant] {
        let r = run(&RunOptions { controller, method: Method::DiscreteGradient4, ..RunOptions::new(Scenario::Head) })
            .unwrap();
        assert!(metrics(&r).peak_contact_force.is_some_and(|f| f > 0.0), "{controller:?}: the robot hits the head");
        // three sub-steps per step, each balanced to round-off: so is their sum
        assert_power_balance(&r.result, 1e-12);
        let led = &r.result.ledger;
        let stored: f64 = led.storage.iter().map(|e| e.last - e.initial).sum();
        let residual = stored + led.total_dissipated() - led.total_supplied();
        assert!(residual.abs() <= 1e-10 * led.energy_scale(), "{controller:?}: residual {residual:e} J");
        if controller == Controller::Tank {
            // the backward sub-step returns damper energy within a step, never over one
            assert_passive(&r.result);
            let (e, pc) = (col(&r, "E_tot"), col(&r, "P_c"));
            for i in 0..e.len() {
                assert!(e[i] <= p.energy_limit + 1e-9, "row {i}: E_tot = {}", e[i]);
                assert!(pc[i] <= p.power_limit + 1e-9, "row {i}: P_c = {}", pc[i]);
            }
        }
    }
}

#[test]
fn the_contact_and_friction_laws_are_passive_and_continuous() {
    let law = ContactLaw { stiffness: 5.0 };
    use phs_core::StorageLaw;
    assert_eq!(law.energy(-0.3), 0.0);
    assert_eq!(law.gradient(-1e-12), 0.0);
    assert!((law.energy(0.2) - 0.1).abs() < 1e-15);
    let hc = HuntCrossley { stiffness: 5.0, damping: 1.0 };
    let mut out = [0.0; 3];
    for (d, rate) in [(-0.1, 3.0), (0.0, 2.0), (0.05, -4.0), (0.2, 1.0)] {
        hc.evaluate(&SignalContext { time: 0.0, inputs: &[d, rate], state: &[] }, &mut out).unwrap();
        assert!(out[0] >= 0.0, "Hunt–Crossley coefficient ≥ 0 at δ = {d}");
        if d <= 0.0 {
            assert_eq!(out[1], 0.0, "no force out of contact, and none at first touch");
        }
    }
    use phs_core::ResistiveLaw;
    let f = Friction::new(0.005, 0.01, 0.01);
    for k in -200..=200 {
        let w = f64::from(k) * 0.005;
        let (e, de) = f.effort(w, &[]);
        assert!(e * w >= 0.0 && de > 0.0, "friction passive and increasing at ω = {w}");
    }
}

#[test]
fn exp1_tracks_like_the_constant_controller_until_it_turns_compliant() {
    // Fig. 8: the motion error with the safety limits (tank) and without (constant)
    let c = comparison(Scenario::Exp1);
    let (et, ec) = (col(&c.tank, "x_e"), col(&c.constant, "x_e"));
    let first_limit = c.tank.summary.t_power_limit_first.expect("the power limit binds");
    let k = (first_limit / 1e-3).round() as usize;
    let early = (0..k).map(|i| (et[i] - ec[i]).abs()).fold(0.0, f64::max);
    assert!(early < 1e-12, "identical until the first limit at {first_limit} s: {early:e}");
    let (mt, mc) = (metrics(&c.tank).max_tracking_error, metrics(&c.constant).max_tracking_error);
    assert!(mt > 2.0 * mc, "compliance costs tracking: {mt} vs {mc} rad");
    for r in [&c.tank, &c.constant] {
        assert!(r.summary.final_position_error.abs() < 1e-4, "{:?} reaches the goal", r.summary.controller);
    }
}

#[test]
fn friction_lowers_the_power_that_reaches_the_link_and_drains_the_tank() {
    let c = comparison(Scenario::Exp1Friction);
    let m = metrics(&c.tank);
    let p = Scenario::Exp1Friction.params();
    let loss = m.friction_loss.expect("friction");
    assert!(loss > 0.01, "friction takes energy: {loss} J");
    // the controller delivers at most P_cmax, the link gets less
    assert!((m.max_controller_power - p.power_limit).abs() < 1e-9);
    assert!(m.max_plant_power < 0.95 * p.power_limit, "{} W reaches the link", m.max_plant_power);
    // the tank pays the friction: its drop is the friction loss (the link is at rest at the end)
    let drop = p.initial_tank_energy - m.final_tank_energy;
    let kinetic = col(&c.tank, "H_plant").last().copied().unwrap();
    assert!((drop - loss - kinetic).abs() < 1e-10, "tank drop {drop} J vs friction {loss} J");
    let free = metrics(&comparison(Scenario::Exp1).tank);
    assert!(free.final_tank_energy - m.final_tank_energy > 0.99 * loss);
}

#[test]
fn exp2_the_tank_controller_hits_the_obstacle_softer_and_yields_to_the_push() {
    let c = comparison(Scenario::Exp2);
    let (mt, mc) = (metrics(&c.tank), metrics(&c.constant));
    assert!(mt.impacts >= Some(1) && mc.impacts >= Some(1), "both reach the obstacle");
    let (ot, oc) = (mt.energy_into_obstacle.unwrap(), mc.energy_into_obstacle.unwrap());
    assert!(ot < 0.5 * oc, "energy into the obstacle: tank {ot} J vs constant {oc} J");
    assert!(mt.peak_contact_force.unwrap() < mc.peak_contact_force.unwrap());
    // at rest against the obstacle the tank controller's E_tot sits at E_max: k_c is lowered
    let p = Scenario::Exp2.params();
    let e = col(&c.tank, "E_tot");
    let at_2s = e[2000];
    assert!((at_2s - p.energy_limit).abs() < 1e-9, "E_tot(2 s) = {at_2s}");
    // the human does positive work on the compliant robot during the push, and more than on
    // the stiff one
    let (ht, hc) = (mt.energy_from_human.unwrap(), mc.energy_from_human.unwrap());
    assert!(ht > hc && hc > 0.0, "human: tank {ht} J vs constant {hc} J");
    // the push is marked in the trace
    let push = col(&c.tank, "tau_push");
    assert!((push[3250] - super_min(&push)).abs() < 1e-12 && (push[3250] + 0.3).abs() < 1e-12);
}

fn super_min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

#[test]
fn head_the_tank_controller_transfers_less_energy_and_power_at_a_larger_tracking_error() {
    let c = comparison(Scenario::Head);
    let (mt, mc) = (metrics(&c.tank), metrics(&c.constant));
    let pairs = [
        ("work_on_head", mt.work_on_head, mc.work_on_head),
        ("peak_head_power", mt.peak_head_power, mc.peak_head_power),
        ("peak_contact_force", mt.peak_contact_force, mc.peak_contact_force),
        ("HIC15", mt.hic15, mc.hic15),
        ("HIC36", mt.hic36, mc.hic36),
    ];
    for (name, t, k) in pairs {
        let (t, k) = (t.unwrap(), k.unwrap());
        assert!(t < 0.5 * k && t > 0.0, "{name}: tank {t} vs constant {k}");
    }
    assert!(mt.hic36 >= mt.hic15, "a longer window never lowers the HIC");
    assert!(mt.max_tracking_error > mc.max_tracking_error, "the trade-off");
    // the work on the head is bounded by what the tank and the robot's motion can give
    assert!(mt.work_on_head.unwrap() < Scenario::Head.params().initial_tank_energy);
    // the head's trace: the acceleration is the net force over its mass
    let (a, f) = (col(&c.tank, "a_head_g"), col(&c.tank, "F_contact"));
    let (pk, _) = safety::peak(&col(&c.tank, "t"), &f);
    assert_eq!(Some(pk), mt.peak_contact_force);
    assert!(a.iter().any(|x| *x > 1.0), "the head is hit hard enough to see");
}

#[test]
fn the_contact_stays_physical_in_sampled_mode() {
    let opts = RunOptions { mode: SignalMode::Sampled { rate: 500.0 }, ..RunOptions::new(Scenario::Exp2) };
    let r = run(&opts).unwrap();
    assert_power_balance(&r.result, 1e-12);
    assert_passive(&r.result);
    // the Hunt–Crossley block is continuous: it is not held at the controller's rate
    let c = col(&r, "tau_contact");
    let changes = c.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(changes > 1000, "contact torque changes every step ({changes})");
}

#[test]
fn the_model_files_reproduce_the_example_traces() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models");
    let cases: [(&str, Scenario, &[&str]); 3] = [
        ("exp1.toml", Scenario::Exp1, &["link.p", "ctrl.position.q", "ctrl.tank.s", "ctrl.law.E_tot", "ctrl.driver.u"]),
        (
            "exp2.toml",
            Scenario::Exp2,
            &["link.p", "ctrl.tank.s", "obstacle.contact.delta", "obstacle.law.force", "ctrl.law.P_c"],
        ),
        (
            "head.toml",
            Scenario::Head,
            &["mass.p", "ctrl.tank.s", "contact.contact.delta", "head.mass.p", "head.neck.q"],
        ),
    ];
    for (file, s, cols) in cases {
        let model = Model::from_file(&dir.join(file)).unwrap();
        let from_file = model.simulate().unwrap();
        let rust = &comparison(s).tank;
        assert_eq!(from_file.trace.names(), rust.result.trace.names(), "{file}: columns");
        for c in cols {
            assert_eq!(from_file.trace.column(c), rust.result.trace.column(c), "{file}: {c}");
        }
        assert_eq!(from_file.ledger.subsystems, rust.result.ledger.subsystems, "{file}: ledger");
    }
}

#[test]
fn the_outputs_hold_the_metrics_the_comparison_and_the_figures() {
    let dir = std::env::temp_dir().join(format!("phs-exp-{}", std::process::id()));
    for (s, figures) in [
        (Scenario::Exp1, &["fig6_motion.svg", "fig7_safety.svg", "fig8_error.svg"][..]),
        (Scenario::Exp2, &["fig10_collision.svg"][..]),
        (Scenario::Head, &["fig_head_impact.svg"][..]),
    ] {
        let c = comparison(s);
        let out = dir.join(s.name());
        c.tank.write_outputs(&out, &s.params()).unwrap();
        let written = c.write_outputs(&out).unwrap();
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        for key in ["max_tracking_error", "energy_into_obstacle", "work_on_head", "HIC15", "HIC36", "friction_loss"] {
            assert!(json.get(key).is_some(), "{s}: summary lacks {key}");
        }
        let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
        assert!(csv.starts_with("metric,unit,tank,constant\n"));
        let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
        assert_eq!(csv.lines().count() + 1, md.lines().count(), "{s}: one row per metric in both");
        for f in figures {
            assert!(written.iter().any(|w| w == f), "{s}: {f} written");
            let svg = std::fs::read_to_string(out.join(f)).unwrap();
            assert!(svg.starts_with("<svg") && svg.contains("constant"), "{s}: {f}");
        }
    }
    let head: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("head/summary.json")).unwrap()).unwrap();
    assert!(head["HIC15"].as_f64().unwrap() > 0.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The release-only accuracy table of the experiments chapter: the largest `|x − x_ref|` over
/// each run, at 1 ms (and the second-order method at 0.5 ms), against RK4 at 10 µs.
const ACCURACY_TABLE: &str = "book/src/measured/accuracy.md";

#[test]
#[ignore = "RK4 at 10 µs over 2–6 s, both controllers: run in release (`cargo test --release -- --ignored`)"]
fn discrete_gradient_at_1ms_agrees_with_rk4_at_10us_in_every_scenario() {
    let worst = |base: &RunOptions, rk: &TankRun| {
        let dg = run(base).unwrap();
        let (xd, xr, td, tr) = (col(&dg, "x"), col(rk, "x"), col(&dg, "t"), col(rk, "t"));
        let mut worst = 0.0f64;
        for (i, &t) in td.iter().enumerate() {
            let j = (t / 1e-5).round() as usize;
            assert!((tr[j] - t).abs() < 1e-9);
            worst = worst.max((xd[i] - xr[j]).abs());
        }
        worst
    };
    let mut table = String::from(
        "| scenario | controller | `discrete-gradient`, 1 ms | `discrete-gradient`, 0.5 ms | `discrete-gradient4`, 1 ms |\n|---|---|---|---|---|\n",
    );
    for s in EXPERIMENTS {
        for controller in [Controller::Tank, Controller::Constant] {
            let base = RunOptions { controller, ..RunOptions::new(s) };
            let rk = run(&RunOptions { method: Method::Rk4, dt: 1e-5, ..base.clone() }).unwrap();
            let w = worst(&base, &rk);
            let half = worst(&RunOptions { dt: 5e-4, ..base.clone() }, &rk);
            let dg4 = worst(&RunOptions { method: Method::DiscreteGradient4, ..base.clone() }, &rk);
            table.push_str(&format!("| `{s}` | {} | {w:.2e} | {half:.2e} | {dg4:.2e} |\n", controller.name()));
            // the fourth-order discrete gradient meets 1e-4 everywhere (its error is set by the
            // kinks of the limits and of the contact, where every method drops to low order)
            assert!(dg4 <= 1e-4, "{s} {controller:?}, discrete-gradient4: {dg4:e}");
            if s == Scenario::Head && controller == Controller::Constant {
                // the stiff controller bounces off the head five times (2·10⁴ N/m, 20 ms per
                // bounce): 1 ms is at the second-order method's documented limit (T_c/20) and
                // its error 1.4e-4 m; halving the step brings it under 1e-4 (second order)
                assert!(w <= 2e-4, "{s} {controller:?}: {w:e}");
                assert!(half <= 1e-4 && half < 0.4 * w, "{s} {controller:?} at 0.5 ms: {half:e}");
                // the fourth-order method at 1 ms (three sub-steps) is closer than the second
                // order at 0.5 ms (two steps) by a factor of more than five (measured: 8.9)
                assert!(dg4 < 0.2 * half, "{s} {controller:?}: {dg4:e} against {half:e}");
            } else {
                assert!(w <= 1e-4, "{s} {controller:?}: {w:e}");
            }
        }
    }
    eprintln!("{table}");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(ACCURACY_TABLE);
    if std::env::var_os("PHS_BLESS").is_some() {
        std::fs::write(&path, &table).unwrap();
    }
    let committed = std::fs::read_to_string(&path).expect("the table (run with PHS_BLESS=1 to write it)");
    assert_eq!(committed, table, "{ACCURACY_TABLE} is out of date: rerun with PHS_BLESS=1");
}
