//! Index layout of a compiled system: where each element's states, resistive port, input,
//! signals and runtime-filled matrix entries live, and which signal feeds which modulation input.

use super::equations::DirectMatrix;
use crate::direct::Matrix;
use crate::element::{Drive, Ratio};
use crate::error::{PhsError, Result};
use crate::graph::{FlatKind, FlatModel, FlatQuantity};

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

/// The (J, R, G) entries of a direct PHS with their coefficients.
pub(crate) type DirectEntries = [Vec<(usize, usize, Coef)>; 3];

#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub state_start: Vec<usize>,
    pub n_states: usize,
    pub zeta: Vec<usize>,
    pub n_zeta: usize,
    pub input: Vec<usize>,
    pub n_inputs: usize,
    pub signal_start: Vec<usize>,
    pub n_signals: usize,
    /// Per node: the signal feeding a modulated transformer's or gyrator's ratio, or a
    /// signal-driven source's value.
    pub signal_in: Vec<Option<usize>>,
    /// Per node: the signals feeding a resistive law's or a direct PHS's modulation inputs.
    pub modulation_signals: Vec<Vec<usize>>,
    pub block_inputs: Vec<Vec<BlockInputRef>>,
    /// Per direct node: its entries and fill atoms. Boxed, like every per-node table here
    /// kept small, so that the other nodes pay one pointer: these tables are allocated and
    /// written for every node, and at 10⁶ elements each byte per node is megabytes.
    pub direct: Vec<Option<Box<DirectLayout>>>,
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

impl Layout {
    pub fn new(m: &FlatModel) -> Result<Self> {
        let nn = m.nodes.len();
        let mut l = Layout {
            state_start: vec![NONE; nn],
            n_states: 0,
            zeta: vec![NONE; nn],
            n_zeta: 0,
            input: vec![NONE; nn],
            n_inputs: 0,
            signal_start: vec![NONE; nn],
            n_signals: 0,
            signal_in: vec![None; nn],
            modulation_signals: vec![Vec::new(); nn],
            block_inputs: vec![Vec::new(); nn],
            direct: vec![None; nn],
            n_atoms: 0,
        };
        for (n, node) in m.nodes.iter().enumerate() {
            match &node.kind {
                FlatKind::Storage(..) => {
                    l.state_start[n] = l.n_states;
                    l.n_states += 1;
                }
                FlatKind::Direct(d) => {
                    l.state_start[n] = l.n_states;
                    l.n_states += d.states().len();
                }
                FlatKind::Resistor(_) => {
                    l.zeta[n] = l.n_zeta;
                    l.n_zeta += 1;
                }
                FlatKind::Source(_) | FlatKind::External(_) => {
                    l.input[n] = l.n_inputs;
                    l.n_inputs += 1;
                }
                FlatKind::Block(b) => {
                    l.signal_start[n] = l.n_signals;
                    l.n_signals += b.outputs().len();
                }
                _ => {}
            }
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
                l.direct[n] = Some(Box::new(DirectLayout { entries: lists, fill }));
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
        let mut filled: Vec<Vec<Option<(usize, FlatQuantity)>>> =
            (0..m.nodes.len()).map(|n| vec![None; count(n)]).collect();
        for link in &m.links {
            let slot = filled[link.to].get_mut(link.input).ok_or_else(|| PhsError::WrongPortKind {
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
        for (n, slots) in filled.into_iter().enumerate() {
            if slots.is_empty() {
                continue;
            }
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
                    self.block_inputs[n].push(BlockInputRef { from, quantity: q });
                    continue;
                }
                match (q, &m.nodes[from].kind) {
                    (FlatQuantity::Output(o), FlatKind::Block(_)) => signals.push(self.signal_start[from] + o),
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
            if is_block {
                continue;
            }
            match &m.nodes[n].kind {
                FlatKind::Transformer(_) | FlatKind::Gyrator(_) | FlatKind::Source(_) if !signals.is_empty() => {
                    self.signal_in[n] = Some(signals[0])
                }
                FlatKind::Resistor(_) | FlatKind::Direct(_) => self.modulation_signals[n] = signals,
                _ => {}
            }
        }
        Ok(())
    }

    pub fn direct_entries(&self, n: usize, which: DirectMatrix) -> Vec<(usize, usize, Coef)> {
        let k = match which {
            DirectMatrix::J => 0,
            DirectMatrix::R => 1,
            DirectMatrix::G => 2,
        };
        self.direct[n].as_ref().map(|l| l.entries[k].clone()).unwrap_or_default()
    }

    /// The first fill atom of (J, R, G) of direct node `n`.
    pub fn direct_fill(&self, n: usize) -> [usize; 3] {
        self.direct[n].as_ref().map_or([NONE; 3], |l| l.fill)
    }
}
