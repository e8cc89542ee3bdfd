//! The compiled port-Hamiltonian system.
//!
//! ```text
//! ẋ = (J(x,m) − R(x,m)) ∇H(x) + G(x,m) u,        y = G(x,m)ᵀ ∇H(x)
//! ```
//!
//! Internally [`Phs`] keeps the *junction structure* `S`, a sparse skew-symmetric map from the
//! co-energies `z = ∇H(x)`, the resistor outputs `ζ` and the inputs `u` to the state rates, the
//! resistor inputs `w` and the outputs:
//!
//! ```text
//! [ ẋ ; w ; −y ] = S(m) [ z ; ζ ; u ],    S = −Sᵀ,    ζ = φ(w)  with ζ·w ≥ 0
//! ```
//!
//! plus, for PHS written directly, their `R` term `ẋ −= R_d z`. Skew `S` is what makes every
//! evaluation satisfy the power balance `zᵀẋ = −ζᵀw − zᵀR_d z + uᵀy` to round-off, for any
//! modulation and any (even non-physical) `z`, which is exactly what a discrete-gradient
//! integrator needs. The familiar `J`, `R`, `G` are derived from `S` and the resistive laws at a
//! point by [`Phs::matrices`]; for linear resistors they are exact and constant.
//!
//! Evaluation uses a [`Workspace`] created once per system; after that nothing allocates.

mod block_eval;
mod bounds;
mod describe;
mod drive;
mod eval;
pub(crate) mod ids;
mod jacobian;
mod layout;
mod loops;
mod matrices;
pub(crate) mod program;
mod psd;
mod sparse;
mod switch;

pub use bounds::{DIAGONAL_PROBE_STATES, UnboundedEnergy};
pub use eval::{PowerBalance, Workspace};
pub use ids::{DissipatorId, EnergyBlockId, InputId, PortId, SignalId, StateId, Subsystem, SubsystemId};
pub use jacobian::{FlowJacobian, SignalCoupling};
pub use layout::{EnergyLayout, QuadraticBlock, ScalarBlock};
pub use matrices::PhsMatrices;
pub use sparse::SparseMatrix;
pub use switch::SwitchSlot;

use std::sync::Arc;

use crate::direct::Matrix;
use crate::element::Variable;
use crate::laws::{Hamiltonian, ResistiveLaw, StorageLaw, TimeFunction};
use crate::name::Name;
use crate::signal::{BlockTiming, SignalBlock};
use program::SparseProgram;

/// A state of the compiled system.
#[derive(Debug, Clone, PartialEq)]
pub struct StateInfo {
    /// Hierarchical name (`mass.p`, `controller.tank.s`).
    pub name: Name,
    /// The element that owns it.
    pub element: Name,
}

/// The energy law of a group of states.
#[derive(Debug, Clone)]
pub enum EnergyLaw {
    /// One state of a one-port storage.
    Scalar(Arc<dyn StorageLaw>),
    /// Several states of a direct PHS.
    Vector(Arc<dyn Hamiltonian>),
}

/// A storage element of the compiled system and the states it covers.
#[derive(Debug, Clone)]
pub struct EnergyBlock {
    /// Element name.
    pub element: Name,
    /// First state index.
    pub start: usize,
    /// Number of states.
    pub len: usize,
    /// The law.
    pub law: EnergyLaw,
    /// `Some(k)` for a one-state block with `H = k x²/2` (evaluated without calling the law).
    pub quadratic: Option<f64>,
}

impl EnergyBlock {
    pub(crate) fn new(element: Name, start: usize, len: usize, law: EnergyLaw) -> Self {
        let quadratic = match &law {
            EnergyLaw::Scalar(l) => l.quadratic(),
            EnergyLaw::Vector(_) => None,
        };
        Self { element, start, len, law, quadratic }
    }
    /// Energy of this block for the full state vector `x`.
    pub fn energy(&self, x: &[f64]) -> f64 {
        if let Some(k) = self.quadratic {
            return crate::laws::quadratic_energy(k, x[self.start]);
        }
        let xs = &x[self.start..self.start + self.len];
        match &self.law {
            EnergyLaw::Scalar(l) => l.energy(xs[0]),
            EnergyLaw::Vector(h) => h.energy(xs),
        }
    }
    /// The block's energy at `x` and its round-off scale ([`Hamiltonian::energy_and_scale`];
    /// `|H_b|` for a one-state storage).
    pub fn energy_and_scale(&self, x: &[f64]) -> (f64, f64) {
        match &self.law {
            EnergyLaw::Vector(h) => h.energy_and_scale(&x[self.start..self.start + self.len]),
            EnergyLaw::Scalar(_) => {
                let h = self.energy(x);
                (h, h.abs())
            }
        }
    }
    /// True when the block's energy is quadratic.
    pub fn is_quadratic(&self) -> bool {
        match &self.law {
            EnergyLaw::Scalar(_) => self.quadratic.is_some(),
            EnergyLaw::Vector(h) => h.quadratic().is_some(),
        }
    }
}

/// Which form a resistive port takes in the chosen causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResistiveForm {
    /// `e = φ(f)`: the flow is the input `w`, the effort the output `ζ`.
    Resistance,
    /// `f = φ⁻¹(e)`: the effort is the input, the flow the output.
    Conductance,
}

/// A resistive element of the compiled system.
#[derive(Debug, Clone)]
pub struct ResistivePort {
    /// Element name.
    pub element: Name,
    /// The law.
    pub law: Arc<dyn ResistiveLaw>,
    /// Its causal form.
    pub form: ResistiveForm,
    pub(crate) signals: Vec<usize>,
    /// `ζ = c·w` for linear laws (`c = r` or `1/r` by form), evaluated without calling the law.
    pub(crate) linear: Option<f64>,
}

/// Where an input's value comes from.
#[derive(Debug, Clone)]
pub enum InputDrive {
    /// A source's time function.
    Time(Arc<dyn TimeFunction>),
    /// A signal (modulated source), by signal index.
    Signal(usize),
    /// Set by the caller ([`Workspace::set_external`]).
    External,
    /// The multiplier of a storage in derivative causality: an unknown the step solves for so
    /// that its output vanishes (see [`crate::constraint`]); held in the workspace like an
    /// external input.
    Multiplier,
}

/// An input `uⱼ` with its conjugate output `yⱼ`.
#[derive(Debug, Clone)]
pub struct InputPort {
    /// The source or port element.
    pub element: Name,
    /// Name of the input (`force.e`).
    pub name: Name,
    /// Name of the conjugate output (`force.f`).
    pub output: Name,
    /// Which variable `u` is.
    pub variable: Variable,
    /// Where `u` comes from.
    pub drive: InputDrive,
}

/// Where a block input's value comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum BlockSource {
    State(usize),
    Signal(usize),
    Measure(usize),
}

#[derive(Debug, Clone)]
pub(crate) struct BlockSlot {
    pub name: Name,
    pub block: Arc<dyn SignalBlock>,
    pub outputs: std::ops::Range<usize>,
    pub inputs: Vec<BlockSource>,
    pub state: std::ops::Range<usize>,
    /// Inputs (uⱼ) driven by this block's outputs.
    pub drives: Vec<usize>,
    /// When the block is evaluated ([`SignalBlock::timing`](crate::SignalBlock::timing)).
    pub timing: BlockTiming,
    /// `Some(k)`: the system's signal input `k` ([`SignalBlock::open_input`](crate::SignalBlock::open_input)), its output
    /// read from the workspace instead of evaluated
    pub external: Option<usize>,
    /// Its output is its one input ([`SignalBlock::passes_through`](crate::SignalBlock::passes_through)): copied, not evaluated
    pub pass_through: bool,
}

/// Whether an update computes the co-energy `∇H(x)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gradient {
    /// Always: the flow reads it from the workspace.
    Compute,
    /// Only when a signal block measures a co-energy: the caller hands its own (a discrete
    /// gradient) to [`Phs::flow_inplace`].
    IfMeasured,
}

/// Which blocks an update or a commit evaluates.
///
/// `periods[b]` is block `b`'s sample period in steps for the run (0: continuous), in the
/// order of [`Phs::block_names`]; the simulation loop resolves it from each block's
/// [`BlockTiming`] and the run's mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockSelection<'a> {
    /// Every block.
    All,
    /// The continuous blocks (period 0).
    Continuous(&'a [usize]),
    /// The sampled blocks due at step `step` (period `p > 0` with `step` a multiple of `p`).
    Due {
        /// Periods per block.
        periods: &'a [usize],
        /// The step.
        step: usize,
    },
    /// The continuous blocks and the sampled ones due at `step`.
    ContinuousAndDue {
        /// Periods per block.
        periods: &'a [usize],
        /// The step.
        step: usize,
    },
}

impl BlockSelection<'_> {
    /// True when block `b` is selected.
    #[inline]
    pub fn includes(self, b: usize) -> bool {
        let due = |p: usize, k: usize| p > 0 && k.is_multiple_of(p);
        match self {
            BlockSelection::All => true,
            BlockSelection::Continuous(p) => p[b] == 0,
            BlockSelection::Due { periods, step } => due(periods[b], step),
            BlockSelection::ContinuousAndDue { periods, step } => periods[b] == 0 || due(periods[b], step),
        }
    }
}

#[derive(Debug, Clone)]
pub(crate) struct DirectSlot {
    pub element: Name,
    pub states: std::ops::Range<usize>,
    pub signals: Vec<usize>,
    /// (first atom, matrix) for each runtime-filled matrix.
    pub fills: Vec<(usize, Matrix)>,
    /// Which of `fills` is `R` (state-dependent), checked ⪰ 0 wherever it is evaluated.
    pub dissipation: Option<usize>,
}

/// A compiled port-Hamiltonian system. Create it with [`compile`](crate::compile) (from a
/// bond graph) or [`DirectPhs`](crate::DirectPhs) + [`compile`](crate::compile).
#[derive(Debug, Clone)]
pub struct Phs {
    pub(crate) states: Vec<StateInfo>,
    pub(crate) energy: Vec<EnergyBlock>,
    /// `energy` split by kind for the step's loops (built with it, never changed apart)
    pub(crate) layout: EnergyLayout,
    pub(crate) initial: Vec<f64>,
    pub(crate) resistors: Vec<ResistivePort>,
    pub(crate) inputs: Vec<InputPort>,
    pub(crate) signal_names: Vec<Name>,
    pub(crate) blocks: Vec<BlockSlot>,
    pub(crate) block_order: Vec<usize>,
    pub(crate) block_state_len: usize,
    pub(crate) directs: Vec<DirectSlot>,
    pub(crate) n_atoms: usize,
    pub(crate) atom_names: Vec<Name>,
    /// rows [ẋ (n) | w (nr) | y (ni)], columns [z (n) | ζ (nr) | u (ni)]
    pub(crate) s: SparseProgram,
    /// n × n over z
    pub(crate) r_direct: SparseProgram,
    pub(crate) meas: SparseProgram,
    /// per modulated two-port: rows e₀, f₀ᵉˡ, e₁, f₁ᵉˡ
    pub(crate) probe: SparseProgram,
    pub(crate) two_ports: Vec<String>,
    /// subsystem ports (instance, port), probed after the modulated elements
    pub(crate) boundary: Vec<(String, String)>,
    /// resistive ports whose input depends on other resistors' outputs (algebraic loops)
    pub(crate) loop_set: Vec<usize>,
    pub(crate) notes: Vec<String>,
    /// `Some(k)` when `H = ½ Σ kᵢ xᵢ²` (every storage a linear one-port): hot loops then work
    /// on this dense vector instead of the blocks.
    pub(crate) diag_k: Option<Vec<f64>>,
    /// The embedded subsystem instances and what came from each (built by the flattening).
    pub(crate) subsystems: Vec<Subsystem>,
    /// Name → position maps, each built on the first lookup it serves.
    pub(crate) names: ids::NameIndex,
    /// Some block reads a measurement, which involves the co-energy `∇H(x)` of the evaluation
    /// point ([`Phs::measures_co_energy`]); decided once at compile time.
    pub(crate) measures_co_energy: bool,
    /// `Some(c)` when every resistive port is linear (`ζₖ = cₖ wₖ`) and none is in an
    /// algebraic loop: the evaluation then runs over this dense vector instead of the
    /// resistors' descriptions (a cache line or two each, on a model of 10⁶ dampers).
    pub(crate) linear_resistors: Option<Vec<f64>>,
    /// The constraint equations: holonomic ones of direct PHS and the multipliers of storages
    /// in derivative causality ([`crate::constraint`]); empty for an ODE.
    pub(crate) constraints: Vec<crate::constraint::SystemConstraint>,
}

impl Phs {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }
    /// The constraint equations ([`crate::constraint`]): empty unless the system is a
    /// port-Hamiltonian DAE.
    pub fn constraints(&self) -> &[crate::constraint::SystemConstraint] {
        &self.constraints
    }
    /// Number of inputs (= outputs).
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }
    /// Number of signals (block outputs).
    pub fn n_signals(&self) -> usize {
        self.signal_names.len()
    }
    /// The states, in order.
    pub fn states(&self) -> &[StateInfo] {
        &self.states
    }
    /// State names, in order.
    pub fn state_names(&self) -> Vec<String> {
        self.states.iter().map(|s| s.name.to_string()).collect()
    }
    /// Index of the state called `name` (the position of [`state_id`](Self::state_id)).
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state_id(name).map(StateId::index)
    }
    /// The storage elements and their laws.
    pub fn energy_blocks(&self) -> &[EnergyBlock] {
        &self.energy
    }
    /// The same blocks split by kind (quadratic one-state, other one-state, several states)
    /// in compact entries: what a loop that runs every step should walk.
    pub fn energy_layout(&self) -> &EnergyLayout {
        &self.layout
    }
    /// The resistive elements.
    pub fn resistive_ports(&self) -> &[ResistivePort] {
        &self.resistors
    }
    /// The inputs and their conjugate outputs.
    pub fn inputs(&self) -> &[InputPort] {
        &self.inputs
    }
    /// Index of the input called `name` (`force.e`) or of its element (`force`) (the
    /// position of [`input_id`](Self::input_id)).
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.input_id(name).map(InputId::index)
    }
    /// The system's signal inputs (open signal inputs at the top level of a model), in the
    /// order [`Workspace::set_signal_input`] takes them: each one's name (also its signal's),
    /// its signal's index and its default value.
    pub fn signal_inputs(&self) -> impl Iterator<Item = (&str, usize, f64)> + '_ {
        self.blocks.iter().filter_map(|b| {
            let default = b.block.open_input()?;
            Some((b.name.as_str(), b.outputs.start, default))
        })
    }
    /// Signal names (`block.output`), in order.
    pub fn signal_names(&self) -> &[Name] {
        &self.signal_names
    }
    /// Index of a signal (the position of [`signal_id`](Self::signal_id)).
    pub fn signal_index(&self, name: &str) -> Option<usize> {
        self.signal_id(name).map(SignalId::index)
    }
    /// The initial state declared by the elements.
    pub fn initial_state(&self) -> Vec<f64> {
        self.initial.clone()
    }
    /// True when the system has signal blocks (a plant alone has none: its steps need not
    /// commit any, [`commit_blocks`](Self::commit_blocks)).
    #[inline]
    pub fn has_blocks(&self) -> bool {
        !self.blocks.is_empty()
    }
    /// Length of the signal blocks' discrete state.
    pub fn block_state_len(&self) -> usize {
        self.block_state_len
    }
    /// The signal blocks' names, in the order of [`BlockSelection`]'s periods.
    pub fn block_names(&self) -> impl Iterator<Item = &str> + '_ {
        self.blocks.iter().map(|b| b.name.as_str())
    }
    /// The signal blocks' timings, in the order of [`block_names`](Self::block_names).
    pub fn block_timings(&self) -> impl Iterator<Item = BlockTiming> + '_ {
        self.blocks.iter().map(|b| b.timing)
    }
    /// For each block (in the order of [`block_names`](Self::block_names)), the block whose
    /// output it copies when it passes its one input through (a part's signal port,
    /// [`SignalBlock::passes_through`](crate::SignalBlock::passes_through)) and that input is
    /// another block's output; `None` for every other block. Such a block's output changes
    /// only when its source's does: the simulation's clock samples it with a sampled source.
    pub fn pass_through_sources(&self) -> Vec<Option<usize>> {
        // the signals are the blocks' outputs laid out in block order (the compiler's signal
        // table): a signal's block is the first whose outputs end after it
        let owner = |s: usize| {
            let p = self.blocks.partition_point(|b| b.outputs.end <= s);
            self.blocks.get(p).filter(|b| b.outputs.contains(&s)).map(|_| p)
        };
        self.blocks
            .iter()
            .map(|b| match b.inputs[..] {
                [BlockSource::Signal(s)] if b.pass_through => owner(s),
                _ => None,
            })
            .collect()
    }
    /// The blocks' initial discrete state.
    pub fn initial_block_state(&self) -> Vec<f64> {
        let mut s = vec![0.0; self.block_state_len];
        for b in &self.blocks {
            b.block.init_state(&mut s[b.state.clone()]);
        }
        s
    }
    /// Names of the dissipators, in the order of
    /// [`dissipation_inplace`](Self::dissipation_inplace): the resistive elements, then every
    /// direct PHS (its `R` term; zero if it has none).
    pub fn dissipator_names(&self) -> Vec<String> {
        self.resistors
            .iter()
            .map(|r| r.element.to_string())
            .chain(self.directs.iter().map(|d| d.element.to_string()))
            .collect()
    }
    /// The two-ports, modulated or not (TF, GY, MTF, MGY), in the order of
    /// [`two_port_powers_inplace`](Self::two_port_powers_inplace).
    pub fn two_port_elements(&self) -> &[String] {
        &self.two_ports
    }
    /// The ports of embedded subsystems as (instance, port), in the order of
    /// [`boundary_powers_inplace`](Self::boundary_powers_inplace).
    pub fn subsystem_ports(&self) -> &[(String, String)] {
        &self.boundary
    }
    /// Decisions the compiler took (causality of free resistors, loops solved, ...).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }
    /// True when nothing in the structure depends on signals or states (a linear
    /// time-invariant structure; resistive laws may still be nonlinear).
    pub fn has_constant_structure(&self) -> bool {
        self.s.is_constant() && self.r_direct.is_constant()
    }
    /// True when some resistive ports form an algebraic loop (one's input reads another's
    /// output), which each evaluation closes by Newton; the flow Jacobian
    /// ([`flow_jacobian`](Self::flow_jacobian)) leaves such loops open.
    pub fn has_resistive_loops(&self) -> bool {
        !self.loop_set.is_empty()
    }
    /// True when every resistive law is linear and the structure is constant.
    pub fn is_linear(&self) -> bool {
        self.has_constant_structure()
            && self.resistors.iter().all(|r| r.law.linear().is_some())
            && self.energy.iter().all(EnergyBlock::is_quadratic)
    }
    /// True when `H` is a sum of one-state terms.
    pub fn is_separable(&self) -> bool {
        self.energy.iter().all(|b| b.len == 1)
    }
    /// Total stored energy `H(x)`.
    pub fn hamiltonian(&self, x: &[f64]) -> f64 {
        self.energy.iter().map(|b| b.energy(x)).sum()
    }
    /// Each energy block's `H_b(x)` into `out` (one entry per block, in block order; the same
    /// values as [`EnergyBlock::energy`]), walking the compact [`energy_layout`](Self::energy_layout):
    /// what a step does with the energies of its new state.
    pub fn block_energies_inplace(&self, x: &[f64], out: &mut [f64]) {
        self.each_block_energy(x, false, |b, h, _| out[b] = h);
    }
    /// [`block_energies_inplace`](Self::block_energies_inplace) with each block's round-off
    /// scale into `scale` ([`EnergyBlock::energy_and_scale`]).
    pub fn block_energies_and_scales_inplace(&self, x: &[f64], out: &mut [f64], scale: &mut [f64]) {
        self.each_block_energy(x, true, |b, h, s| (out[b], scale[b]) = (h, s));
    }
    /// Each block's `(index, H_b(x), scale)` handed to `put`, walking the compact layout; the
    /// scale is `|H_b|` for a one-state block and, with `scales`, a vector block's
    /// [`EnergyBlock::energy_and_scale`] (its energy evaluated once), else 0.
    #[inline(always)]
    fn each_block_energy(&self, x: &[f64], scales: bool, mut put: impl FnMut(usize, f64, f64)) {
        for q in &self.layout.quadratic {
            let h = crate::laws::quadratic_energy(q.k, x[q.state as usize]);
            put(q.block as usize, h, h.abs());
        }
        for b in &self.layout.scalar {
            let h = b.law.energy(x[b.state as usize]);
            put(b.block as usize, h, h.abs());
        }
        for &b in &self.layout.vector {
            let block = &self.energy[b as usize];
            let (h, s) = if scales { block.energy_and_scale(x) } else { (block.energy(x), 0.0) };
            put(b as usize, h, s);
        }
    }
    /// Whether some energy block is a vector one (an arm, a field): its round-off scale may
    /// then differ from `|H_b|` ([`EnergyBlock::energy_and_scale`]).
    pub fn has_vector_energy(&self) -> bool {
        !self.layout.vector.is_empty()
    }
    /// `Some(k)` when `H = ½ Σ kᵢ xᵢ²` exactly (every storage element a linear one-port).
    pub fn quadratic_diagonal(&self) -> Option<&[f64]> {
        self.diag_k.as_deref()
    }
    /// `∇H(x)` into `out`.
    pub fn gradient_inplace(&self, x: &[f64], out: &mut [f64]) {
        if let Some(k) = &self.diag_k {
            for ((o, &k), &x) in out.iter_mut().zip(k).zip(x) {
                *o = k * x;
            }
            return;
        }
        for b in &self.energy {
            if let Some(k) = b.quadratic {
                out[b.start] = k * x[b.start];
                continue;
            }
            let r = b.start..b.start + b.len;
            match &b.law {
                EnergyLaw::Scalar(l) => out[b.start] = l.gradient(x[b.start]),
                EnergyLaw::Vector(h) => h.gradient(&x[r.clone()], &mut out[r]),
            }
        }
    }
    /// `∇H(x)`.
    pub fn gradient(&self, x: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; x.len()];
        self.gradient_inplace(x, &mut g);
        g
    }
    /// The Hessian `∇²H(x)` (block diagonal, one block per storage element).
    pub fn hessian(&self, x: &[f64]) -> SparseMatrix {
        let mut trip = Vec::new();
        let mut buf = Vec::new();
        for b in &self.energy {
            match &b.law {
                EnergyLaw::Scalar(l) => trip.push((b.start, b.start, l.hessian(x[b.start]))),
                EnergyLaw::Vector(h) => {
                    buf.resize(b.len * b.len, 0.0);
                    h.hessian(&x[b.start..b.start + b.len], &mut buf);
                    for j in 0..b.len {
                        for i in 0..b.len {
                            trip.push((b.start + i, b.start + j, buf[i + j * b.len]));
                        }
                    }
                }
            }
        }
        let n = self.n_states();
        SparseMatrix::from_triplets(n, n, trip)
    }
    /// Energy of each storage element at `x`, as (element, H).
    pub fn energies(&self, x: &[f64]) -> Vec<(String, f64)> {
        self.energy.iter().map(|b| (b.element.to_string(), b.energy(x))).collect()
    }
}
