//! Identity after compilation (issue 10): readers resolve what they need through the parts'
//! handles and the compiler's tables, so a renamed instance still works, a missing column is
//! an error naming it (never zeros), and a parameter error points at the field it came from.

use phs::core::{BondGraph, PhsError, compile};
use phs::elements::{EnergyTankController, Mass, Spring, TankParams};
use phs::model::{Model, types};
use phs::solvers::{Columns, Method, MissingColumn, SimulationOptions, Trace, simulate, simulate_into};
use phs_scenarios::energy_tank::{
    ClosedLoop, ControllerNames, LoopNames, RunError, RunOptions, Scenario, build_closed_loop, paper_trace,
};
use phs_scenarios::experiments::WorldNames;

fn short(scenario: Scenario) -> RunOptions {
    RunOptions { t_end: 0.2, ..RunOptions::new(scenario) }
}

/// Scenario A's loop with the controller embedded as `tank_ctrl` and the plant called `body`:
/// the paper trace reads what the handle names, so nothing depends on `ctrl` or `mass`.
#[test]
fn the_paper_trace_follows_the_parts_names_not_fixed_strings() {
    let opts = short(Scenario::A);
    let part = EnergyTankController::new(TankParams { initial_position: 0.1, ..opts.params.clone() })
        .part()
        .expect("valid parameters");
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let body = g.add("body", Mass::new(opts.params.plant_inertia)).unwrap();
    g.bond(v, body).unwrap();
    let c = g.add_subsystem("tank_ctrl", part.graph).unwrap();
    g.bond(v, g.port_named(c, "plant").unwrap()).unwrap();
    let names = LoopNames {
        plant: g.state_name(body, 0).unwrap(),
        controller_instance: "tank_ctrl".into(),
        controller: ControllerNames::Tank(Box::new(part.handle.at("tank_ctrl"))),
        world: WorldNames::default(),
    };
    let sys = compile(&g).unwrap();
    let result = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 0.2))
        .expect("runs");
    let (trace, summary) = paper_trace(&opts, &names, &sys, &result).expect("every column is there");
    assert_eq!(trace.column("x").unwrap(), result.trace.column("tank_ctrl.position.q").unwrap());
    assert_eq!(trace.column("x").unwrap()[0], 0.1);
    // tank + plant energy is conserved by the lossless loop: the columns are the real ones
    assert!(summary.max_h_total_drift < 1e-9, "drift {}", summary.max_h_total_drift);
    assert!(summary.max_e_tot > 0.0 && summary.min_h_tank < 6.0);
}

/// A trace without one of the controller's columns is an error naming that column.
#[test]
fn a_trace_missing_a_column_is_an_error_naming_it() {
    let opts = short(Scenario::A);
    let ClosedLoop { graph, names } = build_closed_loop(&opts).unwrap();
    let sys = compile(&graph).unwrap();
    let ControllerNames::Tank(handle) = &names.controller else { panic!("scenario A runs the tank") };
    let all = phs::solvers::trace_columns(&sys);
    let kept: Vec<&String> = all.iter().filter(|c| **c != handle.tank && c.as_str() != "t").collect();
    assert_eq!(kept.len() + 2, all.len());
    let sim = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 0.05);
    let result = simulate_into(&sys, &sys.initial_state(), sim, &Columns::only(&kept), Trace::default()).unwrap();
    match paper_trace(&opts, &names, &sys, &result) {
        Err(RunError::MissingColumn(MissingColumn { column })) => assert_eq!(column, "ctrl.tank.s"),
        other => panic!("expected a missing column, got {:?}", other.map(|(t, _)| t.names().to_vec())),
    }
    // with every column the same run gives the trace
    let full = simulate(&sys, &sys.initial_state(), sim).unwrap();
    assert!(paper_trace(&opts, &names, &sys, &full).is_ok());
}

/// The experiments read their world's columns and ledger entries through the parts' handles.
#[test]
fn the_experiments_world_names_come_from_their_parts() {
    let names = build_closed_loop(&short(Scenario::Exp2)).unwrap().names;
    let (instance, obstacle) = names.world.obstacle.as_ref().expect("exp2 has an obstacle");
    assert_eq!((instance.as_str(), obstacle.delta.as_str()), ("obstacle", "obstacle.contact.delta"));
    assert_eq!(obstacle.damped.as_ref().map(|d| d.force.as_str()), Some("obstacle.law.force"));
    let head = build_closed_loop(&short(Scenario::Head)).unwrap().names;
    assert_eq!(head.world.head.as_ref().map(|(_, h)| h.neck.as_str()), Some("head.neck.q"));
    assert_eq!(head.plant, "mass.p");
    let r = phs_scenarios::energy_tank::run(&short(Scenario::Exp2)).expect("runs");
    let m = r.summary.safety.expect("an experiment");
    // the obstacle's damper is the dissipator the metric names, resolved by id
    let id = r.system.dissipator_id("obstacle.damper").expect("a dissipator");
    assert_eq!(m.contact_loss, Some(r.result.ledger.dissipators[id.index()].energy));
}

/// The key an element reports with a parameter error is a field of its type in the model
/// file's table, so the model file can point at it.
#[test]
fn elements_report_the_field_of_their_type() {
    let cases: Vec<(&str, BondGraph)> = vec![
        ("mass", one_port(Mass::new(-1.0))),
        ("spring", one_port(Spring::new(f64::NAN))),
        ("tank", one_port(phs::elements::EnergyTank::new(-1.0))),
        ("damper", one_port(phs::elements::Damper::new(-1.0))),
        ("resistor", one_port(phs::elements::Resistor::new(-1.0))),
        ("inductor", one_port(phs::elements::Inductor::new(0.0))),
        ("hardening_spring", one_port(phs::elements::HardeningSpring::new(1.0, -2.0))),
        ("quadratic_drag", one_port(phs::elements::QuadraticDrag::new(-0.5))),
    ];
    for (ty, g) in cases {
        let e = compile(&g).expect_err("a non-physical parameter");
        let PhsError::NonPhysicalParameter { field: Some(field), .. } = &e else { panic!("{ty}: {e:?}") };
        let decl = types::find(ty).expect("a model type");
        assert!(decl.field(field).is_some(), "{ty} reports '{field}', not one of {:?}", decl.field_names());
    }
}

fn one_port(element: impl phs::core::IntoElement) -> BondGraph {
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let x = g.add("x", element).unwrap();
    g.bond(v, x).unwrap();
    let k = g.add("k", Spring::new(1.0)).unwrap();
    g.bond(v, k).unwrap();
    g
}

/// A model-file parameter error points at the line of the field the element reports.
#[test]
fn a_parameter_error_is_located_at_its_field() {
    let base = "[[element]]\nname = \"v\"\ntype = \"1\"\n\n[[element]]\nname = \"m\"\ntype = \"mass\"\nmass = 1.0\n\n\
                [[bond]]\nfrom = \"v\"\nto = \"m\"\n\n[[element]]\nname = \"x\"\n";
    let cases = [
        ("type = \"hardening_spring\"\nhardening = -5.0\nstiffness = 1.0\n", "hardening"),
        ("type = \"spring\"\ninitial = 0.0\nstiffness = -1.0\n", "stiffness"),
        ("type = \"tank\"\nenergy = -1.0\n", "energy"),
        ("type = \"inductor\"\ninitial = 0.5\ninductance = 0.0\n", "inductance"),
        ("type = \"resistor\"\nresistance = -1.0\n", "resistance"),
    ];
    for (fields, key) in cases {
        let src = format!("{base}{fields}\n[[bond]]\nfrom = \"v\"\nto = \"x\"\n");
        let d = Model::from_toml(&src, "model.toml").and_then(|m| m.compile().map(|_| ())).expect_err("non-physical");
        let line = src.lines().nth(d.line - 1).unwrap_or_default();
        assert!(line.starts_with(&format!("{key} =")), "{key}: pointed at line {} '{line}': {d}", d.line);
    }
    // the energy-tank controller's own checks name the field too
    let ctrl = "[[element]]\nname = \"c\"\ntype = \"energy_tank_controller\"\nstiffness = 100.0\ndamping = 20.0\n\
                energy_limit = 6.0\npower_limit = 4.0\nepsilon = 0.01\ninitial_tank_energy = 6.0\n\
                plant_inertia = 1.0\ngate_width = -1.0\nreference = { kind = \"step\", after = 1.0 }\n";
    let d = Model::from_toml(ctrl, "model.toml").and_then(|m| m.compile().map(|_| ())).expect_err("non-physical");
    assert_eq!(ctrl.lines().nth(d.line - 1), Some("gate_width = -1.0"), "{d}");
}
