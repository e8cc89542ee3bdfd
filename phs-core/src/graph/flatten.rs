//! Flattening: subsystems are expanded in place, names become hierarchical.
//!
//! Each exposed port of an embedded subsystem becomes a two-bond 0-junction (`sub.port`), so the
//! orientation of the inner and the outer bond can be chosen freely: the junction's sign rules
//! take care of it. At the top level a port stays an open input of the compiled system.
//!
//! Each signal port of a subsystem becomes a [`SignalRelay`] block (`sub.x_d`, `sub.E_tot`):
//! links from outside to the part's input `x_d` feed the relay, links inside read it; links
//! from the part's output `E_tot` read the relay that the inside feeds. At the top level an
//! input port has nothing to feed it and reads its default.

use std::sync::Arc;

use petgraph::stable_graph::NodeIndex;
use petgraph::visit::{EdgeRef, IntoEdgeReferences, NodeIndexable};

use super::{BondGraph, Edge, LinkQuantity};
use crate::direct::DirectPhs;
use crate::element::{Dissipator, ElementKind, JunctionKind, Ratio, Source, Storage, StorageKind, Variable};
use crate::error::{PhsError, Result};
use crate::name::Name;
use crate::signal::{SignalBlock, SignalDirection, SignalRelay};

/// What a flat node is. The common one-ports borrow their description from the graph (the
/// flat model lives only while the graph is compiled): no copy, and no reference count to
/// raise and lower, per element.
#[derive(Debug, Clone)]
pub(crate) enum FlatKind<'g> {
    /// A storage, its kind copied beside the reference: the passes that only ask whether it
    /// is C or I (causality, the equations) then read no memory of the graph, which at 10⁶
    /// elements is far from the caches by then.
    Storage(StorageKind, &'g Storage),
    Resistor(&'g Dissipator),
    Source(&'g Source),
    Transformer(Ratio),
    Gyrator(Ratio),
    Junction(JunctionKind),
    External(Variable),
    Block(Arc<dyn SignalBlock>),
    Direct(Arc<DirectPhs>),
}

pub(crate) type FlatQuantity = LinkQuantity;

/// A flat node: what it is and where it came from. Its name and its bonds are kept beside the
/// nodes ([`FlatModel::names`], [`FlatModel::bonds_of`]): the compiler's passes read kinds and
/// bonds of every node and names only for messages, so at 10⁶ elements each pass reads 40 bytes
/// a node instead of 140.
#[derive(Debug, Clone)]
pub(crate) struct FlatNode<'g> {
    pub kind: FlatKind<'g>,
    /// For a port junction of a subsystem: (instance name, port name) for messages.
    pub port_of: Option<Box<(String, String)>>,
    /// A free port's junction ([`BondGraph::add_free_port`](crate::BondGraph::add_free_port)):
    /// it may lack its outer bond.
    pub free: bool,
    /// The innermost subsystem instance it was expanded from (an index into
    /// [`FlatModel::instances`]); `None` at the top level. This, not the name, is what the
    /// compiled system's subsystem table is built from.
    pub owner: Option<u32>,
}

/// A bond at a node: the bond's index and the node's port it is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Incidence {
    bond: u32,
    port: u32,
}

impl Incidence {
    pub fn bond(self) -> usize {
        self.bond as usize
    }
    pub fn port(self) -> usize {
        self.port as usize
    }
}

/// A bond between two flat nodes, from `from`'s port `from_port` to `to`'s port `to_port`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FlatBond {
    from: u32,
    from_port: u32,
    to: u32,
    to_port: u32,
}

impl FlatBond {
    fn new(from: usize, from_port: usize, to: usize, to_port: usize) -> Self {
        // saturated: `flatten` reports a model whose indices do not fit
        let ix = |i: usize| u32::try_from(i).unwrap_or(u32::MAX);
        Self { from: ix(from), from_port: ix(from_port), to: ix(to), to_port: ix(to_port) }
    }
    pub fn from(&self) -> usize {
        self.from as usize
    }
    pub fn to(&self) -> usize {
        self.to as usize
    }
}

#[derive(Debug, Clone)]
pub(crate) struct FlatLink {
    pub from: usize,
    pub quantity: FlatQuantity,
    pub to: usize,
    pub input: usize,
}

#[derive(Debug, Clone, Default)]
pub(crate) struct FlatModel<'g> {
    pub nodes: Vec<FlatNode<'g>>,
    /// Each node's hierarchical name (`ctrl.tank`).
    pub names: Vec<Name>,
    /// Every node's bonds, node after node, each node's sorted by port ([`bonds_of`](Self::bonds_of)).
    incidence: Vec<Incidence>,
    /// Node `n`'s bonds are `incidence[incidence_start[n]..incidence_start[n + 1]]`.
    incidence_start: Vec<u32>,
    pub bonds: Vec<FlatBond>,
    pub links: Vec<FlatLink>,
    /// The top-level graph's bonds are `bonds[top_bonds..]`, in the order they were made
    /// (subsystems are flattened first).
    pub top_bonds: usize,
    /// Each embedded subsystem instance (recursively, inner ones first) by its path (`ctrl`,
    /// `ctrl.inner`) with the index of its first own bond: its bonds are
    /// `bonds[start..start + n]` in the order of its [`BondGraph::bonds`].
    pub parts: Vec<(String, usize)>,
    /// Each embedded subsystem instance in the order its expansion began (outer ones before
    /// the ones nested in them): its path and the instance it is nested in.
    pub instances: Vec<(String, Option<u32>)>,
    /// The nodes of the kinds the compiler looks for after its main pass, each list in node
    /// order, so that those passes cost nothing for the nodes they skip (at 10⁶ elements one
    /// pass over every node reads hundreds of megabytes).
    pub special: SpecialNodes,
}

/// See [`FlatModel::special`].
#[derive(Debug, Clone, Default)]
pub(crate) struct SpecialNodes {
    /// Signal blocks (signal-port relays included).
    pub blocks: Vec<usize>,
    /// Direct PHS elements.
    pub directs: Vec<usize>,
    /// Transformers and gyrators, constant or modulated.
    pub two_ports: Vec<usize>,
    /// The port junctions of embedded subsystems (nodes with [`FlatNode::port_of`]).
    pub port_junctions: Vec<usize>,
    /// Sources and open ports (external inputs): the causality they fix comes first.
    pub sources: Vec<usize>,
}

impl FlatModel<'_> {
    /// The bonds of node `n` (bond and port), sorted by port.
    pub fn bonds_of(&self, n: usize) -> &[Incidence] {
        &self.incidence[self.incidence_start[n] as usize..self.incidence_start[n + 1] as usize]
    }
    /// The bond on node `n`'s `k`-th bonded port (in port order).
    pub fn nth_bond(&self, n: usize, k: usize) -> usize {
        self.bonds_of(n)[k].bond()
    }
    /// The bond at `port` of node `n`.
    pub fn bond_at(&self, n: usize, port: usize) -> Option<usize> {
        // sorted by port: a binary search, so a junction of 10⁵ bonds costs O(log n) a lookup
        let bonds = self.bonds_of(n);
        bonds.binary_search_by_key(&port, |i| i.port()).ok().map(|i| bonds[i].bond())
    }
    /// The other end of bond `b` seen from node `n`.
    pub fn other(&self, b: usize, n: usize) -> usize {
        let bond = &self.bonds[b];
        if bond.from() == n { bond.to() } else { bond.from() }
    }
    /// +1 if bond `b` points into node `n`, −1 if it leaves it.
    pub fn sigma(&self, b: usize, n: usize) -> f64 {
        if self.bonds[b].to() == n { 1.0 } else { -1.0 }
    }
}

/// Expands `graph` (and its subsystems, recursively) into a flat model.
pub(crate) fn flatten(graph: &BondGraph) -> Result<FlatModel<'_>> {
    let mut out = FlatModel::default();
    flatten_into(graph, "", None, &mut out)?;
    for (what, count) in [("elements", out.nodes.len()), ("bond ends", 2 * out.bonds.len())] {
        if count >= u32::MAX as usize {
            return Err(PhsError::TooLarge { what: what.into(), count, limit: u32::MAX as usize - 1 });
        }
    }
    out.index_bonds();
    Ok(out)
}

impl FlatModel<'_> {
    /// Builds each node's list of bonds (by counting sort: no allocation per node).
    fn index_bonds(&mut self) {
        let nn = self.nodes.len();
        let mut start = vec![0u32; nn + 1];
        for bond in &self.bonds {
            start[bond.from() + 1] += 1;
            start[bond.to() + 1] += 1;
        }
        for i in 0..nn {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut incidence = vec![Incidence { bond: 0, port: 0 }; start[nn] as usize];
        for (b, bond) in self.bonds.iter().enumerate() {
            let b = b as u32;
            for (end, port) in [(bond.from, bond.from_port), (bond.to, bond.to_port)] {
                incidence[fill[end as usize] as usize] = Incidence { bond: b, port };
                fill[end as usize] += 1;
            }
        }
        for n in 0..nn {
            let list = &mut incidence[start[n] as usize..start[n + 1] as usize];
            if !list.is_sorted_by_key(|i| (i.port, i.bond)) {
                list.sort_unstable_by_key(|i| (i.port, i.bond));
            }
        }
        self.incidence = incidence;
        self.incidence_start = start;
    }

    /// Splits the bond of the one-port storage `storage` with a junction and a multiplier
    /// input (see `compile/multipliers.rs`): a 1-junction and a flow input for a C element (the
    /// flow into the storage becomes an unknown, its effort difference the constraint), a
    /// 0-junction and an effort input for an I element. The bond keeps its orientation
    /// relative to the storage; the input's bond points into the junction. Returns the
    /// input's node.
    pub(crate) fn split_for_multiplier(&mut self, storage: usize) -> usize {
        let FlatKind::Storage(kind, _) = self.nodes[storage].kind else {
            unreachable!("a multiplier splits a storage's bond")
        };
        let b = self.nth_bond(storage, 0);
        let owner = self.nodes[storage].owner;
        let (junction_kind, variable) = match kind {
            StorageKind::C => (JunctionKind::One, Variable::Flow),
            StorageKind::I => (JunctionKind::Zero, Variable::Effort),
        };
        let node = |kind| FlatNode { kind, port_of: None, free: false, owner };
        let j = self.nodes.len();
        self.nodes.push(node(FlatKind::Junction(junction_kind)));
        self.names.push(Name::join(&self.names[storage], "joint"));
        let x = self.nodes.len();
        self.nodes.push(node(FlatKind::External(variable)));
        self.names.push(Name::join(&self.names[storage], "constraint"));
        // the old bond now ends at the junction's port 0; the storage hangs on port 1
        let old = self.bonds[b];
        let into_storage = old.to() == storage;
        self.bonds[b] = if into_storage {
            FlatBond { to: j as u32, to_port: 0, ..old }
        } else {
            FlatBond { from: j as u32, from_port: 0, ..old }
        };
        self.bonds.push(if into_storage { FlatBond::new(j, 1, storage, 0) } else { FlatBond::new(storage, 0, j, 1) });
        self.bonds.push(FlatBond::new(x, 0, j, 2));
        let pos = self.special.sources.partition_point(|&s| s < x);
        self.special.sources.insert(pos, x);
        self.index_bonds();
        x
    }
}

/// Where a flattened subsystem's ports went: its power-port junctions and its signal relays
/// (inputs and outputs in the order of [`BondGraph::signal_ports`]).
#[derive(Debug, Clone, Default)]
struct Boundary {
    ports: Vec<usize>,
    inputs: Vec<usize>,
    /// The defaults of the input ports (read when nothing outside feeds them).
    defaults: Vec<f64>,
    outputs: Vec<usize>,
    /// Each output of each block directly inside, in node order (its flat node, the output's
    /// index): what a link outside reads as `part.block.output`
    /// ([`Element::readable_outputs`](crate::Element::readable_outputs), past the signal ports).
    blocks: Vec<(usize, usize)>,
}

/// Flattens `graph` into `out`; returns its boundary (the flat nodes its ports became).
/// `owner` is the instance `graph` is the inside of (`None` for the top level).
fn flatten_into<'g>(
    graph: &'g BondGraph,
    prefix: &str,
    owner: Option<u32>,
    out: &mut FlatModel<'g>,
) -> Result<Boundary> {
    let top = owner.is_none();
    let g = graph.raw();
    out.nodes.reserve(g.node_count());
    out.names.reserve(g.node_count());
    out.bonds.reserve(g.edge_count());
    let (map, own) = flatten_nodes(graph, prefix, owner, out)?;
    if top {
        out.top_bonds = out.bonds.len();
    } else {
        out.parts.push((prefix.trim_end_matches('.').to_owned(), out.bonds.len()));
    }
    let fed = flatten_edges(graph, prefix, &map, out)?;
    default_unfed_inputs(&map, &fed, out);
    Ok(own)
}

/// A flat node of kind `kind`, from instance `owner`, listed among the nodes the later passes
/// look for; returns its index.
fn push_node<'g>(
    out: &mut FlatModel<'g>,
    owner: Option<u32>,
    name: Name,
    kind: FlatKind<'g>,
    port_of: Option<Box<(String, String)>>,
) -> usize {
    let i = out.nodes.len();
    let special = &mut out.special;
    match kind {
        FlatKind::Block(_) => special.blocks.push(i),
        FlatKind::Direct(_) => special.directs.push(i),
        FlatKind::Transformer(_) | FlatKind::Gyrator(_) => special.two_ports.push(i),
        FlatKind::Source(_) | FlatKind::External(_) => special.sources.push(i),
        _ => {}
    }
    if port_of.is_some() {
        special.port_junctions.push(i);
    }
    out.nodes.push(FlatNode { kind, port_of, owner, free: false });
    out.names.push(name);
    i
}

/// Every node of `graph` into `out` (a subsystem's inside, recursively): what each became, and
/// the graph's own boundary (its ports and signal ports).
fn flatten_nodes<'g>(
    graph: &'g BondGraph,
    prefix: &str,
    owner: Option<u32>,
    out: &mut FlatModel<'g>,
) -> Result<(Vec<Option<Target>>, Boundary)> {
    let top = owner.is_none();
    let g = graph.raw();
    let mut map: Vec<Option<Target>> = vec![None; g.node_bound()];
    let mut own = Boundary::default();
    for idx in g.node_indices() {
        let node = &g[idx];
        // a copy of the graph's name at the top level, inline (no allocation) up to 23 bytes
        let name = if prefix.is_empty() { node.name.clone() } else { Name::concat(&[prefix, &node.name]) };
        let target = match &node.element.kind {
            ElementKind::Subsystem(sub) => {
                out.instances.push((name.to_string(), owner));
                let inst = (out.instances.len() - 1) as u32;
                Target::Part(Box::new(flatten_into(sub, &format!("{name}."), Some(inst), out)?))
            }
            ElementKind::SignalPort(direction, default) => {
                let open = top && *direction == SignalDirection::Input;
                let i = push_node(
                    out,
                    owner,
                    name,
                    FlatKind::Block(Arc::new(SignalRelay { open, default: *default })),
                    None,
                );
                match direction {
                    SignalDirection::Input => {
                        own.inputs.push(i);
                        own.defaults.push(*default);
                    }
                    SignalDirection::Output => own.outputs.push(i),
                }
                Target::Node(i)
            }
            ElementKind::Port(v) => {
                let i = if top {
                    push_node(out, owner, name, FlatKind::External(*v), None)
                } else {
                    let inst = prefix.trim_end_matches('.').to_owned();
                    // a pass-through of two bonds is the same junction of either kind; with its
                    // inner bond alone, a free port's junction sets its input variable to zero: a
                    // 1-junction sums efforts (zero effort), a 0-junction flows (zero flow)
                    let free = node.element.type_name == super::FREE_PORT;
                    let kind = match v {
                        Variable::Effort if free => JunctionKind::One,
                        _ => JunctionKind::Zero,
                    };
                    let i = push_node(
                        out,
                        owner,
                        name,
                        FlatKind::Junction(kind),
                        Some(Box::new((inst, node.name.to_string()))),
                    );
                    out.nodes[i].free = free;
                    i
                };
                own.ports.push(i);
                Target::Node(i)
            }
            ElementKind::Storage(s) => Target::Node(push_node(out, owner, name, FlatKind::Storage(s.kind, s), None)),
            ElementKind::Resistor(r) => Target::Node(push_node(out, owner, name, FlatKind::Resistor(r), None)),
            ElementKind::Source(s) => Target::Node(push_node(out, owner, name, FlatKind::Source(s), None)),
            ElementKind::Transformer(r) => Target::Node(push_node(out, owner, name, FlatKind::Transformer(*r), None)),
            ElementKind::Gyrator(r) => Target::Node(push_node(out, owner, name, FlatKind::Gyrator(*r), None)),
            ElementKind::Junction(j) => Target::Node(push_node(out, owner, name, FlatKind::Junction(*j), None)),
            ElementKind::Block(b) => {
                let i = push_node(out, owner, name, FlatKind::Block(b.clone()), None);
                own.blocks.extend((0..b.outputs().len()).map(|k| (i, k)));
                Target::Node(i)
            }
            ElementKind::Direct(d) => Target::Node(push_node(out, owner, name, FlatKind::Direct(d.clone()), None)),
        };
        map[idx.index()] = Some(target);
    }
    Ok((map, own))
}

/// Every bond and link of `graph` into `out`, in the order they were made, their ends resolved
/// through `map` (a part's port to its port junction, its signal ports to their relays);
/// returns the relays of part inputs that a link feeds.
fn flatten_edges(
    graph: &BondGraph,
    prefix: &str,
    map: &[Option<Target>],
    out: &mut FlatModel<'_>,
) -> Result<std::collections::HashSet<usize>> {
    let g = graph.raw();
    let resolve = |n: NodeIndex, port: usize| -> (usize, usize) {
        match map[n.index()].as_ref().expect("every node was mapped") {
            // the port junction: its inner bond sits on port 0, the outer one on port 1
            Target::Part(b) => (b.ports[port], 1),
            Target::Node(i) => (*i, port),
        }
    };
    let mut fed: std::collections::HashSet<usize> = std::collections::HashSet::new();
    // in the order they were made: the order of their indices, as a graph never removes a
    // bond or link (sorted only should that change; a sort would allocate its scratch)
    let order = |e: &petgraph::stable_graph::EdgeReference<'_, Edge>| match e.weight() {
        Edge::Bond { order, .. } | Edge::Signal { order, .. } => *order,
    };
    // walked in place when in order (no copy of 10⁶ edge references), sorted otherwise
    let sorted: Vec<_>;
    let edges: Box<dyn Iterator<Item = petgraph::stable_graph::EdgeReference<'_, Edge>>> =
        if g.edge_references().is_sorted_by_key(|e| order(&e)) {
            Box::new(g.edge_references())
        } else {
            let mut all: Vec<_> = g.edge_references().collect();
            all.sort_by_key(order);
            sorted = all;
            Box::new(sorted.iter().copied())
        };
    for e in edges {
        match e.weight() {
            Edge::Bond { from_port, to_port, .. } => {
                let (from, fp) = resolve(e.source(), *from_port);
                let (to, tp) = resolve(e.target(), *to_port);
                out.bonds.push(FlatBond::new(from, fp, to, tp));
            }
            Edge::Signal { quantity, input, .. } => {
                let (from, quantity) = match (map[e.source().index()].as_ref().expect("mapped"), quantity) {
                    (Target::Node(i), q) => (*i, *q),
                    // a part's signal output: read the relay its inside feeds
                    (Target::Part(b), LinkQuantity::Output(k)) if *k < b.outputs.len() => {
                        (b.outputs[*k], LinkQuantity::Output(0))
                    }
                    // an output of a block inside the part (`arm.tip.x`)
                    (Target::Part(b), LinkQuantity::Output(k)) if *k - b.outputs.len() < b.blocks.len() => {
                        let (node, out) = b.blocks[*k - b.outputs.len()];
                        (node, LinkQuantity::Output(out))
                    }
                    (Target::Part(_), _) => {
                        return Err(PhsError::UnmeasurableSignal {
                            block: format!("{prefix}{}", g[e.target()].name),
                            input: format!("#{input}"),
                            reason: format!(
                                "'{prefix}{}' is a subsystem; measure an element inside it, or give it a signal output",
                                g[e.source()].name
                            ),
                        });
                    }
                };
                let (to, input) = match map[e.target().index()].as_ref().expect("mapped") {
                    Target::Node(i) => (*i, *input),
                    // a part's signal input: feed its relay
                    Target::Part(b) => match b.inputs.get(*input) {
                        Some(&relay) => {
                            fed.insert(relay);
                            (relay, 0)
                        }
                        None => {
                            return Err(PhsError::WrongPortKind {
                                element: format!("{prefix}{}", g[e.target()].name),
                                reason: format!("no signal input #{input}"),
                            });
                        }
                    },
                };
                out.links.push(FlatLink { from, quantity, to, input });
            }
        }
    }
    Ok(fed)
}

/// A part's signal input that nothing outside feeds reads its default, as when the part is
/// compiled on its own.
fn default_unfed_inputs(map: &[Option<Target>], fed: &std::collections::HashSet<usize>, out: &mut FlatModel<'_>) {
    for target in map.iter().flatten() {
        if let Target::Part(b) = target {
            for (&relay, &default) in b.inputs.iter().zip(&b.defaults) {
                if !fed.contains(&relay) {
                    out.nodes[relay].kind = FlatKind::Block(Arc::new(SignalRelay { open: true, default }));
                }
            }
        }
    }
}

/// What a node of the graph became: a flat node, or (a subsystem) the boundary of its inside,
/// boxed so that the table of every node's target stays two words a node.
#[derive(Debug, Clone)]
enum Target {
    Node(usize),
    Part(Box<Boundary>),
}
