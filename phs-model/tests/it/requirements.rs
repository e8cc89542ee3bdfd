//! Requirements on parameters (`[[require]]`): relations that one parameter's bounds cannot
//! say, checked with the defaults when a file is read and with the values of each build (set
//! from outside, or an instance's `params`), never at each `set`, so that two related values
//! can be set in either order; written back with the model.

use phs_model::Model;

const FILE: &str = include_str!("../fixtures/requirements_part.toml");

fn model() -> Model {
    Model::from_toml(FILE, "requirements_part.toml").unwrap_or_else(|d| panic!("{d}"))
}

/// The line of the fixture that holds `text`, as a diagnostic shows it (`file:line:`).
fn at_line_of(text: &str) -> String {
    let line = FILE.lines().position(|l| l.contains(text)).expect("the fixture holds it") + 1;
    format!("requirements_part.toml:{line}:")
}

#[test]
fn the_defaults_meet_the_requirements_and_writing_keeps_them() {
    let m = model();
    assert_eq!(m.requirements.len(), 1);
    assert_eq!(m.requirements[0].condition, "k < k_max");
    m.compile().unwrap_or_else(|d| panic!("{d}"));
    let text = m.to_toml();
    for kept in ["[[require]]", "condition = \"k < k_max\"", "[[subsystem.require]]", "the range must not be empty"] {
        assert!(text.contains(kept), "{kept} is lost in writing:\n{text}");
    }
    // a parameter's bounds are written back too
    assert!(text.contains("min = 0"), "{text}");
    assert_eq!(Model::from_toml(&text, "again.toml").unwrap_or_else(|d| panic!("{d}")).to_toml(), text);
}

#[test]
fn a_value_set_from_outside_is_checked_when_the_model_is_built() {
    let mut m = model();
    // not refused by `set`: k_max may be raised next
    m.set("k", 20.0).unwrap();
    let e = m.compile().expect_err("k = 20 is above k_max = 10").to_string();
    assert!(
        e.contains("requirement `k < k_max` does not hold for the values it is built with (k = 20, k_max = 10)"),
        "{e}"
    );
    assert!(e.contains("the spring must stay below its rating"), "{e}");
    assert!(e.contains(&at_line_of("condition = \"k < k_max\"")), "{e}");
    m.set("k_max", 30.0).unwrap();
    m.compile().unwrap_or_else(|d| panic!("both set, in this order: {d}"));
}

#[test]
fn an_instance_is_checked_against_its_part_where_its_values_come_from() {
    // its `params`
    let text = FILE.replace("params = { lo = 0.5 }", "params = { lo = 3.0 }");
    let e = Model::from_toml(&text, "requirements_part.toml").unwrap().compile().expect_err("lo = 3 > hi").to_string();
    assert!(e.contains("instance 'r' of part 'range': requirement `lo < hi` does not hold (lo = 3, hi = 2)"), "{e}");
    assert!(e.contains(&at_line_of("params = { lo = 0.5 }")), "{e}");
    assert!(e.contains("give the instance params that meet it"), "{e}");
    // a value set from outside: at the instance's name
    let mut m = model();
    m.set("r.lo", 5.0).unwrap();
    let e = m.compile().expect_err("lo = 5 > hi").to_string();
    assert!(e.contains("(lo = 5, hi = 2)") && e.contains(&at_line_of("name = \"r\"")), "{e}");
    m.set("r.hi", 6.0).unwrap();
    m.compile().unwrap_or_else(|d| panic!("{d}"));
}

#[test]
fn a_condition_that_is_not_true_is_unmet_nan_included() {
    for (condition, holds) in [("k > 0 and k_max > k", true), ("k - 2", false), ("k/0 - k/0", false), ("1", true)] {
        let text = FILE.replace("condition = \"k < k_max\"", &format!("condition = \"{condition}\""));
        let read = Model::from_toml(&text, "requirements_part.toml");
        assert_eq!(read.is_ok(), holds, "{condition}: {:?}", read.err().map(|d| d.to_string()));
    }
}

#[test]
fn a_nested_instance_is_named_by_its_path() {
    let text = include_str!("../fixtures/requirements_nested.toml");
    let mut m = Model::from_toml(text, "requirements_nested.toml").unwrap_or_else(|d| panic!("{d}"));
    m.compile().unwrap_or_else(|d| panic!("{d}"));
    for path in ["o", "o2"] {
        let mut m = m.clone();
        m.set(&format!("{path}.inner.lo"), 5.0).unwrap();
        let e = m.compile().expect_err("lo = 5 > hi").to_string();
        assert!(e.contains(&format!("instance '{path}.inner' of part 'range'")), "{e}");
    }
    // an inline part's table written as a single table is told its own header
    let single = text.replace("[[subsystem.subsystem.require]]", "[subsystem.subsystem.require]");
    let e = Model::from_toml(&single, "requirements_nested.toml").expect_err("a single table").to_string();
    assert!(e.contains("write [[subsystem.subsystem.require]]"), "{e}");
    m.set("o.inner.hi", 9.0).unwrap();
    m.compile().unwrap_or_else(|d| panic!("{d}"));
}

#[test]
fn a_requirement_added_in_code_is_refused_without_pointing_at_a_line() {
    let mut m = model();
    m.requirements.push(phs_model::Requirement::new("k > 5", Some("stiff enough".into())));
    let d = m.compile().expect_err("k = 2 is not above 5");
    assert!(d.message.contains("requirement `k > 5` does not hold for the values it is built with (k = 2)"), "{d}");
    assert!(d.message.contains("(a requirement added in code)") && d.width == 0 && d.source_line.is_empty(), "{d}");
    // values far from 1 are shown in exponent form
    m.set("k", 1e-20).unwrap();
    assert!(m.compile().expect_err("1e-20").message.contains("(k = 1e-20)"));
}
