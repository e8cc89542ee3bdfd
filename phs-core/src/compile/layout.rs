//! Index layout of a compiled system: where each element's states, resistive port, input,
//! signals and runtime-filled matrix entries live, and which signal feeds which modulation input.

use std::collections::HashMap;

use crate::direct::Matrix;
use crate::element::{Drive, Ratio};
use crate::error::{PhsError, Result};
use crate::graph::{FlatKind, FlatModel, FlatQuantity};

/// Which matrix of a direct PHS.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DirectMatrix {
    J,
    R,
    G,
}

/// A coefficient of a directly written matrix: a constant, or atom `k` filled at run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Coef {
    Const(f64),
    Atom(usize),
}

/// Where a block input comes from, before expressions are built.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockInputRef {
    pub from: usize,
    pub quantity: FlatQuantity,
}

pub(crate) const NONE: usize = usize::MAX;

/// What feeds each modulation or block input of a node (while links are resolved).
type InputSlots = Vec<Option<(usize, FlatQuantity)>>;

/// An entry of [`Layout::index`] for nodes without one.
const NO_INDEX: u32 = u32::MAX;

/// The (J, R, G) entries of a direct PHS with their coefficients.
pub(crate) type DirectEntries = [Vec<(usize, usize, Coef)>; 3];

/// Where everything of the compiled system lives, by flat node. One table has an entry for
/// every node (`index`, four bytes); what only some nodes have (modulation signals, block
/// inputs, a direct PHS's entries) is kept for those nodes alone, so that a model of 10⁶
/// dampers and springs pays four bytes a node here.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Per node: its first state (storage, direct PHS), its resistive port (resistor), its
    /// input (source, open port) or its first signal (block); [`NO_INDEX`] for the others.
    index: Vec<u32>,
    pub n_states: usize,
    pub n_zeta: usize,
    pub n_inputs: usize,
    pub n_signals: usize,
    /// The signals feeding each node's modulation inputs, for the nodes that have some: a
    /// modulated transformer's or gyrator's ratio, a signal-driven source's value, a resistive
    /// law's or a direct PHS's modulation inputs.
    signals: HashMap<usize, Vec<usize>>,
    /// Each block's inputs.
    block_inputs: HashMap<usize, Vec<BlockInputRef>>,
    /// Each direct PHS's entries and fill atoms.
    direct: HashMap<usize, DirectLayout>,
    pub n_atoms: usize,
}

/// The layout of a direct PHS element.
#[derive(Debug, Clone)]
pub(crate) struct DirectLayout {
    /// (J, R, G) entries with their coefficients.
    pub entries: DirectEntries,
    /// First fill atom of (J, R, G).
    pub fill: [usize; 3],
}

/// `i` as a 32-bit index, or the error for a model with more than 2³² − 1 `what`.
pub(crate) fn index32(i: usize, what: &str) -> Result<u32> {
    u32::try_from(i).ok().filter(|&i| i < u32::MAX).ok_or_else(|| PhsError::TooLarge {
        what: what.into(),
        count: i,
        limit: u32::MAX as usize - 1,
    })
}

impl Layout {
    pub fn new(m: &FlatModel) -> Result<Self> {
        let mut l = Layout {
            index: Vec::with_capacity(m.nodes.len()),
            n_states: 0,
            n_zeta: 0,
            n_inputs: 0,
            n_signals: 0,
            signals: HashMap::new(),
            block_inputs: HashMap::new(),
            direct: HashMap::new(),
            n_atoms: 0,
        };
        let index = |i: usize| index32(i, "states, dissipators, inputs or signals");
        for node in &m.nodes {
            let (counter, len) = match &node.kind {
                FlatKind::Storage(..) => (&mut l.n_states, 1),
                FlatKind::Direct(d) => (&mut l.n_states, d.states().len()),
                FlatKind::Resistor(_) => (&mut l.n_zeta, 1),
                FlatKind::Source(_) | FlatKind::External(_) => (&mut l.n_inputs, 1),
                FlatKind::Block(b) => (&mut l.n_signals, b.outputs().len()),
                _ => {
                    l.index.push(NO_INDEX);
                    continue;
                }
            };
            l.index.push(index(*counter)?);
            *counter += len;
        }
        // atoms: the signals first (atom k = signal k), then direct-matrix fill values
        l.n_atoms = l.n_signals;
        for &n in &m.special.directs {
            if let FlatKind::Direct(d) = &m.nodes[n].kind {
                let mats = [d.interconnection(), d.dissipation(), d.input_matrix()];
                let mut lists: DirectEntries = Default::default();
                let mut fill = [NONE; 3];
                for (k, mat) in mats.iter().enumerate() {
                    fill[k] = l.n_atoms;
                    match mat {
                        Matrix::Constant { entries, .. } => {
                            lists[k] = entries.iter().map(|&(i, j, v)| (i, j, Coef::Const(v))).collect();
                        }
                        Matrix::Function { pattern, .. } => {
                            lists[k] = pattern
                                .iter()
                                .enumerate()
                                .map(|(p, &(i, j))| (i, j, Coef::Atom(l.n_atoms + p)))
                                .collect();
                            l.n_atoms += pattern.len();
                        }
                    }
                }
                l.direct.insert(n, DirectLayout { entries: lists, fill });
            }
        }
        l.resolve_links(m)?;
        Ok(l)
    }

    fn resolve_links(&mut self, m: &FlatModel) -> Result<()> {
        let inputs_of = |n: usize| -> Vec<String> {
            match &m.nodes[n].kind {
                FlatKind::Transformer(Ratio::Signal) | FlatKind::Gyrator(Ratio::Signal) => vec!["ratio".into()],
                FlatKind::Source(s) if matches!(s.drive, Drive::Signal) => vec!["value".into()],
                FlatKind::Resistor(r) => (0..r.law.modulation_inputs()).map(|k| r.law.modulation_name(k)).collect(),
                FlatKind::Direct(d) => d.modulation_names().to_vec(),
                FlatKind::Block(b) => b.inputs(),
                _ => vec![],
            }
        };
        let count = |n: usize| -> usize {
            match &m.nodes[n].kind {
                FlatKind::Transformer(Ratio::Signal) | FlatKind::Gyrator(Ratio::Signal) => 1,
                FlatKind::Source(s) if matches!(s.drive, Drive::Signal) => 1,
                FlatKind::Resistor(r) => r.law.modulation_inputs(),
                FlatKind::Direct(d) => d.modulation_names().len(),
                FlatKind::Block(b) => b.inputs().len(),
                _ => 0,
            }
        };
        // the inputs of the nodes that have some, in node order (so found by binary search)
        let mut filled: Vec<(usize, InputSlots)> = Vec::new();
        for n in 0..m.nodes.len() {
            let k = count(n);
            if k > 0 {
                filled.push((n, vec![None; k]));
            }
        }
        for link in &m.links {
            let at = filled.binary_search_by_key(&link.to, |&(n, _)| n);
            let slots = at.map_or(&mut [][..], |i| &mut filled[i].1[..]);
            let slot = slots.get_mut(link.input).ok_or_else(|| PhsError::WrongPortKind {
                element: m.names[link.to].to_string(),
                reason: format!("no signal input #{}", link.input),
            })?;
            if slot.is_some() {
                return Err(PhsError::InputLinkedTwice {
                    element: m.names[link.to].to_string(),
                    input: inputs_of(link.to)[link.input].clone(),
                });
            }
            *slot = Some((link.from, link.quantity));
        }
        for (n, slots) in filled {
            let names = inputs_of(n);
            let is_block = matches!(m.nodes[n].kind, FlatKind::Block(_));
            let mut signals = Vec::new();
            for (k, slot) in slots.into_iter().enumerate() {
                let Some((from, q)) = slot else {
                    return Err(PhsError::UnconnectedModulation {
                        element: m.names[n].to_string(),
                        input: names[k].clone(),
                    });
                };
                if is_block {
                    self.block_inputs.entry(n).or_default().push(BlockInputRef { from, quantity: q });
                    continue;
                }
                match (q, &m.nodes[from].kind) {
                    (FlatQuantity::Output(o), FlatKind::Block(_)) => signals.push(self.signal_start(from) + o),
                    _ => {
                        return Err(PhsError::WrongPortKind {
                            element: m.names[n].to_string(),
                            reason: format!(
                                "modulation input '{}' takes a signal block output, not a measurement of '{}'; \
                                 put a block (e.g. a gain) between them",
                                names[k], m.names[from]
                            ),
                        });
                    }
                }
            }
            if !is_block {
                self.signals.insert(n, signals);
            }
        }
        Ok(())
    }

    /// The first state of storage or direct PHS `n`.
    pub fn state_start(&self, n: usize) -> usize {
        self.index[n] as usize
    }
    /// The resistive port of resistor `n`.
    pub fn zeta(&self, n: usize) -> usize {
        self.index[n] as usize
    }
    /// The input of source or open port `n`.
    pub fn input(&self, n: usize) -> usize {
        self.index[n] as usize
    }
    /// The first signal of block `n`.
    pub fn signal_start(&self, n: usize) -> usize {
        self.index[n] as usize
    }
    /// The signal feeding a modulated transformer's or gyrator's ratio, or a signal-driven
    /// source's value.
    pub fn signal_in(&self, n: usize) -> Option<usize> {
        self.signals.get(&n).and_then(|s| s.first().copied())
    }
    /// The signals feeding a resistive law's or a direct PHS's modulation inputs.
    pub fn modulation_signals(&self, n: usize) -> &[usize] {
        self.signals.get(&n).map_or(&[], Vec::as_slice)
    }
    /// Where block `n`'s inputs come from.
    pub fn block_inputs(&self, n: usize) -> &[BlockInputRef] {
        self.block_inputs.get(&n).map_or(&[], Vec::as_slice)
    }

    pub fn direct_entries(&self, n: usize, which: DirectMatrix) -> Vec<(usize, usize, Coef)> {
        let k = match which {
            DirectMatrix::J => 0,
            DirectMatrix::R => 1,
            DirectMatrix::G => 2,
        };
        self.direct.get(&n).map(|l| l.entries[k].clone()).unwrap_or_default()
    }

    /// The first fill atom of (J, R, G) of direct node `n`.
    pub fn direct_fill(&self, n: usize) -> [usize; 3] {
        self.direct.get(&n).map_or([NONE; 3], |l| l.fill)
    }
}
