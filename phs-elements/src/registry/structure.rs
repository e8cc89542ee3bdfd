//! The types that are the graph's own structure rather than library elements: junctions, a
//! part's power and signal ports, and the two a model file builds itself (an instance of a
//! part it defines, a PHS written as matrices).

use phs_core::Variable;

use super::decl::{Build, NONE, ONE, TypeDecl, VALUE, opt, req};
use super::reader::{FieldError, FieldReader};

/// What a port's and a signal output's `safe` field is.
const SAFE: &str = "the value a controller (the part ticked by phs-runtime) outputs for it when a fault withholds the commands: a holding force against gravity (a number, a parameter or an expression of them)";

/// Checks the `safe` field: read here for its errors only (a value that is no number, a NaN),
/// since the runtime takes it from the model (`Model::param`).
fn safe_value(r: &dyn FieldReader) -> Result<(), FieldError> {
    let v = r.num_or("safe", 0.0)?;
    if v.is_finite() {
        Ok(())
    } else {
        Err(FieldError::invalid("safe", format!("safe = {v}: must be a finite number")))
    }
}

/// The junctions and a part's power port.
pub(crate) const JUNCTIONS: &[TypeDecl] = &[
    TypeDecl::new("0", "0-junction: common effort, the flows sum to zero", |r, g| Ok(g.add_zero(r.name())?))
        .ports(&["(any)"]),
    TypeDecl::new("1", "1-junction: common flow, the efforts sum to zero", |r, g| Ok(g.add_one(r.name())?))
        .ports(&["(any)"]),
    TypeDecl {
        name: "port",
        summary: "a power port of a part; compiled alone, an open input",
        fields: &[
            opt(
                "variable",
                "",
                "\"effort\"",
                "the input it takes when the model is compiled alone: \"effort\" or \"flow\"",
            ),
            opt(
                "free",
                "",
                "false",
                "true: the part's user may leave it unbonded; it then imposes zero of its variable (a 3-D controller on a 2-D tip)",
            ),
            opt("safe", "", "0", SAFE),
        ],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "",
        build: Build::Element(|r, g| {
            safe_value(r)?;
            let variable = port_variable(r)?;
            let free = r.has("free") && r.flag("free")?;
            Ok(if free { g.add_free_port(r.name(), variable)? } else { g.add_port(r.name(), variable)? })
        }),
    },
];

/// A part's signal ports.
pub(crate) const SIGNAL_PORTS: &[TypeDecl] = &[
    TypeDecl {
        name: "signal_input",
        summary: "a signal input of a part (links inside read it by its name alone)",
        fields: &[opt("default", "", "0", "the value it reads when nothing feeds it (the part run on its own)")],
        ports: NONE,
        inputs: NONE,
        outputs: VALUE,
        states: NONE,
        example: "",
        build: Build::Element(|r, g| Ok(g.add_signal_input(r.name(), r.num_or("default", 0.0)?)?)),
    },
    TypeDecl {
        name: "signal_output",
        summary: "a signal output of a part (link an inner signal to it by its name alone)",
        fields: &[opt("safe", "", "0", SAFE)],
        ports: NONE,
        inputs: VALUE,
        outputs: VALUE,
        states: NONE,
        example: "",
        build: Build::Element(|r, g| {
            safe_value(r)?;
            Ok(g.add_signal_output(r.name())?)
        }),
    },
];

/// The types a model file builds itself.
pub(crate) const MODEL: &[TypeDecl] = &[
    TypeDecl {
        name: "subsystem",
        summary: "an instance of a part defined by a [[subsystem]] (inline or from a file)",
        fields: &[
            req("of", "", "the name of the [[subsystem]] definition"),
            opt("params", "", "the part's defaults", "params = { k = 3.5, E = \"E_parent\" }: numbers or parameters"),
        ],
        ports: &["*"],
        inputs: &["*"],
        outputs: &["*"],
        states: &["*"],
        example: "",
        build: Build::Subsystem,
    },
    TypeDecl {
        name: "phs",
        summary: "a port-Hamiltonian system written directly: ẋ = (J(x) − R(x)) ∇H(x) + G(x) u, y = Gᵀ ∇H",
        fields: &[
            req("states", "", "state names: states = [\"q\", \"p\"]"),
            opt("Q", "", "", "a quadratic energy, H = xᵀQx/2 (symmetric, ⪰ 0)"),
            opt("H", "J", "", "or the energy as an expression of the states and the parameters"),
            req(
                "J",
                "",
                "the skew interconnection matrix; entries may be expressions of the states (skew for every state)",
            ),
            opt(
                "R",
                "",
                "zero",
                "the dissipation matrix (symmetric, ⪰ 0 at every state; checked wherever a run evaluates it)",
            ),
            req(
                "ports",
                "",
                "ports = [{ name, variable = \"effort\"|\"flow\", g = [column of G, numbers or expressions] }]",
            ),
            opt("initial", "", "zeros", "initial state"),
            opt(
                "constraints",
                "",
                "none",
                "holonomic constraints g(x) = 0 on the states, by name: { rod = \"x^2 + y^2 - L^2\" } (a port-Hamiltonian DAE; the initial state must satisfy them)",
            ),
        ],
        ports: &["*"],
        inputs: NONE,
        outputs: NONE,
        states: &["*"],
        example: "states = [\"q\", \"p\"]\nQ = [[1.0, 0.0], [0.0, 1.0]]\nJ = [[0.0, 1.0], [-1.0, 0.0]]\n\
                  ports = [{ name = \"u\", variable = \"effort\", g = [0.0, 1.0] }]",
        build: Build::Direct,
    },
];

/// A port's `variable`: the input it takes when its part is compiled alone.
fn port_variable(r: &dyn FieldReader) -> Result<Variable, FieldError> {
    match r.text("variable")?.as_deref() {
        Some("effort") | None => Ok(Variable::Effort),
        Some("flow") => Ok(Variable::Flow),
        Some(o) => Err(FieldError::invalid("variable", format!("variable must be \"effort\" or \"flow\", not '{o}'"))),
    }
}
