//! [`Model`] → [`BondGraph`], with every failure located in the file.

use std::collections::{BTreeMap, HashMap};

use phs_core::{BondGraph, Name, Phs, PhsError};
use phs_solvers::{BlockClock, Method, SignalMode, SimulationOptions, SolverError};

use super::diag::{Diagnostic, nearest, short};
use super::types;
use super::{ElementDef, Model, Value};
use phs_elements::registry::Build;

mod bonds;
mod configuration;
mod direct;
mod links;
pub(crate) mod probes;
mod profile;
mod reader;
mod subsystem;

use reader::{Fields, Reader};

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
    let d = at_block_rate(model, block, e.to_string());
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

/// A diagnostic at the `rate` field of `block` (at its name when the rate is not written).
fn at_block_rate(model: &Model, block: &str, message: String) -> Diagnostic {
    match element_at(model, block) {
        Some((m, el)) => {
            let span = el.spans.fields.get("rate").cloned().unwrap_or(el.spans.name.clone());
            m.diag(&span, message)
        }
        None => model.diag(&(0..0), message),
    }
}

/// [`block_rate_diag`] in a controller's words, when the ticks at `tick_rate` do not divide
/// the block's period (its steps are its ticks); other reasons as the run gives them.
pub(crate) fn block_rate_at_ticks(
    model: &Model,
    block: &str,
    rate: f64,
    tick_rate: f64,
    e: &SolverError,
) -> Diagnostic {
    if !matches!(e, SolverError::InvalidBlockRate { fractional: true, .. }) {
        return block_rate_diag(model, block, rate, 1.0 / tick_rate, e);
    }
    let d = at_block_rate(
        model,
        block,
        format!(
            "block '{block}': rate = {rate:?} Hz: its sample period must be a whole number (≥ 1) of the \
             controller's ticks at {tick_rate:?} Hz"
        ),
    );
    let k = (tick_rate / rate).round().max(1.0);
    let ticks = if k == 1.0 { "every tick".to_owned() } else { format!("every {k} ticks") };
    d.help(format!(
        "at {tick_rate:?} Hz the nearest rate with a whole period is {:?} Hz ({ticks}); or tick at a multiple of \
         {rate:?} Hz",
        tick_rate / k
    ))
}

fn located(model: &Model, span: &std::ops::Range<usize>, e: PhsError) -> Diagnostic {
    let d = model.diag(span, e.to_string());
    // a name used twice: where the first one is
    if let PhsError::DuplicateName { name } = &e
        && let Some(first) = model.elements.iter().find(|el| el.name == *name && el.spans.name != *span)
    {
        let line = model.diag(&first.spans.name, "").line;
        return d.help(format!("the first element named '{name}' is at line {line}: rename one of them"));
    }
    d
}

/// Builds the top-level graph.
pub(crate) fn graph(model: &Model) -> Result<BondGraph, Diagnostic> {
    let scope = derived_scope(model, model.parameters.clone())?;
    crate::requirements::check_built(model, &scope)?;
    graph_in(model, &scope, "", &model.overrides)
}

/// `scope` with `model`'s derived parameters computed from it (after `--set`), an error placed
/// at the parameter.
pub(crate) fn derived_scope(model: &Model, scope: BTreeMap<String, f64>) -> Result<BTreeMap<String, f64>, Diagnostic> {
    model.with_derived(scope).map_err(|(name, msg)| {
        let span = model.parameter_spans.get(&name).cloned().unwrap_or(0..0);
        model.diag(&span, msg)
    })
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
        let Some(decl) = types::find(&el.kind) else {
            let d = model.diag(&el.spans.kind, format!("unknown element type '{}'", short(&el.kind)));
            let lower = el.kind.to_lowercase();
            let junction = if lower.contains("one") || lower.starts_with('1') {
                Some("1")
            } else if lower.contains("zero") || lower.starts_with('0') {
                Some("0")
            } else {
                None
            };
            return Err(match junction.or_else(|| nearest(&el.kind, types::all().map(|t| t.name))) {
                Some(n) => d.help(format!("did you mean '{n}'? (`phs types` lists them all)")),
                None => d.help(format!(
                    "known types: {} (`phs types` describes each)",
                    types::all().map(|t| t.name).collect::<Vec<_>>().join(", ")
                )),
            });
        };
        f.check_fields(decl)?;
        let id = match decl.build {
            Build::Element(build) => {
                let reader = Reader::new(f);
                build(&reader, &mut g).map_err(|e| reader.place(e))?
            }
            Build::Subsystem => subsystem::instance(&f, &definitions, path, overrides, &mut g)?,
            Build::Direct => {
                let d = f.direct()?;
                g.add_direct(&el.name, d).map_err(|e| located(model, &el.spans.name, e))?
            }
        };
        debug_assert_eq!(id.index(), defs.len());
        defs.push(el);
    }
    configuration::ratios(model, &mut g, &defs, params)?;
    bonds::bond_all(model, &mut g, &defs)?;
    links::link_all(model, &mut g, &defs)?;
    Ok(g)
}

/// The element a compiled name belongs to (`ctrl.spring`: the instance `ctrl`) and its name's
/// span; an empty span at the file's start when the file has no such element.
pub(crate) fn top_element<'m>(model: &'m Model, name: Option<&str>) -> (Option<&'m ElementDef>, crate::Span) {
    let top = name.map(|n| n.split('.').next().unwrap_or(n));
    let el = top.and_then(|t| model.elements.iter().find(|el| el.name == t));
    (el, el.map_or(0..0, |el| el.spans.name.clone()))
}

/// Points a compiler error at the element it names.
pub(crate) fn locate(model: &Model, e: &PhsError) -> Diagnostic {
    let name = match e {
        PhsError::NonPhysicalParameter { element, .. }
        | PhsError::DanglingPort { element, .. }
        | PhsError::LonelyJunction { element }
        | PhsError::UnconnectedModulation { element, .. }
        | PhsError::InputLinkedTwice { element, .. }
        | PhsError::DerivativeCausality { element, .. }
        | PhsError::NotPassive { element, .. }
        | PhsError::NotSkewSymmetric { element, .. }
        | PhsError::NotSymmetric { element, .. }
        | PhsError::NotPositiveSemidefinite { element, .. }
        | PhsError::WrongPortKind { element, .. }
        | PhsError::SelfBond { element }
        | PhsError::InconsistentStart { element, .. }
        | PhsError::SingularConstraint { element, .. }
        | PhsError::NonFinite { element, .. } => Some(element.clone()),
        PhsError::CausalConflict { first, .. } => Some(first.clone()),
        PhsError::JunctionLoop { elements } => elements.first().cloned(),
        PhsError::UndeterminedJunction { junction, .. } => Some(junction.clone()),
        PhsError::PortReversed { instance, .. } => Some(instance.clone()),
        PhsError::SignalLoop { blocks } => blocks.first().cloned(),
        PhsError::UnmeasurableSignal { block, .. } => Some(block.clone()),
        _ => None,
    };
    if let PhsError::UnmeasurableSignal { block, reason, .. } = e
        && let Some(column) = phs_core::probe_column(block)
    {
        let (span, origin) = match probes::declared_at(model, &column) {
            Some(span) => (span, String::new()),
            None => (0..0, " (named by the run's columns)".to_owned()),
        };
        return model
            .diag(&span, format!("probe '{column}'{origin} cannot be measured: {reason}"))
            .help("probe a storage's or a source's bond, or a junction whose flow (effort) a storage sets");
    }
    let (el, mut span) = top_element(model, name.as_deref());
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
        Some(Value::Text(p)) if reader::is_name(p) => format!(
            "`{key}` is the parameter `{}`: change it under [parameters] or in `--set {}=…` ({requirement})",
            short(p),
            short(p)
        ),
        // an expression is not a parameter a `--set` could name
        Some(Value::Text(p)) => {
            format!("`{key}` is the expression `{}`: change it, or the parameters it reads ({requirement})", short(p))
        }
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
    if let Some(v) = s.start.as_deref().and_then(phs_solvers::StartMode::from_name) {
        o.start = v;
    }
    if let Some(n) = s.max_iterations {
        o.max_iterations = n;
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
