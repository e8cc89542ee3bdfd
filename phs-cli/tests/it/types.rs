//! One declaration per element type (`phs_model::types`, declared beside each element in `phs_elements::registry`) drives the parser, `phs types` and
//! the book: every declared type builds from its example, has the ports and signals it
//! declares and the library type name it is declared under, and each required field is
//! reported by name when it is missing.

use phs_model::{Model, types};

fn element_model(kind: &str, fields: &str) -> String {
    format!("[[element]]\nname = \"e\"\ntype = \"{kind}\"\n{fields}\n")
}

fn subsystem_model() -> String {
    "[[subsystem]]\nname = \"cell\"\n\n[[subsystem.element]]\nname = \"p\"\ntype = \"port\"\n\n\
     [[subsystem.element]]\nname = \"m\"\ntype = \"mass\"\nmass = 1.0\n\n[[subsystem.bond]]\nfrom = \"p\"\nto = \"m\"\n\n\
     [[element]]\nname = \"e\"\ntype = \"subsystem\"\nof = \"cell\"\n"
        .to_owned()
}

#[test]
fn every_declared_type_is_what_it_declares() {
    for t in types::all() {
        let text = if t.name == "subsystem" { subsystem_model() } else { element_model(t.name, t.example) };
        let model = Model::from_toml(&text, "types.toml").unwrap_or_else(|d| panic!("{}: {d}", t.name));
        let g = model.graph().unwrap_or_else(|d| panic!("{} does not build from its example: {d}", t.name));
        let (_, _, el) = g.elements().into_iter().find(|(_, n, _)| *n == "e").expect("built");
        let star = |v: &[&str]| v == ["*"];
        if !star(t.ports) {
            let ports = el.port_names();
            let want: Vec<String> = t.ports.iter().map(|s| s.to_string()).collect();
            let have = if ports.is_empty() { Vec::new() } else { ports };
            assert_eq!(have, want, "{}: power ports", t.name);
        }
        if !star(t.inputs) {
            assert_eq!(el.signal_inputs(), t.inputs, "{}: signal inputs", t.name);
        }
        if !star(t.outputs) {
            assert_eq!(el.signal_outputs(), t.outputs, "{}: signal outputs", t.name);
        }
        // the library's type name is the declared one, for elements that are not blocks or parts
        use phs_core::ElementKind;
        if !matches!(el.kind, ElementKind::Block(_) | ElementKind::Subsystem(_) | ElementKind::SignalPort(..)) {
            assert_eq!(el.type_name, t.name, "{}: library type name", t.name);
        }
    }
}

#[test]
fn a_missing_required_field_is_named() {
    for t in types::all() {
        for f in t.fields.iter().filter(|f| f.default.is_none()) {
            let fields: String =
                t.example.lines().filter(|l| !l.starts_with(&format!("{} =", f.name))).collect::<Vec<_>>().join("\n");
            if fields == t.example {
                continue; // the example does not set it (a type whose example is empty)
            }
            let text = element_model(t.name, &fields);
            let err = Model::from_toml(&text, "types.toml").and_then(|m| m.graph().map(|_| ()));
            let msg = err.err().unwrap_or_else(|| panic!("{} builds without `{}`", t.name, f.name)).to_string();
            assert!(msg.contains(f.name), "{} without `{}`: {msg}", t.name, f.name);
        }
    }
}

#[test]
fn phs_types_prints_the_declarations() {
    let run = |args: &[&str]| {
        let mut out = Vec::new();
        let r = phs_cli::run(args.iter().map(|s| s.to_string()), &mut out);
        (r.map_err(|e| e.to_string()), String::from_utf8(out).unwrap())
    };
    let (r, all) = run(&["phs", "types"]);
    assert!(r.is_ok());
    for t in types::all() {
        assert!(all.lines().any(|l| l.starts_with(t.name) && l.contains(t.summary)), "{}", t.name);
    }
    let (_, one) = run(&["phs", "types", "spring"]);
    assert!(one.contains("stiffness") && one.contains("[N/m]") && one.contains("required"), "{one}");
    assert!(one.contains("initial") && one.contains("default 0"), "{one}");
    assert!(one.contains("states: q"), "{one}");
    let (r, _) = run(&["phs", "types", "sprng"]);
    assert!(r.unwrap_err().contains("did you mean 'spring'"));
}
