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
//! * [`svg`], [`dot`]: the two outputs. SVG needs nothing installed; DOT is for Graphviz users.
//!
//! The causal strokes come from [`phs_core::causality`], which runs the compiler's assignment
//! without stopping at the first problem: a model that does not compile because of its
//! causality is still drawn, with the culprit in red and the messages as a caption.
//!
//! ```
//! use phs::prelude::*;
//! use phs::draw::{DrawOptions, svg};
//! let mut g = BondGraph::new();
//! let v = g.add_one("v")?;
//! let mass = g.add("mass", Mass::new(1.0))?;
//! let spring = g.add("spring", Spring::new(4.0))?;
//! g.bond(v, mass)?;
//! g.bond(v, spring)?;
//! let causality = phs::core::causality(&g)?;
//! let picture = svg("oscillator", &g, Some(&causality), &DrawOptions::default());
//! assert!(picture.contains(">I: mass</text>") && picture.contains(r#"class="causal-stroke""#));
//! # Ok::<(), PhsError>(())
//! ```
//!
//! Expanding parts into clusters (a later `--expand`) fits here as a [`notation::Glyph`] that
//! holds the part's own [`Diagram`], laid out by the same [`layout::layout`] and placed as a
//! block of cells.

pub mod dot;
pub mod layout;
pub mod notation;
pub mod svg;

use std::collections::BTreeMap;

use phs_core::{BondGraph, CausalityReport, ElementKind};

use crate::model::Model;

pub use notation::Diagram;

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
}

impl DrawOptions {
    /// Fills [`types`](Self::types) with the model file's type of each part and block of
    /// `graph` (built from `model`).
    pub fn with_types_of(mut self, model: &Model, graph: &BondGraph) -> Self {
        for (_, name, el) in graph.elements() {
            if matches!(el.kind, ElementKind::Subsystem(_) | ElementKind::Block(_))
                && let Some(def) = model.elements.iter().find(|d| d.name == name)
            {
                self.types.insert(name.to_owned(), def.kind.clone());
            }
        }
        self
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
