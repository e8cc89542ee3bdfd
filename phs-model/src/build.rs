//! [`Model`] → [`BondGraph`], with every failure located in the file.

use std::collections::{BTreeMap, HashMap};

use phs_core::{
    BlockTiming, BondGraph, ElementId, Measure, Name, Phs, PhsError, PortRef, SignalBlock, StorageKind, Variable,
};
use phs_elements::*;
use phs_solvers::{BlockClock, Method, SignalMode, SimulationOptions, SolverError};

use super::diag::{Diagnostic, nearest, short, short_list};
use super::types::{TYPES, TypeDecl};
use super::{ElementDef, Model, Value};

mod profile;

fn as_rows(m: &[Vec<f64>]) -> Vec<&[f64]> {
    m.iter().map(Vec::as_slice).collect()
}

struct Fields<'a> {
    model: &'a Model,
    el: &'a ElementDef,
    params: &'a BTreeMap<String, f64>,
}

impl Fields<'_> {
    fn span(&self, key: &str) -> std::ops::Range<usize> {
        self.el.spans.fields.get(key).cloned().unwrap_or(self.el.spans.name.clone())
    }

    fn get(&self, key: &str) -> Option<&Value> {
        self.el.fields.get(key)
    }

    fn missing(&self, key: &str) -> Diagnostic {
        self.model
            .diag(&self.el.spans.name, format!("element '{}' of type {} needs `{key}`", self.el.name, self.el.kind))
            .help(format!("add {key} = … to the element"))
    }

    fn number_of(&self, key: &str, v: &Value) -> Result<f64, Diagnostic> {
        match v {
            Value::Number(x) => Ok(*x),
            Value::Text(p) => self.params.get(p).copied().ok_or_else(|| {
                let d = self.model.diag(
                    &self.span(key),
                    format!("unknown parameter '{}' in `{key}` of '{}'", short(p), self.el.name),
                );
                if p.trim().parse::<f64>().is_ok() {
                    // `stiffness = "80"`: a number in quotes is a string, which names a parameter
                    return d.help(format!("a number in quotes is text; write it without them: {key} = {}", p.trim()));
                }
                match nearest(p, self.params.keys().map(String::as_str)) {
                    Some(n) => d.help(format!("did you mean '{n}'? (parameters: {})", self.param_list())),
                    None => d.help(format!("define it under [parameters] (parameters: {})", self.param_list())),
                }
            }),
            _ => Err(self
                .model
                .diag(&self.span(key), format!("`{key}` of '{}' must be a number or a parameter name", self.el.name))),
        }
    }

    fn param_list(&self) -> String {
        if self.params.is_empty() { "none".into() } else { short_list(self.params.keys().map(String::as_str), 20) }
    }

    fn num(&self, key: &str) -> Result<f64, Diagnostic> {
        let v = self.get(key).ok_or_else(|| self.missing(key))?;
        self.number_of(key, v)
    }

    /// A required number that must be finite and pass `ok`; otherwise a located
    /// non-physical-parameter error on the field.
    fn checked(&self, key: &str, what: &str, ok: impl Fn(f64) -> bool, requirement: &str) -> Result<f64, Diagnostic> {
        let v = self.num(key)?;
        if v.is_finite() && ok(v) {
            return Ok(v);
        }
        let e = PhsError::NonPhysicalParameter {
            element: self.el.name.to_string(),
            parameter: what.to_owned(),
            value: v,
            requirement: requirement.to_owned(),
            field: Some(key.to_owned()),
        };
        Err(self.model.diag(&self.span(key), e.to_string()).help(change_help(self.el, key, requirement)))
    }

    fn num_or(&self, key: &str, default: f64) -> Result<f64, Diagnostic> {
        match self.get(key) {
            Some(v) => self.number_of(key, v),
            None => Ok(default),
        }
    }

    /// An inline table of expressions (`outputs = { F = "…" }`) as (name, text, span of the
    /// text), in the file's order (for a model built in Rust: the table's, sorted, order).
    fn definitions(&self, key: &str) -> Result<Vec<(String, String, std::ops::Range<usize>)>, Diagnostic> {
        let Some(Value::Table(t)) = self.get(key) else {
            return Err(self.model.diag(
                &self.span(key),
                format!("`{key}` of '{}' must be a table: {key} = {{ name = \"expression\", … }}", self.el.name),
            ));
        };
        let order: Vec<(String, std::ops::Range<usize>)> = match self.el.spans.tables.get(key) {
            Some(o) if o.len() == t.len() => o.clone(),
            _ => t.keys().map(|k| (k.clone(), self.span(key))).collect(),
        };
        let mut defs = Vec::with_capacity(order.len());
        for (name, span) in order {
            match t.get(&name) {
                Some(Value::Text(e)) => defs.push((name, e.clone(), span)),
                _ => {
                    return Err(self.model.diag(
                        &span,
                        format!(
                            "{} '{name}' of '{}' must be an expression string",
                            key.trim_end_matches('s'),
                            self.el.name
                        ),
                    ));
                }
            }
        }
        Ok(defs)
    }

    /// A block's own `mode` ("continuous" | "sampled") and `rate` (Hz): a rate alone means
    /// sampled; neither means the run's default. A rate given by a parameter whose value is 0
    /// (`rate = "law_rate"` with `law_rate = 0`) means continuous, so that a part can leave the
    /// choice to each instance (`params = { law_rate = 100.0 }`); a literal `rate = 0` is an
    /// error.
    fn timing(&self) -> Result<BlockTiming, Diagnostic> {
        let rate = match self.get("rate") {
            None => None,
            Some(v) => {
                let r = self.number_of("rate", v)?;
                if r == 0.0
                    && matches!(v, Value::Text(_))
                    && self.el.kind != "sample_hold"
                    && self.text("mode")?.is_none()
                {
                    return Ok(BlockTiming::Continuous);
                }
                if !(r > 0.0 && r.is_finite()) {
                    return Err(self.model.diag(
                        &self.span("rate"),
                        format!("rate = {r:?} of '{}': must be finite and > 0 (Hz)", self.el.name),
                    ));
                }
                Some(r)
            }
        };
        let mode = self.text("mode")?.map(|m| m.parse::<SignalMode>().map_err(|_| m)).transpose();
        match (mode, rate) {
            (Ok(None), None) => Ok(BlockTiming::Default),
            (Ok(None | Some(SignalMode::Sampled { .. })), Some(rate)) => Ok(BlockTiming::Sampled { rate }),
            (Ok(Some(SignalMode::Continuous)), None) => Ok(BlockTiming::Continuous),
            (Ok(Some(SignalMode::Continuous)), Some(_)) => Err(self
                .model
                .diag(
                    &self.span("rate"),
                    format!("'{}' is continuous: a rate applies to mode = \"sampled\"", self.el.name),
                )
                .help("remove rate, or write mode = \"sampled\"")),
            (Ok(Some(SignalMode::Sampled { .. })), None) => Err(self
                .model
                .diag(&self.span("mode"), format!("'{}' is sampled but has no rate", self.el.name))
                .help("add rate = HZ (its period must be a whole number of steps dt)")),
            (Err(other), _) => Err(self
                .model
                .diag(&self.span("mode"), format!("unknown mode '{}' for block '{}'", short(&other), self.el.name))
                .help(format!(
                    "{}mode is \"continuous\" or \"sampled\" (with rate = HZ); without it the block follows \
                     [simulation]",
                    nearest(&other, SignalMode::NAMES).map_or(String::new(), |n| format!("did you mean '{n}'? "))
                ))),
        }
    }

    /// `enable = true|false`.
    fn flag(&self, key: &str) -> Result<bool, Diagnostic> {
        match self.get(key) {
            None => Ok(false),
            Some(Value::Bool(b)) => Ok(*b),
            Some(_) => {
                Err(self.model.diag(&self.span(key), format!("`{key}` of '{}' must be true or false", self.el.name)))
            }
        }
    }

    fn text(&self, key: &str) -> Result<Option<String>, Diagnostic> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Text(s)) => Ok(Some(s.clone())),
            Some(_) => Err(self.model.diag(&self.span(key), format!("`{key}` of '{}' must be a string", self.el.name))),
        }
    }

    #[allow(clippy::ptr_arg)]
    fn matrix(&self, key: &str, rows: usize, cols: usize) -> Result<Vec<Vec<f64>>, Diagnostic> {
        let bad = || {
            self.model
                .diag(&self.span(key), format!("`{key}` of '{}' must be a {rows}×{cols} matrix [[…], …]", self.el.name))
        };
        let Some(Value::Array(r)) = self.get(key) else { return Err(bad()) };
        if r.len() != rows {
            return Err(bad());
        }
        r.iter()
            .map(|row| match row {
                Value::Array(c) if c.len() == cols => c.iter().map(|v| self.number_of(key, v)).collect(),
                _ => Err(bad()),
            })
            .collect()
    }

    /// A PHS written directly: `states`, quadratic energy `Q`, `J`, optional `R`, `ports`
    /// (tables `{ name, variable = "effort"|"flow", g = [...] }`), optional `initial`.
    fn direct(&self) -> Result<phs_core::DirectPhs, Diagnostic> {
        let Some(Value::Array(st)) = self.get("states") else {
            return Err(self.model.diag(&self.span("states"), format!("'{}' needs states = [\"q\", …]", self.el.name)));
        };
        let states: Vec<String> = st
            .iter()
            .map(|v| match v {
                Value::Text(s) => Ok(s.clone()),
                _ => Err(self.model.diag(&self.span("states"), "state names are strings")),
            })
            .collect::<Result<_, _>>()?;
        let n = states.len();
        let q = self.matrix("Q", n, n)?;
        let j = self.matrix("J", n, n)?;
        let r = if self.get("R").is_some() { self.matrix("R", n, n)? } else { vec![vec![0.0; n]; n] };
        let names: Vec<&str> = states.iter().map(String::as_str).collect();
        let mut b = phs_core::DirectPhs::builder(&names, phs_core::QuadraticEnergy::from_rows(&as_rows(&q)))
            .interconnection(phs_core::Matrix::from_rows(&as_rows(&j)))
            .dissipation(phs_core::Matrix::from_rows(&as_rows(&r)));
        let Some(Value::Array(ports)) = self.get("ports") else {
            return Err(self
                .model
                .diag(&self.span("ports"), format!("'{}' needs ports = [{{ name, variable, g }}, …]", self.el.name)));
        };
        for p in ports {
            let Value::Table(t) = p else {
                return Err(self
                    .model
                    .diag(&self.span("ports"), "each port is { name = …, variable = \"effort\"|\"flow\", g = […] }"));
            };
            let pname = match t.get("name") {
                Some(Value::Text(s)) => s.clone(),
                _ => return Err(self.model.diag(&self.span("ports"), "a port needs name = \"…\"")),
            };
            let var = match t.get("variable") {
                Some(Value::Text(v)) if v == "effort" => Variable::Effort,
                Some(Value::Text(v)) if v == "flow" => Variable::Flow,
                _ => {
                    return Err(self
                        .model
                        .diag(&self.span("ports"), format!("port '{pname}' needs variable = \"effort\" or \"flow\"")));
                }
            };
            let g: Vec<f64> = match t.get("g") {
                Some(Value::Array(c)) if c.len() == n => {
                    c.iter().map(|v| self.number_of("ports", v)).collect::<Result<_, _>>()?
                }
                _ => {
                    return Err(self
                        .model
                        .diag(&self.span("ports"), format!("port '{pname}' needs g = [{n} numbers]")));
                }
            };
            b = b.port(&pname, var, &g);
        }
        if let Some(Value::Array(x0)) = self.get("initial") {
            let x: Vec<f64> = x0.iter().map(|v| self.number_of("initial", v)).collect::<Result<_, _>>()?;
            b = b.initial(&x);
        }
        b.build(&self.el.name).map_err(|e| self.model.diag(&self.el.spans.name, e.to_string()))
    }

    /// Fails on fields the type does not have (before anything is built, so that a
    /// misspelled field is reported as such rather than as a missing one).
    fn check_fields(&self, decl: &TypeDecl) -> Result<(), Diagnostic> {
        for k in self.el.fields.keys() {
            if decl.field(k).is_none() {
                let names = decl.field_names();
                let d = self.model.diag(
                    &self.span(k),
                    format!("unknown field `{}` for an element of type {}", short(k), self.el.kind),
                );
                return Err(match nearest(k, names.iter().copied()) {
                    Some(n) => {
                        d.help(format!("did you mean `{n}`? (fields of {}: {})", self.el.kind, names.join(", ")))
                    }
                    None if names.is_empty() => d.help(format!("elements of type {} take no fields", self.el.kind)),
                    None => d.help(format!("fields of {}: {}", self.el.kind, names.join(", "))),
                });
            }
        }
        Ok(())
    }
}

/// Adds a block with the timing its fields gave (wrapped in [`Timed`] unless the default).
fn add_timed<B: SignalBlock + 'static>(
    g: &mut BondGraph,
    name: &str,
    block: B,
    timing: BlockTiming,
) -> Result<ElementId, PhsError> {
    match timing {
        BlockTiming::Default => g.add_block(name, block),
        t => g.add_block(name, Timed::new(block, t)),
    }
}

/// The element a compiled name (`ctrl.law`) comes from, with the model (file) it is written
/// in: through subsystem instances into their definitions.
fn element_at<'a>(model: &'a Model, path: &str) -> Option<(&'a Model, &'a ElementDef)> {
    let (head, rest) = match path.split_once('.') {
        Some((h, r)) => (h, Some(r)),
        None => (path, None),
    };
    let el = model.elements.iter().find(|el| el.name == head)?;
    let Some(rest) = rest else { return Some((model, el)) };
    let inner = match el.fields.get("of") {
        Some(Value::Text(of)) if el.kind == "subsystem" => definitions(model).get(of.as_str()).copied(),
        _ => None,
    };
    // a built-in part (energy_tank_controller): its blocks are not in a file; point at it
    Some(inner.and_then(|def| element_at(def, rest)).unwrap_or((model, el)))
}

/// Resolves every block's sample period for a run of `sys` with `opts` ([`BlockClock::new`]);
/// a block rate whose period is not a whole number of steps is reported at the block's `rate`
/// field (in the file that writes it), naming the block.
pub(crate) fn block_clock(model: &Model, sys: &Phs, opts: &SimulationOptions) -> Result<BlockClock, Diagnostic> {
    BlockClock::new(sys, opts.dt, opts.mode).map_err(|e| match &e {
        SolverError::InvalidBlockRate { block, rate, .. } => block_rate_diag(model, block, *rate, opts.dt, &e),
        other => model.diag(&(0..0), other.to_string()),
    })
}

pub(crate) fn block_rate_diag(model: &Model, block: &str, rate: f64, dt: f64, e: &SolverError) -> Diagnostic {
    let d = match element_at(model, block) {
        Some((m, el)) => {
            let span = el.spans.fields.get("rate").cloned().unwrap_or(el.spans.name.clone());
            m.diag(&span, e.to_string())
        }
        None => model.diag(&(0..0), e.to_string()),
    };
    let k = (1.0 / (rate * dt)).round().max(1.0);
    if k.is_finite() && dt > 0.0 {
        d.help(format!(
            "with dt = {dt:?} s the nearest rate with a whole period is {:?} Hz ({k} steps); or change dt",
            1.0 / (k * dt)
        ))
    } else {
        d
    }
}

fn located(model: &Model, span: &std::ops::Range<usize>, e: PhsError) -> Diagnostic {
    model.diag(span, e.to_string())
}

/// Builds the top-level graph.
pub(crate) fn graph(model: &Model) -> Result<BondGraph, Diagnostic> {
    graph_in(model, &model.parameters, "", &model.overrides)
}

/// The fields set from outside for element `name` under instance path `path` (no lookup, and no
/// formatted key, when nothing was set).
fn overrides_of<'o>(
    overrides: &'o BTreeMap<String, BTreeMap<String, f64>>,
    path: &str,
    name: &str,
) -> Option<&'o BTreeMap<String, f64>> {
    if overrides.is_empty() { None } else { overrides.get(&format!("{path}{name}")) }
}

/// The definitions of a model file's elements by their position in the graph being built
/// (elements are added in order, so an element's [`ElementId::index`] is its place here). A
/// name is looked up in the graph's own name table: a second table keyed by name had cost a
/// third of building a large file's graph.
type Defs<'a> = Vec<&'a ElementDef>;

/// Builds the graph of `model` with the parameter scope `params` (the enclosing scope and the
/// model's own parameters, resolved); `path` is the instance path (`""` at the top, `"ctrl."`
/// inside `ctrl`), under which `overrides` (from [`Model::set`]) are looked up.
fn graph_in(
    model: &Model,
    params: &BTreeMap<String, f64>,
    path: &str,
    overrides: &BTreeMap<String, BTreeMap<String, f64>>,
) -> Result<BondGraph, Diagnostic> {
    let mut g = BondGraph::with_capacity(model.elements.len(), model.bonds.len() + model.links.len());
    let mut defs: Defs<'_> = Vec::with_capacity(model.elements.len());
    let definitions = definitions(model);
    // fields set from outside (`Model::set("spring.stiffness", …)`) replace the file's
    let patched: Vec<Option<ElementDef>> = model
        .elements
        .iter()
        .map(|el| match overrides_of(overrides, path, &el.name) {
            Some(set) if el.kind != "subsystem" => {
                let mut e = el.clone();
                for (k, v) in set {
                    e.fields.insert(Name::new(k), Value::Number(*v));
                }
                Some(e)
            }
            _ => None,
        })
        .collect();
    for (el, patch) in model.elements.iter().zip(&patched) {
        let el = patch.as_ref().unwrap_or(el);
        let f = Fields { model, el, params };
        let Some(decl) = super::types::find(&el.kind) else {
            let d = model.diag(&el.spans.kind, format!("unknown element type '{}'", short(&el.kind)));
            return Err(match nearest(&el.kind, TYPES.iter().map(|t| t.name)) {
                Some(n) => d.help(format!("did you mean '{n}'? (`phs types` lists them all)")),
                None => d.help(format!(
                    "known types: {} (`phs types` describes each)",
                    TYPES.iter().map(|t| t.name).collect::<Vec<_>>().join(", ")
                )),
            });
        };
        f.check_fields(decl)?;
        let name = el.name.as_str();
        let at = |e: PhsError| located(model, &el.spans.name, e);
        let id = match el.kind.as_str() {
            "0" => g.add_zero(name),
            "1" => g.add_one(name),
            "port" => {
                let v = match f.text("variable")?.as_deref() {
                    Some("effort") | None => Variable::Effort,
                    Some("flow") => Variable::Flow,
                    Some(o) => {
                        return Err(model
                            .diag(&f.span("variable"), format!("variable must be \"effort\" or \"flow\", not '{o}'")));
                    }
                };
                g.add_port(name, v)
            }
            "mass" => g.add(name, Mass::new(f.num("mass")?).with_initial(f.num_or("initial", 0.0)?)),
            "spring" => g.add(name, Spring::new(f.num("stiffness")?).with_initial(f.num_or("initial", 0.0)?)),
            "inertia" => g.add(name, Inertia::new(f.num("inertia")?).with_initial(f.num_or("initial", 0.0)?)),
            "torsion_spring" => {
                g.add(name, TorsionSpring::new(f.num("stiffness")?).with_initial(f.num_or("initial", 0.0)?))
            }
            "capacitor" => g.add(name, Capacitor::new(f.num("capacitance")?).with_initial(f.num_or("initial", 0.0)?)),
            "inductor" => g.add(name, Inductor::new(f.num("inductance")?).with_initial(f.num_or("initial", 0.0)?)),
            "tank" => g.add(name, EnergyTank::new(f.num("energy")?)),
            "displacement" => g.add(name, Displacement::new(f.num_or("initial", 0.0)?)),
            "hardening_spring" => g.add(
                name,
                HardeningSpring::new(f.num("stiffness")?, f.num("hardening")?).with_initial(f.num_or("initial", 0.0)?),
            ),
            "storage" => {
                let kind = match f.text("kind")?.as_deref() {
                    Some("c") | Some("C") => StorageKind::C,
                    Some("i") | Some("I") => StorageKind::I,
                    Some(o) => {
                        return Err(model.diag(&f.span("kind"), format!("kind must be \"c\" or \"i\", not '{o}'")));
                    }
                    None => return Err(f.missing("kind")),
                };
                let state =
                    f.text("state")?.unwrap_or_else(|| if kind == StorageKind::C { "q".into() } else { "p".into() });
                let h = f.text("H")?.ok_or_else(|| f.missing("H"))?;
                let law =
                    ExprStorage::new(kind, &state, &h, params).map_err(|e| expr_diag(model, &f.span("H"), &h, &e))?;
                g.add(name, law.with_initial(f.num_or("initial", 0.0)?))
            }
            "damper" => g.add(name, Damper::new(f.num("damping")?)),
            "rotational_damper" => g.add(name, RotationalDamper::new(f.num("damping")?)),
            "resistor" => g.add(name, phs_elements::Resistor::new(f.num("resistance")?)),
            "quadratic_drag" => g.add(name, QuadraticDrag::new(f.num("coefficient")?)),
            "modulated_damper" => g.add(name, ModulatedDamper),
            "friction" => {
                let viscous = f.checked("viscous", "viscous friction b", |v| v >= 0.0, "must be finite and >= 0")?;
                let coulomb = f.checked("coulomb", "Coulomb friction τ_c", |v| v >= 0.0, "must be finite and >= 0")?;
                let smoothing = f.checked("smoothing", "smoothing speed v_s", |v| v > 0.0, "must be finite and > 0")?;
                g.add(name, Friction::new(viscous, coulomb, smoothing))
            }
            "contact" | "rotational_contact" => {
                let between = match f.get("between") {
                    None => false,
                    Some(Value::Bool(b)) => *b,
                    Some(_) => {
                        return Err(model
                            .diag(&f.span("between"), format!("`between` of '{name}' must be true or false"))
                            .help(
                                "between = true: a contact between two bodies (ports a and b); false: with the ground",
                            ));
                    }
                };
                let contact = UnilateralContact {
                    stiffness: f.checked("stiffness", "contact stiffness k", |v| v > 0.0, "must be finite and > 0")?,
                    damping: match f.get("damping") {
                        Some(_) => {
                            f.checked("damping", "Hunt–Crossley damping c", |v| v >= 0.0, "must be finite and >= 0")?
                        }
                        None => 0.0,
                    },
                    initial_penetration: -f.checked("gap", "initial gap", |_| true, "must be finite")?,
                    two_bodies: between,
                    rotational: el.kind == "rotational_contact",
                };
                g.add_subsystem(name, contact.graph().map_err(at)?)
            }
            "head" => {
                let head = Head {
                    mass: f.checked("mass", "head mass m_h [kg]", |v| v > 0.0, "must be finite and > 0")?,
                    neck_stiffness: f.checked(
                        "neck_stiffness",
                        "neck stiffness k_n [N/m]",
                        |v| v >= 0.0,
                        "must be finite and >= 0",
                    )?,
                    neck_damping: f.checked(
                        "neck_damping",
                        "neck damping b_n [N·s/m]",
                        |v| v >= 0.0,
                        "must be finite and >= 0",
                    )?,
                };
                g.add_subsystem(name, head.graph().map_err(at)?)
            }
            "dissipator" => {
                let e = f.text("e")?.ok_or_else(|| f.missing("e"))?;
                let law = ExprResistor::new(&e, params).map_err(|x| expr_diag(model, &f.span("e"), &e, &x))?;
                g.add(name, law)
            }
            "tf" => g.add(name, Transformer::new(f.num("ratio")?)),
            "gy" => g.add(name, Gyrator::new(f.num("ratio")?)),
            "mtf" => g.add(name, ModulatedTransformer),
            "mgy" => g.add(name, ModulatedGyrator),
            "se" => g.add(name, EffortSource::new(f.profile("value")?)),
            "sf" => g.add(name, FlowSource::new(f.profile("value")?)),
            "mse" => g.add(name, ModulatedEffortSource),
            "msf" => g.add(name, ModulatedFlowSource),
            "constant" => add_timed(&mut g, name, Constant(f.num("value")?), f.timing()?),
            "gain" => add_timed(&mut g, name, Gain(f.num("gain")?), f.timing()?),
            "time_signal" => add_timed(&mut g, name, TimeSignal::new(f.profile("value")?), f.timing()?),
            "signal_input" => g.add_signal_input(name, f.num_or("default", 0.0)?),
            "signal_output" => g.add_signal_output(name),
            "hysteresis_latch" => {
                let mut latch = HysteresisLatch::new(f.num("threshold")?, f.num_or("hysteresis", 0.0)?);
                if f.flag("enable")? {
                    latch = latch.with_enable();
                }
                add_timed(&mut g, name, latch, f.timing()?)
            }
            "sample_hold" => {
                // sampled by definition: `mode` may only say so
                if let Some(m) = f.text("mode")?
                    && !matches!(m.parse(), Ok(SignalMode::Sampled { .. }))
                {
                    return Err(model
                        .diag(
                            &f.span("mode"),
                            format!("a sample_hold is sampled: mode = \"{}\" does not apply", short(&m)),
                        )
                        .help("remove mode; for a continuous pass-through use a gain of 1"));
                }
                add_timed(&mut g, name, SampleHold::new(f.num("rate")?), f.timing()?)
            }
            "integrator" => {
                let block = Integrator { initial: f.num_or("initial", 0.0)?, gain: f.num_or("gain", 1.0)? };
                add_timed(&mut g, name, block, f.timing()?)
            }
            "low_pass" => {
                let block = LowPass { time_constant: f.num("time_constant")?, initial: f.num_or("initial", 0.0)? };
                add_timed(&mut g, name, block, f.timing()?)
            }
            "rate_limiter" => {
                let rising = f.num("rising")?;
                let initial = match f.get("initial") {
                    Some(v) => Some(f.number_of("initial", v)?),
                    None => None,
                };
                let block = RateLimiter { rising, falling: f.num_or("falling", rising)?, initial };
                add_timed(&mut g, name, block, f.timing()?)
            }
            "expression_block" => {
                let inputs: Vec<String> = match f.get("inputs") {
                    Some(Value::Array(a)) => a
                        .iter()
                        .map(|v| match v {
                            Value::Text(s) => Ok(s.clone()),
                            _ => Err(model.diag(&f.span("inputs"), "inputs are names: inputs = [\"x\", \"v\"]")),
                        })
                        .collect::<Result<_, _>>()?,
                    None => Vec::new(),
                    Some(_) => return Err(model.diag(&f.span("inputs"), "inputs are names: inputs = [\"x\", \"v\"]")),
                };
                if f.get("outputs").is_none() {
                    return Err(model
                        .diag(&f.span("outputs"), format!("'{name}' needs outputs = {{ name = \"expression\", … }}"))
                        .help(
                            "e.g. outputs = { F = \"k*(x_d - x) - b*v\" }; the inputs, t and the parameters are known",
                        ));
                }
                let outputs = f.definitions("outputs")?;
                let locals = if f.get("locals").is_some() { f.definitions("locals")? } else { Vec::new() };
                let locs: Vec<(&str, &str)> = locals.iter().map(|(n, e, _)| (n.as_str(), e.as_str())).collect();
                let outs: Vec<(&str, &str)> = outputs.iter().map(|(n, e, _)| (n.as_str(), e.as_str())).collect();
                let ins: Vec<&str> = inputs.iter().map(String::as_str).collect();
                let block = ExprBlock::with_locals(&ins, &locs, &outs, params).map_err(|e| {
                    // the definition the error is in: its own expression, located in the file
                    let def = e.definition.as_deref().and_then(|d| locals.iter().chain(&outputs).find(|x| x.0 == d));
                    match def {
                        Some((d, text, span)) if *text == e.source => {
                            let mut diag = expr_diag(model, span, text, &e);
                            diag.message =
                                diag.message.replacen("in expression", &format!("in the expression of '{d}'"), 1);
                            diag
                        }
                        Some((_, _, span)) => model.diag(span, e.message.clone()),
                        None => model.diag(&f.span("inputs"), e.message.clone()),
                    }
                })?;
                add_timed(&mut g, name, block, f.timing()?)
            }
            "energy_tank_controller" => {
                let damper = match f.text("damper")?.as_deref() {
                    None | Some("returned") => DamperEnergy::ReturnedToTank,
                    Some("lost") => DamperEnergy::Lost,
                    Some(o) => {
                        return Err(model
                            .diag(&f.span("damper"), format!("damper must be \"returned\" or \"lost\", not '{o}'")));
                    }
                };
                let p = TankParams {
                    stiffness: f.num("stiffness")?,
                    damping: f.num("damping")?,
                    energy_limit: f.num("energy_limit")?,
                    power_limit: f.num("power_limit")?,
                    epsilon: f.num("epsilon")?,
                    initial_tank_energy: f.num("initial_tank_energy")?,
                    tank_upper_bound: match f.get("tank_upper_bound") {
                        Some(v) => Some(f.number_of("tank_upper_bound", v)?),
                        None => None,
                    },
                    damper,
                    gate_hysteresis: f.num_or("gate_hysteresis", 0.0)?,
                    gate_width: f.num_or("gate_width", 0.0)?,
                    plant_inertia: f.num("plant_inertia")?,
                    initial_position: f.num_or("initial_position", 0.0)?,
                    reference: f.profile("reference")?,
                };
                let sub = EnergyTankController::new(p).graph().map_err(|e| match &e {
                    // the controller names itself: point at the field the parameter came from
                    PhsError::NonPhysicalParameter { parameter, value, requirement, field, .. } => {
                        let e = PhsError::NonPhysicalParameter {
                            element: name.to_owned(),
                            parameter: parameter.clone(),
                            value: *value,
                            requirement: requirement.clone(),
                            field: field.clone(),
                        };
                        match parameter_span(el, field.as_deref()) {
                            Some(s) => model.diag(&s, e.to_string()),
                            None => at(e),
                        }
                    }
                    _ => at(e),
                })?;
                g.add_subsystem(name, sub)
            }
            "impedance_controller" => {
                // the controller itself takes any gains; an active law is not a model value
                let gain = |key: &str, what: &str| -> Result<f64, Diagnostic> {
                    let v = f.num(key)?;
                    if v >= 0.0 && v.is_finite() {
                        return Ok(v);
                    }
                    let e = PhsError::NonPhysicalParameter {
                        element: name.to_owned(),
                        parameter: what.to_owned(),
                        value: v,
                        requirement: "must be finite and >= 0".into(),
                        field: Some(key.to_owned()),
                    };
                    Err(model.diag(&f.span(key), e.to_string()))
                };
                let c = ImpedanceController {
                    law: phs_elements::controllers::ImpedanceLaw {
                        stiffness: gain("stiffness", "stiffness k [N/m]")?,
                        damping: gain("damping", "damping b [N·s/m]")?,
                        reference: f.profile("reference")?,
                    },
                    initial_position: f.num_or("initial_position", 0.0)?,
                };
                g.add_subsystem(name, c.graph().map_err(at)?)
            }
            "subsystem" => {
                let of = f.text("of")?.ok_or_else(|| f.missing("of"))?;
                let Some(def) = definitions.get(of.as_str()) else {
                    let d = model.diag(&f.span("of"), format!("no subsystem definition called '{}'", short(&of)));
                    return Err(match nearest(&of, model.subsystems.iter().map(|(n, _)| n.as_str())) {
                        Some(n) => d.help(format!("did you mean '{n}'?")),
                        None => d.help("define it with [[subsystem]] name = \"…\" (inline or file = \"…\")"),
                    });
                };
                if def.elements.is_empty() {
                    return Err(model
                        .diag(&f.span("of"), format!("subsystem '{of}' has no elements"))
                        .help("give the definition [[subsystem.element]] tables, or remove the instance"));
                }
                // the part's scope: the enclosing parameters, then its own (declared with their
                // defaults), then the instance's `params`, then values set from outside
                let mut scope = params.clone();
                scope.extend(def.parameters.iter().map(|(k, v)| (k.clone(), *v)));
                match f.get("params") {
                    None => {}
                    Some(Value::Table(t)) => {
                        for (k, v) in t {
                            if !def.parameters.contains_key(k) {
                                let known: Vec<&str> = def.parameters.keys().map(String::as_str).collect();
                                let d = model.diag(
                                    &f.span("params"),
                                    format!("part '{of}' has no parameter '{}' (set by instance '{name}')", short(k)),
                                );
                                return Err(match nearest(k, known.iter().copied()) {
                                    Some(n) => {
                                        d.help(format!("did you mean '{n}'? (its parameters: {})", known.join(", ")))
                                    }
                                    None if known.is_empty() => d.help(format!(
                                        "'{of}' declares no parameters: add them under its [parameters]"
                                    )),
                                    None => {
                                        d.help(format!("its parameters: {}", short_list(known.iter().copied(), 20)))
                                    }
                                });
                            }
                            // a number, or a parameter of the enclosing scope by name
                            scope.insert(k.clone(), f.number_of("params", v)?);
                        }
                    }
                    Some(_) => {
                        return Err(model
                            .diag(&f.span("params"), format!("`params` of '{name}' must be a table"))
                            .help("write params = { k = 3.5, E_max = \"E_lim\" } (numbers or parameter names)"));
                    }
                }
                let inner = format!("{path}{name}");
                if let Some(set) = overrides.get(&inner) {
                    scope.extend(set.iter().map(|(k, v)| (k.clone(), *v)));
                }
                g.add_subsystem(name, graph_in(def, &scope, &format!("{inner}."), overrides)?)
            }
            "phs" => {
                let d = f.direct()?;
                g.add_direct(name, d)
            }
            other => {
                return Err(model.diag(&el.spans.kind, format!("element type '{other}' is listed but not built")));
            }
        }
        .map_err(at)?;
        debug_assert_eq!(id.index(), defs.len());
        defs.push(el);
    }
    for b in &model.bonds {
        let from = port_ref(model, &g, &defs, &b.from, &b.from_span)?;
        let to = port_ref(model, &g, &defs, &b.to, &b.to_span)?;
        g.bond(from, to).map_err(|e| {
            let culprit = match &e {
                PhsError::NoSuchPort { element, .. }
                | PhsError::PortConnectedTwice { element, .. }
                | PhsError::WrongPortKind { element, .. } => Some(element.as_str()),
                _ => None,
            };
            let from_name = b.from.split('.').next().unwrap_or(&b.from);
            let span = if culprit == Some(from_name) && b.from != b.to { &b.from_span } else { &b.to_span };
            model.diag(span, e.to_string())
        })?;
    }
    // a part's signal port is named alone in links: `from = "x_d"`, `to = "E_tot"`
    let is_signal_port = |g: &BondGraph, name: &str| {
        g.id(name)
            .and_then(|id| defs.get(id.index()))
            .is_some_and(|d| matches!(d.kind.as_str(), "signal_input" | "signal_output"))
    };
    for l in &model.links {
        let from_text = if is_signal_port(&g, &l.from) { format!("{}.value", l.from) } else { l.from.to_string() };
        let to_text = if is_signal_port(&g, &l.to) { format!("{}.value", l.to) } else { l.to.to_string() };
        let (src, q) = from_text.split_once('.').ok_or_else(|| {
            model.diag(&l.from_span, format!("link source '{}' needs a quantity", l.from)).help(
                "write \"element.state\", \"element.effort\", \"element.flow\" (\".k\" for port k) or \"block.output\"",
            )
        })?;
        let (sid, sdef) = lookup(model, &g, &defs, src, &l.from_span)?;
        let (quantity, port) = match q.split_once('.') {
            Some((a, p)) => (a, Some(p)),
            None => (q, None),
        };
        let port_idx = match port {
            None => None,
            Some(p) => {
                Some(p.parse::<usize>().map_err(|_| model.diag(&l.from_span, format!("'{p}' is not a port number")))?)
            }
        };
        let m = if g.element(sid).map(|e| !e.signal_outputs().is_empty()).unwrap_or(false) {
            Measure::output(sid, q)
        } else {
            match (quantity, port_idx) {
                ("state", None) => Measure::state(sid),
                ("state", Some(k)) => Measure::state_k(sid, k),
                ("effort", None) => Measure::effort(sid),
                ("effort", Some(k)) => Measure::effort_at(sid, k),
                ("flow", None) => Measure::flow(sid),
                ("flow", Some(k)) => Measure::flow_at(sid, k),
                (other, _) => {
                    let d =
                        model.diag(&l.from_span, format!("'{other}' is not a quantity of '{}' ({})", src, sdef.kind));
                    return Err(match nearest(other, ["state", "effort", "flow"]) {
                        Some(n) => d.help(format!("did you mean '{n}'? (state, effort, flow)")),
                        None => d.help("quantities: state, effort, flow; blocks: their outputs"),
                    });
                }
            }
        };
        let (dst, input) = to_text.split_once('.').ok_or_else(|| {
            model
                .diag(&l.to_span, format!("link target '{}' needs an input", l.to))
                .help("write \"element.input\" (e.g. \"mtf.ratio\")")
        })?;
        let (did, _) = lookup(model, &g, &defs, dst, &l.to_span)?;
        g.link(m, did, input).map_err(|e| {
            let span = match e {
                PhsError::NoSuchPort { .. } => &l.from_span,
                _ => &l.to_span,
            };
            model.diag(span, e.to_string())
        })?;
    }
    Ok(g)
}

fn expr_diag(model: &Model, span: &std::ops::Range<usize>, text: &str, e: &ExprError) -> Diagnostic {
    // point inside the quoted expression when it is on one line of the file
    // (inside its quotes: the key may read like the expression; with an escape in the string the
    // text is not found and the field is shown as a whole)
    let field = model.src.get(span.clone()).unwrap_or_default();
    let inner = ['"', '\''].iter().find_map(|q| field.find(&format!("{q}{text}{q}")).map(|i| span.start + i + 1));
    match inner {
        Some(start) => {
            // the column counts characters: the caret goes under the whole character
            let col = text.char_indices().nth(e.column.saturating_sub(1)).map_or(text.len(), |(i, _)| i);
            let len = text.get(col..).and_then(|s| s.chars().next()).map_or(1, char::len_utf8);
            model.diag(&(start + col..start + col + len), format!("in expression: {}", e.message))
        }
        None => model.diag(span, format!("in expression `{text}`: {} (column {})", e.message, e.column)),
    }
}

fn lookup<'a>(
    model: &Model,
    g: &BondGraph,
    defs: &Defs<'a>,
    name: &str,
    span: &std::ops::Range<usize>,
) -> Result<(ElementId, &'a ElementDef), Diagnostic> {
    g.id(name).and_then(|id| Some((id, *defs.get(id.index())?))).ok_or_else(|| {
        let d = model.diag(span, format!("no element called '{}'", short(name)));
        // in name order, as a suggestion must not depend on the file's order
        let mut names: Vec<&str> = defs.iter().map(|d| d.name.as_str()).collect();
        names.sort_unstable();
        match nearest(name, names) {
            Some(n) => d.help(format!("did you mean '{n}'?")),
            None => d.help("declare it with [[element]] name = \"…\""),
        }
    })
}

fn port_ref(
    model: &Model,
    g: &BondGraph,
    defs: &Defs<'_>,
    text: &str,
    span: &std::ops::Range<usize>,
) -> Result<PortRef, Diagnostic> {
    let (name, port) = match text.split_once('.') {
        Some((n, p)) => (n, Some(p)),
        None => (text, None),
    };
    let (id, _) = lookup(model, g, defs, name, span)?;
    match port {
        None => Ok(id.into()),
        Some(p) => match p.parse::<usize>() {
            Ok(k) => Ok(id.port(k)),
            Err(_) => g.port_named(id, p).map_err(|e| {
                let d = model.diag(span, e.to_string());
                let ports = g.element(id).map(|el| el.port_names()).unwrap_or_default();
                match nearest(p, ports.iter().map(String::as_str)) {
                    Some(n) => d.help(format!("did you mean '{name}.{n}'?")),
                    None => d,
                }
            }),
        },
    }
}

/// Points a compiler error at the element it names.
pub(crate) fn locate(model: &Model, e: &PhsError) -> Diagnostic {
    let name = match e {
        PhsError::NonPhysicalParameter { element, .. }
        | PhsError::DanglingPort { element, .. }
        | PhsError::UnconnectedModulation { element, .. }
        | PhsError::InputLinkedTwice { element, .. }
        | PhsError::DerivativeCausality { element, .. }
        | PhsError::NotPassive { element, .. }
        | PhsError::NotSkewSymmetric { element, .. }
        | PhsError::NotSymmetric { element, .. }
        | PhsError::NotPositiveSemidefinite { element, .. }
        | PhsError::WrongPortKind { element, .. }
        | PhsError::NonFinite { element, .. } => Some(element.clone()),
        PhsError::CausalConflict { first, .. } => Some(first.clone()),
        PhsError::JunctionLoop { elements } => elements.first().cloned(),
        PhsError::SignalLoop { blocks } => blocks.first().cloned(),
        PhsError::UnmeasurableSignal { block, .. } => Some(block.clone()),
        _ => None,
    };
    let top = name.as_deref().map(|n| n.split('.').next().unwrap_or(n));
    let el = top.and_then(|t| model.elements.iter().find(|el| el.name == t));
    let mut span = el.map_or(0..0, |el| el.spans.name.clone());
    if let (PhsError::NonPhysicalParameter { element, field, .. }, Some(el)) = (e, el)
        && *element == el.name
        && let Some(s) = parameter_span(el, field.as_deref())
    {
        span = s;
    }
    let d = model.diag(&span, e.to_string());
    match (e, el) {
        (PhsError::DerivativeCausality { .. } | PhsError::CausalConflict { .. } | PhsError::JunctionLoop { .. }, _) => {
            d.help("see the hint above; `phs graph` draws the bond graph")
        }
        (PhsError::NonPhysicalParameter { element, field: Some(key), requirement, .. }, Some(el))
            if el.name == *element && el.fields.contains_key(key.as_str()) =>
        {
            d.help(change_help(el, key, requirement))
        }
        _ => d,
    }
}

/// What to change for a rejected field value: the field, or the parameter it names (which a
/// `--set NAME=…` may have overridden).
fn change_help(el: &ElementDef, key: &str, requirement: &str) -> String {
    match el.fields.get(key) {
        Some(Value::Text(p)) => format!(
            "`{key}` is the parameter `{}`: change it under [parameters] or in `--set {}=…` ({requirement})",
            short(p),
            short(p)
        ),
        _ => format!("change `{key}` ({requirement})"),
    }
}

/// The span of the field a parameter error came from: the field the element reports
/// ([`PhsError::NonPhysicalParameter`]'s `field`, the model-file key). Without one, the
/// element's only profile field: a profile (a source's `value`) is a time function that checks
/// itself without knowing which field holds it, and the compiler's own checks on a law (a
/// resistor that would divide by zero in conductance form) see the law, not the field.
fn parameter_span(el: &ElementDef, field: Option<&str>) -> Option<std::ops::Range<usize>> {
    let fields = &el.spans.fields;
    if let Some(key) = field {
        return fields.get(key).cloned();
    }
    let mut profiles = fields.iter().filter(|(k, _)| matches!(el.fields.get(k.as_str()), Some(Value::Table(_))));
    match (profiles.next(), profiles.next()) {
        (Some((_, only)), None) => Some(only.clone()),
        _ => None,
    }
}

/// `[simulation]` → options.
pub(crate) fn simulation_options(model: &Model) -> Result<SimulationOptions, Diagnostic> {
    let mut o = SimulationOptions::default();
    let Some(s) = &model.simulation else { return Ok(o) };
    let span = |k: &str| s.spans.get(k).cloned().unwrap_or(0..0);
    if let Some(name) = &s.integrator {
        o.method = name.parse::<Method>().map_err(|e| {
            let d = model.diag(&span("integrator"), e.to_string());
            match nearest(name, Method::NAMES) {
                Some(n) => d.help(format!("did you mean '{n}'?")),
                None => d,
            }
        })?;
    }
    if let Some(dt) = s.dt {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(model.diag(&span("dt"), format!("dt = {dt} must be finite and > 0")));
        }
        o.dt = dt;
    }
    if let Some(t) = s.t_end {
        if !(t > 0.0 && t.is_finite()) {
            return Err(model.diag(&span("t_end"), format!("t_end = {t} must be finite and > 0")));
        }
        o.t_end = t;
    }
    if let Some(d) = s.decimation {
        o.decimation = d;
    }
    // a rate is checked even where the mode does not use it: `rate = nan` is never a setting
    if let Some(rate) = s.rate
        && !(rate > 0.0 && rate.is_finite())
    {
        return Err(model.diag(&span("rate"), format!("rate = {rate:?}: must be finite and > 0")));
    }
    // `columns` is read by the `phs` command (trace selection), not by the solver
    o.mode = match s.mode.as_deref().map(str::parse::<SignalMode>).transpose() {
        Ok(None | Some(SignalMode::Continuous)) => SignalMode::Continuous,
        Ok(Some(SignalMode::Sampled { rate })) => SignalMode::Sampled { rate: s.rate.unwrap_or(rate) },
        Err(e) => {
            let hint = s.mode.as_deref().and_then(|m| nearest(m, SignalMode::NAMES));
            let hint = hint.map_or(String::new(), |n| format!("did you mean '{n}'? "));
            return Err(model.diag(&span("mode"), e.to_string()).help(format!("{hint}sampled takes rate = HZ")));
        }
    };
    // the one validation the library and the command use, located at the key it names
    if let Err(phs_solvers::SolverError::InvalidOption { option, value, reason }) = o.schedule() {
        // a step count out of range (too many steps, or a dt longer than the run) is reported
        // as dt's; when the file's t_end is the value further out of proportion (in orders of
        // magnitude from the defaults: t_end = 1e308 or 1e-300 with dt = 0.01), it is shown there
        if option == "dt" && o.dt > 0.0 && o.dt.is_finite() && o.t_end > 0.0 && s.t_end.is_some() {
            let d = SimulationOptions::default();
            let off = |v: f64, default: f64| (v / default).log10().abs();
            if s.dt.is_none() || off(o.t_end, d.t_end) > off(o.dt, d.dt) {
                return Err(model.diag(&span("t_end"), format!("t_end = {:?}: {reason}", o.t_end)));
            }
        }
        let key = if s.spans.contains_key(option.as_str()) { option.as_str() } else { "dt" };
        let at = s.spans.get(key).cloned().unwrap_or(0..0);
        return Err(model.diag(&at, format!("{option} = {value}: {reason}")));
    }
    Ok(o)
}

/// The most elements a model may instantiate, subsystem instances expanded, each bond and
/// link counting as one too (2 million).
/// A model past it is refused by [`Model::graph`](super::Model::graph) before anything is built,
/// so that a few small files instancing each other cannot take minutes and gigabytes.
pub const MAX_ELEMENTS: usize = 2_000_000;

/// The subsystem definitions of a model by name (the first of a name counts).
fn definitions(model: &Model) -> HashMap<&str, &Model> {
    let mut defs = HashMap::new();
    for (n, d) in &model.subsystems {
        defs.entry(n.as_str()).or_insert(&**d);
    }
    defs
}

/// Counts, per definition, the elements an instance brings (itself and, for a subsystem, its
/// definition's), once per definition (definitions are shared and may be instanced millions of
/// times over), with saturating arithmetic.
#[derive(Default)]
struct Counter<'a> {
    counts: HashMap<*const Model, usize>,
    defs: HashMap<*const Model, HashMap<&'a str, &'a Model>>,
}

impl<'a> Counter<'a> {
    /// The definition an element instances, if it is a subsystem whose definition exists.
    fn def_of(&mut self, model: &'a Model, el: &ElementDef) -> Option<&'a Model> {
        let Some(Value::Text(of)) = el.fields.get("of") else { return None };
        if el.kind != "subsystem" {
            return None;
        }
        self.defs.entry(model as *const Model).or_insert_with(|| definitions(model)).get(of.as_str()).copied()
    }

    /// Elements an instance of `el` (in `model`) brings.
    fn instance(&mut self, model: &'a Model, el: &ElementDef) -> usize {
        match self.def_of(model, el) {
            Some(def) => self.count(def).saturating_add(1),
            None => 1,
        }
    }

    fn count(&mut self, model: &'a Model) -> usize {
        if let Some(&n) = self.counts.get(&(model as *const Model)) {
            return n;
        }
        let n = model.elements.iter().fold(0usize, |n, el| n.saturating_add(self.instance(model, el)));
        let n = n.saturating_add(model.bonds.len()).saturating_add(model.links.len());
        self.counts.insert(model as *const Model, n);
        n
    }
}

/// Refuses a model without elements, and one that would instantiate more than
/// [`MAX_ELEMENTS`], naming the instance that takes it past the cap.
pub(crate) fn check_size(model: &Model) -> Result<(), Diagnostic> {
    if model.elements.is_empty() {
        return Err(model
            .diag(&(0..0), "the model has no elements")
            .help("add elements: [[element]] with name = \"…\" and type = \"…\" (mass, spring, 1, se, …)"));
    }
    let mut c = Counter::default();
    let total = c.count(model);
    if total <= MAX_ELEMENTS {
        return Ok(());
    }
    let shown = if total == usize::MAX { format!("more than {}", usize::MAX - 1) } else { total.to_string() };
    // descend into the definition that is too big by itself, down to the one where instances
    // that each fit add up past the cap
    let mut m = model;
    let mut via: Vec<String> = Vec::new();
    'descend: loop {
        let mut sum = 0usize;
        for el in &m.elements {
            let n = c.instance(m, el);
            if n > MAX_ELEMENTS
                && let Some(def) = c.def_of(m, el)
            {
                via.push(format!("'{}' ({})", el.name, m.file));
                m = def;
                continue 'descend;
            }
            sum = sum.saturating_add(n);
            if sum > MAX_ELEMENTS {
                let what = match c.def_of(m, el) {
                    Some(_) => format!("instance '{}' ({n} elements)", el.name),
                    None => format!("element '{}'", el.name),
                };
                let d = m.diag(
                    &el.spans.name,
                    format!(
                        "{what} takes the model past {MAX_ELEMENTS} elements (phs::model::MAX_ELEMENTS): \
                         it would instantiate {shown}"
                    ),
                );
                return Err(if via.is_empty() {
                    d.help("split the model, or instance fewer or smaller subsystems")
                } else {
                    d.help(format!("instanced through {}", via.join(" → ")))
                });
            }
        }
        // not reached: a model over the cap has an instance over it or adds up past it
        return Err(m.diag(&(0..0), format!("the model would instantiate {shown} elements, more than {MAX_ELEMENTS}")));
    }
}
