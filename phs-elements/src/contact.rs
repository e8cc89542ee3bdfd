//! Impacts: a unilateral contact (translational or rotational) and a head on a neck.
//!
//! ## The contact
//!
//! A penalty contact between two bodies (or a body and the ground) with penetration
//! `δ = x_a − x_b` (the gap is `−δ`): it acts only while `δ > 0`.
//!
//! ```text
//!   storage   H(δ) = ½ k max(0, δ)²        force  k·max(0, δ)          (a one-sided spring)
//!   damping   F_d = c·max(0, δ)·δ̇          Hunt–Crossley: zero at first touch, so the
//!                                          contact force is continuous in time
//! ```
//!
//! Both are library pieces: the storage is a C element with [`ContactLaw`], the damping a
//! [`ModulatedDamper`] whose coefficient `c·max(0, δ)` is set by the [`HuntCrossley`] block
//! from the storage's own state. **Passive by construction**: the storage is bounded below
//! (`H ≥ 0`), and the damper's coefficient is `c·max(0, δ) ≥ 0` for every state, so it only
//! ever takes power (`F_d δ̇ = c max(0, δ) δ̇² ≥ 0`). The block is a physical law, not a
//! digital controller: it declares itself [`continuous`](phs_core::SignalBlock::continuous),
//! so in sampled mode too it is evaluated at every evaluation point of the scheme, and the
//! dissipation booked in the ledger is the scheme's own `c max(0, δ̄) (δ̄̇)²` at the step's
//! evaluation point.
//!
//! The [`UnilateralContact`] part wires them: port `a` (bond into it from body `a`'s
//! junction) and, for a contact between two bodies, port `b` (bond out of it to body `b`'s
//! junction):
//!
//! ```text
//!   a ──► 0 (common force F) ──► b          ground contact:   a ──► 1 (δ̇ = v_a)
//!         │                                                        ├─► contact  H(δ)
//!         └──► 1 (δ̇ = v_a − v_b) ─┬─► contact  H(δ)                └─► damper   c·max(0,δ)
//!                                  └─► damper   c·max(0,δ)
//! ```
//!
//! The contact force pushes `a` back and `b` forward. The state `contact.delta` starts at
//! `δ(0)` (negative while apart: `x_a(0) − x_b(0)` for the obstacle at `x_b`).
//!
//! ## Integrating through the kink
//!
//! `H` is `C¹` but not `C²` at `δ = 0`. The discrete gradient of a one-state storage is the
//! exact quotient `(H(δ') − H(δ))/(δ' − δ)`, so the per-step balance
//! `ΔH = −h·D + h·S` still holds to round-off across the kink (tested to 1e-12 relative).
//! What can be lost is *order*: the contact force `k max(0, δ)` is continuous but its slope
//! jumps, so the motion is `C²` in time with a jump in the third derivative at touch-down and
//! lift-off. A step that straddles such an instant has a local error `O(h³)` whatever the
//! method (the usual argument: the method matches the Taylor expansion only up to the first
//! non-smooth term). With a fixed number of contacts this adds `O(h³)` to the global error:
//!
//! | method | smooth order | with contacts |
//! |---|---|---|
//! | `discrete-gradient`, `midpoint` | 2 | 2 (unchanged) |
//! | `discrete-gradient4` | 4 | between 2 and 3, balance still exact |
//! | `gauss2`, `gauss3`, `rk4` | 4, 6, 4 | about 3 |
//! | `euler` | 1 | 1 |
//!
//! (`midpoint` also loses the exact balance: its `ΔH` is exact only for quadratic `H`, and a
//! crossing step is not.) The step must resolve the contact oscillation:
//! `h ≤ T_c / 20` with `T_c = 2π √(μ/k)` (`μ` the reduced inertia); e.g. `k = 2·10⁴ N/m`
//! against `μ = 0.8 kg` gives `T_c ≈ 40 ms`, so `h = 1 ms` (about 20 steps per bounce) is
//! adequate and `h = 10 µs` is a reference. At that limit the second-order error of the book's
//! head impact is 1.4e-4 m; `discrete-gradient4` at the same step, three sub-steps each, is 35
//! times closer and keeps the exact balance. Newton sees `H''` jump from `0` to `k` when a step
//! crosses the kink; the discrete-gradient step therefore uses the exact slope of the quotient
//! (continuous across the kink) in its Newton matrix, and converges in a few iterations.
//!
//! ## The head
//!
//! [`Head`]: a mass `m_h` on a neck (spring `k_n` and damper `b_n` to the ground, about its
//! rest position), with one port `impact` (bond into it). Its position is `x_h(0)` plus the
//! neck spring's state `neck.q`.

use std::sync::Arc;

use crate::controllers::PartGraph;
use crate::controllers::handle::{at, signal_of, state_of};
use phs_core::{
    BondGraph, Element, ElementId, ElementKind, Measure, ParameterViolation, PhsError, SignalBlock, SignalContext,
    SignalError, Storage, StorageKind, StorageLaw, Variable,
};

use crate::dissipation::{Damper, ModulatedDamper};
use crate::registry::{Build, FieldError, FieldReader, NONE, TypeDecl, opt, req};
use crate::storage::{Mass, Spring};

/// `H(δ) = ½ k max(0, δ)²`: a one-sided spring (`C¹`, piecewise quadratic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Contact stiffness `k` (N/m or N·m/rad), ≥ 0.
    pub stiffness: f64,
}

impl StorageLaw for ContactLaw {
    fn relocated(&self) -> Option<Arc<dyn StorageLaw>> {
        Some(Arc::new(*self))
    }
    fn energy(&self, d: f64) -> f64 {
        let p = d.max(0.0);
        0.5 * self.stiffness * p * p
    }
    fn gradient(&self, d: f64) -> f64 {
        self.stiffness * d.max(0.0)
    }
    fn hessian(&self, d: f64) -> f64 {
        if d > 0.0 { self.stiffness } else { 0.0 }
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::non_negative("contact stiffness k", self.stiffness).map_err(|v| v.with_field("stiffness"))
    }
    fn describe(&self) -> String {
        format!("{}·max(0, δ)²/2", self.stiffness)
    }
}

/// The Hunt–Crossley law as a signal block: inputs `delta` (the contact's state) and `rate`
/// (`δ̇`); outputs `damping = c·max(0, δ)` (≥ 0 always), `force` (the total contact force
/// `k max(0, δ) + c max(0, δ) δ̇`) and `in_contact` (1 while `δ > 0`). Continuous.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HuntCrossley {
    /// Contact stiffness `k`.
    pub stiffness: f64,
    /// Hunt–Crossley coefficient `c` (N·s/m² or N·m·s/rad²), ≥ 0.
    pub damping: f64,
}

impl SignalBlock for HuntCrossley {
    fn inputs(&self) -> Vec<String> {
        vec!["delta".into(), "rate".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["damping".into(), "force".into(), "in_contact".into()]
    }
    fn continuous(&self) -> bool {
        true
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        let (d, rate) = (ctx.inputs[0].max(0.0), ctx.inputs[1]);
        out[0] = self.damping * d;
        out[1] = self.stiffness * d + self.damping * d * rate;
        out[2] = f64::from(u8::from(ctx.inputs[0] > 0.0));
        Ok(())
    }
}

/// A unilateral (one-sided) contact: a penalty spring `½ k max(0, δ)²` with optional
/// Hunt–Crossley damping `c max(0, δ) δ̇` (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnilateralContact {
    /// Contact stiffness `k` (N/m, or N·m/rad when rotational).
    pub stiffness: f64,
    /// Hunt–Crossley coefficient `c` (N·s/m², or N·m·s/rad²); 0 for none.
    pub damping: f64,
    /// Initial penetration `δ(0)` (negative while apart: minus the initial gap).
    pub initial_penetration: f64,
    /// Between two bodies (ports `a` and `b`) rather than a body and the ground (port `a`).
    pub two_bodies: bool,
    /// Rotational (an angle `δ`, a torque) rather than translational; changes units only.
    pub rotational: bool,
}

impl UnilateralContact {
    /// A contact of body `a` with the ground at a gap `gap` (> 0 when apart), no damping.
    pub fn ground(stiffness: f64, gap: f64) -> Self {
        Self { stiffness, damping: 0.0, initial_penetration: -gap, two_bodies: false, rotational: false }
    }
    /// A contact between bodies `a` and `b` at a gap `gap` (> 0 when apart), no damping.
    pub fn between(stiffness: f64, gap: f64) -> Self {
        Self { two_bodies: true, ..Self::ground(stiffness, gap) }
    }
    /// Sets the Hunt–Crossley coefficient.
    pub fn with_damping(mut self, c: f64) -> Self {
        self.damping = c;
        self
    }
    /// Marks it rotational (torques, angles).
    pub fn rotational(mut self) -> Self {
        self.rotational = true;
        self
    }

    /// The subsystem graph (checks the parameters first). Inside: `contact` (state
    /// `contact.delta`), and with damping `damper` and the block `law` ([`HuntCrossley`]).
    pub fn graph(&self) -> Result<BondGraph, PhsError> {
        self.part().map(|p| p.graph)
    }

    /// The subsystem graph and the [`ContactHandle`] naming its quantities.
    pub fn part(&self) -> Result<PartGraph<ContactHandle>, PhsError> {
        let what = if self.rotational { "rotational contact" } else { "contact" };
        let unit = if self.rotational { ("N·m/rad", "N·m·s/rad²") } else { ("N/m", "N·s/m²") };
        // `field` is this struct's field (a model file's contact checks its own fields first)
        let check = |parameter: String, field: &str, value: f64, ok: bool, requirement: &str| {
            if ok {
                Ok(())
            } else {
                Err(PhsError::NonPhysicalParameter {
                    element: what.to_owned(),
                    parameter,
                    value,
                    requirement: requirement.to_owned(),
                    field: Some(field.to_owned()),
                })
            }
        };
        let k = self.stiffness;
        check(format!("stiffness k [{}]", unit.0), "stiffness", k, k.is_finite() && k > 0.0, "must be finite and > 0")?;
        let c = self.damping;
        check(format!("damping c [{}]", unit.1), "damping", c, c.is_finite() && c >= 0.0, "must be finite and >= 0")?;
        let d0 = self.initial_penetration;
        check("initial penetration".into(), "initial_penetration", d0, d0.is_finite(), "must be finite")?;
        let mut g = BondGraph::new();
        let a = g.add_port("a", Variable::Flow)?;
        let rel = g.add_one("rel")?;
        if self.two_bodies {
            let force = g.add_zero("force")?;
            let b = g.add_port("b", Variable::Flow)?;
            g.bond(a, force)?;
            g.bond(force, b)?;
            g.bond(force, rel)?;
        } else {
            g.bond(a, rel)?;
        }
        let storage = Storage {
            kind: StorageKind::C,
            law: Arc::new(ContactLaw { stiffness: k }),
            state: "delta".into(),
            initial: d0,
        };
        let contact = g.add("contact", Element::new(ElementKind::Storage(storage), "contact_spring"))?;
        g.bond(rel, contact)?;
        let mut damped = None;
        if c > 0.0 {
            let damper = g.add("damper", ModulatedDamper)?;
            g.bond(rel, damper)?;
            let block = g.add_block("law", HuntCrossley { stiffness: k, damping: c })?;
            g.link(Measure::state(contact), block, "delta")?;
            g.link(Measure::flow(rel), block, "rate")?;
            g.link(Measure::output(block, "damping"), damper, "damping")?;
            damped = Some(DampedContact {
                force: signal_of(&g, block, "force")?,
                in_contact: signal_of(&g, block, "in_contact")?,
                damper: g.name(damper).unwrap_or_default().to_owned(),
            });
        }
        let handle = ContactHandle { delta: state_of(&g, contact)?, damped };
        Ok(PartGraph { graph: g, handle })
    }
}

/// A head: a mass `m_h` on a neck spring `k_n` and damper `b_n` to the ground, one port
/// `impact` (bond into it). Inside: `v` (its velocity), `mass` (`mass.p`), `neck` (`neck.q`,
/// the displacement from rest), `neck_damper`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Head {
    /// Head mass `m_h` (kg).
    pub mass: f64,
    /// Neck stiffness `k_n` (N/m).
    pub neck_stiffness: f64,
    /// Neck damping `b_n` (N·s/m).
    pub neck_damping: f64,
}

impl Head {
    /// The subsystem graph.
    pub fn graph(&self) -> Result<BondGraph, PhsError> {
        self.part().map(|p| p.graph)
    }

    /// The subsystem graph and the [`HeadHandle`] naming its states.
    pub fn part(&self) -> Result<PartGraph<HeadHandle>, PhsError> {
        let mut g = BondGraph::new();
        let port = g.add_port("impact", Variable::Effort)?;
        let v = g.add_one("v")?;
        let mass = g.add("mass", Mass::new(self.mass))?;
        let neck = g.add("neck", Spring::new(self.neck_stiffness))?;
        let damper = g.add("neck_damper", Damper::new(self.neck_damping))?;
        g.bond(port, v)?;
        for e in [mass, neck, damper] {
            g.bond(v, e)?;
        }
        let handle = HeadHandle { momentum: state_of(&g, mass)?, neck: state_of(&g, neck)? };
        Ok(PartGraph { graph: g, handle })
    }
}

/// The quantities of a [`UnilateralContact`] part, named as the compiled system and the
/// trace call them (relative to the part; [`at`](Self::at) places them).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ContactHandle {
    /// The penetration state `δ`.
    pub delta: String,
    /// With Hunt–Crossley damping: its law's outputs and its damper.
    pub damped: Option<DampedContact>,
}

/// The damping side of a [`ContactHandle`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DampedContact {
    /// The total contact force (a signal).
    pub force: String,
    /// 1 while in contact (a signal).
    pub in_contact: String,
    /// The modulated damper (a dissipator).
    pub damper: String,
}

impl ContactHandle {
    /// The names when the part is embedded as `instance`.
    pub fn at(&self, instance: &str) -> ContactHandle {
        ContactHandle {
            delta: at(instance, &self.delta),
            damped: self.damped.as_ref().map(|d| DampedContact {
                force: at(instance, &d.force),
                in_contact: at(instance, &d.in_contact),
                damper: at(instance, &d.damper),
            }),
        }
    }
}

/// The states of a [`Head`] part, named as the compiled system and the trace call them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeadHandle {
    /// The head's momentum `p`.
    pub momentum: String,
    /// The neck's displacement from rest `q`.
    pub neck: String,
}

impl HeadHandle {
    /// The names when the part is embedded as `instance`.
    pub fn at(&self, instance: &str) -> HeadHandle {
        HeadHandle { momentum: at(instance, &self.momentum), neck: at(instance, &self.neck) }
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// A contact's declaration: its units of stiffness, gap and damping, its example, and whether
/// it is rotational.
macro_rules! contact_type {
    ($name:literal, $summary:literal, [$k:literal, $gap:literal, $c:literal], $example:literal, $rotational:literal) => {
        TypeDecl {
            name: $name,
            summary: $summary,
            fields: &[
                req("stiffness", $k, "contact stiffness k (> 0)"),
                req("gap", $gap, "initial gap (δ(0) = −gap; a negative gap starts in contact, pre-loaded)"),
                opt("damping", $c, "0", "Hunt–Crossley coefficient c (≥ 0)"),
                opt(
                    "between",
                    "",
                    "false",
                    "true: between two bodies (ports a and b); false: a body and the ground (port a)",
                ),
            ],
            ports: &["a"],
            inputs: NONE,
            // a part without signal ports: what it computes is read by name inside it
            outputs: NONE,
            states: &["contact.delta (the penetration δ); with damping > 0 its law's signals law.force, law.damping, \
                 law.in_contact are trace columns and may be linked from"],
            example: $example,
            build: Build::Element(|r, g| build_contact(r, g, $rotational)),
        }
    };
}

/// The contacts and the head of model files (parts).
pub(crate) const TYPES: &[TypeDecl] = &[
    contact_type!(
        "contact",
        "unilateral contact, H = ½ k max(0, δ)², optional Hunt–Crossley damping c δ v while in contact (a part)",
        ["N/m", "m", "N·s/m²"],
        "stiffness = 1000.0\ngap = 0.1",
        false
    ),
    contact_type!(
        "rotational_contact",
        "unilateral rotational contact (a joint stop), as `contact` with angles and torques",
        ["N·m/rad", "rad", "N·m·s/rad²"],
        "stiffness = 5.0\ngap = 0.6",
        true
    ),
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
        build: Build::Element(|r, g| {
            let head = Head {
                mass: FieldError::check_with("mass", r.num("mass")?, |v| {
                    ParameterViolation::positive("head mass m_h [kg]", v)
                })?,
                neck_stiffness: FieldError::check_with("neck_stiffness", r.num("neck_stiffness")?, |v| {
                    ParameterViolation::non_negative("neck stiffness k_n [N/m]", v)
                })?,
                neck_damping: FieldError::check_with("neck_damping", r.num("neck_damping")?, |v| {
                    ParameterViolation::non_negative("neck damping b_n [N·s/m]", v)
                })?,
            };
            Ok(g.add_subsystem(r.name(), head.graph()?)?)
        }),
    },
];

/// `contact` and `rotational_contact`: the model file's fields (`gap` is the negative initial
/// penetration), checked as they are read.
fn build_contact(r: &dyn FieldReader, g: &mut BondGraph, rotational: bool) -> Result<ElementId, FieldError> {
    let between = r.flag("between").map_err(|_| {
        FieldError::invalid("between", format!("`between` of '{}' must be true or false", r.name()))
            .with_help("between = true: a contact between two bodies (ports a and b); false: with the ground")
    })?;
    let stiffness = FieldError::check_with("stiffness", r.num("stiffness")?, |v| {
        ParameterViolation::positive("contact stiffness k", v)
    })?;
    let damping = match r.has("damping") {
        true => FieldError::check_with("damping", r.num("damping")?, |v| {
            ParameterViolation::non_negative("Hunt–Crossley damping c", v)
        })?,
        false => 0.0,
    };
    let gap = FieldError::check_with("gap", r.num("gap")?, |v| match v.is_finite() {
        true => Ok(()),
        false => Err(ParameterViolation::new("initial gap", v, "must be finite")),
    })?;
    let contact = UnilateralContact { stiffness, damping, initial_penetration: -gap, two_bodies: between, rotational };
    Ok(g.add_subsystem(r.name(), contact.graph()?)?)
}
