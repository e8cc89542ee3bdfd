//! The flow Jacobian `A = ∂ẋ/∂z` on a fixed sparsity pattern, filled without allocating.
//!
//! `A = S_xz + S_xζ diag(φ') S_wz − R_d`, with the tangent slopes `φ'` of the resistive laws at
//! the last evaluation. Resistive algebraic loops are not closed here (`L ≈ I`): the implicit
//! integrators use `A` only to build Newton matrices, and their residuals are exact, so Newton
//! still converges to the exact solution (it may need one or two more iterations).

use super::eval::Workspace;
use super::program::SparseProgram;
use super::{BlockSelection, BlockSource, InputDrive, Phs, SparseMatrix};

/// One way an entry of a row reaches a known (a co-energy `z_j` or an input `u_j`): directly,
/// or through a resistive port, whose output `ζ_r = φ_r(w_r)` enters the row and whose input
/// `w_r` is row `n + r` of `S`. The flow Jacobian keeps the paths to co-energies, the input
/// matrix those to inputs, the signal coupling those of the measurements; a path into another
/// resistive port (an algebraic loop) is not followed (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FlowPath {
    /// Entry `e` of the row reads column `col`.
    Direct { e: usize, col: usize },
    /// Entry `e` reads the output of resistive port `r`, whose input row's entry `e2` reads
    /// column `col`.
    Through { e: usize, r: usize, e2: usize, col: usize },
}

/// The part of `∂ẋ/∂x` that goes through signals and state-dependent matrices
/// ([`Phs::signal_coupling`]).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SignalCoupling {
    /// State rates reached (sorted).
    pub rows: Vec<usize>,
    /// States read (sorted).
    pub states: Vec<usize>,
}

/// The pattern of `A = ∂ẋ/∂z` and the recipe to fill its values.
#[derive(Debug, Clone, Default)]
pub struct FlowJacobian {
    n: usize,
    /// CSR row starts into `col`.
    row_start: Vec<usize>,
    col: Vec<usize>,
    direct: Vec<(usize, usize)>,
    damping: Vec<(usize, usize)>,
    products: Vec<(usize, usize, usize, usize)>,
}

impl FlowJacobian {
    /// Number of states.
    pub fn dim(&self) -> usize {
        self.n
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.col.len()
    }
    /// Entries of row `i` as (entry index, column).
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        (self.row_start[i]..self.row_start[i + 1]).map(move |e| (e, self.col[e]))
    }
    /// The most entries in one row: the longest sum a flow evaluation forms. The residual of
    /// an implicit step cannot be resolved below about `ε` times this (times the row's scale),
    /// which matters for a junction that gathers 10⁶ bonds.
    pub fn max_row_len(&self) -> usize {
        self.row_start.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0)
    }
    /// Fills the values of `A` (length [`nnz`](Self::nnz)) from the last evaluation in `ws`.
    pub fn fill(&self, ws: &Workspace, values: &mut [f64]) {
        values.fill(0.0);
        for &(a, s) in &self.direct {
            values[a] += ws.s_vals[s];
        }
        for &(a, r) in &self.damping {
            values[a] -= ws.r_vals[r];
        }
        for &(a, s1, k, s2) in &self.products {
            values[a] += ws.s_vals[s1] * ws.slope[k] * ws.s_vals[s2];
        }
    }
}

impl Phs {
    /// The pattern and fill recipe of the flow Jacobian `∂ẋ/∂z` (built once, at setup).
    pub fn flow_jacobian(&self) -> FlowJacobian {
        let n = self.n_states();
        let (mut direct, mut damping, mut products) = (Vec::new(), Vec::new(), Vec::new());
        let mut row_start = Vec::with_capacity(n + 1);
        row_start.push(0);
        let mut col: Vec<usize> = Vec::new();
        // each row's contributions with their column in place of the entry index, renumbered
        // once the row's sorted columns are known: linear in the number of contributions
        let (mut d0, mut m0, mut p0) = (0, 0, 0);
        for i in 0..n {
            let row_begin = col.len();
            for path in self.flow_paths(&self.s, i) {
                match path {
                    FlowPath::Direct { e, col: c } if c < n => {
                        direct.push((c, e));
                        col.push(c);
                    }
                    FlowPath::Through { e, r, e2, col: c } if c < n => {
                        products.push((c, e, r, e2));
                        col.push(c);
                    }
                    _ => {}
                }
            }
            for e in self.r_direct.row_start[i]..self.r_direct.row_start[i + 1] {
                damping.push((self.r_direct.col[e], e));
                col.push(self.r_direct.col[e]);
            }
            col[row_begin..].sort_unstable();
            let mut len = row_begin;
            for k in row_begin..col.len() {
                if k == row_begin || col[k] != col[len - 1] {
                    col[len] = col[k];
                    len += 1;
                }
            }
            col.truncate(len);
            let cols = &col[row_begin..];
            let at = |c: usize| row_begin + cols.binary_search(&c).expect("every contribution's column is in its row");
            for d in &mut direct[d0..] {
                d.0 = at(d.0);
            }
            for d in &mut damping[m0..] {
                d.0 = at(d.0);
            }
            for p in &mut products[p0..] {
                p.0 = at(p.0);
            }
            (d0, m0, p0) = (direct.len(), damping.len(), products.len());
            row_start.push(col.len());
        }
        FlowJacobian { n, row_start, col, direct, damping, products }
    }

    /// `B = ∂ẋ/∂u`, the flow's input matrix (`n × n_inputs`): `S_xu + S_xζ diag(c) S_wu`, for a
    /// constant structure whose resistive laws are all linear (`ζ = c w`), else `None`.
    /// Resistive loops are not closed (as in [`flow_jacobian`](Self::flow_jacobian)). Then
    /// `ẋ = A z + B u`; the linear step uses it to solve for the midpoint in one go.
    pub fn input_flow_matrix(&self) -> Option<SparseMatrix> {
        if !self.has_constant_structure() {
            return None;
        }
        let slopes: Vec<f64> = self.resistors.iter().map(|r| r.law.linear()).collect::<Option<_>>()?;
        let mut vals = vec![0.0; self.s.nnz()];
        self.s.eval(&[], &mut vals);
        let n = self.n_states();
        let nr = self.resistors.len();
        let mut trip = Vec::new();
        let u0 = n + nr;
        for i in 0..n {
            for path in self.flow_paths(&self.s, i) {
                match path {
                    FlowPath::Direct { e, col } if col >= u0 => trip.push((i, col - u0, vals[e])),
                    FlowPath::Through { e, r, e2, col } if col >= u0 => {
                        trip.push((i, col - u0, vals[e] * slopes[r] * vals[e2]));
                    }
                    _ => {}
                }
            }
        }
        Some(SparseMatrix::from_triplets(n, self.inputs.len(), trip))
    }

    /// How the flow depends on `x` through what [`flow_jacobian`](Self::flow_jacobian) leaves
    /// out: the signals (block outputs that read states or measurements) and state-dependent
    /// direct-PHS matrices. `states` lists the states those depend on, `rows` the state rates
    /// they reach (entries with atoms, signal-driven inputs, modulated resistive laws). An
    /// exact Newton matrix needs the `rows × states` block of `∂ẋ/∂x` on top of `A∇²H`; it is
    /// empty for a system without signals or state-dependent matrices. Both lists are sorted.
    /// Only the blocks in `which` count: a held (sampled) block does not move within a step.
    pub fn signal_coupling(&self, which: BlockSelection<'_>) -> SignalCoupling {
        let n = self.n_states();
        let nr = self.resistors.len();
        let blocks = self.state_blocks();
        let mut states = vec![false; n];
        let add_z = |c: usize, states: &mut [bool]| {
            let blk = &self.energy[blocks[c].0];
            states[blk.start..blk.start + blk.len].iter_mut().for_each(|s| *s = true);
        };
        for (bi, b) in self.blocks.iter().enumerate() {
            if !which.includes(bi) {
                continue;
            }
            for src in &b.inputs {
                match *src {
                    BlockSource::State(i) => states[i] = true,
                    BlockSource::Signal(_) => {}
                    BlockSource::Measure(r) => {
                        for path in self.flow_paths(&self.meas, r) {
                            if let FlowPath::Direct { col, .. } | FlowPath::Through { col, .. } = path
                                && col < n
                            {
                                add_z(col, &mut states);
                            }
                        }
                    }
                }
            }
        }
        for d in &self.directs {
            if d.fills.iter().any(|(_, m)| matches!(m, crate::direct::Matrix::Function { .. })) {
                states[d.states.clone()].iter_mut().for_each(|s| *s = true);
            }
        }
        let signal_input = |j: usize| matches!(self.inputs[j].drive, InputDrive::Signal(_));
        // a column of S that carries a signal's influence into a state rate
        let modulated_resistor: Vec<bool> = (0..nr)
            .map(|k| {
                let row = n + k;
                !self.resistors[k].signals.is_empty()
                    || self.s.row_atoms(row).next().is_some()
                    || (self.s.row_start[row]..self.s.row_start[row + 1])
                        .any(|e| self.s.col[e] >= n + nr && signal_input(self.s.col[e] - n - nr))
            })
            .collect();
        let rows: Vec<usize> = (0..n)
            .filter(|&i| {
                self.s.row_atoms(i).next().is_some()
                    || self.r_direct.row_atoms(i).next().is_some()
                    || (self.s.row_start[i]..self.s.row_start[i + 1]).any(|e| {
                        let c = self.s.col[e];
                        (c >= n + nr && signal_input(c - n - nr)) || (c >= n && c < n + nr && modulated_resistor[c - n])
                    })
            })
            .collect();
        let states: Vec<usize> = (0..n).filter(|&i| states[i]).collect();
        if rows.is_empty() || states.is_empty() {
            return SignalCoupling::default();
        }
        SignalCoupling { rows, states }
    }

    /// The paths of row `row` of `prog` (a program over the knowns `z, ζ, u`, such as `S` or
    /// the measurements) to the co-energies and inputs: each entry that reads `z` or `u`
    /// directly, and for each entry that reads a resistive output `ζ_r`, the entries of `w_r`'s
    /// row of `S` that read `z` or `u`.
    fn flow_paths<'a>(&'a self, prog: &'a SparseProgram, row: usize) -> impl Iterator<Item = FlowPath> + 'a {
        let n = self.n_states();
        let nr = self.resistors.len();
        (prog.row_start[row]..prog.row_start[row + 1]).flat_map(move |e| {
            let c = prog.col[e];
            let resistor = (n..n + nr).contains(&c).then(|| c - n);
            let direct = resistor.is_none().then_some(FlowPath::Direct { e, col: c });
            let through = resistor.into_iter().flat_map(move |r| {
                let w = n + r;
                (self.s.row_start[w]..self.s.row_start[w + 1])
                    .map(move |e2| (e2, self.s.col[e2]))
                    .filter(move |&(_, c2)| !(n..n + nr).contains(&c2))
                    .map(move |(e2, col)| FlowPath::Through { e, r, e2, col })
            });
            direct.into_iter().chain(through)
        })
    }

    /// For each state, the energy block that holds it and its position inside the block.
    pub fn state_blocks(&self) -> Vec<(usize, usize)> {
        let mut v = vec![(0, 0); self.n_states()];
        for (b, blk) in self.energy.iter().enumerate() {
            for k in 0..blk.len {
                v[blk.start + k] = (b, k);
            }
        }
        v
    }

    /// Writes the Hessian blocks at `x`: block `b` occupies `len²` entries (column-major) at
    /// offset `Σ_{c<b} len_c²` of `out`.
    pub fn hessian_blocks_inplace(&self, x: &[f64], out: &mut [f64]) {
        let mut off = 0;
        for b in &self.energy {
            match &b.law {
                // a quadratic one-state block's Hessian is its constant (no call through the law)
                super::EnergyLaw::Scalar(_) if b.quadratic.is_some() => out[off] = b.quadratic.expect("checked"),
                super::EnergyLaw::Scalar(l) => out[off] = l.hessian(x[b.start]),
                super::EnergyLaw::Vector(h) => {
                    h.hessian(&x[b.start..b.start + b.len], &mut out[off..off + b.len * b.len])
                }
            }
            off += b.len * b.len;
        }
    }
}
