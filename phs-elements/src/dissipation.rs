//! Dissipative elements.
//!
//! | element | law | parameter |
//! |---|---|---|
//! | [`Damper`] | `F = b v` | damping `b ≥ 0` (N·s/m) |
//! | [`RotationalDamper`] | `τ = b ω` | damping `b ≥ 0` (N·m·s/rad) |
//! | [`Resistor`] | `V = R I` | resistance `R ≥ 0` (Ω) |
//! | [`NonlinearResistor`] | `e = φ(f)` from a closure with its derivative | `φ(f)·f ≥ 0`, checked |
//! | [`QuadraticDrag`] | `F = c v |v|` | `c ≥ 0` (N·s²/m²) |
//! | [`Friction`] | `e = b f + τ_c tanh(f/v_s)` | `b ≥ 0`, `τ_c ≥ 0`, `v_s > 0` |
//!
//! Every law takes power (`e·f ≥ 0`). The compiler picks resistance or conductance form as the
//! graph's causality requires; linear laws invert exactly, nonlinear ones by a bracketed Newton
//! iteration unless they provide their inverse.

use std::fmt;
use std::sync::Arc;

use crate::registry::{Build, FieldError, NONE, ONE, TypeDecl, missing, req};
use phs_core::{Dissipator, Element, ElementKind, IntoElement, ParameterViolation, ResistiveLaw};

/// `e = r f`, the law behind every linear resistive element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearLaw {
    r: f64,
    param: &'static str,
    /// The element's field the parameter comes from (`damping`, `resistance`).
    field: &'static str,
}

impl ResistiveLaw for LinearLaw {
    fn effort(&self, flow: f64, _m: &[f64]) -> (f64, f64) {
        (self.r * flow, self.r)
    }
    fn flow(&self, effort: f64, _m: &[f64]) -> (f64, f64) {
        (effort / self.r, 1.0 / self.r)
    }
    fn linear(&self) -> Option<f64> {
        Some(self.r)
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::non_negative(self.param, self.r).map_err(|v| v.with_field(self.field))
    }
    fn describe(&self) -> String {
        format!("e = {}·f", self.r)
    }
}

fn resistor(law: impl ResistiveLaw + 'static, type_name: &'static str) -> Element {
    Element::new(ElementKind::Resistor(Dissipator { law: Arc::new(law) }), type_name)
}

macro_rules! linear_resistor {
    ($(#[$doc:meta])* $name:ident, $field:ident, $param:literal, $type:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            /// The coefficient.
            pub $field: f64,
        }
        impl $name {
            /// A new element.
            pub fn new($field: f64) -> Self {
                Self { $field }
            }
        }
        impl IntoElement for $name {
            fn into_element(self) -> Element {
                resistor(LinearLaw { r: self.$field, param: $param, field: stringify!($field) }, $type)
            }
        }
    };
}

linear_resistor!(
    /// Viscous damper, `F = b v`.
    Damper, damping, "damping b [N·s/m]", "damper"
);
linear_resistor!(
    /// Rotational viscous damper, `τ = b ω`.
    RotationalDamper, damping, "damping b [N·m·s/rad]", "rotational_damper"
);
linear_resistor!(
    /// Electrical resistor, `V = R I`.
    Resistor, resistance, "resistance R [Ω]", "resistor"
);

/// Quadratic (aerodynamic) drag, `F = c v |v|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticDrag {
    /// Drag coefficient (N·s²/m²).
    pub coefficient: f64,
}

impl QuadraticDrag {
    /// A new drag element.
    pub fn new(coefficient: f64) -> Self {
        Self { coefficient }
    }
}

impl ResistiveLaw for QuadraticDrag {
    fn effort(&self, v: f64, _m: &[f64]) -> (f64, f64) {
        (self.coefficient * v * v.abs(), 2.0 * self.coefficient * v.abs())
    }
    fn flow(&self, e: f64, _m: &[f64]) -> (f64, f64) {
        let c = self.coefficient;
        let v = e.signum() * (e.abs() / c).sqrt();
        let d = if v == 0.0 { f64::INFINITY } else { 1.0 / (2.0 * c * v.abs()) };
        (v, d)
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::positive("drag coefficient c [N·s²/m²]", self.coefficient)
            .map_err(|v| v.with_field("coefficient"))
    }
    fn describe(&self) -> String {
        format!("e = {}·f·|f|", self.coefficient)
    }
}

impl IntoElement for QuadraticDrag {
    fn into_element(self) -> Element {
        resistor(self, "quadratic_drag")
    }
}

type LawFn = Arc<dyn Fn(f64) -> (f64, f64) + Send + Sync>;

/// A resistive element with a user law `f ↦ (φ(f), φ'(f))`; the compiler rejects it if
/// `φ(f)·f < 0` anywhere on its sample grid.
#[derive(Clone)]
pub struct NonlinearResistor {
    law: LawFn,
    description: String,
}

impl fmt::Debug for NonlinearResistor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "NonlinearResistor({})", self.description)
    }
}

impl NonlinearResistor {
    /// From a law returning the effort and its derivative for a flow.
    pub fn new(law: impl Fn(f64) -> (f64, f64) + Send + Sync + 'static) -> Self {
        Self { law: Arc::new(law), description: "user law".into() }
    }
    /// Sets the formula shown by `describe`.
    pub fn with_description(mut self, text: &str) -> Self {
        self.description = text.to_owned();
        self
    }
}

impl ResistiveLaw for NonlinearResistor {
    fn effort(&self, flow: f64, _m: &[f64]) -> (f64, f64) {
        (self.law)(flow)
    }
    fn describe(&self) -> String {
        self.description.clone()
    }
}

impl IntoElement for NonlinearResistor {
    fn into_element(self) -> Element {
        resistor(self, "nonlinear_resistor")
    }
}

/// A damper whose damping is a signal: `F = b(t) v`, with `b` linked to its input `damping`.
/// It takes power only while `b ≥ 0`; a negative signal would create energy, which the energy
/// audit reports (the law does not clip it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModulatedDamper;

impl ResistiveLaw for ModulatedDamper {
    fn effort(&self, flow: f64, m: &[f64]) -> (f64, f64) {
        (m[0] * flow, m[0])
    }
    fn flow(&self, effort: f64, m: &[f64]) -> (f64, f64) {
        (effort / m[0], 1.0 / m[0])
    }
    fn modulation_inputs(&self) -> usize {
        1
    }
    fn modulation_name(&self, _k: usize) -> String {
        "damping".into()
    }
    fn describe(&self) -> String {
        "e = damping·f".into()
    }
}

impl IntoElement for ModulatedDamper {
    fn into_element(self) -> Element {
        resistor(self, "modulated_damper")
    }
}

/// Joint friction: viscous plus a smoothed Coulomb term, `e = b f + τ_c tanh(f / v_s)`
/// (translational: N with m/s; rotational: N·m with rad/s).
///
/// Passive for every flow: `b f² ≥ 0` and `tanh(f/v_s)·f ≥ 0`; strictly increasing, so it
/// inverts uniquely in conductance causality (by the bracketed Newton iteration). The smoothing
/// speed `v_s` replaces the sign function's jump by a slope `τ_c / v_s` at rest: the stiffer
/// it is, the smaller the step must be to resolve a stick (`h ≲ m v_s / τ_c` for an inertia
/// `m` braked by friction alone).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Viscous coefficient `b` (N·s/m or N·m·s/rad).
    pub viscous: f64,
    /// Coulomb level `τ_c` (N or N·m).
    pub coulomb: f64,
    /// Smoothing speed `v_s` (m/s or rad/s), > 0.
    pub smoothing: f64,
}

impl Friction {
    /// Viscous `b`, Coulomb `τ_c` smoothed over `v_s`.
    pub fn new(viscous: f64, coulomb: f64, smoothing: f64) -> Self {
        Self { viscous, coulomb, smoothing }
    }
}

impl ResistiveLaw for Friction {
    fn effort(&self, f: f64, _m: &[f64]) -> (f64, f64) {
        let th = (f / self.smoothing).tanh();
        (self.viscous * f + self.coulomb * th, self.viscous + self.coulomb * (1.0 - th * th) / self.smoothing)
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::non_negative("viscous friction b", self.viscous).map_err(|v| v.with_field("viscous"))?;
        ParameterViolation::non_negative("Coulomb friction τ_c", self.coulomb).map_err(|v| v.with_field("coulomb"))?;
        ParameterViolation::positive("smoothing speed v_s", self.smoothing).map_err(|v| v.with_field("smoothing"))
    }
    fn describe(&self) -> String {
        format!("e = {}·f + {}·tanh(f/{})", self.viscous, self.coulomb, self.smoothing)
    }
}

impl IntoElement for Friction {
    fn into_element(self) -> Element {
        resistor(self, "friction")
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// The dissipators of model files.
pub(crate) const TYPES: &[TypeDecl] = &[
    TypeDecl::new("damper", "linear damper, F = b v (R element)", |r, g| {
        Ok(g.add(r.name(), Damper::new(r.num("damping")?))?)
    })
    .fields(&[req("damping", "N·s/m", "damping b")])
    .ports(ONE)
    .example("damping = 1.0"),
    TypeDecl::new("rotational_damper", "linear rotational damper, τ = b ω (R element)", |r, g| {
        Ok(g.add(r.name(), RotationalDamper::new(r.num("damping")?))?)
    })
    .fields(&[req("damping", "N·m·s/rad", "damping b")])
    .ports(ONE)
    .example("damping = 1.0"),
    TypeDecl::new("resistor", "resistor, u = R i (R element)", |r, g| {
        Ok(g.add(r.name(), Resistor::new(r.num("resistance")?))?)
    })
    .fields(&[req("resistance", "Ω", "resistance R")])
    .ports(ONE)
    .example("resistance = 1.0"),
    TypeDecl::new("quadratic_drag", "drag e = c f |f| (R element)", |r, g| {
        Ok(g.add(r.name(), QuadraticDrag::new(r.num("coefficient")?))?)
    })
    .fields(&[req("coefficient", "", "drag coefficient c (≥ 0)")])
    .ports(ONE)
    .example("coefficient = 0.5"),
    TypeDecl::new(
        "modulated_damper",
        "damper whose coefficient is a signal, F = b(t) v, b ≥ 0 (MR element)",
        |r, g| Ok(g.add(r.name(), ModulatedDamper)?),
    )
    .ports(ONE)
    .inputs(&["damping"]),
    TypeDecl::new(
        "friction",
        "viscous plus smoothed Coulomb friction, F = b v + τ_c tanh(v / v_s) (passive R element)",
        |r, g| {
            let law = Friction::new(r.num("viscous")?, r.num("coulomb")?, r.num("smoothing")?);
            // the law's own check, before the element is added: placed at the field it names
            law.validate().map_err(FieldError::violation)?;
            Ok(g.add(r.name(), law)?)
        },
    )
    .fields(&[
        req("viscous", "N·s/m or N·m·s/rad", "viscous coefficient b (≥ 0)"),
        req("coulomb", "N or N·m", "Coulomb level τ_c (≥ 0)"),
        req("smoothing", "m/s or rad/s", "smoothing speed v_s (> 0)"),
    ])
    .ports(ONE)
    .example("viscous = 0.005\ncoulomb = 0.01\nsmoothing = 0.01"),
];

/// The dissipator written as an expression (listed after the contacts).
pub(crate) const EXPRESSION_TYPES: &[TypeDecl] = &[TypeDecl {
    name: "dissipator",
    summary: "resistive law written as an expression e(f) (passive when e·f ≥ 0)",
    fields: &[req("e", "", "the effort as an expression of the flow f and the parameters")],
    ports: ONE,
    inputs: NONE,
    outputs: NONE,
    states: NONE,
    example: "e = \"2*f\"",
    build: Build::Element(|r, g| {
        let e = r.text("e")?.ok_or_else(|| missing("e"))?;
        let law = crate::expression::ExprResistor::new(&e, r.parameters())
            .map_err(|error| FieldError::expression("e", None, &e, error))?;
        Ok(g.add(r.name(), law)?)
    }),
}];
