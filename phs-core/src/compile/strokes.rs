//! The compiler's causality assignment as seen from outside: one causal stroke per bond of
//! the graph as built (subsystems unexpanded), and the causal problems by element name.
//!
//! This is what a bond-graph drawing needs: the stroke sits at the end that *receives* the
//! effort (the element there sets the flow). [`causality`] runs the same procedure as
//! [`compile`](crate::compile) and does not stop at the first problem: a storage that cannot
//! have integral causality is given derivative causality and reported, a bond that fits no
//! rule is left without a stroke, so a graph that does not compile can still be drawn with its
//! culprits marked.

use super::causality::analyse;
use super::validate;
use crate::error::{PhsError, Result};
use crate::graph::{BondGraph, BondId, flatten};

/// One end of a bond.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BondEnd {
    /// The tail (`from`: power leaves this element).
    Tail,
    /// The head (`to`: power enters this element).
    Head,
}

impl BondEnd {
    /// The other end.
    pub fn other(self) -> Self {
        match self {
            BondEnd::Tail => BondEnd::Head,
            BondEnd::Head => BondEnd::Tail,
        }
    }
}

/// The causality of one bond.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BondCausality {
    /// The bond.
    pub bond: BondId,
    /// The end with the causal stroke: the element there receives the effort and sets the
    /// flow. `None` when the assignment could not decide it (a causal problem).
    pub stroke: Option<BondEnd>,
}

impl BondCausality {
    /// The end that sets the effort (the end without the stroke).
    pub fn effort_set_by(&self) -> Option<BondEnd> {
        self.stroke.map(BondEnd::other)
    }
}

/// A causal problem: the compiler's error and the (hierarchical) names of the elements it
/// concerns.
#[derive(Debug, Clone, PartialEq)]
pub struct CausalityProblem {
    /// What [`compile`](crate::compile) reports for it (the first problem is its error).
    pub error: PhsError,
    /// The element at fault: the storage in derivative causality, the junction or two-port
    /// where two impositions meet.
    pub culprit: String,
    /// The other elements involved (the ones that fixed the conflicting causality).
    pub involved: Vec<String>,
}

/// Causal strokes of a whole graph.
#[derive(Debug, Clone, PartialEq)]
pub struct CausalityReport {
    /// One entry per bond of the graph's top level, in the order of
    /// [`BondGraph::bonds`].
    pub bonds: Vec<BondCausality>,
    /// The causal problems in the order the procedure met them; empty when the graph's
    /// causality is fine.
    pub problems: Vec<CausalityProblem>,
    /// The storages in derivative causality (their stroke at the junction's end): no problem,
    /// the compiler keeps each as a constraint with a multiplier (see [`crate::constraint`]),
    /// unless told to refuse them ([`ConstraintMode::Refuse`](crate::ConstraintMode)).
    pub dependent: Vec<CausalityProblem>,
    /// The compiler's notes (free causality chosen, …).
    pub notes: Vec<String>,
    /// The bonds inside each subsystem instance (recursively), by instance path (`ctrl`,
    /// `ctrl.inner`), each in the order of that subsystem's own [`BondGraph::bonds`] (its
    /// [`BondId`]s are the subsystem graph's): what a drawing of the part's inside needs.
    pub parts: Vec<(String, Vec<BondCausality>)>,
}

impl CausalityReport {
    /// The causality of one bond.
    pub fn bond(&self, id: BondId) -> Option<&BondCausality> {
        self.bonds.iter().find(|b| b.bond == id)
    }

    /// The causality of the bonds inside the subsystem instance at `path` (`ctrl`,
    /// `ctrl.inner`), in the order of its [`BondGraph::bonds`]; `None` if there is no such
    /// instance.
    pub fn part(&self, path: &str) -> Option<&[BondCausality]> {
        self.parts.iter().find(|(p, _)| p == path).map(|(_, b)| b.as_slice())
    }
}

/// Assigns causality to `graph` as [`compile`](crate::compile) does, keeping on past causal
/// problems. Errors only when the graph cannot be flattened or a power port is not bonded
/// (then no causality exists to show).
pub fn causality(graph: &BondGraph) -> Result<CausalityReport> {
    let flat = flatten(graph)?;
    validate::connections(&flat)?;
    let a = analyse(&flat);
    let name = |n: usize| flat.names[n].to_string();
    let strokes = |g: &BondGraph, start: usize| -> Vec<BondCausality> {
        g.bonds()
            .iter()
            .enumerate()
            .map(|(k, info)| {
                let b = start + k;
                let fb = &flat.bonds[b];
                let stroke = a.setter(b).map(|s| if s == fb.from() { BondEnd::Head } else { BondEnd::Tail });
                BondCausality { bond: info.id, stroke }
            })
            .collect()
    };
    let bonds = strokes(graph, flat.top_bonds);
    let parts = flat
        .parts
        .iter()
        .filter_map(|(path, start)| Some((path.clone(), strokes(graph.subsystem_at(path)?, *start))))
        .collect();
    let (dependent, problems): (Vec<CausalityProblem>, Vec<CausalityProblem>) = a
        .problems
        .into_iter()
        .map(|p| {
            let culprit = name(p.culprit);
            let mut involved: Vec<String> = p.involved.iter().map(|&n| name(n)).filter(|n| *n != culprit).collect();
            involved.dedup();
            CausalityProblem { error: p.error, culprit, involved }
        })
        .partition(|p| matches!(p.error, PhsError::DerivativeCausality { .. }));
    Ok(CausalityReport { bonds, problems, dependent, notes: a.notes, parts })
}
