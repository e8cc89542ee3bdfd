//! Causality assignment (the sequential causality assignment procedure, SCAP).
//!
//! Every bond gets a causal stroke: the end that *sets the effort* (the other end sets the flow).
//! Order, as in Karnopp–Margolis–Rosenberg:
//!
//! 1. fixed causality (sources, open ports, direct-PHS ports), propagated through junctions and
//!    two-ports;
//! 2. integral causality for each storage; a storage whose causality is already fixed the other
//!    way, or whose choice contradicts an earlier one, is in derivative causality → error naming
//!    it and the element that fixed it;
//! 3. each resistor whose causality is still free gets resistance form (`e = φ(f)`), or
//!    conductance form if that contradicts; resistors chosen this way may form algebraic loops,
//!    which the compiled system solves at evaluation time;
//! 4. any bond still free lies on a loop of junctions: it gets an arbitrary stroke, and the
//!    equation builder reports a zero-order loop if one results.
//!
//! Trials are undone with an undo log, so the cost stays linear in the number of bonds for the
//! usual sparse networks.

use crate::element::{JunctionKind, StorageKind, Variable};
use crate::error::{PhsError, Result};
use crate::graph::{FlatKind, FlatModel};

/// The assignment: for each bond, the node that sets its effort.
#[derive(Debug, Clone)]
pub(crate) struct Causality {
    pub setter: Vec<usize>,
    pub notes: Vec<String>,
}

struct Conflict {
    at: usize,
    first: usize,
    second: usize,
    variable: Variable,
}

/// No node sets the bond's effort yet.
const UNSET: u32 = u32::MAX;

struct Scap<'a> {
    m: &'a FlatModel<'a>,
    /// For each bond, the node that sets its effort, or [`UNSET`] (four bytes a bond: at 10⁶
    /// elements the procedure's tables stay a fraction of the model's size).
    setter: Vec<u32>,
    /// For each set bond, the node whose rule set it first (for messages).
    origin: Vec<u32>,
    /// The bonds set by the trial under way, to undo it (emptied when a trial succeeds, so it
    /// stays as small as one trial's propagation).
    log: Vec<u32>,
    queue: Vec<usize>,
    /// Nodes in `queue` (each waits there once: a junction whose 10⁵ bonds are set in one
    /// sweep is revisited once, not 10⁵ times, which keeps SCAP linear on star graphs).
    queued: Vec<bool>,
    /// Set when a conflict is a junction whose common variable nothing determines.
    undetermined: Option<usize>,
}

impl<'a> Scap<'a> {
    fn setter(&self, b: usize) -> Option<usize> {
        let s = self.setter[b];
        (s != UNSET).then_some(s as usize)
    }

    fn origin(&self, b: usize) -> usize {
        self.origin[b] as usize
    }

    fn set(&mut self, b: usize, node: usize, origin: usize, at: usize) -> Result<(), Conflict> {
        match self.setter(b) {
            None => {
                self.setter[b] = node as u32;
                self.origin[b] = origin as u32;
                self.log.push(b as u32);
                for end in [self.m.bonds[b].from(), self.m.bonds[b].to()] {
                    if !self.queued[end] {
                        self.queued[end] = true;
                        self.queue.push(end);
                    }
                }
                Ok(())
            }
            Some(s) if s == node => Ok(()),
            Some(_) => Err(Conflict {
                // a seed conflicts where its bond meets the rest of the graph
                at: if at == origin { self.m.other(b, origin) } else { at },
                first: self.origin(b),
                second: origin,
                // `node` setting the effort means `at` insists on imposing it, or the flow
                variable: if node == at { Variable::Effort } else { Variable::Flow },
            }),
        }
    }

    fn propagate(&mut self, origin: usize) -> Result<(), Conflict> {
        while let Some(n) = self.queue.pop() {
            self.queued[n] = false;
            self.rule(n, origin)?;
        }
        Ok(())
    }

    fn rule(&mut self, n: usize, origin: usize) -> Result<(), Conflict> {
        let m = self.m;
        let node = &m.nodes[n];
        match &node.kind {
            FlatKind::Junction(kind) => {
                // 0-junction: exactly one bond where it does NOT set the effort;
                // 1-junction: exactly one bond where it DOES set the effort.
                let special_is_set = *kind == JunctionKind::One;
                let (mut n_special, mut first_special, mut n_free, mut one_free) = (0, usize::MAX, 0, usize::MAX);
                for b in m.bonds_of(n).iter().map(|i| i.bond()) {
                    match self.setter(b) {
                        None => {
                            n_free += 1;
                            one_free = b;
                        }
                        Some(s) if (s == n) == special_is_set => {
                            if n_special == 1 {
                                return Err(Conflict {
                                    at: n,
                                    first: self.origin(first_special),
                                    second: self.origin(b),
                                    variable: if special_is_set { Variable::Flow } else { Variable::Effort },
                                });
                            }
                            n_special += 1;
                            first_special = b;
                        }
                        Some(_) => {}
                    }
                }
                if n_special == 0 && n_free == 0 {
                    // every bond decided and none gives the common variable: it is undetermined
                    self.undetermined = Some(n);
                    let b = m.nth_bond(n, 0);
                    return Err(Conflict {
                        at: n,
                        first: self.origin(b),
                        second: origin,
                        variable: if special_is_set { Variable::Flow } else { Variable::Effort },
                    });
                }
                if n_special == 1 && n_free > 0 {
                    for k in 0..m.bonds_of(n).len() {
                        let b = m.nth_bond(n, k);
                        if self.setter(b).is_none() {
                            let who = if special_is_set { self.m.other(b, n) } else { n };
                            self.set(b, who, origin, n)?;
                        }
                    }
                } else if n_special == 0 && n_free == 1 {
                    let b = one_free;
                    let who = if special_is_set { n } else { self.m.other(b, n) };
                    self.set(b, who, origin, n)?;
                }
            }
            FlatKind::Transformer(_) | FlatKind::Gyrator(_) if m.bonds_of(n).len() == 2 => {
                let gy = matches!(node.kind, FlatKind::Gyrator(_));
                let (b1, b2) = (m.nth_bond(n, 0), m.nth_bond(n, 1));
                for (a, c) in [(b1, b2), (b2, b1)] {
                    if let Some(s) = self.setter(a) {
                        let sets_a = s == n;
                        // TF sets the effort on exactly one port; GY on both or neither.
                        let sets_c = if gy { sets_a } else { !sets_a };
                        let who = if sets_c { n } else { self.m.other(c, n) };
                        let first = self.origin(a);
                        self.set(c, who, origin, n).map_err(|mut e| {
                            e.first = first;
                            e
                        })?;
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn undo(&mut self, mark: usize) {
        while self.log.len() > mark {
            let b = self.log.pop().expect("len > mark");
            self.setter[b as usize] = UNSET;
        }
        for n in self.queue.drain(..) {
            self.queued[n] = false;
        }
    }

    /// Sets bond `b` so that `node` sets (or not) its effort, then propagates; undone on conflict.
    fn trial(&mut self, b: usize, setter: usize, origin: usize) -> Result<(), Conflict> {
        let mark = self.log.len();
        self.undetermined = None;
        let r = self.set(b, setter, origin, origin).and_then(|_| self.propagate(origin));
        match r {
            Err(_) => self.undo(mark),
            // nothing before a successful trial is ever undone
            Ok(()) => self.log.clear(),
        }
        r
    }

    fn name(&self, n: usize) -> String {
        self.m.names[n].to_string()
    }

    fn conflict_error(&self, c: Conflict) -> PhsError {
        if self.undetermined == Some(c.at) {
            // no loop can pass through a junction with fewer than two routing neighbours: it is
            // short of an element that sets its variable
            let routing = |n: usize| {
                matches!(self.m.nodes[n].kind, FlatKind::Junction(_) | FlatKind::Transformer(_) | FlatKind::Gyrator(_))
            };
            let neighbours: Vec<usize> = self.m.bonds_of(c.at).iter().map(|i| self.m.other(i.bond(), c.at)).collect();
            if let FlatKind::Junction(kind) = self.m.nodes[c.at].kind
                && neighbours.iter().filter(|&&n| routing(n)).count() < 2
            {
                let variable = if kind == JunctionKind::One { "flow" } else { "effort" };
                let mut elements: Vec<String> = neighbours.iter().map(|&n| self.name(n)).collect();
                elements.dedup();
                return PhsError::UndeterminedJunction {
                    junction: self.name(c.at),
                    variable: variable.into(),
                    elements,
                };
            }
            let mut elements = vec![self.name(c.at)];
            elements.extend(self.m.bonds_of(c.at).iter().map(|i| self.name(self.m.other(i.bond(), c.at))));
            elements.dedup();
            return PhsError::JunctionLoop { elements };
        }
        PhsError::CausalConflict {
            at: self.name(c.at),
            first: self.name(c.first),
            second: self.name(c.second),
            variable: c.variable.to_string(),
        }
    }
}

/// A causal problem found by [`analyse`]: the error the compiler reports, and the names of the
/// nodes it concerns (the culprit first).
#[derive(Debug, Clone)]
pub(crate) struct Problem {
    pub error: PhsError,
    pub culprit: usize,
    pub involved: Vec<usize>,
}

/// The assignment as far as it goes: bonds that no rule could decide stay unset, and every
/// problem is recorded instead of stopping at the first (a drawing shows them all).
#[derive(Debug, Clone)]
pub(crate) struct Analysis {
    setter: Vec<u32>,
    pub notes: Vec<String>,
    pub problems: Vec<Problem>,
}

impl Analysis {
    /// The node that sets bond `b`'s effort, if any rule decided it.
    pub fn setter(&self, b: usize) -> Option<usize> {
        let s = self.setter[b];
        (s != UNSET).then_some(s as usize)
    }
}

/// Assigns causality to every bond of a flat model whose ports are all connected; the first
/// problem is the error.
pub(crate) fn assign(m: &FlatModel) -> Result<Causality> {
    let a = analyse(m);
    if let Some(p) = a.problems.into_iter().next() {
        return Err(p.error);
    }
    debug_assert!(!a.setter.contains(&UNSET), "no problem, so every bond was assigned");
    let setter = a.setter.into_iter().map(|s| s as usize).collect();
    Ok(Causality { setter, notes: a.notes })
}

impl Scap<'_> {
    fn problem(&self, c: Conflict) -> Problem {
        let involved = if self.undetermined == Some(c.at) {
            self.m.bonds_of(c.at).iter().map(|i| self.m.other(i.bond(), c.at)).collect()
        } else {
            vec![c.first, c.second]
        };
        let culprit = c.at;
        Problem { error: self.conflict_error(c), culprit, involved }
    }
}

/// Runs the SCAP over a flat model whose ports are all connected. The state at the first
/// problem is exactly where [`assign`] stops, so its error is the compiler's; after it the
/// procedure goes on as the textbooks do (a storage that cannot have integral causality gets
/// derivative causality, a bond that fits no rule stays undecided).
pub(crate) fn analyse(m: &FlatModel) -> Analysis {
    let nb = m.bonds.len();
    let mut s = Scap {
        m,
        setter: vec![UNSET; nb],
        origin: vec![UNSET; nb],
        log: Vec::new(),
        queue: Vec::new(),
        queued: vec![false; m.nodes.len()],
        undetermined: None,
    };
    let mut notes = Vec::new();
    let mut problems = Vec::new();
    // bonds whose own rule failed: no arbitrary stroke for them in step 4
    let mut failed = vec![false; nb];

    // 1. fixed causality (sources, open ports, direct PHS), in node order
    let mut fixing: Vec<usize> = m.special.sources.iter().chain(&m.special.directs).copied().collect();
    fixing.sort_unstable();
    for n in fixing {
        let node = &m.nodes[n];
        let fixed: Vec<(usize, bool)> = match &node.kind {
            FlatKind::Source(src) => vec![(m.nth_bond(n, 0), src.kind == Variable::Effort)],
            FlatKind::External(v) => vec![(m.nth_bond(n, 0), *v == Variable::Effort)],
            FlatKind::Direct(d) => {
                m.bonds_of(n).iter().map(|i| (i.bond(), d.ports()[i.port()].input == Variable::Flow)).collect()
            }
            _ => continue,
        };
        for (b, sets_effort) in fixed {
            let who = if sets_effort { n } else { m.other(b, n) };
            if let Err(c) = s.trial(b, who, n) {
                problems.push(s.problem(c));
                failed[b] = true;
            }
        }
    }

    // 2. integral causality for storages
    for (n, node) in m.nodes.iter().enumerate() {
        let FlatKind::Storage(kind, _) = node.kind else { continue };
        let b = m.nth_bond(n, 0);
        let who = if kind == StorageKind::C { n } else { m.other(b, n) };
        if let Err(c) = s.trial(b, who, n) {
            if s.undetermined.is_some() {
                problems.push(s.problem(c));
            } else {
                let forced_by = if c.first == n { c.second } else { c.first };
                let at = if c.at == n { m.other(b, n) } else { c.at };
                let via = if at != n && at != forced_by { format!(" through '{}'", s.name(at)) } else { String::new() };
                let error = PhsError::DerivativeCausality {
                    element: s.name(n),
                    forced_by: s.name(forced_by),
                    variable: match kind {
                        StorageKind::C => "effort".into(),
                        StorageKind::I => "flow".into(),
                    },
                    via,
                };
                problems.push(Problem { error, culprit: n, involved: vec![forced_by, at] });
            }
            // derivative causality, as far as the rest allows
            failed[b] = s.trial(b, m.other(b, who), n).is_err();
        }
    }

    // 3. resistors still free
    for (n, node) in m.nodes.iter().enumerate() {
        let FlatKind::Resistor(_) = &node.kind else { continue };
        let b = m.nth_bond(n, 0);
        if s.setter(b).is_some() {
            continue;
        }
        notes.push(format!(
            "resistor '{}' has free causality (not fixed by storages or sources); chosen here",
            m.names[n]
        ));
        if s.trial(b, n, n).is_ok() {
            continue;
        }
        if let Err(c) = s.trial(b, m.other(b, n), n) {
            problems.push(s.problem(c));
            failed[b] = true;
        }
    }

    // 4. bonds left free lie on junction loops
    for b in 0..nb {
        if s.setter(b).is_some() || failed[b] {
            continue;
        }
        let (from, to) = (m.bonds[b].from(), m.bonds[b].to());
        notes.push(format!(
            "bond '{}' → '{}' had free causality (junction loop); chosen arbitrarily",
            m.names[from], m.names[to]
        ));
        if s.trial(b, from, from).is_ok() {
            continue;
        }
        if let Err(c) = s.trial(b, to, from) {
            problems.push(s.problem(c));
        }
    }

    Analysis { setter: s.setter, notes, problems }
}
