//! Identity after compilation: typed ids and the subsystem table.
//!
//! Names (`mass.p`, `ctrl.law.E_tot`) are for display, CSV headers and error messages. Code
//! that works on a compiled [`Phs`](super::Phs) resolves a name once into a small `Copy` id
//! ([`StateId`], [`InputId`], [`SignalId`], [`DissipatorId`], [`EnergyBlockId`], [`PortId`],
//! [`SubsystemId`]) through a hash map built at compile time, and from then on works with
//! the id. Which element came from which embedded subsystem is recorded while the graph is
//! flattened ([`Subsystem`]), never recovered by matching name prefixes.

use std::sync::OnceLock;

use crate::name::Name;
use crate::name::table::NameTable;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(crate) u32);

        impl $name {
            /// The position in the compiled system's list (the same position as in the
            /// position-indexed vectors: the state vector, the inputs, ...).
            pub fn index(self) -> usize {
                self.0 as usize
            }
            #[allow(dead_code)] // not every id is made from a position
            pub(crate) fn new(i: usize) -> Self {
                debug_assert!(u32::try_from(i).is_ok());
                Self(i as u32)
            }
        }
    };
}

id_type!(
    /// A state of a compiled system: its position in `x` ([`Phs::states`](super::Phs::states)).
    StateId
);
id_type!(
    /// An input `uⱼ` (and its conjugate output `yⱼ`) ([`Phs::inputs`](super::Phs::inputs)).
    InputId
);
id_type!(
    /// A signal, a block output ([`Phs::signal_names`](super::Phs::signal_names)).
    SignalId
);
id_type!(
    /// A dissipator, in the order of [`Phs::dissipator_names`](super::Phs::dissipator_names).
    DissipatorId
);
id_type!(
    /// A storage element ([`Phs::energy_blocks`](super::Phs::energy_blocks)).
    EnergyBlockId
);
id_type!(
    /// A power port of an embedded subsystem, in the order of
    /// [`Phs::subsystem_ports`](super::Phs::subsystem_ports).
    PortId
);
id_type!(
    /// An embedded subsystem instance ([`Phs::subsystems`](super::Phs::subsystems)).
    SubsystemId
);

/// An embedded subsystem instance of a compiled system and what came from it.
///
/// Membership is recorded by the flattening (which flat element was expanded from which
/// instance), so it does not depend on names. The lists of states, storage blocks,
/// dissipators, inputs and signals include those of nested instances (`ctrl` holds what
/// `ctrl.inner` holds); [`ports`](Self::ports) are the instance's own power ports only (the
/// ports of a nested instance are inside it). Every list is in increasing order.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct Subsystem {
    /// The instance path (`ctrl`, `ctrl.inner`).
    pub path: String,
    /// The instance it is embedded in (`None` for one at the top level).
    pub parent: Option<SubsystemId>,
    /// Its states.
    pub states: Vec<StateId>,
    /// Its storage elements.
    pub energy_blocks: Vec<EnergyBlockId>,
    /// Its dissipators (resistive elements and direct PHS).
    pub dissipators: Vec<DissipatorId>,
    /// Its inputs (sources inside it).
    pub inputs: Vec<InputId>,
    /// Its signals (outputs of blocks inside it, its signal ports' relays).
    pub signals: Vec<SignalId>,
    /// Its own power ports (the probes of [`boundary_powers_inplace`](super::Phs::boundary_powers_inplace)).
    pub ports: Vec<PortId>,
}

impl Subsystem {
    pub(crate) fn new(path: String, parent: Option<SubsystemId>) -> Self {
        Self {
            path,
            parent,
            states: Vec::new(),
            energy_blocks: Vec::new(),
            dissipators: Vec::new(),
            inputs: Vec::new(),
            signals: Vec::new(),
            ports: Vec::new(),
        }
    }
}

/// The name → position tables of a compiled system: [`NameTable`]s of positions whose names
/// are read, through the `*_key` functions below, from the lists the system already holds (no
/// copy of the names). A lookup hashes the name once and compares it with the candidates whose
/// 32 hash bits agree.
///
/// Each table is built on the first lookup it serves, not by the compiler: a system of 10⁶
/// elements that is only stepped never builds them (at that size building them cost about
/// as much as a tenth of compiling), and a lookup of a state builds the state table alone.
#[derive(Debug, Clone, Default)]
pub(crate) struct NameIndex {
    states: OnceLock<NameTable>,
    /// Entry `2j` is input `j`'s name (`force.e`), `2j + 1` its element (`force`).
    inputs: OnceLock<NameTable>,
    signals: OnceLock<NameTable>,
    dissipators: OnceLock<NameTable>,
    energy_blocks: OnceLock<NameTable>,
    subsystems: OnceLock<NameTable>,
}

/// The entry called `name` in the table `cell` of the `n` names `key(entry)`, built first if
/// it is not yet.
fn lookup<'a>(cell: &OnceLock<NameTable>, n: usize, name: &str, key: impl Fn(u32) -> &'a str + Copy) -> Option<u32> {
    cell.get_or_init(|| NameTable::build(n, key)).get(name, key)
}

// The keys of the tables: the names in the system's lists (an entry out of range, which the
// tables never hold, reads as the empty name).
fn state_key(sys: &super::Phs, i: u32) -> &str {
    sys.states.get(i as usize).map_or("", |s| s.name.as_str())
}
fn input_key(sys: &super::Phs, e: u32) -> &str {
    sys.inputs
        .get(e as usize / 2)
        .map_or("", |i| if e.is_multiple_of(2) { i.name.as_str() } else { i.element.as_str() })
}
fn signal_key(sys: &super::Phs, i: u32) -> &str {
    sys.signal_names.get(i as usize).map_or("", Name::as_str)
}
fn dissipator_key(sys: &super::Phs, i: u32) -> &str {
    sys.dissipator_name(DissipatorId(i)).unwrap_or("")
}
fn block_key(sys: &super::Phs, i: u32) -> &str {
    sys.energy.get(i as usize).map_or("", |b| b.element.as_str())
}
fn subsystem_key(sys: &super::Phs, i: u32) -> &str {
    sys.subsystems.get(i as usize).map_or("", |s| s.path.as_str())
}

/// What a flat node contributed to the compiled system, booked against the instance it came
/// from while the system is assembled.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Member {
    State(usize),
    EnergyBlock(usize),
    Dissipator(usize),
    Input(usize),
    Signal(usize),
    Port(usize),
}

/// The subsystem table from the flattening's instances and the members booked against them
/// (each with its innermost instance): every member but a port also belongs to the
/// instances around its owner.
pub(crate) fn subsystem_table(instances: &[(String, Option<u32>)], members: &[(u32, Member)]) -> Vec<Subsystem> {
    let mut table: Vec<Subsystem> =
        instances.iter().map(|(path, parent)| Subsystem::new(path.clone(), parent.map(SubsystemId))).collect();
    for &(owner, member) in members {
        if let Member::Port(p) = member {
            if let Some(s) = table.get_mut(owner as usize) {
                s.ports.push(PortId::new(p));
            }
            continue;
        }
        let mut at = Some(owner as usize);
        while let Some(o) = at {
            let Some(s) = table.get_mut(o) else { break };
            match member {
                Member::State(i) => s.states.push(StateId::new(i)),
                Member::EnergyBlock(i) => s.energy_blocks.push(EnergyBlockId::new(i)),
                Member::Dissipator(i) => s.dissipators.push(DissipatorId::new(i)),
                Member::Input(i) => s.inputs.push(InputId::new(i)),
                Member::Signal(i) => s.signals.push(SignalId::new(i)),
                Member::Port(_) => {}
            }
            // parents come before their children in the flattening, so this terminates
            at = s.parent.map(SubsystemId::index).filter(|&p| p < o);
        }
    }
    for s in &mut table {
        s.states.sort_unstable();
        s.energy_blocks.sort_unstable();
        s.dissipators.sort_unstable();
        s.inputs.sort_unstable();
        s.signals.sort_unstable();
        s.ports.sort_unstable();
    }
    table
}

/// Lookups by name (resolved once, through the maps built at compile time) and accessors by id.
///
/// ```
/// use phs_core::{DirectPhs, Matrix, QuadraticEnergy, Variable};
/// let msd = DirectPhs::builder(&["q", "p"], QuadraticEnergy::diagonal(&[100.0, 1.0]))
///     .interconnection(Matrix::from_rows(&[&[0.0, 1.0], &[-1.0, 0.0]]))
///     .port("force", Variable::Effort, &[0.0, 1.0])
///     .build("msd")?;
/// let sys = msd.compile("msd")?;
/// let p = sys.state_id("msd.p").expect("a state of the model");
/// assert_eq!(p.index(), 1);
/// assert_eq!(sys.state(p).map(|s| s.name.as_str()), Some("msd.p"));
/// # Ok::<(), phs_core::PhsError>(())
/// ```
impl super::Phs {
    /// The state called `name` (`mass.p`).
    pub fn state_id(&self, name: &str) -> Option<StateId> {
        lookup(&self.names.states, self.states.len(), name, |i| state_key(self, i)).map(StateId)
    }
    /// The input called `name` (`force.e`) or the input of the element `name` (`force`).
    pub fn input_id(&self, name: &str) -> Option<InputId> {
        lookup(&self.names.inputs, 2 * self.inputs.len(), name, |e| input_key(self, e)).map(|e| InputId(e / 2))
    }
    /// The signal called `name` (`ctrl.law.E_tot`).
    pub fn signal_id(&self, name: &str) -> Option<SignalId> {
        lookup(&self.names.signals, self.signal_names.len(), name, |i| signal_key(self, i)).map(SignalId)
    }
    /// The dissipator of the element `name` (a resistive element or a direct PHS).
    pub fn dissipator_id(&self, name: &str) -> Option<DissipatorId> {
        lookup(&self.names.dissipators, self.resistors.len() + self.directs.len(), name, |i| dissipator_key(self, i))
            .map(DissipatorId)
    }
    /// The storage element `name`.
    pub fn energy_block_id(&self, name: &str) -> Option<EnergyBlockId> {
        lookup(&self.names.energy_blocks, self.energy.len(), name, |i| block_key(self, i)).map(EnergyBlockId)
    }
    /// The embedded subsystem instance at `path` (`ctrl`, `ctrl.inner`).
    pub fn subsystem_id(&self, path: &str) -> Option<SubsystemId> {
        lookup(&self.names.subsystems, self.subsystems.len(), path, |i| subsystem_key(self, i)).map(SubsystemId)
    }

    /// [`state_id`](Self::state_id), with an error naming a missing state.
    pub fn require_state(&self, name: &str) -> crate::Result<StateId> {
        self.state_id(name).ok_or_else(|| unknown("state", name))
    }
    /// [`signal_id`](Self::signal_id), with an error naming a missing signal.
    pub fn require_signal(&self, name: &str) -> crate::Result<SignalId> {
        self.signal_id(name).ok_or_else(|| unknown("signal", name))
    }
    /// [`input_id`](Self::input_id), with an error naming a missing input.
    pub fn require_input(&self, name: &str) -> crate::Result<InputId> {
        self.input_id(name).ok_or_else(|| unknown("input", name))
    }
    /// [`dissipator_id`](Self::dissipator_id), with an error naming a missing dissipator.
    pub fn require_dissipator(&self, name: &str) -> crate::Result<DissipatorId> {
        self.dissipator_id(name).ok_or_else(|| unknown("dissipator", name))
    }
    /// [`subsystem_id`](Self::subsystem_id), with an error naming a missing instance.
    pub fn require_subsystem(&self, path: &str) -> crate::Result<SubsystemId> {
        self.subsystem_id(path).ok_or_else(|| unknown("subsystem", path))
    }

    /// The state `id`.
    pub fn state(&self, id: StateId) -> Option<&super::StateInfo> {
        self.states.get(id.index())
    }
    /// The input `id`.
    pub fn input(&self, id: InputId) -> Option<&super::InputPort> {
        self.inputs.get(id.index())
    }
    /// The name of signal `id`.
    pub fn signal_name(&self, id: SignalId) -> Option<&str> {
        self.signal_names.get(id.index()).map(Name::as_str)
    }
    /// The element name of dissipator `id`.
    pub fn dissipator_name(&self, id: DissipatorId) -> Option<&str> {
        let nr = self.resistors.len();
        match id.index().checked_sub(nr) {
            None => self.resistors.get(id.index()).map(|r| r.element.as_str()),
            Some(d) => self.directs.get(d).map(|d| d.element.as_str()),
        }
    }
    /// The storage element `id`.
    pub fn energy_block(&self, id: EnergyBlockId) -> Option<&super::EnergyBlock> {
        self.energy.get(id.index())
    }
    /// Subsystem port `id` as (instance, port).
    pub fn subsystem_port(&self, id: PortId) -> Option<(&str, &str)> {
        self.boundary.get(id.index()).map(|(i, p)| (i.as_str(), p.as_str()))
    }

    /// The embedded subsystem instances (nested ones too), outer ones before those nested in
    /// them, in the order the flattening met them.
    pub fn subsystems(&self) -> &[Subsystem] {
        &self.subsystems
    }
    /// The subsystem instance at `path` (`ctrl`, `ctrl.inner`).
    pub fn subsystem(&self, path: &str) -> Option<&Subsystem> {
        self.subsystem_id(path).and_then(|id| self.subsystem_by_id(id))
    }
    /// The subsystem instance `id`.
    pub fn subsystem_by_id(&self, id: SubsystemId) -> Option<&Subsystem> {
        self.subsystems.get(id.index())
    }
}

fn unknown(kind: &str, name: &str) -> crate::PhsError {
    crate::PhsError::UnknownQuantity { kind: kind.to_owned(), name: name.to_owned() }
}

#[cfg(test)]
mod tests {
    use crate::{BondGraph, DirectPhs, Matrix, QuadraticEnergy, Variable, compile};

    /// An oscillator `H = (q² + p²)/2` with damping `r` on `p` and, if `port` is given, one
    /// port acting on `p`.
    fn oscillator(name: &str, r: f64, port: Option<Variable>) -> DirectPhs {
        let mut b = DirectPhs::builder(&["q", "p"], QuadraticEnergy::diagonal(&[1.0, 1.0]))
            .interconnection(Matrix::from_rows(&[&[0.0, 1.0], &[-1.0, 0.0]]))
            .dissipation(Matrix::from_rows(&[&[0.0, 0.0], &[0.0, r]]));
        if let Some(v) = port {
            b = b.port("u", v, &[0.0, 1.0]);
        }
        b.build(name).expect("a valid oscillator")
    }

    /// `ctrl` (with `ctrl.inner` nested in it) next to a sibling instance `ctrl2` and a
    /// top-level element `ctrl_x` whose names start like `ctrl`'s.
    fn nested() -> crate::Phs {
        let mut inner = BondGraph::new();
        inner.add_direct("n", oscillator("n", 0.2, None)).expect("unique");
        let mut ctrl = BondGraph::new();
        let a = ctrl.add_port("a", Variable::Effort).expect("unique");
        let m = ctrl.add_direct("m", oscillator("m", 0.1, Some(Variable::Effort))).expect("unique");
        ctrl.bond(a, m.port(0)).expect("free ports");
        ctrl.add_subsystem("inner", inner).expect("unique");
        let mut sibling = BondGraph::new();
        sibling.add_direct("k", oscillator("k", 0.3, None)).expect("unique");
        let mut top = BondGraph::new();
        let x = top.add_direct("ctrl_x", oscillator("ctrl_x", 0.4, Some(Variable::Flow))).expect("unique");
        let c = top.add_subsystem("ctrl", ctrl).expect("unique");
        top.add_subsystem("ctrl2", sibling).expect("unique");
        let port = top.port_named(c, "a").expect("the part's port");
        top.bond(x.port(0), port).expect("free ports");
        compile(&top).expect("a valid model")
    }

    fn state_names(sys: &crate::Phs, ids: &[super::StateId]) -> Vec<String> {
        ids.iter().filter_map(|&i| sys.state(i)).map(|s| s.name.to_string()).collect()
    }

    #[test]
    fn the_subsystem_table_comes_from_the_flattening() {
        let sys = nested();
        let paths: Vec<&str> = sys.subsystems().iter().map(|s| s.path.as_str()).collect();
        assert_eq!(paths, ["ctrl", "ctrl.inner", "ctrl2"]);
        let ctrl = sys.subsystem("ctrl").expect("an instance");
        let inner = sys.subsystem("ctrl.inner").expect("an instance");
        let sibling = sys.subsystem("ctrl2").expect("an instance");
        assert_eq!(ctrl.parent, None);
        assert_eq!(inner.parent, sys.subsystem_id("ctrl"));
        // the outer instance holds what the nested one holds; the names that merely start
        // with "ctrl" belong elsewhere
        assert_eq!(state_names(&sys, &ctrl.states), ["ctrl.m.q", "ctrl.m.p", "ctrl.inner.n.q", "ctrl.inner.n.p"]);
        assert_eq!(state_names(&sys, &inner.states), ["ctrl.inner.n.q", "ctrl.inner.n.p"]);
        assert_eq!(state_names(&sys, &sibling.states), ["ctrl2.k.q", "ctrl2.k.p"]);
        let dissipators = |s: &super::Subsystem| -> Vec<&str> {
            s.dissipators.iter().filter_map(|&d| sys.dissipator_name(d)).collect()
        };
        assert_eq!(dissipators(ctrl), ["ctrl.m", "ctrl.inner.n"]);
        assert_eq!(dissipators(sibling), ["ctrl2.k"]);
        let blocks = |s: &super::Subsystem| -> Vec<&str> {
            s.energy_blocks.iter().filter_map(|&b| sys.energy_block(b)).map(|b| b.element.as_str()).collect()
        };
        assert_eq!(blocks(ctrl), ["ctrl.m", "ctrl.inner.n"]);
        assert_eq!(blocks(inner), ["ctrl.inner.n"]);
        // ports: the instance's own only
        assert_eq!(ctrl.ports.len(), 1);
        assert_eq!(sys.subsystem_port(ctrl.ports[0]), Some(("ctrl", "a")));
        assert!(inner.ports.is_empty() && sibling.ports.is_empty());
        // nothing of the top-level element `ctrl_x` is in any instance
        let x = sys.energy_block_id("ctrl_x").expect("a storage");
        assert!(sys.subsystems().iter().all(|s| !s.energy_blocks.contains(&x)));
        assert!(sys.subsystem("ctrl_x").is_none() && sys.subsystem("ctr").is_none());
    }

    #[test]
    fn ids_resolve_names_once_and_agree_with_the_positions() {
        let sys = nested();
        for (i, s) in sys.states().iter().enumerate() {
            let id = sys.state_id(&s.name).expect("every state has an id");
            assert_eq!(id.index(), i);
            assert_eq!(sys.state_index(&s.name), Some(i));
        }
        for (i, name) in sys.dissipator_names().iter().enumerate() {
            let id = sys.dissipator_id(name).expect("every dissipator has an id");
            assert_eq!((id.index(), sys.dissipator_name(id)), (i, Some(name.as_str())));
        }
        // the bonded ports are no inputs of the whole
        assert_eq!((sys.n_inputs(), sys.input_id("ctrl_x")), (0, None));
        assert_eq!(sys.state_id("ctrl.m"), None);
        let e = sys.require_state("ctrl.m").expect_err("an element, not a state");
        assert_eq!(e.to_string(), "the compiled system has no state 'ctrl.m'");
        assert_eq!(sys.signal_id("ctrl.m.q"), None);
    }
}
