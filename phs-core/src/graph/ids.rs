//! The graph's handles (element, bond, port), what a signal link measures, and the views of
//! bonds and links the graph gives out.

use petgraph::stable_graph::{EdgeIndex, NodeIndex};

/// Handle of an element (or junction, port, subsystem, block) in one [`BondGraph`](crate::BondGraph).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ElementId(pub(crate) NodeIndex);

/// Handle of a power bond in one [`BondGraph`](crate::BondGraph).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BondId(pub(crate) EdgeIndex);

/// A power port of an element: the element and the port index (`None`: the only port, or the
/// next free port of a junction).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PortRef {
    /// The element.
    pub element: ElementId,
    /// The port index, if the element has several.
    pub port: Option<usize>,
}

impl ElementId {
    /// The element's position in its graph: the graph's elements are numbered 0, 1, 2, … in
    /// the order they were added (a failed `add` takes no number).
    pub fn index(self) -> usize {
        self.0.index()
    }

    /// Port `k` of this element (0-based; a TF's input is 0, its output 1).
    pub fn port(self, k: usize) -> PortRef {
        PortRef { element: self, port: Some(k) }
    }
}

impl From<ElementId> for PortRef {
    fn from(element: ElementId) -> Self {
        PortRef { element, port: None }
    }
}

/// A measurable quantity of an element, the source of a signal link.
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    /// The element measured (or the block whose output is read).
    pub element: ElementId,
    /// What is measured.
    pub quantity: Quantity,
}

/// What a [`Measure`] reads.
#[derive(Debug, Clone, PartialEq)]
pub enum Quantity {
    /// The `k`-th state of a storage (0 for a one-port) or of a direct PHS.
    State(usize),
    /// The effort at a port (`None`: the only port, or a 0-junction's common effort).
    Effort(Option<usize>),
    /// The flow into the element at a port (`None`: the only port, or a 1-junction's common flow).
    Flow(Option<usize>),
    /// A block's output, by name.
    Output(String),
}

impl Measure {
    /// The state of a storage element.
    pub fn state(element: ElementId) -> Self {
        Self { element, quantity: Quantity::State(0) }
    }
    /// The `k`-th state of a direct PHS element.
    pub fn state_k(element: ElementId, k: usize) -> Self {
        Self { element, quantity: Quantity::State(k) }
    }
    /// The effort of a one-port, or a 0-junction's common effort.
    pub fn effort(element: ElementId) -> Self {
        Self { element, quantity: Quantity::Effort(None) }
    }
    /// The flow into a one-port, or a 1-junction's common flow (a velocity sensor).
    pub fn flow(element: ElementId) -> Self {
        Self { element, quantity: Quantity::Flow(None) }
    }
    /// The effort at port `k`.
    pub fn effort_at(element: ElementId, k: usize) -> Self {
        Self { element, quantity: Quantity::Effort(Some(k)) }
    }
    /// The flow into the element at port `k`.
    pub fn flow_at(element: ElementId, k: usize) -> Self {
        Self { element, quantity: Quantity::Flow(Some(k)) }
    }
    /// The output `name` of a signal block.
    pub fn output(block: ElementId, name: &str) -> Self {
        Self { element: block, quantity: Quantity::Output(name.to_owned()) }
    }
}

/// A bond as seen from outside: its ends and ports.
#[derive(Debug, Clone, PartialEq)]
pub struct BondInfo {
    /// The bond.
    pub id: BondId,
    /// Element at the tail (power leaves it).
    pub from: ElementId,
    /// Port at the tail.
    pub from_port: usize,
    /// Element at the head (power enters it).
    pub to: ElementId,
    /// Port at the head.
    pub to_port: usize,
}

/// A signal link as seen from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInfo {
    /// The measured element or the block.
    pub from: ElementId,
    /// What is measured (`state 0`, `flow`, or the block output's name).
    pub quantity: String,
    /// The element or block fed.
    pub to: ElementId,
    /// The input's name.
    pub input: String,
}
