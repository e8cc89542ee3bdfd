//! Probes: a junction's common flow, a port's effort, as trace columns measured at each row's
//! state, declared in `[simulation] probes` or named by a run's columns.

use phs_model::Model;
use phs_solvers::{Columns, Simulation, SimulationOptions};

const LEVER: &str = include_str!("../fixtures/probes_lever.toml");

fn run(model: &Model, extra: &[String]) -> phs_solvers::Trace {
    let sys = model.compile_with_columns(extra).unwrap();
    let opts = SimulationOptions { dt: 1e-3, t_end: 0.02, ..Default::default() };
    let sim = Simulation::with_columns(&sys, &sys.initial_state(), opts, &Columns::All).unwrap();
    sim.run().unwrap().trace
}

#[test]
fn junction_flows_are_the_storages_co_energies_through_the_structure() {
    let model = Model::from_toml(LEVER, "probes_lever.toml").unwrap();
    let trace = run(&model, &[]);
    let (p, q) = (trace.column("mass.p").unwrap(), trace.column("spring.q").unwrap());
    let (w, w2, e) =
        (trace.column("w.flow").unwrap(), trace.column("w2.flow").unwrap(), trace.column("spring.effort").unwrap());
    assert_eq!(p.len(), 21);
    for k in 0..p.len() {
        // m = 2, n = 3, k = 10: w = p/m, w2 = n w, the spring's effort k q, on every row
        assert_eq!(w[k], p[k] / 2.0, "row {k}");
        assert!((w2[k] - 3.0 * w[k]).abs() <= 1e-15 * w2[k].abs(), "row {k}");
        assert!((e[k] - 10.0 * q[k]).abs() <= 1e-15 * e[k].abs().max(1e-300), "row {k}");
    }
}

#[test]
fn a_column_selection_that_names_a_flow_adds_its_probe() {
    let model = Model::from_toml(LEVER, "probes_lever.toml").unwrap();
    let trace = run(&model, &["lever.flow.1".to_owned(), "mass.p".to_owned()]);
    let (w2, f1) = (trace.column("w2.flow").unwrap(), trace.column("lever.flow.1").unwrap());
    // the flow *into* the lever at port 1 is the junction's flow with the bond's sign
    assert!(w2.iter().zip(&f1).all(|(a, b)| a == &-b));
    // without the selection there is no such column, and nothing is added to the drawing
    assert!(run(&model, &[]).column("lever.flow.1").is_none());
    assert!(model.graph().unwrap().id("w:flow").is_none());
}

#[test]
fn a_probe_that_cannot_be_measured_names_itself_and_the_resistor() {
    let text = LEVER.replace("\"spring.effort\"]", "\"spring.effort\", \"drag.effort\"]").replace(
        "[simulation]",
        "[[element]]\nname = \"drag\"\ntype = \"damper\"\ndamping = 1\n\n[[bond]]\nfrom = \"w\"\nto = \"drag\"\n\n[simulation]",
    );
    let e = Model::from_toml(&text, "probes_lever.toml").unwrap().compile().unwrap_err().to_string();
    assert!(e.contains("probe 'drag.effort' cannot be measured") && e.contains("resistive element 'drag'"), "{e}");
    assert!(e.contains(":45:"), "{e}"); // at the `probes` key
}

#[test]
fn probes_survive_writing_the_model_back() {
    let model = Model::from_toml(LEVER, "probes_lever.toml").unwrap();
    let again = Model::from_toml(&model.to_toml(), "again.toml").unwrap();
    assert_eq!(again.simulation.unwrap().probes, ["w.flow", "w2.flow", "spring.effort"]);
}
