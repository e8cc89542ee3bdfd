//! Compilation: bond graph → port-Hamiltonian system.
//!
//! ```text
//! BondGraph ──flatten──► FlatModel ──validate──► causality ──equations──► Phs
//! ```
//!
//! Each stage is a plain function, testable alone. The cost is linear in the size of the graph
//! for sparse networks (see `benches/compile.rs`). At 10⁶ elements what the compiler holds no
//! longer fits in the caches, so its data are laid out for passes that stream: names inline
//! ([`Name`]), per-node tables of 32-bit indices, a flat node's kind apart from its name and
//! bonds, every expression's and every row's terms in one array each. Compiling allocates
//! nothing per element.

mod assemble;
mod causality;
mod eliminate;
mod equations;
pub(crate) mod expr;
mod layout;
mod multipliers;
mod strokes;
mod validate;

use std::collections::HashMap;

pub use multipliers::ConstraintMode;
pub use strokes::{BondCausality, BondEnd, CausalityProblem, CausalityReport, causality};

use equations::{Equations, Var};
use expr::{Known, LinComb, Scale};
use layout::Layout;

use crate::element::Ratio;
use crate::error::{PhsError, Result};
use crate::graph::{BondGraph, FlatKind, FlatModel, flatten};
use crate::system::program::SparseProgram;
use crate::system::{BlockSlot, BlockSource, InputDrive, InputPort, Phs};

/// Compiles a bond graph (with its subsystems, direct PHS elements and signal blocks) into a
/// port-Hamiltonian system.
///
/// A storage in derivative causality is kept as a constraint with a multiplier (a
/// port-Hamiltonian DAE, see [`crate::constraint`]); [`compile_with`] chooses otherwise.
pub fn compile(graph: &BondGraph) -> Result<Phs> {
    compile_with(graph, ConstraintMode::Keep)
}

/// [`compile`], with what to do about storages in derivative causality.
pub fn compile_with(graph: &BondGraph, constraints: ConstraintMode) -> Result<Phs> {
    let mut flat = flatten(graph)?;
    validate::validate(&flat)?;
    let inserted = if constraints == ConstraintMode::Refuse { Vec::new() } else { multipliers::insert(&mut flat) };
    let caus = causality::assign(&flat)?;
    check_divisions(&flat, &caus.setter)?;
    let layout = Layout::new(&flat)?;
    let to_eliminate: Vec<usize> =
        if constraints == ConstraintMode::Eliminate { inserted.iter().map(|i| i.input).collect() } else { Vec::new() };
    let (mut sys, eliminated) = assemble::assemble(&flat, &caus.setter, &layout, caus.notes, &to_eliminate)?;
    multipliers::attach(&flat, &mut sys, &inserted, &eliminated);
    Ok(sys)
}

/// The ratio of two-port `n` and whether its causality divides by it (a TF that sets the
/// effort of port 1, a GY that sets no effort); `None` for other nodes.
fn division(m: &FlatModel, setter: &[usize], n: usize) -> Option<(Ratio, bool)> {
    let node = &m.nodes[n];
    match node.kind {
        FlatKind::Transformer(r) => Some((r, setter[m.nth_bond(n, 1)] == n)),
        FlatKind::Gyrator(r) => Some((r, setter[m.nth_bond(n, 0)] != n)),
        _ => None,
    }
}

/// A two-port whose causality divides by its ratio needs a nonzero constant ratio.
fn check_divisions(m: &FlatModel, setter: &[usize]) -> Result<()> {
    for &n in &m.special.two_ports {
        let Some((ratio, divides)) = division(m, setter, n) else { continue };
        if divides && ratio == Ratio::Constant(0.0) {
            return Err(PhsError::NonPhysicalParameter {
                element: m.names[n].to_string(),
                parameter: "ratio".into(),
                field: Some("ratio".into()),
                value: 0.0,
                requirement: "must be nonzero: in this causality the element divides by its ratio".into(),
            });
        }
    }
    Ok(())
}

fn col_of(n: usize, nr: usize) -> impl Fn(Known) -> usize {
    move |k| match k {
        Known::Z(i) => i as usize,
        Known::Zeta(k) => n + k as usize,
        Known::U(j) => n + nr + j as usize,
    }
}

/// The expression of an effort or flow measured at a node.
fn measure(m: &FlatModel, eq: &mut Equations<'_>, node: usize, port: Option<usize>, effort: bool) -> Result<LinComb> {
    let nd = &m.nodes[node];
    let bad = |reason: String| PhsError::UnmeasurableSignal { block: String::new(), input: String::new(), reason };
    let b = match port {
        Some(p) => m.bond_at(node, p).ok_or_else(|| bad(format!("'{}' has no bonded port {p}", m.names[node])))?,
        None => match &nd.kind {
            FlatKind::Junction(j) => {
                let ok = matches!(
                    (j, effort),
                    (crate::element::JunctionKind::Zero, true) | (crate::element::JunctionKind::One, false)
                );
                if !ok {
                    return Err(bad(format!(
                        "a {}-junction has no common {}; measure at one of its ports",
                        if effort { 1 } else { 0 },
                        if effort { "effort" } else { "flow" }
                    )));
                }
                // the common variable, as carried by the bond (not port-signed)
                let b =
                    m.bonds_of(node).first().map(|i| i.bond()).ok_or_else(|| bad("junction without bonds".into()))?;
                return if effort { eq.owned(Var::E(b)) } else { eq.owned(Var::F(b)) };
            }
            _ if m.bonds_of(node).len() == 1 => m.nth_bond(node, 0),
            _ => return Err(bad(format!("'{}' has several ports; name one", m.names[node]))),
        },
    };
    if effort { eq.owned(Var::E(b)) } else { Ok(eq.expr(Var::F(b))?.scaled(Scale::constant(m.sigma(b, node)))) }
}

/// Orders the blocks so that each runs after the blocks it reads (directly, through a
/// measurement whose coefficients are signals, or through a signal-driven input).
fn order_blocks(
    blocks: &[BlockSlot],
    meas: &SparseProgram,
    inputs: &[InputPort],
    signal_owner: &[usize],
    n: usize,
    nr: usize,
) -> Result<Vec<usize>> {
    let nb = blocks.len();
    let mut deps: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (bi, b) in blocks.iter().enumerate() {
        for src in &b.inputs {
            match *src {
                BlockSource::Signal(s) => deps[bi].push(signal_owner[s]),
                BlockSource::Measure(r) => {
                    for a in meas.row_atoms(r) {
                        if a < signal_owner.len() {
                            deps[bi].push(signal_owner[a]);
                        }
                    }
                    for e in meas.entries(r) {
                        let c = meas.col(e);
                        if c >= n + nr
                            && let InputDrive::Signal(s) = inputs[c - n - nr].drive
                        {
                            deps[bi].push(signal_owner[s]);
                        }
                    }
                }
                BlockSource::State(_) => {}
            }
        }
    }
    // Kahn's algorithm, stable in insertion order
    let mut indeg = vec![0usize; nb];
    let mut users: HashMap<usize, Vec<usize>> = HashMap::new();
    for (bi, d) in deps.iter_mut().enumerate() {
        d.sort_unstable();
        d.dedup();
        indeg[bi] = d.len();
        for &x in d.iter() {
            users.entry(x).or_default().push(bi);
        }
    }
    let mut ready: Vec<usize> = (0..nb).rev().filter(|&b| indeg[b] == 0).collect();
    let mut order = Vec::with_capacity(nb);
    while let Some(b) = ready.pop() {
        order.push(b);
        if let Some(us) = users.get(&b) {
            for &u in us {
                indeg[u] -= 1;
                if indeg[u] == 0 {
                    ready.push(u);
                }
            }
        }
    }
    if order.len() < nb {
        let blocks = (0..nb).filter(|b| !order.contains(b)).map(|b| blocks[b].name.to_string()).collect();
        return Err(PhsError::SignalLoop { blocks });
    }
    Ok(order)
}
