//! Parts take parameters: a definition declares them with defaults, an instance sets any of
//! them (numbers or the enclosing model's parameters by name) and wins over the default; an
//! unknown one is a located error listing the part's parameters; `Model::set` (the command's
//! `--set`) reaches the model's own parameters and any instance's.

use phs_model::Model;

const CELL: &str = include_str!("../fixtures/part_parameters_cell.toml");

fn model(a: &str, b: &str) -> Result<Model, Box<phs_model::Diagnostic>> {
    Model::from_toml(&CELL.replace("INSTANCE_A", a).replace("INSTANCE_B", b), "cells.toml")
}

/// The stiffness and inverse mass of each instance, from the compiled system's energies.
fn coefficients(m: &Model) -> Vec<(String, f64)> {
    let sys = m.compile().unwrap();
    sys.energy_blocks().iter().map(|b| (b.element.to_string(), b.quadratic.unwrap())).collect()
}

#[test]
fn the_instance_wins_over_the_default() {
    let m = model("params = { k = 3.5 }", "params = { m = \"m_plant\" }").unwrap();
    let c = coefficients(&m);
    let get = |n: &str| c.iter().find(|(e, _)| e == n).unwrap().1;
    assert_eq!(get("a.spring"), 3.5, "a's override");
    assert_eq!(get("a.mass"), 1.0, "a keeps m's default: 1/m = 1");
    assert_eq!(get("b.spring"), 100.0, "b keeps k's default");
    assert_eq!(get("b.mass"), 0.5, "b takes the enclosing parameter m_plant = 2");
    // the declaration's unit and doc are kept, and survive a round trip
    let (_, cell) = &m.subsystems[0];
    assert_eq!(cell.parameter_info["k"].unit.as_deref(), Some("N/m"));
    let again = Model::from_toml(&m.to_toml(), "again.toml").unwrap();
    assert_eq!(coefficients(&again), coefficients(&m));
}

#[test]
fn an_unknown_override_is_located_and_lists_the_parameters() {
    let e = model("params = { kk = 3.5 }", "").unwrap().compile().err().unwrap();
    let text = e.to_string();
    assert!(text.contains("part 'cell' has no parameter 'kk'"), "{text}");
    assert!(text.contains("did you mean 'k'?"), "{text}");
    assert_eq!((e.line, e.column), (52, 1), "the instance's params: {text}");
    let e = model("params = { k = \"nope\" }", "").unwrap().compile().err().unwrap();
    assert!(e.to_string().contains("unknown parameter 'nope'"), "{e}");
    let e = model("params = 3", "").unwrap().compile().err().unwrap();
    assert!(e.to_string().contains("must be a table"), "{e}");
}

#[test]
fn set_reaches_the_model_and_any_instance() {
    let mut m = model("", "").unwrap();
    m.set("a.k", 7.0).unwrap();
    m.set("m_plant", 4.0).unwrap();
    let c = coefficients(&m);
    let get = |n: &str| c.iter().find(|(e, _)| e == n).unwrap().1;
    assert_eq!(get("a.spring"), 7.0);
    assert_eq!(get("b.spring"), 100.0, "set on a does not touch b, though they share the definition");
    assert_eq!(m.parameters["m_plant"], 4.0);
    // --set wins over the instance's params
    let mut m = model("params = { k = 3.5 }", "").unwrap();
    m.set("a.k", 9.0).unwrap();
    assert_eq!(coefficients(&m).iter().find(|(e, _)| e == "a.spring").unwrap().1, 9.0);
    for (name, fragment) in [
        ("q", "the model has no parameter 'q'"),
        ("c.k", "no element or part instance 'c'"),
        ("a.kk", "part 'a' has no parameter 'kk' (did you mean 'k'?)"),
        ("a.k.x", "no element or part instance 'k'"),
        ("a.spring.stifness", "element 'a.spring' (spring) has no field 'stifness' (did you mean 'stiffness'?)"),
        ("a.mass.mass.x", "'mass' is a mass element, not a part"),
    ] {
        let e = m.set(name, 1.0).err().unwrap();
        assert!(e.contains(fragment), "{name}: {e}");
    }
    assert!(m.set("a.k", f64::NAN).is_err());
    // a field of an element inside a part, and of a top-level element
    let mut m = model("", "").unwrap();
    m.set("b.spring.stiffness", 12.0).unwrap();
    m.set("ground.value", 0.0).unwrap();
    let c = coefficients(&m);
    assert_eq!(c.iter().find(|(e, _)| e == "b.spring").unwrap().1, 12.0);
    assert_eq!(c.iter().find(|(e, _)| e == "a.spring").unwrap().1, 100.0);
}

#[test]
fn a_model_file_runs_with_its_own_settings() {
    let text = CELL.replace("INSTANCE_A", "").replace("INSTANCE_B", "")
        + "\n[simulation]\ndt = 1e-3\nt_end = 0.5\ncolumns = [\"H\"]\n";
    let run = Model::from_toml(&text, "x.toml").unwrap().simulate().unwrap();
    assert_eq!(run.trace.names(), ["t", "H"]);
    assert_eq!(run.trace.len(), 501);
    let h = run.trace.column("H").unwrap();
    assert!((h[500] - h[0]).abs() < 1e-12, "lossless cells keep their energy");
}

#[test]
fn the_command_takes_set() {
    let dir = std::env::temp_dir().join(format!("phs-set-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cells.toml");
    std::fs::write(&path, CELL.replace("INSTANCE_A", "").replace("INSTANCE_B", "")).unwrap();
    let run = |args: &[&str]| {
        let mut out = Vec::new();
        let mut all = vec!["phs".to_owned(), "check".to_owned(), path.display().to_string()];
        all.extend(args.iter().map(|s| s.to_string()));
        let r = phs_cli::run(all, &mut out);
        (r.map_err(|e| (e.code(), e.to_string())), String::from_utf8(out).unwrap())
    };
    let (r, out) = run(&["--set", "a.k=42", "--set", "m_plant=3"]);
    assert!(r.is_ok(), "{r:?}");
    assert!(out.contains("42"), "{out}");
    let (r, _) = run(&["--set", "a.kk=1"]);
    let (code, msg) = r.err().unwrap();
    assert_eq!(code, 2);
    assert!(msg.contains("--set a.kk=1: part 'a' has no parameter 'kk'"), "{msg}");
    let (r, _) = run(&["--set", "k"]);
    assert!(r.err().unwrap().1.contains("write NAME=VALUE"));
    let (r, _) = run(&["--set", "a.k=abc"]);
    assert!(r.err().unwrap().1.contains("'abc' is not a number"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_misspelled_part_port_gets_a_suggestion() {
    let text = CELL.replace("INSTANCE_A", "").replace("INSTANCE_B", "").replace("to = \"a.port\"", "to = \"a.prt\"");
    let e = Model::from_toml(&text, "cells.toml").unwrap().compile().expect_err("no port a.prt");
    assert!(e.to_string().contains("did you mean 'a.port'?"), "{e}");
}
