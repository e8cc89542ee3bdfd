//! # phs-model: the model-file language
//!
//! Reads a model file (TOML), checks it with located diagnostics (file, line, column, the line
//! itself and what to do), builds the bond graph it describes from the element library, and
//! writes a model back as TOML. No command-line, drawing or plotting dependency: the `phs`
//! command (`phs-cli`), the drawings (`phs-draw`) and any other front end build on it. The
//! facade re-exports it as `phs::model`.
//!
//! ## Declarative models
//!
//! TOML files that describe what the Rust builder can build.
//!
//! ```toml
//! name = "mass-spring-damper"
//!
//! [parameters]            # named values, usable wherever a number is expected
//! m = 1.0
//! k = 100.0
//!
//! [[element]]             # elements, junctions, ports, blocks, subsystem instances
//! name = "v"
//! type = "1"
//!
//! [[element]]
//! name = "force"
//! type = "se"
//! value = { kind = "step", time = 0.0, after = 1.0 }   # a number, a parameter or a profile
//!
//! [[element]]
//! name = "mass"
//! type = "mass"
//! mass = "m"
//!
//! [[element]]
//! name = "spring"
//! type = "storage"        # nonlinear storage as an expression, differentiated automatically
//! kind = "c"
//! H = "0.5*k*q^2"
//!
//! [[bond]]                # power flows from `from` to `to`; "tf.1", "sub.port" name ports
//! from = "force"
//! to = "v"
//!
//! [[link]]                # signal links: "elem.state|effort|flow[.port]" or "block.output" → "elem.input"
//! from = "v.flow"
//! to = "law.v"
//!
//! [[subsystem]]           # definitions, inline or `file = "cell.toml"`, used by type = "subsystem", of = "cell"
//! name = "cell"
//!
//! [simulation]
//! integrator = "discrete-gradient"
//! dt = 1e-3
//! t_end = 3.0
//! ```
//!
//! An `expression_block` is a control law written as expressions (grammar:
//! [`phs_elements::expression`]): `inputs = ["x", "v"]`, optional `locals = { x_e = "x_d - x" }`
//! and `outputs = { F = "k*x_e - b*v", P = "F*v" }`. Locals, then outputs, are evaluated in the
//! order they are written in the file, and each may use the inputs, `t`, the parameters and the
//! definitions before it (`toml` sorts table keys; the order is recovered from their positions
//! and kept when the model is written back). In a model built in Rust, a [`Value::Table`] is a
//! sorted map, so its definitions are evaluated in sorted order.
//!
//! Blocks take `mode = "continuous" | "sampled"` and `rate = HZ` (a rate alone means sampled;
//! neither means the run's default). A rate may be a parameter, so that a part lets each
//! instance choose: `rate = "law_rate"` with `law_rate = 0` means continuous (a literal
//! `rate = 0` is an error), `params = { law_rate = 100.0 }` samples at 100 Hz
//! (`examples/models/parts/energy_tank_controller.toml`).
//!
//! Every mistake is reported as a [`Diagnostic`] with the file, line and column, the line itself
//! and what to do. The element types, their fields, ports and signals are declared once in
//! [`types`] (`phs types` prints them), beside each element in `phs_elements::registry`.
//!
//! No input makes this layer panic, hang or exhaust memory: files are regular files of at most
//! [`MAX_MODEL_BYTES`], each subsystem file is read and parsed once per load and shared,
//! include cycles are reported, a model that would instantiate more than [`MAX_ELEMENTS`]
//! elements is refused before anything is built, and every position is computed on character
//! boundaries (the lints below keep unchecked indexing and `unwrap` out of this module).

#![forbid(unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::string_slice,
    clippy::panic,
    clippy::unreachable
)]

mod build;
mod diag;
mod fields;
mod params;
mod parse;
mod requirements;
mod source;
mod split;
pub mod types;
mod write;

use std::collections::{BTreeMap, HashSet};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use phs_core::Name;

pub use build::MAX_ELEMENTS;
pub use diag::{Diagnostic, MAX_CANDIDATES, MAX_SUGGESTED_LEN, did_you_mean, nearest};
pub use fields::FieldMap;
pub use requirements::Requirement;
pub use source::{FileKind, MAX_MODEL_BYTES, ReadError, read_as};
pub use types::{FieldDecl, TypeDecl};

/// A field value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number.
    Number(f64),
    /// A string: a parameter name, an expression, a name.
    Text(String),
    /// A boolean.
    Bool(bool),
    /// An inline table (a profile).
    Table(BTreeMap<String, Value>),
    /// An array (a table of points).
    Array(Vec<Value>),
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Number(v)
    }
}

impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value::Text(v.to_owned())
    }
}

/// Where something stands in its file (byte range); empty for models built in Rust.
pub type Span = Range<usize>;

/// An `[[element]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementDef {
    /// Name.
    pub name: Name,
    /// Type (`mass`, `1`, `mtf`, `energy_tank_controller`, …).
    pub kind: Name,
    /// The other fields.
    pub fields: FieldMap,
    pub(crate) spans: Spans,
}

/// Spans of an item's parts.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Spans {
    pub whole: Span,
    pub name: Span,
    pub kind: Span,
    pub fields: FieldMap<Span>,
    /// For each inline-table field (`outputs = { … }`): its keys in the file's order, each with
    /// the span of its value. `toml`'s tables are sorted maps, so the order is recovered from
    /// the keys' positions; blocks evaluate their definitions in this order.
    pub tables: BTreeMap<String, Vec<(String, Span)>>,
}

/// A `[[bond]]` or `[[link]]`: from → to.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// Source (`element` or `element.port`; for links `element.quantity` or `block.output`).
    pub from: Name,
    /// Destination (`element` or `element.port`; for links `element.input`).
    pub to: Name,
    pub(crate) from_span: Span,
    pub(crate) to_span: Span,
}

/// Simulation settings of a model file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimulationDef {
    /// Integrator name.
    pub integrator: Option<String>,
    /// Step (s).
    pub dt: Option<f64>,
    /// End time (s).
    pub t_end: Option<f64>,
    /// `continuous` or `sampled`.
    pub mode: Option<String>,
    /// Controller rate (Hz) in sampled mode.
    pub rate: Option<f64>,
    /// Record every n-th step.
    pub decimation: Option<usize>,
    /// Newton's iteration limit per step (implicit integrators; default 50).
    pub max_iterations: Option<usize>,
    /// The trace columns `phs simulate` writes by default (all when absent).
    pub columns: Option<Vec<String>>,
    /// Measured efforts and flows recorded as trace columns of their own (`w.flow`, a
    /// 1-junction's common flow; `spring.effort`; `lever.flow.1`); see [`Model::compile_with_columns`].
    pub probes: Vec<String>,
    /// What the compiler does with storages in derivative causality: `keep` (a
    /// port-Hamiltonian DAE, the default), `eliminate` (solve the multiplier out where exact)
    /// or `refuse` ([`phs_core::ConstraintMode`]).
    pub constraints: Option<String>,
    /// An initial state that violates a constraint between storages: `refuse` it (the
    /// default) or `project` it, with the impulsive loss booked (`phs_solvers::StartMode`).
    pub start: Option<String>,
    pub(crate) spans: BTreeMap<String, Span>,
}

/// A model: the description a file holds (or a Rust program builds), with where it came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Model {
    /// Name.
    pub name: Option<String>,
    /// Named values. In a subsystem definition these are the part's parameters with their
    /// defaults: an instance sets any of them with `params = { name = value }`.
    pub parameters: BTreeMap<String, f64>,
    /// Unit and description of parameters that declare them (`k = { default = 1.0, unit =
    /// "N/m", doc = "…" }`).
    pub parameter_info: BTreeMap<String, ParameterInfo>,
    /// Parameters written as expressions of the others (`I = "m*l^2"`), in file order. Their
    /// values in [`parameters`](Self::parameters) are those of the file; every build computes
    /// them again from the current values, so a `--set m=3` leaves none stale, and a part's
    /// from its instance's.
    pub derived: Vec<(String, String)>,
    /// Relations the parameters must satisfy (`[[require]]`, `H0 > epsilon`), checked with the
    /// defaults when the file is read and with the values of each build.
    pub requirements: Vec<Requirement>,
    /// Elements, in order.
    pub elements: Vec<ElementDef>,
    /// Power bonds.
    pub bonds: Vec<Connection>,
    /// Signal links.
    pub links: Vec<Connection>,
    /// Subsystem definitions (shared: a file included many times is one definition).
    pub subsystems: Vec<(String, Arc<Model>)>,
    /// Simulation settings.
    pub simulation: Option<SimulationDef>,
    pub(crate) file: String,
    /// The text of the file it came from, shared with its inline subsystems.
    pub(crate) src: Arc<str>,
    /// The file it was read from (canonical), if it was read from one.
    pub(crate) path: Option<PathBuf>,
    /// Parameter values set from outside ([`Model::set`]) for instances, by instance path
    /// (`ctrl`, `ctrl.inner`).
    pub(crate) overrides: BTreeMap<String, BTreeMap<String, f64>>,
    /// Where each derived parameter is written.
    pub(crate) parameter_spans: BTreeMap<String, Span>,
}

/// What a parameter declares besides its default.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParameterInfo {
    /// Unit (free text: `N/m`, `J`).
    pub unit: Option<String>,
    /// What it is.
    pub doc: Option<String>,
    /// The least value it may take (`min = 0`: a gain, a limit).
    pub min: Option<f64>,
    /// The largest value it may take.
    pub max: Option<f64>,
}

impl ParameterInfo {
    /// `None` when `value` is within the bounds, else what it must be (`must be ≥ 0`).
    pub fn violation(&self, value: f64) -> Option<String> {
        let low = self.min.filter(|m| value.is_nan() || value < *m);
        let high = self.max.filter(|m| value.is_nan() || value > *m);
        match (low, high, self.min, self.max) {
            (None, None, _, _) => None,
            (_, _, Some(a), Some(b)) => Some(format!("must be between {a} and {b}")),
            (Some(a), _, _, _) => Some(format!("must be ≥ {a}")),
            (_, Some(b), _, _) => Some(format!("must be ≤ {b}")),
        }
    }
}

/// Why [`Model::simulate`] did not finish.
#[derive(Debug)]
pub enum ModelRunError {
    /// The model is invalid.
    Model(Box<Diagnostic>),
    /// The run could not start (options, columns).
    Run(Box<phs_solvers::SolverError>),
    /// The run failed; what it computed is inside.
    Failed(Box<phs_solvers::SimulationFailure>),
}

impl std::fmt::Display for ModelRunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelRunError::Model(d) => write!(f, "{d}"),
            ModelRunError::Run(e) => write!(f, "{e}"),
            ModelRunError::Failed(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ModelRunError {}

fn unknown_parameter<'a>(name: &str, owner: &str, known: impl Iterator<Item = &'a String> + Clone) -> String {
    let hint = did_you_mean(name, known.clone().map(String::as_str));
    let list: Vec<&str> = known.map(String::as_str).collect();
    format!(
        "{owner} has no parameter '{name}'{hint}; its parameters: {}",
        if list.is_empty() { "none".to_owned() } else { list.join(", ") }
    )
}

impl Model {
    /// An empty model (for building in Rust).
    pub fn new(name: &str) -> Self {
        Self { name: Some(name.to_owned()), file: "<rust>".into(), ..Self::default() }
    }
    /// Adds a parameter.
    pub fn parameter(mut self, name: &str, value: f64) -> Self {
        self.parameters.insert(name.to_owned(), value);
        self
    }
    /// Adds an element with its fields.
    pub fn element(mut self, name: &str, kind: &str, fields: &[(&str, Value)]) -> Self {
        self.elements.push(ElementDef {
            name: Name::new(name),
            kind: Name::new(kind),
            fields: fields.iter().map(|(k, v)| (Name::new(k), v.clone())).collect(),
            spans: Spans::default(),
        });
        self
    }
    /// Adds a bond.
    pub fn bond(mut self, from: &str, to: &str) -> Self {
        self.bonds.push(Connection { from: from.into(), to: to.into(), from_span: 0..0, to_span: 0..0 });
        self
    }
    /// Adds a signal link.
    pub fn link(mut self, from: &str, to: &str) -> Self {
        self.links.push(Connection { from: from.into(), to: to.into(), from_span: 0..0, to_span: 0..0 });
        self
    }
    /// Adds a subsystem definition.
    pub fn subsystem(mut self, name: &str, model: Model) -> Self {
        self.subsystems.push((name.to_owned(), Arc::new(model)));
        self
    }
    /// Sets the simulation settings.
    pub fn simulation(mut self, sim: SimulationDef) -> Self {
        self.simulation = Some(sim);
        self
    }

    /// Parses a model from TOML text; `file` names it in diagnostics and anchors relative
    /// `file = "…"` subsystem paths (its directory).
    pub fn from_toml(src: &str, file: &str) -> Result<Self, Box<Diagnostic>> {
        parse::parse(src, file).map_err(Box::new)
    }

    /// Reads and parses a model file and the subsystem files it includes.
    ///
    /// Refuses what is not a regular file (a directory, a device, a FIFO), files larger than
    /// [`MAX_MODEL_BYTES`] and text that is not UTF-8; the messages name the path.
    pub fn from_file(path: &Path) -> Result<Self, Box<Diagnostic>> {
        parse::load(path).map_err(Box::new)
    }

    /// Every file the model was read from: its own (when it came from
    /// [`from_file`](Self::from_file)) and every subsystem file it includes, directly or not,
    /// each once, as canonical paths, in the order they were first included. Empty for a model
    /// built in Rust or parsed from text that includes no file.
    pub fn sources(&self) -> Vec<PathBuf> {
        fn walk<'a>(
            m: &'a Model,
            seen: &mut HashSet<*const Model>,
            paths: &mut HashSet<&'a Path>,
            out: &mut Vec<PathBuf>,
        ) {
            if let Some(p) = &m.path
                && paths.insert(p.as_path())
            {
                out.push(p.clone());
            }
            for (_, s) in &m.subsystems {
                if seen.insert(Arc::as_ptr(s)) {
                    walk(s, seen, paths, out);
                }
            }
        }
        let mut out = Vec::new();
        walk(self, &mut HashSet::new(), &mut HashSet::new(), &mut out);
        out
    }

    /// The bond graph it describes.
    ///
    /// Fails (with a located diagnostic) on a model without elements and on one that would
    /// instantiate more than [`MAX_ELEMENTS`] elements, counted before anything is built.
    pub fn graph(&self) -> Result<phs_core::BondGraph, Box<Diagnostic>> {
        build::check_size(self).map_err(Box::new)?;
        build::graph(self).map_err(Box::new)
    }

    /// Compiles it, with its probes (`[simulation] probes`, and the `columns` that name an
    /// effort or a flow); compiler errors point at the element they name.
    pub fn compile(&self) -> Result<phs_core::Phs, Box<Diagnostic>> {
        self.compile_with_columns(&[])
    }

    /// [`compile`](Self::compile), recording as well the efforts and flows that `columns` (a
    /// run's column selection, such as the command's `--columns`) names: `w.flow` is a
    /// 1-junction's common flow, `n.effort` a 0-junction's common effort, `lever.flow.1` the
    /// flow at a port. Other names are left to the run's column check.
    pub fn compile_with_columns(&self, columns: &[String]) -> Result<phs_core::Phs, Box<Diagnostic>> {
        let mut g = self.graph()?;
        build::probes::add_probes(self, &mut g, columns).map_err(Box::new)?;
        let mode = self
            .simulation
            .as_ref()
            .and_then(|s| s.constraints.as_deref())
            .and_then(phs_core::ConstraintMode::from_name)
            .unwrap_or_default();
        phs_core::compile_with(&g, mode).map_err(|e| Box::new(build::locate(self, &e)))
    }

    /// The model as TOML text (reads back to an equal model), with the values [`set`](Self::set)
    /// gave written in: an element's field as the field, an instance's parameter in its
    /// `params`. A value set deeper, inside a part's own instances or elements
    /// (`ctrl.inner.k`), has no place in a model file: a comment at the top names it.
    ///
    /// Subsystem definitions are written inline, so a definition shared under several names
    /// (one file included as two subsystems) is written once per name, at every level.
    pub fn to_toml(&self) -> String {
        write::to_toml(self)
    }

    /// The simulation options from `[simulation]` (defaults where absent).
    pub fn simulation_options(&self) -> Result<phs_solvers::SimulationOptions, Box<Diagnostic>> {
        build::simulation_options(self).map_err(Box::new)
    }

    /// Sets a parameter from outside (`phs … --set NAME=VALUE`): `NAME` is a parameter of the
    /// model, `part.NAME` one of the instance `part` (any depth: `outer.inner.NAME`), and
    /// `element.FIELD` a numeric field of an element (`spring.stiffness`, or
    /// `ctrl.energy_limit` of a built-in controller; inside parts too: `part.spring.stiffness`).
    /// The value wins over the file's, and over the instance's `params`. An unknown name is an
    /// error that lists what there is.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err(format!("{name} = {value}: not a finite number"));
        }
        let (path, param) = match name.rsplit_once('.') {
            Some((p, n)) => (Some(p), n),
            None => (None, name),
        };
        let Some(path) = path else {
            if let Some((_, text)) = self.derived.iter().find(|(n, _)| n == param) {
                return Err(format!("{param} = \"{text}\" is derived from other parameters: set those instead"));
            }
            if let Some(why) = self.parameter_info.get(param).and_then(|i| i.violation(value)) {
                return Err(format!("{param} = {value}: {why} (its declaration's bounds)"));
            }
            return match self.parameters.get_mut(param) {
                Some(v) => {
                    *v = value;
                    Ok(())
                }
                None => Err(unknown_parameter(param, "the model", self.parameters.keys())),
            };
        };
        // walk the instance path through the definitions; the last step may also be an element
        // that is not a part, whose numeric field is then set (`spring.stiffness`,
        // `ctrl.energy_limit` for a built-in controller)
        let steps: Vec<&str> = path.split('.').collect();
        let mut def: &Model = self;
        for (k, inst) in steps.iter().enumerate() {
            let Some(el) = def.elements.iter().find(|e| e.name == *inst) else {
                let names: Vec<&str> = def.elements.iter().map(|e| e.name.as_str()).collect();
                let hint = did_you_mean(inst, names.iter().copied());
                return Err(format!("no element or part instance '{inst}'{hint}"));
            };
            if el.kind != "subsystem" {
                if let Some(next) = steps.get(k + 1) {
                    return Err(format!("'{inst}' is a {} element, not a part: it has no '{next}'", el.kind));
                }
                let fields = types::find(&el.kind).map(TypeDecl::field_names).unwrap_or_default();
                if let Some(Value::Array(_) | Value::Table(_)) = el.fields.get(param) {
                    return Err(format!(
                        "element '{path}' ({}): '{param}' is a list or a table in the file, and a value set from \
                         outside is one number: change it in the file",
                        el.kind
                    ));
                }
                if !fields.contains(&param) {
                    let hint = did_you_mean(param, fields.iter().copied());
                    return Err(format!(
                        "element '{path}' ({}) has no field '{param}'{hint}; its fields: {}",
                        el.kind,
                        if fields.is_empty() { "none".to_owned() } else { fields.join(", ") }
                    ));
                }
                self.overrides.entry(path.to_owned()).or_default().insert(param.to_owned(), value);
                return Ok(());
            }
            let of = match el.fields.get("of") {
                Some(Value::Text(of)) => of.as_str(),
                _ => return Err(format!("instance '{inst}' names no definition (`of`)")),
            };
            def = def
                .subsystems
                .iter()
                .find(|(n, _)| n == of)
                .map(|(_, d)| d.as_ref())
                .ok_or_else(|| format!("no subsystem definition '{of}'"))?;
        }
        if let Some((_, text)) = def.derived.iter().find(|(n, _)| n == param) {
            return Err(format!(
                "{path}.{param} = \"{text}\" is derived from the part's other parameters: set those instead"
            ));
        }
        if !def.parameters.contains_key(param) {
            return Err(unknown_parameter(param, &format!("part '{path}'"), def.parameters.keys()));
        }
        if let Some(why) = def.parameter_info.get(param).and_then(|i| i.violation(value)) {
            return Err(format!("{path}.{param} = {value}: {why} (the part's declaration)"));
        }
        self.overrides.entry(path.to_owned()).or_default().insert(param.to_owned(), value);
        Ok(())
    }

    /// Runs the model with its own `[simulation]` settings (for tests and scripts): builds,
    /// compiles and simulates, keeping every column in memory.
    pub fn simulate(&self) -> Result<phs_solvers::SimulationResult, ModelRunError> {
        let sys = self.compile().map_err(ModelRunError::Model)?;
        let opts = self.simulation_options().map_err(ModelRunError::Model)?;
        let columns = match self.simulation.as_ref().and_then(|s| s.columns.as_ref()) {
            Some(c) => phs_solvers::Columns::Only(c.clone()),
            None => phs_solvers::Columns::All,
        };
        self.block_clock(&sys, &opts).map_err(ModelRunError::Model)?;
        let sim = phs_solvers::Simulation::with_columns(&sys, &sys.initial_state(), opts, &columns)
            .map_err(|e| ModelRunError::Run(Box::new(e)))?;
        sim.run().map_err(ModelRunError::Failed)
    }

    /// Every block's sample period for a run of `sys` with `opts`: a block's `rate` whose
    /// period is not a whole number of steps is reported at that field, naming the block.
    pub fn block_clock(
        &self,
        sys: &phs_core::Phs,
        opts: &phs_solvers::SimulationOptions,
    ) -> Result<phs_solvers::BlockClock, Box<Diagnostic>> {
        build::block_clock(self, sys, opts).map_err(Box::new)
    }

    /// A located diagnostic for a solver error that names a part of this model (a bad block
    /// rate, a start that violates an element's constraint, an integrator of the file's that
    /// does not solve constraints), `None` for other errors.
    pub fn locate_solver_error(&self, e: &phs_solvers::SolverError, dt: f64) -> Option<Diagnostic> {
        match e {
            phs_solvers::SolverError::InvalidBlockRate { block, rate, .. } => {
                Some(build::block_rate_diag(self, block, *rate, dt, e))
            }
            // at the element whose constraint the start violates
            phs_solvers::SolverError::InconsistentStart { source } => Some(build::locate(self, source)),
            // at the integrator the file asks for (a method from the command line is no place in it)
            phs_solvers::SolverError::ConstraintsNeedMethod { .. } => {
                self.simulation_diag("integrator", &e.to_string())
            }
            _ => None,
        }
    }

    /// [`locate_solver_error`](Self::locate_solver_error) for a controller's run, whose steps
    /// are its ticks at `tick_rate` Hz: a block rate the ticks do not divide is said in ticks.
    pub fn locate_tick_error(&self, e: &phs_solvers::SolverError, tick_rate: f64) -> Option<Diagnostic> {
        match e {
            phs_solvers::SolverError::InvalidBlockRate { block, rate, .. } => {
                Some(build::block_rate_at_ticks(self, block, *rate, tick_rate, e))
            }
            _ => self.locate_solver_error(e, 1.0 / tick_rate),
        }
    }

    /// A diagnostic at the value of `key` in `[simulation]` (`None` when the file has none).
    pub fn simulation_diag(&self, key: &str, message: &str) -> Option<Diagnostic> {
        let span = self.simulation.as_ref()?.spans.get(key)?;
        Some(self.diag(span, message))
    }

    /// A diagnostic at the element `element` (`ctrl.spring`: at its instance `ctrl`).
    pub fn element_diag(&self, element: &str, message: impl Into<String>) -> Diagnostic {
        self.diag(&build::top_element(self, Some(element)).1, message)
    }

    pub(crate) fn diag(&self, span: &Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::at(&self.file, &self.src, span.clone(), message)
    }
}
