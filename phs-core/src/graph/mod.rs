//! The model graph: elements and junctions joined by power bonds and signal links.
//!
//! [`BondGraph`] is a builder over a petgraph `StableDiGraph`, hidden behind the id newtypes
//! [`ElementId`], [`BondId`] and [`PortRef`]. A bond's direction is the direction of positive
//! power (the half arrow); a signal link carries a measured quantity into a block input or a
//! block output into a modulation input. Every `add_*`, [`bond`](BondGraph::bond) and
//! [`link`](BondGraph::link) call checks what it can (unique names, port counts and kinds) and
//! returns a `Result`; what needs the whole graph (dangling ports, causality) is checked by the
//! compiler. [`add_all`](BondGraph::add_all) adds many elements with one check of their names,
//! the way to build a large generated model.
//!
//! A graph with [`add_port`](BondGraph::add_port) nodes can be placed in another graph as one
//! element ([`add_subsystem`](BondGraph::add_subsystem)), to any depth; names inside it become
//! hierarchical (`controller.tank`).

mod flatten;
mod ids;
mod query;

pub use ids::Quantity;
pub use ids::{BondId, BondInfo, ElementId, LinkInfo, Measure, PortRef};

pub(crate) use flatten::{FlatKind, FlatModel, FlatQuantity, flatten};

use std::sync::Arc;

use petgraph::Direction;
use petgraph::stable_graph::{NodeIndex, StableDiGraph};
use petgraph::visit::{EdgeRef, IntoEdgeReferences};

use crate::direct::DirectPhs;
use crate::element::{Element, ElementKind, IntoElement, JunctionKind, PortCount, Variable};
use crate::error::{PhsError, Result};
use crate::name::Name;
use crate::name::table::{NameTable, Probe};
use crate::signal::{SignalBlock, SignalDirection};

#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub name: Name,
    pub element: Element,
    /// The next free port of a junction (one past the highest port bonded), so that bonding a
    /// junction costs O(1), not a scan of its bonds: a star of 10⁵ springs builds in linear time.
    pub next_port: usize,
}

#[derive(Debug, Clone)]
pub(crate) enum Edge {
    Bond { from_port: usize, to_port: usize, order: usize },
    Signal { quantity: LinkQuantity, input: usize, order: usize },
}

/// A resolved signal-link source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LinkQuantity {
    State(usize),
    Effort(Option<usize>),
    Flow(Option<usize>),
    Output(usize),
}

/// A bond graph under construction. Cheap to clone (elements are shared `Arc`s).
#[derive(Debug, Clone, Default)]
pub struct BondGraph {
    graph: StableDiGraph<Node, Edge>,
    /// name → node, keyed by the nodes' own names (no second copy of each name)
    names: NameTable,
    order: usize,
}

/// The type name of a free port ([`BondGraph::add_free_port`]).
pub(crate) const FREE_PORT: &str = "free_port";

impl BondGraph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty graph with room for `elements` elements and `connections` bonds and signal
    /// links, so that building a large graph whose size is known never regrows (and copies) its
    /// tables. It only reserves: a graph that outgrows it grows as usual.
    pub fn with_capacity(elements: usize, connections: usize) -> Self {
        Self {
            graph: StableDiGraph::with_capacity(elements, connections),
            names: NameTable::with_capacity(elements),
            order: 0,
        }
    }

    /// Adds an element under a unique name (no `.`, which separates hierarchy levels).
    pub fn add(&mut self, name: &str, element: impl IntoElement) -> Result<ElementId> {
        check_name(name)?;
        let hash = self.names.hash(name);
        let graph = &self.graph;
        let at = match self.names.find_or_slot(hash, |n| graph[node(n)].name == name) {
            Probe::Found(_) => return Err(PhsError::DuplicateName { name: name.to_owned() }),
            Probe::Vacant(at) => at,
        };
        let element = element.into_element();
        let node = self.graph.add_node(Node { name: Name::new(name), element, next_port: 0 });
        self.names.insert_at(at, hash, entry(node));
        Ok(ElementId(node))
    }

    /// Adds many elements at once, in order: what [`add`](Self::add) does for each, with the
    /// names checked in one pass after the elements are in. Returns their ids, in order. On an
    /// invalid or repeated name nothing is added: the first invalid name is reported, or else
    /// the first name that repeats one before it (the later of the two, as `add` would). A
    /// batch holding both reports the invalid name, where one `add` after another would stop
    /// at whichever comes first.
    ///
    /// Prefer it for large generated models: at 10⁶ elements the name table is far larger than
    /// the caches, so `add`, which must answer at once whether its name is new, waits for
    /// memory once per element (building then costs about twice as much per element as at
    /// 10³); checking all names in one loop lets those waits overlap.
    ///
    /// ```
    /// use phs_core::{BondGraph, Element, JunctionKind};
    /// let mut g = BondGraph::new();
    /// let ids = g.add_all((0..3).map(|i| (format!("v{i}"), Element::junction(JunctionKind::One))))?;
    /// g.bond(ids[0], ids[1])?;
    /// assert_eq!(g.id("v2"), Some(ids[2]));
    /// // a repeated name adds nothing
    /// assert!(g.add_all([("w", Element::junction(JunctionKind::One)), ("v1", Element::junction(JunctionKind::Zero))]).is_err());
    /// assert_eq!((g.len(), g.id("w")), (3, None));
    /// # Ok::<(), phs_core::PhsError>(())
    /// ```
    pub fn add_all<S: Into<Name>, E: IntoElement>(
        &mut self,
        elements: impl IntoIterator<Item = (S, E)>,
    ) -> Result<Vec<ElementId>> {
        let elements = elements.into_iter();
        let (lower, _) = elements.size_hint();
        let mut ids = Vec::with_capacity(lower);
        let mut hashes = Vec::with_capacity(lower);
        for (name, element) in elements {
            let name = name.into();
            if let Err(e) = check_name(&name) {
                self.remove_last(&ids);
                return Err(e);
            }
            // hashed now, while the name is in the cache
            hashes.push(self.names.hash(&name));
            let element = element.into_element();
            ids.push(ElementId(self.graph.add_node(Node { name, element, next_port: 0 })));
        }
        let graph = &self.graph;
        let placed =
            self.names.insert_all(&hashes, |k| entry(ids[k].0), |n, k| graph[node(n)].name == graph[ids[k].0].name);
        if let Err((k, _)) = placed {
            let name = self.graph[ids[k].0].name.to_string();
            // the batch's nodes are the last ones, from the first id on
            let first = entry(ids[0].0);
            self.names.retain(|n| n < first);
            self.remove_last(&ids);
            return Err(PhsError::DuplicateName { name });
        }
        Ok(ids)
    }

    /// Removes the nodes just added (no bond touches them yet), last first, so that the graph
    /// hands out the same indices again.
    fn remove_last(&mut self, ids: &[ElementId]) {
        for id in ids.iter().rev() {
            self.graph.remove_node(id.0);
        }
    }

    /// Adds a 0-junction (common effort; the flows sum to zero).
    pub fn add_zero(&mut self, name: &str) -> Result<ElementId> {
        self.add(name, Element::junction(JunctionKind::Zero))
    }

    /// Adds a 1-junction (common flow; the efforts sum to zero).
    pub fn add_one(&mut self, name: &str) -> Result<ElementId> {
        self.add(name, Element::junction(JunctionKind::One))
    }

    /// Adds an exposed port. Inside a subsystem it is where an outer bond attaches; when this
    /// graph is compiled alone it becomes an open input taking `input` (effort or flow) with the
    /// conjugate variable as output. Bond it so that power flows from the port into the graph.
    pub fn add_port(&mut self, name: &str, input: Variable) -> Result<ElementId> {
        self.add(name, Element::new(ElementKind::Port(input), "port"))
    }

    /// Adds a *free* power port of this graph as a part: as [`add_port`](Self::add_port), but
    /// a part whose port is left unbonded outside is not in error: the port then imposes zero
    /// of its `input` variable (no force on a free joint or tip, for `Variable::Effort`).
    /// Compiled on its own, the graph has the port as an input, as any port.
    pub fn add_free_port(&mut self, name: &str, input: Variable) -> Result<ElementId> {
        self.add(name, Element::new(ElementKind::Port(input), FREE_PORT))
    }

    /// Places `graph` here as one element; its ports (in the order they were added) are this
    /// element's ports, also reachable by name with [`port_named`](Self::port_named).
    pub fn add_subsystem(&mut self, name: &str, graph: BondGraph) -> Result<ElementId> {
        self.add(name, Element::new(ElementKind::Subsystem(Arc::new(graph)), "subsystem"))
    }

    /// Adds a signal input of this graph as a part: inside, links read it as `name.value`
    /// (`Measure::output(id, "value")`); outside, the part takes the signal input `name`
    /// (`g.link(…, part, "name")`). Compiled on its own, the graph reads `default` there.
    pub fn add_signal_input(&mut self, name: &str, default: f64) -> Result<ElementId> {
        self.add(name, Element::new(ElementKind::SignalPort(SignalDirection::Input, default), "signal_input"))
    }

    /// Adds a signal output of this graph as a part: inside, link a signal to its input
    /// `value`; outside, the part has the signal output `name` (`Measure::output(part, "name")`),
    /// which is also a trace column `part.name`.
    pub fn add_signal_output(&mut self, name: &str) -> Result<ElementId> {
        self.add(name, Element::new(ElementKind::SignalPort(SignalDirection::Output, 0.0), "signal_output"))
    }

    /// The names of this graph's signal ports of one direction, in the order they were added.
    pub fn signal_ports(&self, direction: SignalDirection) -> Vec<String> {
        self.graph
            .node_indices()
            .filter(|&i| matches!(self.graph[i].element.kind, ElementKind::SignalPort(d, _) if d == direction))
            .map(|i| self.graph[i].name.to_string())
            .collect()
    }

    /// Adds a signal block (computational unit).
    pub fn add_block(&mut self, name: &str, block: impl SignalBlock + 'static) -> Result<ElementId> {
        self.add(name, Element::new(ElementKind::Block(Arc::new(block)), "block"))
    }

    /// Adds a PHS written directly as a multi-port element.
    pub fn add_direct(&mut self, name: &str, phs: DirectPhs) -> Result<ElementId> {
        self.add(name, Element::new(ElementKind::Direct(Arc::new(phs)), "phs"))
    }

    /// Connects two power ports with a bond; positive power flows from `from` to `to`.
    pub fn bond(&mut self, from: impl Into<PortRef>, to: impl Into<PortRef>) -> Result<BondId> {
        let (from, to) = (from.into(), to.into());
        // before the ports are resolved: a bond to itself is the mistake, not the port it reuses
        if from.element == to.element
            && let Some(node) = self.graph.node_weight(from.element.0)
        {
            return Err(PhsError::SelfBond { element: node.name.to_string() });
        }
        let fp = self.resolve_port(from)?;
        let tp = self.resolve_port(to)?;
        self.order += 1;
        let e = self.graph.add_edge(
            from.element.0,
            to.element.0,
            Edge::Bond { from_port: fp, to_port: tp, order: self.order },
        );
        for (n, k) in [(from.element.0, fp), (to.element.0, tp)] {
            let node = &mut self.graph[n];
            node.next_port = node.next_port.max(k + 1);
        }
        Ok(BondId(e))
    }

    /// Port `name` of a subsystem or direct-PHS element.
    pub fn port_named(&self, element: ElementId, name: &str) -> Result<PortRef> {
        let node = self.node(element)?;
        let names = node.element.port_names();
        match names.iter().position(|n| n == name) {
            Some(k) => Ok(element.port(k)),
            None => Err(PhsError::NoSuchPort {
                element: node.name.to_string(),
                port: name.to_owned(),
                available: names.join(", "),
            }),
        }
    }

    /// Links a measured quantity (or a block output) to the input `input` of a block or a
    /// modulated element (`"ratio"` of an MTF, `"value"` of an MSe, ...).
    pub fn link(&mut self, from: Measure, to: ElementId, input: &str) -> Result<()> {
        let src = self.node(from.element)?;
        let quantity = match &from.quantity {
            Quantity::Output(name) => {
                let outs = src.element.readable_outputs();
                match outs.iter().position(|o| o == name) {
                    Some(k) => LinkQuantity::Output(k),
                    None => {
                        return Err(PhsError::NoSuchPort {
                            element: src.name.to_string(),
                            port: format!("output '{name}'"),
                            available: outs.join(", "),
                        });
                    }
                }
            }
            Quantity::State(k) => LinkQuantity::State(*k),
            Quantity::Effort(p) => LinkQuantity::Effort(*p),
            Quantity::Flow(p) => LinkQuantity::Flow(*p),
        };
        let dst = self.node(to)?;
        let inputs = dst.element.signal_inputs();
        let Some(slot) = inputs.iter().position(|i| i == input) else {
            return Err(PhsError::WrongPortKind {
                element: dst.name.to_string(),
                reason: if inputs.is_empty() {
                    format!("it takes no signal input (asked for '{input}')")
                } else {
                    format!("no signal input '{input}' (its inputs: {})", inputs.join(", "))
                },
            });
        };
        let taken = self
            .graph
            .edges_directed(to.0, Direction::Incoming)
            .any(|e| matches!(e.weight(), Edge::Signal { input, .. } if *input == slot));
        if taken {
            return Err(PhsError::InputLinkedTwice { element: dst.name.to_string(), input: input.into() });
        }
        self.order += 1;
        self.graph.add_edge(from.element.0, to.0, Edge::Signal { quantity, input: slot, order: self.order });
        Ok(())
    }

    /// Records a measured effort or flow as a trace column of its own: a 1-junction's common
    /// flow (`Measure::flow(w)` gives the column `w.flow`), a 0-junction's common effort, or the
    /// effort or flow at an element's port (`lever.flow.1`). It adds a [`Probe`](crate::Probe)
    /// block named `w:flow` ([`probe_block_name`](crate::probe_block_name)) fed by the measure; the
    /// compiler refuses, as for any link, a quantity that depends on a resistive element.
    pub fn probe(&mut self, measure: Measure) -> Result<ElementId> {
        let name = self.node(measure.element)?.name.to_string();
        let (what, port) = match measure.quantity {
            Quantity::Effort(p) => ("effort", p),
            Quantity::Flow(p) => ("flow", p),
            Quantity::State(_) | Quantity::Output(_) => {
                return Err(PhsError::WrongPortKind {
                    element: name,
                    reason: "a probe records an effort or a flow (states and signals are trace columns already)".into(),
                });
            }
        };
        let column = match port {
            Some(k) => format!("{name}.{what}.{k}"),
            None => format!("{name}.{what}"),
        };
        self.probe_as(measure, &column)
    }

    /// [`probe`](Self::probe) with the column named `column` (a port named as the user wrote
    /// it, `arm.effort.q1`, rather than by its number).
    pub fn probe_as(&mut self, measure: Measure, column: &str) -> Result<ElementId> {
        let block = self.add_block(&crate::probe_block_name(column), crate::Probe { column: column.to_owned() })?;
        self.link(measure, block, "value")?;
        Ok(block)
    }

    pub(crate) fn raw(&self) -> &StableDiGraph<Node, Edge> {
        &self.graph
    }

    fn node(&self, id: ElementId) -> Result<&Node> {
        self.graph.node_weight(id.0).ok_or_else(|| PhsError::UnknownElement { name: format!("#{}", id.0.index()) })
    }

    /// Checks the port against the element's port count and that it is still free; returns
    /// the port index to record on the bond.
    fn resolve_port(&self, p: PortRef) -> Result<usize> {
        let node = self.node(p.element)?;
        let used = || {
            self.graph
                .edges_directed(p.element.0, Direction::Outgoing)
                .filter_map(|e| match e.weight() {
                    Edge::Bond { from_port, .. } => Some(*from_port),
                    _ => None,
                })
                .chain(self.graph.edges_directed(p.element.0, Direction::Incoming).filter_map(|e| match e.weight() {
                    Edge::Bond { to_port, .. } => Some(*to_port),
                    _ => None,
                }))
        };
        let k = match node.element.power_ports() {
            PortCount::Any => p.port.unwrap_or(node.next_port),
            PortCount::Fixed(0) => {
                return Err(PhsError::WrongPortKind {
                    element: node.name.to_string(),
                    reason: format!("a {} has no power ports; connect it with signal links", node.element.type_name),
                });
            }
            PortCount::Fixed(n) => {
                let k = match p.port {
                    Some(k) => k,
                    None if n == 1 => 0,
                    None => {
                        return Err(PhsError::WrongPortKind {
                            element: node.name.to_string(),
                            reason: format!(
                                "it has {n} power ports ({}); say which one with .port(k)",
                                node.element.port_names().join(", ")
                            ),
                        });
                    }
                };
                if k >= n {
                    return Err(PhsError::NoSuchPort {
                        element: node.name.to_string(),
                        port: k.to_string(),
                        available: node.element.port_names().join(", "),
                    });
                }
                k
            }
        };
        // a junction's automatic port is past every bonded one: free without a scan
        let automatic = matches!(node.element.power_ports(), PortCount::Any) && p.port.is_none();
        if !automatic && used().any(|u| u == k) {
            return Err(self.connected_twice(p.element, k));
        }
        Ok(k)
    }

    fn connected_twice(&self, id: ElementId, port: usize) -> PhsError {
        let other = self
            .graph
            .edges_directed(id.0, Direction::Outgoing)
            .filter(|e| matches!(e.weight(), Edge::Bond { from_port, .. } if *from_port == port))
            .map(|e| e.target())
            .chain(
                self.graph
                    .edges_directed(id.0, Direction::Incoming)
                    .filter(|e| matches!(e.weight(), Edge::Bond { to_port, .. } if *to_port == port))
                    .map(|e| e.source()),
            )
            .next()
            .map(|n| self.graph[n].name.to_string())
            .unwrap_or_default();
        let node = &self.graph[id.0];
        let name = node.element.port_names().get(port).filter(|n| n.as_str() != "(any)").cloned();
        PhsError::PortConnectedTwice {
            element: node.name.to_string(),
            port: name.unwrap_or_else(|| port.to_string()),
            other,
        }
    }
}

/// A node's entry in the name table: its index.
fn entry(n: NodeIndex) -> u32 {
    n.index() as u32
}

/// The node of a name-table entry.
fn node(entry: u32) -> NodeIndex {
    NodeIndex::new(entry as usize)
}

fn check_name(name: &str) -> Result<()> {
    let reason = if name.is_empty() {
        "names must not be empty"
    } else if name.contains('.') {
        "'.' separates hierarchy levels and cannot appear in a name"
    } else if name.chars().any(char::is_whitespace) {
        "names must not contain white space"
    } else {
        return Ok(());
    };
    Err(PhsError::InvalidName { name: name.to_owned(), reason: reason.into() })
}

#[cfg(test)]
mod tests;
