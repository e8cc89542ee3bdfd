//! Every element type a model file knows, declared once: its fields (unit, default, what they
//! mean), power ports, signal inputs and outputs, and states.
//!
//! The parser checks fields against this table (a misspelled or missing field is reported from
//! it), `phs types` prints it, and the book's element reference is generated from it;
//! `tests/types.rs` builds one element of every type and checks that the ports, signals and
//! library type name the table declares are what the built element has, so the table cannot
//! drift from the code.

/// A field of an element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldDecl {
    /// The key in the file.
    pub name: &'static str,
    /// Unit (free text; empty when it has none or depends on the domain).
    pub unit: &'static str,
    /// The default when the field is left out; `None` means the field is required.
    pub default: Option<&'static str>,
    /// What it is.
    pub doc: &'static str,
    /// A profile field: a number, a parameter, or a profile table of one of
    /// [`phs_elements::profile_schema::PROFILE_KINDS`] (listed by [`FieldDecl::doc_text`]).
    pub profile: bool,
}

impl FieldDecl {
    /// What it is, with the profile kinds and their fields for a profile field (from the schema
    /// the parser reads profiles with).
    pub fn doc_text(&self) -> String {
        if !self.profile {
            return self.doc.to_owned();
        }
        let kinds: Vec<String> = phs_elements::profile_schema::PROFILE_KINDS.iter().map(ToString::to_string).collect();
        format!("{}: {} (fields without a value are required)", self.doc, kinds.join(" | "))
    }
}

/// An element type of model files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TypeDecl {
    /// `type = "…"`.
    pub name: &'static str,
    /// One line on what it is.
    pub summary: &'static str,
    /// Its fields.
    pub fields: &'static [FieldDecl],
    /// Its power ports (bonds name them `elem.PORT`; one-ports take plain `elem`; junctions any
    /// number).
    pub ports: &'static [&'static str],
    /// The signal inputs links can feed (`to = "elem.INPUT"`); `*` when they are the element's
    /// own declaration (blocks with `inputs = […]`, parts).
    pub inputs: &'static [&'static str],
    /// The signal outputs links can read (`from = "elem.OUTPUT"`), `*` as for inputs.
    pub outputs: &'static [&'static str],
    /// Its states (trace columns `elem.STATE`).
    pub states: &'static [&'static str],
    /// Fields of a valid instance, as TOML lines (for `tests/types.rs` and the book).
    pub example: &'static str,
}

impl TypeDecl {
    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&'static FieldDecl> {
        self.fields.iter().find(|f| f.name == name)
    }
    /// The names of its fields.
    pub fn field_names(&self) -> Vec<&'static str> {
        self.fields.iter().map(|f| f.name).collect()
    }
}

const fn req(name: &'static str, unit: &'static str, doc: &'static str) -> FieldDecl {
    FieldDecl { name, unit, default: None, doc, profile: false }
}

const fn opt(name: &'static str, unit: &'static str, default: &'static str, doc: &'static str) -> FieldDecl {
    FieldDecl { name, unit, default: Some(default), doc, profile: false }
}

/// A required profile field.
const fn profile(name: &'static str, unit: &'static str) -> FieldDecl {
    FieldDecl { name, unit, default: None, doc: "a number, a parameter, or a profile table", profile: true }
}

const INITIAL: FieldDecl = opt("initial", "", "0", "initial state");
const MODE: FieldDecl = opt("mode", "", "the model's", "\"continuous\" or \"sampled\": when the block is evaluated");
const RATE: FieldDecl = opt("rate", "Hz", "the model's", "sampling rate; alone it means mode = \"sampled\"");
const ONE: &[&str] = &["0"];
const TWO: &[&str] = &["0", "1"];
const NONE: &[&str] = &[];
const VALUE: &[&str] = &["value"];

macro_rules! storage {
    ($name:literal, $summary:literal, $param:literal, $unit:literal, $doc:literal, $state:literal) => {
        TypeDecl {
            name: $name,
            summary: $summary,
            fields: &[req($param, $unit, $doc), INITIAL],
            ports: ONE,
            inputs: NONE,
            outputs: NONE,
            states: &[$state],
            example: concat!($param, " = 2.0"),
        }
    };
}

/// The element types, in the order `phs types` lists them.
pub const TYPES: &[TypeDecl] = &[
    TypeDecl {
        name: "0",
        summary: "0-junction: common effort, the flows sum to zero",
        fields: &[],
        ports: &["(any)"],
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "1",
        summary: "1-junction: common flow, the efforts sum to zero",
        fields: &[],
        ports: &["(any)"],
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "port",
        summary: "a power port of a part; compiled alone, an open input",
        fields: &[opt(
            "variable",
            "",
            "\"effort\"",
            "the input it takes when the model is compiled alone: \"effort\" or \"flow\"",
        )],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "",
    },
    storage!("mass", "point mass, H = p²/2m (I element)", "mass", "kg", "mass m", "p"),
    storage!("spring", "linear spring, H = k q²/2 (C element)", "stiffness", "N/m", "stiffness k", "q"),
    storage!("inertia", "rotational inertia, H = p²/2J (I element)", "inertia", "kg·m²", "inertia J", "p"),
    storage!("torsion_spring", "torsion spring, H = k q²/2 (C element)", "stiffness", "N·m/rad", "stiffness k", "q"),
    storage!("capacitor", "capacitor, H = q²/2C (C element)", "capacitance", "F", "capacitance C", "q"),
    storage!("inductor", "inductor, H = p²/2L (I element)", "inductance", "H", "inductance L", "p"),
    TypeDecl {
        name: "tank",
        summary: "energy tank, H = s²/2 (C element); starts holding `energy`",
        fields: &[req("energy", "J", "initial energy")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: &["s"],
        example: "energy = 1.0",
    },
    TypeDecl {
        name: "displacement",
        summary: "a zero-energy C element whose state integrates the flow (a position sensor)",
        fields: &[INITIAL],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: &["q"],
        example: "",
    },
    TypeDecl {
        name: "hardening_spring",
        summary: "spring H = k q²/2 + a q⁴/4",
        fields: &[
            req("stiffness", "N/m", "linear stiffness k"),
            req("hardening", "N/m³", "cubic coefficient a"),
            INITIAL,
        ],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: &["q"],
        example: "stiffness = 1.0\nhardening = 10.0",
    },
    TypeDecl {
        name: "storage",
        summary: "storage with an energy written as an expression, differentiated automatically",
        fields: &[
            req("kind", "", "\"c\" (state q, effort = ∂H/∂q) or \"i\" (state p, flow = ∂H/∂p)"),
            req("H", "J", "the energy as an expression of the state and the parameters"),
            opt("state", "", "q for c, p for i", "the state's name in expressions and columns"),
            INITIAL,
        ],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: &["q or p (or `state`)"],
        example: "kind = \"c\"\nH = \"0.5*q^2\"",
    },
    TypeDecl {
        name: "damper",
        summary: "linear damper, F = b v (R element)",
        fields: &[req("damping", "N·s/m", "damping b")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "damping = 1.0",
    },
    TypeDecl {
        name: "rotational_damper",
        summary: "linear rotational damper, τ = b ω (R element)",
        fields: &[req("damping", "N·m·s/rad", "damping b")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "damping = 1.0",
    },
    TypeDecl {
        name: "resistor",
        summary: "resistor, u = R i (R element)",
        fields: &[req("resistance", "Ω", "resistance R")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "resistance = 1.0",
    },
    TypeDecl {
        name: "quadratic_drag",
        summary: "drag e = c f |f| (R element)",
        fields: &[req("coefficient", "", "drag coefficient c (≥ 0)")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "coefficient = 0.5",
    },
    TypeDecl {
        name: "modulated_damper",
        summary: "damper whose coefficient is a signal, F = b(t) v, b ≥ 0 (MR element)",
        fields: &[],
        ports: ONE,
        inputs: &["damping"],
        outputs: NONE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "friction",
        summary: "viscous plus smoothed Coulomb friction, F = b v + τ_c tanh(v / v_s) (passive R element)",
        fields: &[
            req("viscous", "N·s/m or N·m·s/rad", "viscous coefficient b (≥ 0)"),
            req("coulomb", "N or N·m", "Coulomb level τ_c (≥ 0)"),
            req("smoothing", "m/s or rad/s", "smoothing speed v_s (> 0)"),
        ],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "viscous = 0.005\ncoulomb = 0.01\nsmoothing = 0.01",
    },
    TypeDecl {
        name: "contact",
        summary: "unilateral contact, H = ½ k max(0, δ)², optional Hunt–Crossley damping c δ v while in contact (a part)",
        fields: &[
            req("stiffness", "N/m", "contact stiffness k (> 0)"),
            req("gap", "m", "initial gap (δ(0) = −gap; a negative gap starts in contact, pre-loaded)"),
            opt("damping", "N·s/m²", "0", "Hunt–Crossley coefficient c (≥ 0)"),
            opt(
                "between",
                "",
                "false",
                "true: between two bodies (ports a and b); false: a body and the ground (port a)",
            ),
        ],
        ports: &["a"],
        inputs: NONE,
        outputs: &["*"],
        states: &["*"],
        example: "stiffness = 1000.0\ngap = 0.1",
    },
    TypeDecl {
        name: "rotational_contact",
        summary: "unilateral rotational contact (a joint stop), as `contact` with angles and torques",
        fields: &[
            req("stiffness", "N·m/rad", "contact stiffness k (> 0)"),
            req("gap", "rad", "initial gap (δ(0) = −gap; a negative gap starts in contact, pre-loaded)"),
            opt("damping", "N·m·s/rad²", "0", "Hunt–Crossley coefficient c (≥ 0)"),
            opt(
                "between",
                "",
                "false",
                "true: between two bodies (ports a and b); false: a body and the ground (port a)",
            ),
        ],
        ports: &["a"],
        inputs: NONE,
        outputs: &["*"],
        states: &["*"],
        example: "stiffness = 5.0\ngap = 0.6",
    },
    TypeDecl {
        name: "head",
        summary: "a head: a mass on a neck spring and damper to the ground (a part with port `impact`)",
        fields: &[
            req("mass", "kg", "head mass m_h (> 0)"),
            req("neck_stiffness", "N/m", "neck stiffness k_n (≥ 0)"),
            req("neck_damping", "N·s/m", "neck damping b_n (≥ 0)"),
        ],
        ports: &["impact"],
        inputs: NONE,
        outputs: NONE,
        states: &["mass.p", "neck.q"],
        example: "mass = 4.0\nneck_stiffness = 500.0\nneck_damping = 30.0",
    },
    TypeDecl {
        name: "dissipator",
        summary: "resistive law written as an expression e(f) (passive when e·f ≥ 0)",
        fields: &[req("e", "", "the effort as an expression of the flow f and the parameters")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "e = \"2*f\"",
    },
    TypeDecl {
        name: "tf",
        summary: "transformer: e₀ = n e₁, f₁ = n f₀ (power-conserving)",
        fields: &[req("ratio", "", "ratio n")],
        ports: TWO,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "ratio = 2.0",
    },
    TypeDecl {
        name: "gy",
        summary: "gyrator: e₀ = r f₁, e₁ = r f₀ (power-conserving)",
        fields: &[req("ratio", "", "ratio r")],
        ports: TWO,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "ratio = 0.5",
    },
    TypeDecl {
        name: "mtf",
        summary: "modulated transformer: the ratio is a signal",
        fields: &[],
        ports: TWO,
        inputs: &["ratio"],
        outputs: NONE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "mgy",
        summary: "modulated gyrator: the ratio is a signal",
        fields: &[],
        ports: TWO,
        inputs: &["ratio"],
        outputs: NONE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "se",
        summary: "effort source (force, voltage, torque) with a time profile",
        fields: &[profile("value", "")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "value = 1.0",
    },
    TypeDecl {
        name: "sf",
        summary: "flow source (velocity, current) with a time profile",
        fields: &[profile("value", "")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: NONE,
        example: "value = 1.0",
    },
    TypeDecl {
        name: "mse",
        summary: "modulated effort source: the effort is a signal",
        fields: &[],
        ports: ONE,
        inputs: VALUE,
        outputs: NONE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "msf",
        summary: "modulated flow source: the flow is a signal",
        fields: &[],
        ports: ONE,
        inputs: VALUE,
        outputs: NONE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "constant",
        summary: "signal block: a constant",
        fields: &[req("value", "", "the value"), MODE, RATE],
        ports: NONE,
        inputs: NONE,
        outputs: VALUE,
        states: NONE,
        example: "value = 1.0",
    },
    TypeDecl {
        name: "gain",
        summary: "signal block: value = gain × input",
        fields: &[req("gain", "", "the gain"), MODE, RATE],
        ports: NONE,
        inputs: &["input"],
        outputs: VALUE,
        states: NONE,
        example: "gain = 2.0",
    },
    TypeDecl {
        name: "time_signal",
        summary: "signal block: a time profile",
        fields: &[profile("value", ""), MODE, RATE],
        ports: NONE,
        inputs: NONE,
        outputs: VALUE,
        states: NONE,
        example: "value = { kind = \"sine\", amplitude = 1.0, frequency = 2.0 }",
    },
    TypeDecl {
        name: "signal_input",
        summary: "a signal input of a part (links inside read it by its name alone)",
        fields: &[opt("default", "", "0", "the value it reads when nothing feeds it (the part run on its own)")],
        ports: NONE,
        inputs: NONE,
        outputs: VALUE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "signal_output",
        summary: "a signal output of a part (link an inner signal to it by its name alone)",
        fields: &[],
        ports: NONE,
        inputs: VALUE,
        outputs: VALUE,
        states: NONE,
        example: "",
    },
    TypeDecl {
        name: "expression_block",
        summary: "signal block: outputs (and local definitions) as expressions of its inputs, t and the parameters",
        fields: &[
            opt("inputs", "", "none", "input names: inputs = [\"x\", \"v\"]"),
            req("outputs", "", "outputs = { F = \"k*(x_d - x)\" }, in order; later ones may use earlier ones"),
            opt("locals", "", "none", "local definitions, in order: locals = { x_e = \"x_d - x\" }"),
            MODE,
            RATE,
        ],
        ports: NONE,
        inputs: &["*"],
        outputs: &["*"],
        states: NONE,
        example: "inputs = [\"x\"]\noutputs = { y = \"2*x\" }",
    },
    TypeDecl {
        name: "hysteresis_latch",
        summary: "signal block: on = 1 once input < threshold, off again above threshold + hysteresis",
        fields: &[
            req("threshold", "", "the level below which it switches on"),
            opt("hysteresis", "", "0", "how far above the threshold it switches off again (≥ 0)"),
            opt("enable", "", "false", "true: a second input `enable` must be nonzero for it to switch on"),
            MODE,
            RATE,
        ],
        ports: NONE,
        inputs: &["input"],
        outputs: &["on"],
        states: &["(the latch)"],
        example: "threshold = 0.1",
    },
    TypeDecl {
        name: "sample_hold",
        summary: "signal block: samples its input at `rate` and holds it",
        fields: &[req("rate", "Hz", "the sampling rate"), opt("mode", "", "\"sampled\"", "always sampled")],
        ports: NONE,
        inputs: &["input"],
        outputs: VALUE,
        states: NONE,
        example: "rate = 100.0",
    },
    TypeDecl {
        name: "integrator",
        summary: "signal block: value = initial + gain ∫ input dt (trapezoid between commits)",
        fields: &[opt("initial", "", "0", "initial value"), opt("gain", "", "1", "gain"), MODE, RATE],
        ports: NONE,
        inputs: &["input"],
        outputs: VALUE,
        states: &["(the integral)"],
        example: "",
    },
    TypeDecl {
        name: "low_pass",
        summary: "signal block: first-order low-pass, τ ẏ = u − y (exact for a linear input between commits)",
        fields: &[
            req("time_constant", "s", "time constant τ (> 0)"),
            opt("initial", "", "0", "initial output"),
            MODE,
            RATE,
        ],
        ports: NONE,
        inputs: &["input"],
        outputs: VALUE,
        states: &["(the output)"],
        example: "time_constant = 0.1",
    },
    TypeDecl {
        name: "rate_limiter",
        summary: "signal block: follows its input at most `rising` up and `falling` down per second",
        fields: &[
            req("rising", "1/s", "largest rate of rise (> 0)"),
            opt("falling", "1/s", "rising", "largest rate of fall (> 0)"),
            opt("initial", "", "the first input", "initial output"),
            MODE,
            RATE,
        ],
        ports: NONE,
        inputs: &["input"],
        outputs: VALUE,
        states: &["(the output)"],
        example: "rising = 2.0",
    },
    TypeDecl {
        name: "energy_tank_controller",
        summary: "the paper's energy- and power-limited impedance controller as one part (Tadele et al. 2014)",
        fields: &[
            req("stiffness", "N/m or N·m/rad", "nominal stiffness k_co"),
            req("damping", "N·s/m or N·m·s/rad", "nominal damping b_o"),
            req("energy_limit", "J", "E_max on E_tot = ½ k_c x_e² + ½ m ẋ²"),
            req("power_limit", "W", "P_cmax on P_c = F_c ẋ"),
            req("epsilon", "J", "empty-tank threshold ε"),
            req("initial_tank_energy", "J", "H_tank(0), > ε"),
            opt("tank_upper_bound", "J", "none", "no power flows into a tank holding this much"),
            opt("damper", "", "\"returned\"", "\"returned\" (to the tank, the paper's eq. 12) or \"lost\""),
            opt("gate_hysteresis", "J", "0", "hysteresis of the empty-tank gate"),
            opt("gate_width", "J", "0", "width of a smooth gate (0: the paper's hard gate)"),
            req("plant_inertia", "kg or kg·m²", "the plant's m used in E_tot"),
            opt("initial_position", "m or rad", "0", "the plant's initial position"),
            profile("reference", "m or rad"),
        ],
        ports: &["plant"],
        inputs: NONE,
        outputs: &["*"],
        states: &["position.q", "tank.s"],
        example: "stiffness = 100.0\ndamping = 20.0\nenergy_limit = 6.0\npower_limit = 4.0\nepsilon = 0.01\n\
                  initial_tank_energy = 6.0\nplant_inertia = 1.0\nreference = 1.0",
    },
    TypeDecl {
        name: "impedance_controller",
        summary: "constant-parameter impedance controller F = k (x_d − x) − b ẋ as one part",
        fields: &[
            req("stiffness", "N/m or N·m/rad", "stiffness k"),
            req("damping", "N·s/m or N·m·s/rad", "damping b"),
            profile("reference", "m or rad"),
            opt("initial_position", "m or rad", "0", "the plant's initial position"),
        ],
        ports: &["plant"],
        inputs: NONE,
        outputs: &["*"],
        states: &["position.q"],
        example: "stiffness = 100.0\ndamping = 20.0\nreference = 1.0",
    },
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
    },
    TypeDecl {
        name: "phs",
        summary: "a port-Hamiltonian system written directly: ẋ = (J − R) Q x + G u, y = Gᵀ Q x",
        fields: &[
            req("states", "", "state names: states = [\"q\", \"p\"]"),
            req("Q", "", "the energy matrix, H = xᵀQx/2 (symmetric, ⪰ 0)"),
            req("J", "", "the skew interconnection matrix"),
            opt("R", "", "zero", "the dissipation matrix (symmetric, ⪰ 0)"),
            req("ports", "", "ports = [{ name, variable = \"effort\"|\"flow\", g = [column of G] }]"),
            opt("initial", "", "zeros", "initial state"),
        ],
        ports: &["*"],
        inputs: NONE,
        outputs: NONE,
        states: &["*"],
        example: "states = [\"q\", \"p\"]\nQ = [[1.0, 0.0], [0.0, 1.0]]\nJ = [[0.0, 1.0], [-1.0, 0.0]]\n\
                  ports = [{ name = \"u\", variable = \"effort\", g = [0.0, 1.0] }]",
    },
];

/// The declaration of type `name`.
pub fn find(name: &str) -> Option<&'static TypeDecl> {
    TYPES.iter().find(|t| t.name == name)
}

/// A type's declaration as text (what `phs types TYPE` prints).
pub fn describe(t: &TypeDecl) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "{} — {}", t.name, t.summary);
    if t.fields.is_empty() {
        let _ = writeln!(s, "  fields: none");
    } else {
        let _ = writeln!(s, "  fields:");
        let w = t.fields.iter().map(|f| f.name.chars().count()).max().unwrap_or(0);
        for f in t.fields {
            let unit = if f.unit.is_empty() { String::new() } else { format!(" [{}]", f.unit) };
            let need = match f.default {
                None => "required".to_owned(),
                Some(d) => format!("default {d}"),
            };
            let _ = writeln!(s, "    {:<w$}  {}{unit} ({need})", f.name, f.doc_text());
        }
    }
    let list = |v: &[&str]| if v.is_empty() { "none".to_owned() } else { v.join(", ") };
    let star = "(its own declaration)";
    let show = |v: &[&str]| if v == ["*"] { star.to_owned() } else { list(v) };
    let _ = writeln!(s, "  power ports: {}", show(t.ports));
    let _ = writeln!(s, "  signal inputs: {}", show(t.inputs));
    let _ = writeln!(s, "  signal outputs: {}", show(t.outputs));
    let _ = writeln!(s, "  states: {}", show(t.states));
    if !t.ports.is_empty() && t.ports != ["*"] {
        let _ = writeln!(
            s,
            "  links may also read an element's power variables: `NAME.effort`, `NAME.flow` (`NAME.effort.k` \
             for port k), and a storage's `NAME.state`"
        );
    }
    s
}
