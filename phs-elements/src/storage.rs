//! Storage elements: springs, masses, capacitors, inductors, their rotational twins, the energy
//! tank, and nonlinear storage from closures.
//!
//! | element | kind | state | energy | parameter |
//! |---|---|---|---|---|
//! | [`Spring`] | C | `q` displacement (m) | `k q²/2` | stiffness `k ≥ 0` (N/m) |
//! | [`Mass`] | I | `p` momentum (kg·m/s) | `p²/2m` | mass `m > 0` (kg) |
//! | [`TorsionSpring`] | C | `q` angle (rad) | `k q²/2` | stiffness `k ≥ 0` (N·m/rad) |
//! | [`Inertia`] | I | `p` angular momentum (kg·m²/s) | `p²/2J` | inertia `J > 0` (kg·m²) |
//! | [`Capacitor`] | C | `q` charge (C) | `q²/2C` | capacitance `C > 0` (F) |
//! | [`Inductor`] | I | `p` flux linkage (Wb) | `p²/2L` | inductance `L > 0` (H) |
//! | [`EnergyTank`] | C | `s` (√J) | `s²/2` | initial energy `≥ 0` (J) |
//! | [`Displacement`] | C | `q` (m or rad) | `0` | none: a position sensor |
//! | [`HardeningSpring`] | C | `q` (m) | `k q²/2 + a q⁴/4` | `k ≥ 0`, `a ≥ 0` |
//! | [`PendulumGravity`] | C | `q` (rad) | `m g l (1 − cos q)` | `m ≥ 0`, `l ≥ 0`, `g` finite |
//! | [`NonlinearStorage`] | C or I | any | a closure | checked by the user's `validate` |
//!
//! A C element sets the effort `e = H'(q)` on its bond and integrates the flow; an I element
//! sets the flow `f = H'(p)` and integrates the effort. Bond towards the element (power in).

use std::borrow::Cow;
use std::fmt;
use std::sync::Arc;

use phs_core::{BondGraph, ElementId};
use phs_core::{
    Element, ElementKind, IntoElement, LawSource, ParameterViolation, Storage, StorageKind, StorageLaw, rust_literal,
};

use crate::registry::{Build, FieldError, FieldReader, INITIAL, NONE, ONE, TypeDecl, missing, opt, req};

/// `H = k x²/2`: the law behind every linear storage; `k` is a stiffness or an inverse
/// mass/inertia/capacitance/inductance, and `param` the physical parameter it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadraticLaw {
    k: f64,
    param: &'static str,
    /// The element's field the parameter comes from (`mass`, `stiffness`).
    field: &'static str,
    value: f64,
    allow_zero: bool,
}

impl QuadraticLaw {
    fn stiffness(param: &'static str, field: &'static str, value: f64) -> Self {
        Self { k: value, param, field, value, allow_zero: true }
    }
    fn inverse(param: &'static str, field: &'static str, value: f64) -> Self {
        Self { k: 1.0 / value, param, field, value, allow_zero: false }
    }
}

impl StorageLaw for QuadraticLaw {
    fn energy(&self, x: f64) -> f64 {
        phs_core::quadratic_energy(self.k, x)
    }
    fn gradient(&self, x: f64) -> f64 {
        self.k * x
    }
    fn hessian(&self, _x: f64) -> f64 {
        self.k
    }
    fn quadratic(&self) -> Option<f64> {
        Some(self.k)
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        let keyed = |v: ParameterViolation| v.with_field(self.field);
        if self.allow_zero {
            ParameterViolation::non_negative(self.param, self.value).map_err(keyed)?;
        } else {
            ParameterViolation::positive(self.param, self.value).map_err(keyed)?;
        }
        if !self.k.is_finite() {
            // a subnormal mass or capacitance: its inverse overflows
            return Err(keyed(ParameterViolation::new(
                self.param,
                self.value,
                "is so small that its inverse overflows",
            )));
        }
        Ok(())
    }
    fn describe(&self) -> String {
        format!("{}·x²/2 ({} = {})", self.k, self.param, self.value)
    }
}

fn storage(
    kind: StorageKind,
    law: impl StorageLaw + 'static,
    state: impl Into<Cow<'static, str>>,
    initial: f64,
    type_name: &'static str,
) -> Element {
    Element::new(ElementKind::Storage(Storage { kind, law: Arc::new(law), state: state.into(), initial }), type_name)
}

macro_rules! linear_storage {
    ($(#[$doc:meta])* $name:ident, $field:ident, $kind:ident, $state:literal, $ctor:ident, $param:literal, $type:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            /// The physical parameter.
            pub $field: f64,
            /// Initial value of the state.
            pub initial: f64,
        }
        impl $name {
            /// With the state initially at zero.
            pub fn new($field: f64) -> Self {
                Self { $field, initial: 0.0 }
            }
            /// Sets the initial state.
            pub fn with_initial(mut self, x0: f64) -> Self {
                self.initial = x0;
                self
            }
        }
        impl IntoElement for $name {
            fn into_element(self) -> Element {
                storage(StorageKind::$kind, QuadraticLaw::$ctor($param, stringify!($field), self.$field), $state, self.initial, $type)
            }
        }
    };
}

linear_storage!(
    /// Linear spring, `H = k q²/2`; state `q` = displacement (m), stiffness in N/m.
    Spring, stiffness, C, "q", stiffness, "stiffness k [N/m]", "spring"
);
linear_storage!(
    /// Point mass, `H = p²/2m`; state `p` = momentum (kg·m/s), mass in kg.
    Mass, mass, I, "p", inverse, "mass m [kg]", "mass"
);
linear_storage!(
    /// Torsion spring, `H = k q²/2`; state `q` = angle (rad), stiffness in N·m/rad.
    TorsionSpring, stiffness, C, "q", stiffness, "stiffness k [N·m/rad]", "torsion_spring"
);
linear_storage!(
    /// Rotational inertia, `H = p²/2J`; state `p` = angular momentum (kg·m²/s), inertia in kg·m².
    Inertia, inertia, I, "p", inverse, "inertia J [kg·m²]", "inertia"
);
linear_storage!(
    /// Capacitor, `H = q²/2C`; state `q` = charge (C), capacitance in F.
    Capacitor, capacitance, C, "q", inverse, "capacitance C [F]", "capacitor"
);
linear_storage!(
    /// Inductor, `H = p²/2L`; state `p` = flux linkage (Wb), inductance in H.
    Inductor, inductance, I, "p", inverse, "inductance L [H]", "inductor"
);

/// An energy tank, `H = s²/2`: a unit spring whose state `s` (√J) is the tank level, with
/// `s(0) = √(2 H₀)`. Its effort is `s`; a modulated transformer draws power from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyTank {
    /// Initial stored energy (J).
    pub initial_energy: f64,
}

impl EnergyTank {
    /// A tank holding `initial_energy` joules.
    pub fn new(initial_energy: f64) -> Self {
        Self { initial_energy }
    }
}

impl IntoElement for EnergyTank {
    fn into_element(self) -> Element {
        let e = self.initial_energy;
        let law = TankLaw { initial_energy: e };
        storage(StorageKind::C, law, "s", (2.0 * e.max(0.0)).sqrt(), "tank")
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct TankLaw {
    initial_energy: f64,
}

impl StorageLaw for TankLaw {
    fn relocated(&self) -> Option<Arc<dyn StorageLaw>> {
        Some(Arc::new(*self))
    }
    fn energy(&self, s: f64) -> f64 {
        0.5 * s * s
    }
    fn gradient(&self, s: f64) -> f64 {
        s
    }
    fn hessian(&self, _s: f64) -> f64 {
        1.0
    }
    fn quadratic(&self) -> Option<f64> {
        Some(1.0)
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        // a model file's tank declares it as `energy`
        ParameterViolation::non_negative("initial energy [J]", self.initial_energy).map_err(|v| v.with_field("energy"))
    }
    fn describe(&self) -> String {
        "s²/2".into()
    }
}

/// A zero-energy C element: its state integrates the flow of the junction it sits on, so it
/// measures a displacement (position, angle, charge) without exerting any effort.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Displacement {
    /// Initial displacement.
    pub initial: f64,
}

impl Displacement {
    /// Starting at `x0`.
    pub fn new(x0: f64) -> Self {
        Self { initial: x0 }
    }
}

impl IntoElement for Displacement {
    fn into_element(self) -> Element {
        storage(
            StorageKind::C,
            QuadraticLaw::stiffness("stiffness", "stiffness", 0.0),
            "q",
            self.initial,
            "displacement",
        )
    }
}

/// Hardening (Duffing) spring, `H = k q²/2 + a q⁴/4`, effort `k q + a q³`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardeningSpring {
    /// Linear stiffness (N/m).
    pub stiffness: f64,
    /// Cubic coefficient (N/m³).
    pub hardening: f64,
    /// Initial displacement (m).
    pub initial: f64,
}

impl HardeningSpring {
    /// A spring at rest.
    pub fn new(stiffness: f64, hardening: f64) -> Self {
        Self { stiffness, hardening, initial: 0.0 }
    }
    /// Sets the initial displacement.
    pub fn with_initial(mut self, q0: f64) -> Self {
        self.initial = q0;
        self
    }
}

impl StorageLaw for HardeningSpring {
    fn relocated(&self) -> Option<Arc<dyn StorageLaw>> {
        Some(Arc::new(*self))
    }
    fn energy(&self, q: f64) -> f64 {
        0.5 * self.stiffness * q * q + 0.25 * self.hardening * q.powi(4)
    }
    fn gradient(&self, q: f64) -> f64 {
        self.stiffness * q + self.hardening * q.powi(3)
    }
    fn hessian(&self, q: f64) -> f64 {
        self.stiffness + 3.0 * self.hardening * q * q
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::non_negative("stiffness k [N/m]", self.stiffness).map_err(|v| v.with_field("stiffness"))?;
        ParameterViolation::non_negative("hardening a [N/m³]", self.hardening).map_err(|v| v.with_field("hardening"))
    }
    fn describe(&self) -> String {
        format!("{}·q²/2 + {}·q⁴/4", self.stiffness, self.hardening)
    }
    fn source(&self) -> Option<LawSource> {
        let (k, a) = (rust_literal(self.stiffness), rust_literal(self.hardening));
        Some(LawSource {
            energy: format!("0.5 * {k} * x * x + 0.25 * {a} * x.powi(4)"),
            gradient: format!("{k} * x + {a} * x.powi(3)"),
            hessian: format!("{k} + 3.0 * {a} * x * x"),
        })
    }
}

impl IntoElement for HardeningSpring {
    fn into_element(self) -> Element {
        let x0 = self.initial;
        storage(StorageKind::C, self, "q", x0, "hardening_spring")
    }
}

/// Gravity on a pendulum, `H = m g l (1 − cos q)` with `q` the angle from the downward
/// vertical: a C element whose effort is the gravity torque `m g l sin q` (pair it with an
/// [`Inertia`] `m l²` on a 1-junction for a pendulum). Bounded below (by 0 when `g ≥ 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PendulumGravity {
    /// Bob mass `m` (kg).
    pub mass: f64,
    /// Length `l` from the pivot to the centre of mass (m).
    pub length: f64,
    /// Gravitational acceleration `g` (m/s²).
    pub gravity: f64,
    /// Initial angle (rad).
    pub initial: f64,
}

impl PendulumGravity {
    /// Gravity on mass `m` at distance `l`, with `g = 9.81` m/s², hanging down at rest.
    pub fn new(mass: f64, length: f64) -> Self {
        Self { mass, length, gravity: 9.81, initial: 0.0 }
    }
    /// Sets the gravitational acceleration.
    pub fn with_gravity(mut self, g: f64) -> Self {
        self.gravity = g;
        self
    }
    /// Sets the initial angle.
    pub fn with_initial(mut self, q0: f64) -> Self {
        self.initial = q0;
        self
    }
    fn weight_arm(&self) -> f64 {
        self.mass * self.gravity * self.length
    }
}

impl StorageLaw for PendulumGravity {
    fn relocated(&self) -> Option<Arc<dyn StorageLaw>> {
        Some(Arc::new(*self))
    }
    fn energy(&self, q: f64) -> f64 {
        // 2 sin²(q/2) = 1 − cos q, without the cancellation near the bottom
        let s = (0.5 * q).sin();
        2.0 * self.weight_arm() * s * s
    }
    fn gradient(&self, q: f64) -> f64 {
        self.weight_arm() * q.sin()
    }
    fn hessian(&self, q: f64) -> f64 {
        self.weight_arm() * q.cos()
    }
    fn source(&self) -> Option<LawSource> {
        let w = rust_literal(self.weight_arm());
        Some(LawSource {
            energy: format!("{{ let s = (0.5 * x).sin(); 2.0 * {w} * s * s }}"),
            gradient: format!("{w} * x.sin()"),
            hessian: format!("{w} * x.cos()"),
        })
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::non_negative("mass m [kg]", self.mass).map_err(|v| v.with_field("mass"))?;
        ParameterViolation::non_negative("length l [m]", self.length).map_err(|v| v.with_field("length"))?;
        ParameterViolation::finite("gravity g [m/s²]", self.gravity).map_err(|v| v.with_field("gravity"))
    }
    fn describe(&self) -> String {
        format!("{}·{}·{}·(1 − cos q)", self.mass, self.gravity, self.length)
    }
}

impl IntoElement for PendulumGravity {
    fn into_element(self) -> Element {
        let x0 = self.initial;
        storage(StorageKind::C, self, "q", x0, "pendulum_gravity")
    }
}

type ScalarFn = Arc<dyn Fn(f64) -> f64 + Send + Sync>;

/// Storage with a user-supplied law: `H`, `H'` and `H''` as closures.
#[derive(Clone)]
pub struct NonlinearStorage {
    kind: StorageKind,
    state: String,
    initial: f64,
    energy: ScalarFn,
    gradient: ScalarFn,
    hessian: ScalarFn,
    description: String,
}

impl fmt::Debug for NonlinearStorage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "NonlinearStorage({:?}, {})", self.kind, self.description)
    }
}

impl NonlinearStorage {
    /// A C-type (state `q`, effort `H'(q)`) or I-type (state `p`, flow `H'(p)`) storage from closures.
    pub fn new(
        kind: StorageKind,
        energy: impl Fn(f64) -> f64 + Send + Sync + 'static,
        gradient: impl Fn(f64) -> f64 + Send + Sync + 'static,
        hessian: impl Fn(f64) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Self {
            kind,
            state: if kind == StorageKind::C { "q".into() } else { "p".into() },
            initial: 0.0,
            energy: Arc::new(energy),
            gradient: Arc::new(gradient),
            hessian: Arc::new(hessian),
            description: "user law".into(),
        }
    }
    /// Sets the initial state.
    pub fn with_initial(mut self, x0: f64) -> Self {
        self.initial = x0;
        self
    }
    /// Sets the state's short name.
    pub fn with_state_name(mut self, name: &str) -> Self {
        self.state = name.to_owned();
        self
    }
    /// Sets the formula shown by `describe`.
    pub fn with_description(mut self, text: &str) -> Self {
        self.description = text.to_owned();
        self
    }
}

impl StorageLaw for NonlinearStorage {
    fn relocated(&self) -> Option<Arc<dyn StorageLaw>> {
        Some(Arc::new(self.clone()))
    }
    fn energy(&self, x: f64) -> f64 {
        (self.energy)(x)
    }
    fn gradient(&self, x: f64) -> f64 {
        (self.gradient)(x)
    }
    fn hessian(&self, x: f64) -> f64 {
        (self.hessian)(x)
    }
    fn describe(&self) -> String {
        self.description.clone()
    }
}

impl IntoElement for NonlinearStorage {
    fn into_element(self) -> Element {
        let (kind, state, x0) = (self.kind, self.state.clone(), self.initial);
        storage(kind, self, state, x0, "nonlinear_storage")
    }
}

// ── model-file declarations (see `crate::registry`) ──

macro_rules! storage_type {
    ($name:literal, $summary:literal, $param:literal, $unit:literal, $doc:literal, $state:literal, $ty:ident) => {
        TypeDecl {
            name: $name,
            summary: $summary,
            fields: &[req($param, $unit, $doc), INITIAL],
            ports: ONE,
            inputs: NONE,
            outputs: NONE,
            states: &[$state],
            example: concat!($param, " = 2.0"),
            build: Build::Element(|r, g| {
                Ok(g.add(r.name(), $ty::new(r.num($param)?).with_initial(r.num_or("initial", 0.0)?))?)
            }),
        }
    };
}

/// The storages of model files.
pub(crate) const TYPES: &[TypeDecl] = &[
    storage_type!("mass", "point mass, H = p²/2m (I element)", "mass", "kg", "mass m", "p", Mass),
    storage_type!("spring", "linear spring, H = k q²/2 (C element)", "stiffness", "N/m", "stiffness k", "q", Spring),
    storage_type!(
        "inertia",
        "rotational inertia, H = p²/2J (I element)",
        "inertia",
        "kg·m²",
        "inertia J",
        "p",
        Inertia
    ),
    storage_type!(
        "torsion_spring",
        "torsion spring, H = k q²/2 (C element)",
        "stiffness",
        "N·m/rad",
        "stiffness k",
        "q",
        TorsionSpring
    ),
    storage_type!("capacitor", "capacitor, H = q²/2C (C element)", "capacitance", "F", "capacitance C", "q", Capacitor),
    storage_type!("inductor", "inductor, H = p²/2L (I element)", "inductance", "H", "inductance L", "p", Inductor),
    TypeDecl {
        name: "tank",
        summary: "energy tank, H = s²/2 (C element); starts holding `energy`",
        fields: &[req("energy", "J", "initial energy")],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: &["s"],
        example: "energy = 1.0",
        build: Build::Element(|r, g| Ok(g.add(r.name(), EnergyTank::new(r.num("energy")?))?)),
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
        build: Build::Element(|r, g| Ok(g.add(r.name(), Displacement::new(r.num_or("initial", 0.0)?))?)),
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
        build: Build::Element(|r, g| {
            let law = HardeningSpring::new(r.num("stiffness")?, r.num("hardening")?);
            Ok(g.add(r.name(), law.with_initial(r.num_or("initial", 0.0)?))?)
        }),
    },
    TypeDecl {
        name: "pendulum_gravity",
        summary: "gravity on a pendulum, H = m g l (1 − cos q), q from the downward vertical (C element)",
        fields: &[
            req("mass", "kg", "bob mass m"),
            req("length", "m", "length l to the centre of mass"),
            opt("gravity", "m/s²", "9.81", "gravitational acceleration g"),
            INITIAL,
        ],
        ports: ONE,
        inputs: NONE,
        outputs: NONE,
        states: &["q"],
        example: "mass = 2.0\nlength = 0.5",
        build: Build::Element(|r, g| {
            let law = PendulumGravity::new(r.num("mass")?, r.num("length")?).with_gravity(r.num_or("gravity", 9.81)?);
            Ok(g.add(r.name(), law.with_initial(r.num_or("initial", 0.0)?))?)
        }),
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
        build: Build::Element(build_expression_storage),
    },
];

/// `storage`: an energy written as an expression of the state.
fn build_expression_storage(r: &dyn FieldReader, g: &mut BondGraph) -> Result<ElementId, FieldError> {
    let kind = match r.text("kind")?.as_deref() {
        Some("c") | Some("C") => StorageKind::C,
        Some("i") | Some("I") => StorageKind::I,
        Some(o) => return Err(FieldError::invalid("kind", format!("kind must be \"c\" or \"i\", not '{o}'"))),
        None => return Err(missing("kind")),
    };
    let state = r.text("state")?.unwrap_or_else(|| if kind == StorageKind::C { "q".into() } else { "p".into() });
    let h = r.text("H")?.ok_or_else(|| missing("H"))?;
    let law = crate::expression::ExprStorage::new(kind, &state, &h, r.parameters())
        .map_err(|error| FieldError::expression("H", None, &h, error))?;
    Ok(g.add(r.name(), law.with_initial(r.num_or("initial", 0.0)?))?)
}

#[cfg(test)]
#[path = "storage_tests.rs"]
mod tests;
