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

mod causality;
mod equations;
pub(crate) mod expr;
mod layout;
mod strokes;
mod validate;

use std::collections::HashMap;

pub use strokes::{BondCausality, BondEnd, CausalityProblem, CausalityReport, causality};

use equations::{DirectMatrix, Equations, Var, add_coef};
use expr::{Factors, Known, LinComb, Rows, Scale};
use layout::{Coef, Layout};

use crate::element::{Drive, Ratio, StorageKind, Variable};
use crate::error::{PhsError, Result};
use crate::graph::{BondGraph, FlatKind, FlatModel, FlatQuantity, flatten};
use crate::name::Name;
use crate::system::ids::{Member, NameIndex, subsystem_table};
use crate::system::program::SparseProgram;
use crate::system::{
    BlockSlot, BlockSource, DirectSlot, EnergyBlock, EnergyLaw, InputDrive, InputPort, Phs, ResistiveForm,
    ResistivePort, StateInfo,
};

/// Compiles a bond graph (with its subsystems, direct PHS elements and signal blocks) into a
/// port-Hamiltonian system.
pub fn compile(graph: &BondGraph) -> Result<Phs> {
    let flat = flatten(graph)?;
    validate::validate(&flat)?;
    let caus = causality::assign(&flat)?;
    check_divisions(&flat, &caus.setter)?;
    let layout = Layout::new(&flat)?;
    assemble(&flat, &caus.setter, &layout, caus.notes)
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

fn assemble(m: &FlatModel, setter: &[usize], l: &Layout, mut notes: Vec<String>) -> Result<Phs> {
    let (n, nr, ni) = (l.n_states, l.n_zeta, l.n_inputs);
    let mut eq = Equations::new(m, setter, l);
    // the rows of S: ẋ (n), then w (nr), then y (ni)
    let mut rows = Rows::new(n + nr + ni);
    let (wrow, yrow) = (|k: usize| n + k, |j: usize| n + nr + j);
    let mut rd_rows = Rows::new(n);

    let mut states = vec![StateInfo { name: Name::default(), element: Name::default() }; n];
    let mut energy = Vec::with_capacity(n); // at most one block per state
    let mut initial = vec![0.0; n];
    let mut resistors = Vec::with_capacity(nr);
    let mut inputs = Vec::with_capacity(ni);
    let mut directs = Vec::new();
    // what each node contributed, booked against the subsystem instance it came from
    let mut members: Vec<(u32, Member)> = Vec::new();

    for (idx, node) in m.nodes.iter().enumerate() {
        let sigma = |b: usize| m.sigma(b, idx);
        let mut book = |member: Member| {
            if let Some(owner) = node.owner {
                members.push((owner, member));
            }
        };
        match &node.kind {
            FlatKind::Storage(kind, s) => {
                let i = l.state_start(idx);
                let b = m.nth_bond(idx, 0);
                match *kind {
                    StorageKind::C => rows.set_scaled(i, eq.expr(Var::F(b))?.terms(), Scale::constant(sigma(b))),
                    StorageKind::I => rows.set(i, eq.expr(Var::E(b))?.terms()),
                }
                states[i] = StateInfo { name: Name::join(&m.names[idx], &s.state), element: m.names[idx].clone() };
                initial[i] = s.initial;
                energy.push(EnergyBlock::new(m.names[idx].clone(), i, 1, EnergyLaw::Scalar(s.law.clone())));
                book(Member::State(i));
                book(Member::EnergyBlock(energy.len() - 1));
            }
            FlatKind::Resistor(r) => {
                let k = l.zeta(idx);
                let b = m.nth_bond(idx, 0);
                let form = if setter[b] == idx { ResistiveForm::Resistance } else { ResistiveForm::Conductance };
                match form {
                    ResistiveForm::Resistance => {
                        rows.set_scaled(wrow(k), eq.expr(Var::F(b))?.terms(), Scale::constant(sigma(b)))
                    }
                    ResistiveForm::Conductance => rows.set(wrow(k), eq.expr(Var::E(b))?.terms()),
                }
                if form == ResistiveForm::Conductance {
                    if r.law.linear() == Some(0.0) {
                        return Err(PhsError::NonPhysicalParameter {
                            element: m.names[idx].to_string(),
                            parameter: "resistance".into(),
                            // the compiler sees the law, not the element's field
                            field: None,
                            value: 0.0,
                            requirement: "must be > 0: in this causality the element computes f = e/r".into(),
                        });
                    }
                    notes.push(format!("resistor '{}' in conductance form (f = φ⁻¹(e))", m.names[idx]));
                }
                let linear = r.law.linear().map(|c| if form == ResistiveForm::Resistance { c } else { 1.0 / c });
                resistors.push(ResistivePort {
                    element: m.names[idx].clone(),
                    law: r.law.clone(),
                    form,
                    signals: l.modulation_signals(idx).to_vec(),
                    linear,
                });
                book(Member::Dissipator(resistors.len() - 1));
            }
            FlatKind::Source(_) | FlatKind::External(_) => {
                let j = l.input(idx);
                let b = m.nth_bond(idx, 0);
                let (variable, drive) = match &node.kind {
                    FlatKind::Source(s) => (
                        s.kind,
                        match &s.drive {
                            Drive::Time(f) => InputDrive::Time(f.clone()),
                            Drive::Signal => InputDrive::Signal(l.signal_in(idx).expect("linked (checked by layout)")),
                            Drive::External => InputDrive::External,
                        },
                    ),
                    FlatKind::External(v) => (*v, InputDrive::External),
                    _ => unreachable!(),
                };
                match variable {
                    Variable::Effort => {
                        rows.set_scaled(yrow(j), eq.expr(Var::F(b))?.terms(), Scale::constant(-sigma(b)))
                    }
                    Variable::Flow => rows.set(yrow(j), eq.expr(Var::E(b))?.terms()),
                }
                inputs.push(InputPort {
                    element: m.names[idx].clone(),
                    name: Name::join(&m.names[idx], variable.letter()),
                    output: Name::join(&m.names[idx], variable.conjugate().letter()),
                    variable,
                    drive,
                });
                book(Member::Input(inputs.len() - 1));
            }
            FlatKind::Direct(d) => {
                let off = l.state_start(idx);
                let nd = d.states().len();
                // port inputs u_j as expressions of the neighbours
                let mut u = Vec::new();
                for (p, port) in d.ports().iter().enumerate() {
                    let b = m.bond_at(idx, p).expect("validated");
                    u.push(match port.input {
                        Variable::Effort => eq.owned(Var::E(b))?,
                        Variable::Flow => eq.expr(Var::F(b))?.scaled(Scale::constant(sigma(b))),
                    });
                }
                // its rows, built here and then set (a direct PHS is one element of many states)
                let mut xr = vec![LinComb::default(); nd];
                let mut rr = vec![LinComb::default(); nd];
                for (i, k, c) in l.direct_entries(idx, DirectMatrix::J) {
                    add_coef(&mut xr[i], Known::Z((off + k) as u32), c);
                }
                for (i, k, c) in l.direct_entries(idx, DirectMatrix::R) {
                    add_coef(&mut rr[i], Known::Z((off + k) as u32), c);
                }
                for (i, j, c) in l.direct_entries(idx, DirectMatrix::G) {
                    let (cc, f) = match c {
                        Coef::Const(v) => (v, Factors::default()),
                        Coef::Atom(a) => (1.0, vec![(a as u32, 1)].into()),
                    };
                    xr[i].add_scaled_factors(&u[j], cc, &f);
                }
                for i in 0..nd {
                    xr[i].normalize();
                    rr[i].normalize();
                    rows.set(off + i, &xr[i].terms);
                    rd_rows.set(off + i, &rr[i].terms);
                    states[off + i] =
                        StateInfo { name: Name::join(&m.names[idx], &d.states()[i]), element: m.names[idx].clone() };
                    initial[off + i] = d.initial()[i];
                    book(Member::State(off + i));
                }
                energy.push(EnergyBlock::new(
                    m.names[idx].clone(),
                    off,
                    nd,
                    EnergyLaw::Vector(d.hamiltonian().clone()),
                ));
                let mut fills = Vec::new();
                for (k, mat) in [d.interconnection(), d.dissipation(), d.input_matrix()].into_iter().enumerate() {
                    if mat.fill_len() > 0 {
                        fills.push((l.direct_fill(idx)[k], mat.clone()));
                    }
                }
                directs.push(DirectSlot {
                    element: m.names[idx].clone(),
                    states: off..off + nd,
                    signals: l.modulation_signals(idx).to_vec(),
                    fills,
                });
                // the dissipators are the resistive elements, then every direct PHS
                book(Member::EnergyBlock(energy.len() - 1));
                book(Member::Dissipator(nr + directs.len() - 1));
            }
            _ => {}
        }
    }

    // signal names and atom names
    let mut signal_names = Vec::with_capacity(l.n_signals);
    let mut signal_owner = Vec::with_capacity(l.n_signals);
    let mut block_nodes = Vec::new();
    for &idx in &m.special.blocks {
        let node = &m.nodes[idx];
        if let FlatKind::Block(b) = &node.kind {
            for o in b.outputs() {
                signal_names.push(Name::from(b.signal_name(&m.names[idx], &o)));
                signal_owner.push(block_nodes.len());
                if let Some(owner) = node.owner {
                    members.push((owner, Member::Signal(signal_names.len() - 1)));
                }
            }
            block_nodes.push(idx);
        }
    }
    let mut atom_names = signal_names.clone();
    atom_names.resize(l.n_atoms, Name::default());
    let mut modulated_fill = vec![false; l.n_atoms];
    for &idx in &m.special.directs {
        let node = &m.nodes[idx];
        if let FlatKind::Direct(d) = &node.kind {
            for (k, mat) in [d.interconnection(), d.dissipation(), d.input_matrix()].into_iter().enumerate() {
                if let crate::direct::Matrix::Function { pattern, .. } = mat {
                    let base = l.direct_fill(idx)[k];
                    for (p, &(i, j)) in pattern.iter().enumerate() {
                        atom_names[base + p] = Name::from(format!("{}.{}[{i},{j}]", m.names[idx], ["J", "R", "G"][k]));
                        modulated_fill[base + p] = !d.modulation_names().is_empty();
                    }
                }
            }
        }
    }

    // measurements for block inputs
    let mut meas_rows = Vec::new();
    let mut blocks = Vec::new();
    let mut state_len = 0;
    for &idx in &block_nodes {
        let FlatKind::Block(block) = &m.nodes[idx].kind else { unreachable!() };
        let in_names = block.inputs();
        let mut srcs = Vec::new();
        for (k, r) in l.block_inputs(idx).iter().enumerate() {
            let unmeasurable = |reason: String| PhsError::UnmeasurableSignal {
                block: m.names[idx].to_string(),
                input: in_names[k].clone(),
                reason,
            };
            let from = &m.nodes[r.from];
            let src = match (r.quantity, &from.kind) {
                (FlatQuantity::Output(o), FlatKind::Block(_)) => BlockSource::Signal(l.signal_start(r.from) + o),
                (FlatQuantity::State(0), FlatKind::Storage(..)) => BlockSource::State(l.state_start(r.from)),
                (FlatQuantity::State(s), FlatKind::Direct(d)) if s < d.states().len() => {
                    BlockSource::State(l.state_start(r.from) + s)
                }
                (FlatQuantity::State(_), _) => {
                    return Err(unmeasurable(format!("'{}' has no such state", m.names[r.from])));
                }
                (FlatQuantity::Effort(p) | FlatQuantity::Flow(p), _) => {
                    let is_effort = matches!(r.quantity, FlatQuantity::Effort(_));
                    let lc = measure(m, &mut eq, r.from, p, is_effort).map_err(|e| match e {
                        PhsError::UnmeasurableSignal { reason, .. } => unmeasurable(reason),
                        other => other,
                    })?;
                    if let Some(t) = lc.terms.iter().find(|t| matches!(t.var, Known::Zeta(_))) {
                        let Known::Zeta(z) = t.var else { unreachable!() };
                        return Err(unmeasurable(format!(
                            "it depends on the resistive element '{}'; measure a storage or source bond instead",
                            resistors[z as usize].element
                        )));
                    }
                    if lc.terms.iter().flat_map(|t| t.factors.iter()).any(|&(a, _)| modulated_fill[a as usize]) {
                        return Err(unmeasurable("it depends on a modulated matrix of a direct PHS".into()));
                    }
                    meas_rows.push(lc);
                    BlockSource::Measure(meas_rows.len() - 1)
                }
                (FlatQuantity::Output(_), _) => {
                    return Err(unmeasurable(format!("'{}' is not a block", m.names[r.from])));
                }
            };
            srcs.push(src);
        }
        let outputs = l.signal_start(idx)..l.signal_start(idx) + block.outputs().len();
        let sl = block.state_len();
        let drives = inputs
            .iter()
            .enumerate()
            .filter(|(_, i)| matches!(i.drive, InputDrive::Signal(s) if outputs.contains(&s)))
            .map(|(j, _)| j)
            .collect();
        blocks.push(BlockSlot {
            name: m.names[idx].clone(),
            block: block.clone(),
            outputs,
            inputs: srcs,
            state: state_len..state_len + sl,
            drives,
            timing: block.timing(),
        });
        state_len += sl;
    }
    let meas = SparseProgram::from_rows(meas_rows.len(), |i| &meas_rows[i].terms, col_of(n, nr));
    let block_order = order_blocks(&blocks, &meas, &inputs, &signal_owner, n, nr)?;

    // power probes on the ports of modulated two-ports (energy routed by modulation)
    let mut probe_rows = Vec::new();
    let mut modulated = Vec::new();
    for &idx in &m.special.two_ports {
        let node = &m.nodes[idx];
        if let FlatKind::Transformer(Ratio::Signal) | FlatKind::Gyrator(Ratio::Signal) = node.kind {
            for b in [m.nth_bond(idx, 0), m.nth_bond(idx, 1)] {
                probe_rows.push(eq.owned(Var::E(b))?);
                probe_rows.push(eq.expr(Var::F(b))?.scaled(Scale::constant(m.sigma(b, idx))));
            }
            modulated.push(m.names[idx].to_string());
        }
    }
    // and on the outer bond of every subsystem port: power into the subsystem
    let mut boundary = Vec::new();
    for &idx in &m.special.port_junctions {
        let node = &m.nodes[idx];
        if let Some((inst, port)) = node.port_of.as_deref() {
            let b = m.bond_at(idx, 1).expect("validated: port junctions have their outer bond");
            probe_rows.push(eq.owned(Var::E(b))?);
            probe_rows.push(eq.expr(Var::F(b))?.scaled(Scale::constant(m.sigma(b, idx))));
            boundary.push((inst.clone(), port.clone()));
            if let Some(owner) = node.owner {
                members.push((owner, Member::Port(boundary.len() - 1)));
            }
        }
    }
    let probe = SparseProgram::from_rows(probe_rows.len(), |i| &probe_rows[i].terms, col_of(n, nr));
    let s = SparseProgram::from_rows(rows.len(), |i| rows.row(i), col_of(n, nr));
    let r_direct = SparseProgram::from_rows(rd_rows.len(), |i| rd_rows.row(i), col_of(n, nr));
    drop((rows, rd_rows));

    // resistive algebraic loops: resistors whose input reads another resistor's output
    let mut in_loop = vec![false; nr];
    for k in 0..nr {
        let row = n + k;
        for e in s.entries(row) {
            let c = s.col(e);
            if c >= n && c < n + nr {
                in_loop[k] = true;
                in_loop[c - n] = true;
            }
        }
    }
    let loop_set: Vec<usize> = (0..nr).filter(|&k| in_loop[k]).collect();
    if !loop_set.is_empty() {
        let names: Vec<&str> = loop_set.iter().map(|&k| resistors[k].element.as_str()).collect();
        notes.push(format!("resistive algebraic loop among {names:?}, solved by Newton at each evaluation"));
    }
    for &idx in &m.special.two_ports {
        if let Some((Ratio::Signal, true)) = division(m, setter, idx) {
            notes.push(format!(
                "'{}' divides by its modulated ratio in this causality; a zero ratio would be singular (swap its ports to avoid it)",
                m.names[idx]
            ));
        }
    }

    // fresh copies of the laws the steps call, allocated back to back in state order (see
    // `StorageLaw::relocated`)
    for b in energy.iter_mut() {
        if let EnergyLaw::Scalar(law) = &mut b.law
            && b.quadratic.is_none()
            && let Some(copy) = law.relocated()
        {
            *law = copy;
        }
    }
    let diag_k = (energy.len() == n && energy.iter().all(|b| b.quadratic.is_some()))
        .then(|| energy.iter().map(|b| b.quadratic.expect("checked")).collect());
    let subsystems = subsystem_table(&m.instances, &members);
    let measures_co_energy =
        blocks.iter().any(|b| b.inputs.iter().any(|s| matches!(s, crate::system::BlockSource::Measure(_))));
    let linear_resistors = (loop_set.is_empty() && resistors.iter().all(|r| r.linear.is_some()))
        .then(|| resistors.iter().map(|r| r.linear.expect("checked")).collect());
    let layout = crate::system::EnergyLayout::new(&energy);
    let phs = Phs {
        subsystems,
        names: NameIndex::default(),
        diag_k,
        states,
        energy,
        layout,
        initial,
        resistors,
        inputs,
        signal_names,
        blocks,
        block_order,
        block_state_len: state_len,
        directs,
        n_atoms: l.n_atoms,
        atom_names,
        s,
        r_direct,
        meas,
        probe,
        modulated,
        boundary,
        loop_set,
        notes,
        measures_co_energy,
        linear_resistors,
    };
    Ok(phs)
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
