//! The last stage: from the flat model, its causality and its layout to the compiled [`Phs`].
//!
//! ```text
//! one pass over the nodes ──► rows of S (ẋ, w, y) and R_direct, states, energies, dissipators, inputs, direct PHS
//! signal tables          ──► signal and atom names
//! block slots            ──► each block's input sources (measurements as rows), its outputs, its state
//! power probes           ──► the ports of modulated two-ports and of subsystems
//! resistive loops, notes, relocated laws ──► Phs
//! ```
//!
//! Each stage is a function of what the ones before it produced, called in this order: the
//! equation builder memoizes the expressions it forms, so the order of the calls is the order
//! of the terms in the compiled programs.

use super::equations::{Equations, Var, add_coef};
use super::expr::{Factors, Known, LinComb, Rows, Scale};
use super::layout::{Coef, DirectMatrix, Layout};
use super::{col_of, division, order_blocks};
use crate::element::{Drive, Ratio, StorageKind, Variable};
use crate::error::{PhsError, Result};
use crate::graph::{FlatKind, FlatModel, FlatQuantity};
use crate::name::Name;
use crate::system::ids::{Member, NameIndex, subsystem_table};
use crate::system::program::SparseProgram;
use crate::system::{
    BlockSlot, BlockSource, DirectSlot, EnergyBlock, EnergyLaw, InputDrive, InputPort, Phs, ResistiveForm,
    ResistivePort, StateInfo,
};

/// What the pass over the nodes forms: the rows of `S` (`ẋ` (n), then `w` (nr), then `y`
/// (ni)) and of the direct PHS' `R`, and the compiled system's tables.
struct Parts {
    rows: Rows,
    rd_rows: Rows,
    states: Vec<StateInfo>,
    energy: Vec<EnergyBlock>,
    initial: Vec<f64>,
    resistors: Vec<ResistivePort>,
    inputs: Vec<InputPort>,
    directs: Vec<DirectSlot>,
    /// The constraint equations (holonomic ones of direct PHS, in node order).
    constraints: Vec<crate::constraint::SystemConstraint>,
    /// What each node contributed, booked against the subsystem instance it came from.
    members: Vec<(u32, Member)>,
    notes: Vec<String>,
}

impl Parts {
    /// Books `member` against the instance `owner` (if the node came from one).
    fn book(&mut self, owner: Option<u32>, member: Member) {
        if let Some(owner) = owner {
            self.members.push((owner, member));
        }
    }
}

/// The compiler's context: the flat model, which node sets each bond's effort, the layout.
#[derive(Clone, Copy)]
struct Ctx<'a> {
    m: &'a FlatModel<'a>,
    setter: &'a [usize],
    l: &'a Layout,
}

/// Assembles the compiled system; the multiplier inputs at the flat nodes `eliminate` are
/// solved out where that is exact (`eliminate.rs`). Returns the system and the inputs solved
/// out.
pub(super) fn assemble(
    m: &FlatModel,
    setter: &[usize],
    l: &Layout,
    notes: Vec<String>,
    eliminate: &[usize],
) -> Result<(Phs, Vec<usize>)> {
    let (n, nr, ni) = (l.n_states, l.n_zeta, l.n_inputs);
    let cx = Ctx { m, setter, l };
    let mut eq = Equations::new(m, setter, l);
    let mut p = Parts {
        rows: Rows::new(n + nr + ni),
        rd_rows: Rows::new(n),
        states: vec![StateInfo { name: Name::default(), element: Name::default() }; n],
        energy: Vec::with_capacity(n), // at most one block per state
        initial: vec![0.0; n],
        resistors: Vec::with_capacity(nr),
        inputs: Vec::with_capacity(ni),
        directs: Vec::new(),
        constraints: Vec::new(),
        members: Vec::new(),
        notes,
    };
    for idx in 0..m.nodes.len() {
        match &m.nodes[idx].kind {
            FlatKind::Storage(kind, _) => storage(cx, &mut eq, &mut p, idx, *kind)?,
            FlatKind::Resistor(_) => resistor(cx, &mut eq, &mut p, idx)?,
            FlatKind::Source(_) | FlatKind::External(_) => input(cx, &mut eq, &mut p, idx)?,
            FlatKind::Direct(_) => direct(cx, &mut eq, &mut p, idx)?,
            _ => {}
        }
    }
    let js: Vec<usize> = eliminate.iter().map(|&idx| l.input(idx)).collect();
    let solved = super::eliminate::eliminate_all(&mut p.rows, &p.energy, n, nr, &js);
    let eliminated: Vec<usize> = solved.iter().map(|(j, _)| *j).collect();
    let signals = signal_tables(cx, &mut p.members);
    let (blocks, mut meas_rows, block_state_len) = block_slots(cx, &mut eq, &p, &signals)?;
    for (j, value) in &solved {
        for row in &mut meas_rows {
            super::eliminate::substitute(row, *j, value);
        }
    }
    let meas = SparseProgram::from_rows(meas_rows.len(), |i| &meas_rows[i].terms, col_of(n, nr));
    let block_order = order_blocks(&blocks, &meas, &p.inputs, &signals.owner, n, nr)?;
    let mut probes = power_probes(cx, &mut eq, &mut p.members)?;
    // what measures a multiplier solved out reads its value instead
    for (j, value) in &solved {
        for row in &mut probes.rows {
            super::eliminate::substitute(row, *j, value);
        }
    }
    let probe = SparseProgram::from_rows(probes.rows.len(), |i| &probes.rows[i].terms, col_of(n, nr));
    let s = SparseProgram::from_rows(p.rows.len(), |i| p.rows.row(i), col_of(n, nr));
    let r_direct = SparseProgram::from_rows(p.rd_rows.len(), |i| p.rd_rows.row(i), col_of(n, nr));
    let Parts { states, mut energy, initial, resistors, inputs, directs, constraints, members, mut notes, .. } = p;
    let loop_set = resistive_loop(&s, n, nr);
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
    relocate_laws(&mut energy);
    let diag_k = (energy.len() == n && energy.iter().all(|b| b.quadratic.is_some()))
        .then(|| energy.iter().map(|b| b.quadratic.expect("checked")).collect());
    let subsystems = subsystem_table(&m.instances, &members);
    let measures_co_energy = blocks.iter().any(|b| b.inputs.iter().any(|s| matches!(s, BlockSource::Measure(_))));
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
        signal_names: signals.names,
        blocks,
        block_order,
        block_state_len,
        directs,
        n_atoms: l.n_atoms,
        atom_names: signals.atom_names,
        s,
        r_direct,
        meas,
        probe,
        two_ports: probes.two_ports,
        boundary: probes.boundary,
        loop_set,
        notes,
        measures_co_energy,
        linear_resistors,
        constraints,
    };
    Ok((phs, eliminated))
}

/// A storage: its state's row of `ẋ` (the flow it receives, or the effort of an I element), its
/// energy block.
fn storage(cx: Ctx<'_>, eq: &mut Equations<'_>, p: &mut Parts, idx: usize, kind: StorageKind) -> Result<()> {
    let (m, l) = (cx.m, cx.l);
    let FlatKind::Storage(_, s) = &m.nodes[idx].kind else { return Ok(()) };
    let i = l.state_start(idx);
    let b = m.nth_bond(idx, 0);
    match kind {
        StorageKind::C => p.rows.set_scaled(i, eq.expr(Var::F(b))?.terms(), Scale::constant(m.sigma(b, idx))),
        StorageKind::I => p.rows.set(i, eq.expr(Var::E(b))?.terms()),
    }
    p.states[i] = StateInfo { name: Name::join(&m.names[idx], &s.state), element: m.names[idx].clone() };
    p.initial[i] = s.initial;
    p.energy.push(EnergyBlock::new(m.names[idx].clone(), i, 1, EnergyLaw::Scalar(s.law.clone())));
    let owner = m.nodes[idx].owner;
    p.book(owner, Member::State(i));
    p.book(owner, Member::EnergyBlock(p.energy.len() - 1));
    Ok(())
}

/// A resistive element: its row of `w` (its flow in resistance form, its effort in conductance
/// form) and its port.
fn resistor(cx: Ctx<'_>, eq: &mut Equations<'_>, p: &mut Parts, idx: usize) -> Result<()> {
    let (m, l) = (cx.m, cx.l);
    let FlatKind::Resistor(r) = &m.nodes[idx].kind else { return Ok(()) };
    let k = l.zeta(idx);
    let b = m.nth_bond(idx, 0);
    let form = if cx.setter[b] == idx { ResistiveForm::Resistance } else { ResistiveForm::Conductance };
    let wrow = l.n_states + k;
    match form {
        ResistiveForm::Resistance => {
            p.rows.set_scaled(wrow, eq.expr(Var::F(b))?.terms(), Scale::constant(m.sigma(b, idx)))
        }
        ResistiveForm::Conductance => p.rows.set(wrow, eq.expr(Var::E(b))?.terms()),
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
        p.notes.push(format!("resistor '{}' in conductance form (f = φ⁻¹(e))", m.names[idx]));
    }
    let linear = r.law.linear().map(|c| if form == ResistiveForm::Resistance { c } else { 1.0 / c });
    p.resistors.push(ResistivePort {
        element: m.names[idx].clone(),
        law: r.law.clone(),
        form,
        signals: l.modulation_signals(idx).to_vec(),
        linear,
    });
    p.book(m.nodes[idx].owner, Member::Dissipator(p.resistors.len() - 1));
    Ok(())
}

/// A source or an external input: its row of `y` (the conjugate of what it imposes) and its
/// input port.
fn input(cx: Ctx<'_>, eq: &mut Equations<'_>, p: &mut Parts, idx: usize) -> Result<()> {
    let (m, l) = (cx.m, cx.l);
    let j = l.input(idx);
    let b = m.nth_bond(idx, 0);
    let (variable, drive) = match &m.nodes[idx].kind {
        FlatKind::Source(s) => (
            s.kind,
            match &s.drive {
                Drive::Time(f) => InputDrive::Time(f.clone()),
                Drive::Signal => InputDrive::Signal(l.signal_in(idx).expect("linked (checked by layout)")),
                Drive::External => InputDrive::External,
            },
        ),
        FlatKind::External(v) => (*v, InputDrive::External),
        _ => return Ok(()),
    };
    let yrow = l.n_states + l.n_zeta + j;
    match variable {
        Variable::Effort => p.rows.set_scaled(yrow, eq.expr(Var::F(b))?.terms(), Scale::constant(-m.sigma(b, idx))),
        Variable::Flow => p.rows.set(yrow, eq.expr(Var::E(b))?.terms()),
    }
    p.inputs.push(InputPort {
        element: m.names[idx].clone(),
        name: Name::join(&m.names[idx], variable.letter()),
        output: Name::join(&m.names[idx], variable.conjugate().letter()),
        variable,
        drive,
    });
    p.book(m.nodes[idx].owner, Member::Input(p.inputs.len() - 1));
    Ok(())
}

/// A PHS written directly: its rows of `ẋ` and `R_direct` from its `J`, `R`, `G` (its port
/// inputs as expressions of its neighbours), its states and energy block, its slot.
fn direct(cx: Ctx<'_>, eq: &mut Equations<'_>, p: &mut Parts, idx: usize) -> Result<()> {
    let (m, l) = (cx.m, cx.l);
    let FlatKind::Direct(d) = &m.nodes[idx].kind else { return Ok(()) };
    let off = l.state_start(idx);
    let nd = d.states().len();
    // port inputs u_j as expressions of the neighbours
    let mut u = Vec::new();
    for (k, port) in d.ports().iter().enumerate() {
        let b = m.bond_at(idx, k).expect("validated");
        u.push(match port.input {
            Variable::Effort => eq.owned(Var::E(b))?,
            Variable::Flow => eq.expr(Var::F(b))?.scaled(Scale::constant(m.sigma(b, idx))),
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
    let owner = m.nodes[idx].owner;
    for i in 0..nd {
        xr[i].normalize();
        rr[i].normalize();
        p.rows.set(off + i, &xr[i].terms);
        p.rd_rows.set(off + i, &rr[i].terms);
        p.states[off + i] =
            StateInfo { name: Name::join(&m.names[idx], &d.states()[i]), element: m.names[idx].clone() };
        p.initial[off + i] = d.initial()[i];
        p.book(owner, Member::State(off + i));
    }
    p.energy.push(EnergyBlock::new(m.names[idx].clone(), off, nd, EnergyLaw::Vector(d.hamiltonian().clone())));
    for c in d.constraints() {
        use crate::constraint::{ConstraintKind, FunctionRef, SystemConstraint};
        p.constraints.push(SystemConstraint {
            name: Name::join(&m.names[idx], &c.name),
            element: m.names[idx].clone(),
            equation: format!("{} = 0", c.formula),
            kind: ConstraintKind::Holonomic { states: off..off + nd, function: FunctionRef(c.function.clone()) },
        });
    }
    let mut fills = Vec::new();
    let mut dissipation = None;
    for (k, mat) in [d.interconnection(), d.dissipation(), d.input_matrix()].into_iter().enumerate() {
        if mat.fill_len() > 0 {
            if k == 1 {
                dissipation = Some(fills.len());
            }
            fills.push((l.direct_fill(idx)[k], mat.clone()));
        }
    }
    p.directs.push(DirectSlot {
        element: m.names[idx].clone(),
        states: off..off + nd,
        signals: l.modulation_signals(idx).to_vec(),
        fills,
        dissipation,
    });
    // the dissipators are the resistive elements, then every direct PHS
    p.book(owner, Member::EnergyBlock(p.energy.len() - 1));
    p.book(owner, Member::Dissipator(l.n_zeta + p.directs.len() - 1));
    Ok(())
}

/// The signals (the blocks' outputs, in block order) and the atoms of the symbolic
/// coefficients (the signals, then the entries of the direct PHS' state-dependent matrices).
struct Signals {
    names: Vec<Name>,
    /// The block (its place in `blocks`) whose output each signal is.
    owner: Vec<usize>,
    /// The blocks' nodes, in order.
    blocks: Vec<usize>,
    atom_names: Vec<Name>,
    /// The atoms that are entries of a modulated matrix (a measurement must not read them).
    modulated_fill: Vec<bool>,
}

fn signal_tables(cx: Ctx<'_>, members: &mut Vec<(u32, Member)>) -> Signals {
    let (m, l) = (cx.m, cx.l);
    let mut names = Vec::with_capacity(l.n_signals);
    let mut owner = Vec::with_capacity(l.n_signals);
    let mut blocks = Vec::new();
    for &idx in &m.special.blocks {
        let node = &m.nodes[idx];
        if let FlatKind::Block(b) = &node.kind {
            for o in b.outputs() {
                names.push(Name::from(b.signal_name(&m.names[idx], &o)));
                owner.push(blocks.len());
                if let Some(inst) = node.owner {
                    members.push((inst, Member::Signal(names.len() - 1)));
                }
            }
            blocks.push(idx);
        }
    }
    let mut atom_names = names.clone();
    atom_names.resize(l.n_atoms, Name::default());
    let mut modulated_fill = vec![false; l.n_atoms];
    for &idx in &m.special.directs {
        let node = &m.nodes[idx];
        if let FlatKind::Direct(d) = &node.kind {
            for (k, mat) in [d.interconnection(), d.dissipation(), d.input_matrix()].into_iter().enumerate() {
                if let crate::direct::Matrix::Function { pattern, .. } = mat {
                    let base = l.direct_fill(idx)[k];
                    for (q, &(i, j)) in pattern.iter().enumerate() {
                        atom_names[base + q] = Name::from(format!("{}.{}[{i},{j}]", m.names[idx], ["J", "R", "G"][k]));
                        modulated_fill[base + q] = !d.modulation_names().is_empty();
                    }
                }
            }
        }
    }
    Signals { names, owner, blocks, atom_names, modulated_fill }
}

/// Each block's slot: where its inputs come from (a signal, a state, or a measurement formed
/// as a row of its own), its outputs, its state, the inputs it drives; with the measurement
/// rows and the length of all the blocks' state.
fn block_slots(
    cx: Ctx<'_>,
    eq: &mut Equations<'_>,
    p: &Parts,
    signals: &Signals,
) -> Result<(Vec<BlockSlot>, Vec<LinComb>, usize)> {
    let (m, l) = (cx.m, cx.l);
    let mut meas_rows = Vec::new();
    let mut blocks = Vec::new();
    let mut state_len = 0;
    for &idx in &signals.blocks {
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
                (FlatQuantity::Effort(port) | FlatQuantity::Flow(port), _) => {
                    let is_effort = matches!(r.quantity, FlatQuantity::Effort(_));
                    let lc = super::measure(m, eq, r.from, port, is_effort).map_err(|e| match e {
                        PhsError::UnmeasurableSignal { reason, .. } => unmeasurable(reason),
                        other => other,
                    })?;
                    if let Some(t) = lc.terms.iter().find(|t| matches!(t.var, Known::Zeta(_))) {
                        let Known::Zeta(z) = t.var else { unreachable!() };
                        return Err(unmeasurable(format!(
                            "it depends on the resistive element '{}'; measure a storage or source bond instead",
                            p.resistors[z as usize].element
                        )));
                    }
                    if lc.terms.iter().flat_map(|t| t.factors.iter()).any(|&(a, _)| signals.modulated_fill[a as usize])
                    {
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
        if let Some(k) = block.switch_slot().filter(|&k| k >= sl) {
            return Err(PhsError::SignalBlock {
                block: m.names[idx].to_string(),
                message: format!("its switch slot {k} is outside its state of length {sl}"),
            });
        }
        let drives = p
            .inputs
            .iter()
            .enumerate()
            .filter(|(_, i)| matches!(i.drive, InputDrive::Signal(s) if outputs.contains(&s)))
            .map(|(j, _)| j)
            .collect();
        let pass_through = block.passes_through() && srcs.len() == 1 && outputs.len() == 1;
        blocks.push(BlockSlot {
            name: m.names[idx].clone(),
            block: block.clone(),
            outputs,
            inputs: srcs,
            state: state_len..state_len + sl,
            drives,
            timing: block.timing(),
            external: block.open_input().map(|_| blocks.iter().filter(|b: &&BlockSlot| b.external.is_some()).count()),
            pass_through,
        });
        state_len += sl;
    }
    Ok((blocks, meas_rows, state_len))
}

/// The power probes: effort and flow rows on both ports of every two-port, modulated or not (the
/// energy it carries across, which the ledger books net and gross), and on the outer bond of
/// every subsystem port (the power into the subsystem).
struct Probes {
    rows: Vec<LinComb>,
    two_ports: Vec<String>,
    boundary: Vec<(String, String)>,
}

fn power_probes(cx: Ctx<'_>, eq: &mut Equations<'_>, members: &mut Vec<(u32, Member)>) -> Result<Probes> {
    let m = cx.m;
    let mut rows = Vec::new();
    // `special.two_ports` holds exactly the transformers and gyrators, modulated or not
    let mut two_ports = Vec::with_capacity(m.special.two_ports.len());
    for &idx in &m.special.two_ports {
        for b in [m.nth_bond(idx, 0), m.nth_bond(idx, 1)] {
            rows.push(eq.owned(Var::E(b))?);
            rows.push(eq.expr(Var::F(b))?.scaled(Scale::constant(m.sigma(b, idx))));
        }
        two_ports.push(m.names[idx].to_string());
    }
    let mut boundary = Vec::new();
    for &idx in &m.special.port_junctions {
        let node = &m.nodes[idx];
        if let Some((inst, port)) = node.port_of.as_deref() {
            // a free port left unbonded outside carries no power: not a boundary
            let Some(b) = m.bond_at(idx, 1) else { continue };
            rows.push(eq.owned(Var::E(b))?);
            rows.push(eq.expr(Var::F(b))?.scaled(Scale::constant(m.sigma(b, idx))));
            boundary.push((inst.clone(), port.clone()));
            if let Some(owner) = node.owner {
                members.push((owner, Member::Port(boundary.len() - 1)));
            }
        }
    }
    Ok(Probes { rows, two_ports, boundary })
}

/// The resistive elements in an algebraic loop: those whose row of `w` reads another's `ζ`, and
/// those read.
fn resistive_loop(s: &SparseProgram, n: usize, nr: usize) -> Vec<usize> {
    let mut in_loop = vec![false; nr];
    for k in 0..nr {
        for e in s.entries(n + k) {
            let c = s.col(e);
            if c >= n && c < n + nr {
                in_loop[k] = true;
                in_loop[c - n] = true;
            }
        }
    }
    (0..nr).filter(|&k| in_loop[k]).collect()
}

/// Fresh copies of the laws the steps call, allocated back to back in state order (see
/// `StorageLaw::relocated`).
fn relocate_laws(energy: &mut [EnergyBlock]) {
    for b in energy.iter_mut() {
        if let EnergyLaw::Scalar(law) = &mut b.law
            && b.quadratic.is_none()
            && let Some(copy) = law.relocated()
        {
            *law = copy;
        }
    }
}
