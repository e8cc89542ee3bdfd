//! Bond-graph drawings as the textbooks draw them (Karnopp, Margolis and Rosenberg; 20-sim):
//! `I: mass`, `C: spring`, `0`/`1` junctions, half-arrow bonds in the direction of power, the
//! causal stroke at the end that receives the effort, modulating signals as full arrows, parts
//! as boxes with their ports named.
//!
//! ```text
//! BondGraph + CausalityReport ──notation──► Diagram ──layout──► Layout ──svg──► SVG
//!                                                    └──────────────dot──► Graphviz DOT
//! ```
//!
//! * [`notation`]: what each node and bond looks like ([`Diagram`]);
//! * [`layout`]: where it goes (a grid layout of our own; the module says why);
//! * [`svg()`], [`dot()`]: the two outputs. SVG needs nothing installed; DOT is for Graphviz users.
//!
//! The causal strokes come from [`phs_core::causality`], which runs the compiler's assignment
//! without stopping at the first problem: a model that does not compile because of its
//! causality is still drawn, with the culprit in red and the messages as a caption.
//!
//! ```
//! use phs_core::{BondGraph, PhsError};
//! use phs_draw::{DrawOptions, svg};
//! use phs_elements::{Mass, Spring};
//! let mut g = BondGraph::new();
//! let v = g.add_one("v")?;
//! let mass = g.add("mass", Mass::new(1.0))?;
//! let spring = g.add("spring", Spring::new(4.0))?;
//! g.bond(v, mass)?;
//! g.bond(v, spring)?;
//! let causality = phs_core::causality(&g)?;
//! let picture = svg("oscillator", &g, Some(&causality), &DrawOptions::default());
//! assert!(picture.contains(">I: mass</text>") && picture.contains(r#"class="causal-stroke""#));
//! # Ok::<(), PhsError>(())
//! ```
//!
//! Parts expanded into clusters ([`DrawOptions::expand`], `phs graph --expand`) are a
//! [`notation::Glyph::Cluster`] node holding the part's own [`Diagram`] (its nodes named by
//! path, `ctrl.v`), laid out by the same [`layout::layout`] and placed as one (large) cell;
//! its ports sit on the frame on the side of their outer neighbour, the inside mirrored so that
//! the first one is on that half. Built-in parts (`energy_tank_controller`) are subsystems too
//! and expand like file parts. Inner strokes come from [`phs_core::CausalityReport::part`].

#![forbid(unsafe_code)]

pub mod dot;
pub mod layout;
pub mod notation;
pub mod plot;
pub mod svg;

use std::collections::BTreeMap;

use phs_core::{BondGraph, CausalityReport, ElementKind};

use phs_model::Model;

pub use notation::{Diagram, Expand};

/// What to show besides the elements and bonds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrawOptions {
    /// Number the bonds (1, 2, … in the order they were made).
    pub numbers: bool,
    /// Name the junctions under their `0`/`1`.
    pub names: bool,
    /// Annotate each bond with its effort and flow (`e₃`, `f₃`, by bond number).
    pub annotate: bool,
    /// Type names shown under the names of boxes (parts, blocks), by element name; the
    /// `phs` command fills it from the model file (`energy_tank_controller`).
    pub types: BTreeMap<String, String>,
    /// Which parts are drawn as clusters of their own bond graph (`--expand`).
    pub expand: Expand,
}

impl DrawOptions {
    /// Fills [`types`](Self::types) with the model file's type of each part and block of
    /// `graph` (built from `model`), by path (`ctrl`, `ctrl.law`): a built-in part by its type
    /// (`energy_tank_controller`), a part defined in the model or a file by its definition's
    /// name (`impedance`), the parts inside parts likewise.
    pub fn with_types_of(mut self, model: &Model, graph: &BondGraph) -> Self {
        fill_types(&mut self.types, "", model, graph);
        self
    }
}

fn fill_types(types: &mut BTreeMap<String, String>, prefix: &str, model: &Model, graph: &BondGraph) {
    // only parts and blocks are named by type; the definitions by name, looked up once (a
    // search per element was quadratic in the model's size)
    let defs: std::collections::HashMap<&str, &phs_model::ElementDef> =
        model.elements.iter().map(|d| (d.name.as_str(), d)).collect();
    for (_, name, el) in graph.elements() {
        if !matches!(el.kind, ElementKind::Subsystem(_) | ElementKind::Block(_)) {
            continue;
        }
        let Some(def) = defs.get(name).copied() else { continue };
        let path = format!("{prefix}{name}");
        match &el.kind {
            ElementKind::Subsystem(sub) => {
                let of = match def.fields.get("of") {
                    Some(phs_model::Value::Text(t)) if def.kind == "subsystem" => Some(t.as_str()),
                    _ => None,
                };
                types.insert(path.clone(), of.unwrap_or(&def.kind).to_owned());
                if let Some(inner) = of.and_then(|of| model.subsystems.iter().find(|(n, _)| n == of)) {
                    fill_types(types, &format!("{path}."), &inner.1, sub);
                }
            }
            ElementKind::Block(_) => {
                types.insert(path, def.kind.to_string());
            }
            _ => {}
        }
    }
}

/// The SVG drawing of `graph` with the causal strokes of `causality` (none if `None`).
pub fn svg(title: &str, graph: &BondGraph, causality: Option<&CausalityReport>, opts: &DrawOptions) -> String {
    let d = Diagram::new(title, graph, causality, opts);
    svg::render(&d, &layout::layout(&d))
}

/// The Graphviz DOT text of `graph` with the causal strokes of `causality` (none if `None`).
pub fn dot(title: &str, graph: &BondGraph, causality: Option<&CausalityReport>, opts: &DrawOptions) -> String {
    dot::render(&Diagram::new(title, graph, causality, opts))
}
