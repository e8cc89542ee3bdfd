//! Parameters written as expressions of other parameters (`I = "m*l^2"`), computed again after
//! every `--set` so that none goes stale, in parts from their instance's values; and any numeric
//! field may be such an expression.

use phs_model::Model;

const PENDULUM: &str = r#"
[parameters]
m = 2.0
l = 0.5
I = "m*l^2"
half = "I/2"

[[element]]
name = "w"
type = "1"

[[element]]
name = "joint"
type = "inertia"
inertia = "I"

[[element]]
name = "spring"
type = "torsion_spring"
stiffness = "2*half + l"

[[bond]]
from = "w"
to = "joint"

[[bond]]
from = "w"
to = "spring"
"#;

/// The compiled system's `Q` diagonal (`H = ½ Σ kᵢ xᵢ²`): the inverse inertia and the stiffness.
fn coefficients(m: &Model) -> Vec<f64> {
    let sys = m.compile().unwrap_or_else(|d| panic!("{d}"));
    sys.quadratic_diagonal().expect("quadratic").to_vec()
}

#[test]
fn a_derived_parameter_follows_the_parameters_it_reads() {
    let mut m = Model::from_toml(PENDULUM, "p.toml").unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(m.parameters["I"], 0.5);
    assert_eq!(m.parameters["half"], 0.25);
    assert_eq!(coefficients(&m), [1.0 / 0.5, 2.0 * 0.25 + 0.5]);
    m.set("m", 3.0).unwrap();
    assert_eq!(coefficients(&m), [1.0 / 0.75, 0.75 + 0.5], "--set m=3 leaves no derived value stale");
    let e = m.set("I", 1.0).unwrap_err();
    assert!(e.contains("derived"), "{e}");
    // written back, a derived parameter stays an expression
    let text = m.to_toml();
    assert!(text.contains("I = \"m*l^2\""), "{text}");
    assert_eq!(Model::from_toml(&text, "q.toml").unwrap().to_toml(), text);
}

#[test]
fn a_part_computes_its_derived_parameters_from_its_instance() {
    let text = include_str!("../fixtures/parameters_part.toml");
    let mut m = Model::from_toml(text, "part.toml").unwrap_or_else(|d| panic!("{d}"));
    let inverse_inertia = |m: &Model| coefficients(m)[0];
    // the instance passes m = m_plant = 4 and l = 1 (an expression): I = 4
    assert_eq!(inverse_inertia(&m), 0.25);
    m.set("m_plant", 8.0).unwrap();
    assert_eq!(inverse_inertia(&m), 0.125);
}

#[test]
fn a_derived_parameter_that_cannot_be_computed_is_located() {
    for (bad, says) in [
        ("I = \"m*lenght^2\"", "lenght"),
        ("I = \"J + 1\"\nJ = \"I*2\"", "loop"),
        ("I = \"1/(m - 2)\"", "not a finite number"),
    ] {
        let text = PENDULUM.replace("I = \"m*l^2\"", bad);
        let d = Model::from_toml(&text, "p.toml").map(|_| ()).unwrap_err();
        assert!(d.message.contains(says), "{bad}: {d}");
        assert!(d.line > 1, "{bad}: located: {d}");
    }
}

#[test]
fn a_test_reads_a_part_instances_parameters() {
    let mut m = Model::from_toml(include_str!("../fixtures/parameters_part.toml"), "part.toml").unwrap();
    assert_eq!(m.param("m_plant"), Some(4.0));
    // the instance passes m = m_plant and l = 2*0.5; the part derives I = m l²
    assert_eq!(m.param("p.m"), Some(4.0));
    assert_eq!(m.param("p.l"), Some(1.0));
    assert_eq!(m.param("p.I"), Some(4.0));
    assert_eq!(m.param("s.stiffness"), Some(1.0));
    m.set("m_plant", 8.0).unwrap();
    assert_eq!(m.param("p.I"), Some(8.0));
    m.set("p.l", 0.5).unwrap();
    assert_eq!(m.param("p.I"), Some(2.0));
    for missing in ["nope", "p.nope", "q.m", "s.stiffness.x"] {
        assert_eq!(m.param(missing), None, "{missing}");
    }
}

/// `to_toml` writes the values `set` gave: an element's field as the field, an instance's
/// parameter in its `params`; one set inside a part's own instance has no place in a file and
/// is named in a comment.
#[test]
fn values_set_are_written_back() {
    let text = r#"
[parameters]
k = 100.0

[[subsystem]]
name = "d"

[subsystem.parameters]
c = 1.0

[[subsystem.element]]
name = "a"
type = "port"
variable = "flow"

[[subsystem.element]]
name = "r"
type = "damper"
damping = "c"

[[subsystem.bond]]
from = "a"
to = "r"

[[element]]
name = "w"
type = "1"

[[element]]
name = "mass"
type = "mass"
mass = 1.0

[[element]]
name = "spring"
type = "spring"
stiffness = "k"

[[element]]
name = "p"
type = "subsystem"
of = "d"
params = { c = 2.0 }

[[bond]]
from = "w"
to = "mass"

[[bond]]
from = "w"
to = "spring"

[[bond]]
from = "w"
to = "p.a"
"#;
    let mut m = Model::from_toml(text, "set.toml").unwrap();
    m.set("spring.stiffness", 70.0).unwrap();
    m.set("p.c", 3.0).unwrap();
    let back = Model::from_toml(&m.to_toml(), "back.toml").unwrap();
    assert_eq!(back.param("spring.stiffness"), Some(70.0));
    assert_eq!(back.param("p.c"), Some(3.0));
    assert_eq!(back.param("k"), Some(100.0));
    assert_eq!(coefficients(&back), coefficients(&m));
    let mut nested = Model::from_toml(include_str!("../fixtures/requirements_nested.toml"), "n.toml").unwrap();
    nested.set("o.inner.lo", 0.5).unwrap();
    let written = nested.to_toml();
    assert!(written.starts_with("# not written") && written.contains("o.inner.lo = 0.5"), "{written}");
}
