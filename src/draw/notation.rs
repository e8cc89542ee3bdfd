//! Textbook notation: what each node and bond of a [`BondGraph`] looks like, independent of
//! where it is placed and of the output format.
//!
//! Labels follow Karnopp, Margolis and Rosenberg: `I: mass`, `C: spring`, `R: damper`,
//! `Se: force`, `Sf`, `TF`, `GY`, the modulated `MTF`, `MGY`, `MSe`, `MSf` (and `MR` for a
//! resistor with a modulation input); junctions are `0` and `1`. Parts (subsystems), signal
//! blocks and PHS written as matrices are boxes.

use phs_core::{
    BondEnd, BondGraph, CausalityReport, Drive, ElementId, ElementKind, JunctionKind, Ratio, StorageKind, Variable,
};

use super::DrawOptions;

/// How a node is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Glyph {
    /// A one-port or two-port written as text (`I: mass`, `TF: lever`).
    Symbol,
    /// A `0` or `1` junction (its name on a second, smaller line with `--names`).
    Junction,
    /// A box: a part (subsystem), a signal block or a PHS written as matrices; its ports are
    /// named at the ends of the bonds that meet it.
    Box,
}

/// A node of the drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The element in the graph.
    pub id: ElementId,
    /// Its name in the graph.
    pub name: String,
    /// How it is drawn.
    pub glyph: Glyph,
    /// The label, line by line (the first is the main one).
    pub lines: Vec<String>,
    /// The culprit of a causal problem (drawn highlighted).
    pub culprit: bool,
}

/// A power bond of the drawing: a half arrow in the direction of power.
#[derive(Debug, Clone, PartialEq)]
pub struct Bond {
    /// Index of the tail node (power leaves it) in [`Diagram::nodes`].
    pub from: usize,
    /// Index of the head node (power enters it).
    pub to: usize,
    /// The bond's number (1-based, in the order the bonds were made).
    pub number: usize,
    /// The end with the causal stroke (it receives the effort); `None` when causality is
    /// unknown or undecided.
    pub stroke: Option<BondEnd>,
    /// Port label at the tail (a part's port name, a two-port's port number where the power
    /// direction does not tell it).
    pub tail_port: Option<String>,
    /// Port label at the head.
    pub head_port: Option<String>,
    /// Effort and flow names (with `--annotate`): `e₃`, `f₃`.
    pub annotation: Option<(String, String)>,
    /// On a causal problem: its stroke is undecided or its element is the culprit.
    pub culprit: bool,
}

/// A signal link: a full arrow from the measured element or block to the input it feeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// Index of the source node.
    pub from: usize,
    /// Index of the node fed.
    pub to: usize,
    /// `quantity → input`.
    pub label: String,
}

/// Everything a renderer needs, in graph order.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagram {
    /// The model's name.
    pub title: String,
    /// Nodes, in the graph's insertion order.
    pub nodes: Vec<Node>,
    /// Bonds, in the order they were made.
    pub bonds: Vec<Bond>,
    /// Signal links.
    pub signals: Vec<Signal>,
    /// Messages of the causal problems (drawn as a caption), or why causality is not shown.
    pub problems: Vec<String>,
    /// Whether the bonds carry numbers (`--numbers`).
    pub numbers: bool,
}

/// The textbook symbol of an element (`None` for boxes).
pub fn symbol(kind: &ElementKind, modulated: bool) -> Option<&'static str> {
    Some(match kind {
        ElementKind::Storage(s) => match s.kind {
            StorageKind::C => "C",
            StorageKind::I => "I",
        },
        ElementKind::Resistor(_) if modulated => "MR",
        ElementKind::Resistor(_) => "R",
        ElementKind::Source(s) => match (s.kind, &s.drive) {
            (Variable::Effort, Drive::Signal) => "MSe",
            (Variable::Flow, Drive::Signal) => "MSf",
            (Variable::Effort, _) => "Se",
            (Variable::Flow, _) => "Sf",
        },
        ElementKind::Transformer(Ratio::Signal) => "MTF",
        ElementKind::Transformer(_) => "TF",
        ElementKind::Gyrator(Ratio::Signal) => "MGY",
        ElementKind::Gyrator(_) => "GY",
        ElementKind::Junction(JunctionKind::Zero) => "0",
        ElementKind::Junction(JunctionKind::One) => "1",
        ElementKind::Port(Variable::Effort) => "port e",
        ElementKind::Port(Variable::Flow) => "port f",
        _ => return None,
    })
}

/// Digits as Unicode subscripts (`12` → `₁₂`).
fn subscript(n: usize) -> String {
    n.to_string().chars().map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c)).collect()
}

/// The top-level element that a (hierarchical) name belongs to.
fn top_level(name: &str) -> &str {
    name.split('.').next().unwrap_or(name)
}

impl Diagram {
    /// The drawing of `graph`, with the causal strokes of `causality` (none if `None`).
    pub fn new(title: &str, graph: &BondGraph, causality: Option<&CausalityReport>, opts: &DrawOptions) -> Self {
        let culprits: Vec<&str> =
            causality.map(|c| c.problems.iter().map(|p| top_level(&p.culprit)).collect()).unwrap_or_default();
        // (culprit, involved) pairs: the bonds between them are part of the problem
        let pairs: Vec<(&str, &str)> = causality
            .map(|c| {
                c.problems
                    .iter()
                    .flat_map(|p| p.involved.iter().map(move |i| (top_level(&p.culprit), top_level(i))))
                    .collect()
            })
            .unwrap_or_default();
        let ids: Vec<ElementId> = graph.elements().map(|(id, _, _)| id).collect();
        let index = |id: ElementId| ids.iter().position(|&i| i == id).unwrap_or(0);
        let nodes: Vec<Node> = graph
            .elements()
            .map(|(id, name, el)| {
                let modulated = !el.signal_inputs().is_empty();
                let (glyph, lines) = match (&el.kind, symbol(&el.kind, modulated)) {
                    (ElementKind::Junction(_), Some(s)) => {
                        let mut l = vec![s.to_owned()];
                        if opts.names {
                            l.push(name.to_owned());
                        }
                        (Glyph::Junction, l)
                    }
                    (_, Some(s)) => (Glyph::Symbol, vec![format!("{s}: {name}")]),
                    (kind, None) => {
                        let mut l = vec![name.to_owned()];
                        let what = opts.types.get(name).cloned().or_else(|| match kind {
                            ElementKind::Direct(_) => Some("PHS".to_owned()),
                            ElementKind::Block(_) => Some("block".to_owned()),
                            ElementKind::Subsystem(_) => Some("part".to_owned()),
                            _ => None,
                        });
                        l.extend(what);
                        (Glyph::Box, l)
                    }
                };
                Node { id, name: name.to_owned(), glyph, lines, culprit: culprits.contains(&name) }
            })
            .collect();
        let infos = graph.bonds();
        let bonds = infos
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let (from, to) = (index(b.from), index(b.to));
                let stroke = causality.and_then(|c| c.bond(b.id)).and_then(|c| c.stroke);
                let port = |id: ElementId, p: usize| -> Option<String> {
                    let el = graph.element(id)?;
                    match &el.kind {
                        ElementKind::Subsystem(_) | ElementKind::Direct(_) => el.port_names().get(p).cloned(),
                        ElementKind::Transformer(_) | ElementKind::Gyrator(_) => {
                            // the through orientation (power into port 0, out of port 1) is what
                            // the half arrows show; any other needs the numbers
                            let through = infos.iter().any(|o| o.to == id && o.to_port == 0)
                                && infos.iter().any(|o| o.from == id && o.from_port == 1);
                            (!through).then(|| p.to_string())
                        }
                        _ => None,
                    }
                };
                let undecided = causality.is_some_and(|c| !c.problems.is_empty()) && stroke.is_none();
                let on_culprit =
                    |n: usize| nodes[n].culprit && matches!(nodes[n].glyph, Glyph::Symbol) && causality.is_some();
                Bond {
                    from,
                    to,
                    number: k + 1,
                    stroke,
                    tail_port: port(b.from, b.from_port),
                    head_port: port(b.to, b.to_port),
                    annotation: opts
                        .annotate
                        .then(|| (format!("e{}", subscript(k + 1)), format!("f{}", subscript(k + 1)))),
                    culprit: undecided
                        || on_culprit(from)
                        || on_culprit(to)
                        || pairs.iter().any(|&(c, i)| {
                            let (a, b) = (nodes[from].name.as_str(), nodes[to].name.as_str());
                            (a, b) == (c, i) || (b, a) == (c, i)
                        }),
                }
            })
            .collect();
        let signals = graph
            .links()
            .iter()
            .map(|l| Signal { from: index(l.from), to: index(l.to), label: format!("{} → {}", l.quantity, l.input) })
            .collect();
        let problems = causality.map(|c| c.problems.iter().map(|p| p.error.to_string()).collect()).unwrap_or_default();
        Diagram { title: title.to_owned(), nodes, bonds, signals, problems, numbers: opts.numbers }
    }
}
