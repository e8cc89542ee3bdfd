//! The flow Jacobian `A = ∂ẋ/∂z` on a fixed sparsity pattern, filled without allocating.
//!
//! `A = S_xz + S_xζ diag(φ') S_wz − R_d`, with the tangent slopes `φ'` of the resistive laws at
//! the last evaluation, and for resistive algebraic loops the loop's closure
//! `(I − D S_KK)⁻¹` (`loops.rs`), so that the Newton matrices built from `A` are exact.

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
    /// The values do not change during a run (constant structure, linear resistive laws).
    constant: bool,
    /// The resistive loops' closure (`loops.rs`), `None` without loops.
    closure: Option<Box<super::loops::LoopClosure>>,
}

impl FlowJacobian {
    /// True when the values are the same at every evaluation: the structure is constant and
    /// every resistive law linear (the slopes are constants). A Newton matrix then fills them
    /// once, not at every refresh.
    pub fn is_constant(&self) -> bool {
        self.constant
    }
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
        if let Some(c) = &self.closure {
            c.add_to(ws, values);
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
        let mut closure = super::loops::LoopClosure::new(self).map(Box::new);
        // per row, the closure's (xk index) entries, and the targets placed once columns are known
        let mut pending: Vec<(usize, usize)> = Vec::new();
        for i in 0..n {
            let row_begin = col.len();
            pending.clear();
            if let Some(cl) = &closure {
                for (x, &(row, _, _)) in cl.xk.iter().enumerate() {
                    if row == i {
                        for (c, &zc) in cl.zcols.iter().enumerate() {
                            pending.push((x, c));
                            col.push(zc);
                        }
                    }
                }
            }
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
            for e in self.r_direct.entries(i) {
                damping.push((self.r_direct.col(e), e));
                col.push(self.r_direct.col(e));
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
            if let Some(cl) = &mut closure {
                for &(x, c) in &pending {
                    cl.targets.push((at(cl.zcols[c]), x, c));
                }
            }
            (d0, m0, p0) = (direct.len(), damping.len(), products.len());
            row_start.push(col.len());
        }
        let constant = self.has_constant_structure() && self.resistors.iter().all(|r| r.linear.is_some());
        FlowJacobian { n, row_start, col, direct, damping, products, constant, closure }
    }

    /// `B = ∂ẋ/∂u`, the flow's input matrix (`n × n_inputs`): `S_xu + S_xζ diag(c) S_wu`, for a
    /// constant structure whose resistive laws are all linear (`ζ = c w`), else `None`.
    /// Resistive loops are not closed (as in [`flow_jacobian`](Self::flow_jacobian)). Then
    /// `ẋ = A z + B u`; the linear step uses it to solve for the midpoint in one go.
    pub fn input_flow_matrix(&self) -> Option<SparseMatrix> {
        if !self.has_constant_structure() {
            return None;
        }
        // the slope in each resistor's causal form (`1/r` in conductance form), as the flow uses it
        let slopes: Vec<f64> = self.resistors.iter().map(|r| r.linear).collect::<Option<_>>()?;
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
                    || self.s.entries(row).any(|e| self.s.col(e) >= n + nr && signal_input(self.s.col(e) - n - nr))
            })
            .collect();
        let rows: Vec<usize> = (0..n)
            .filter(|&i| {
                self.s.row_atoms(i).next().is_some()
                    || self.r_direct.row_atoms(i).next().is_some()
                    || self.s.entries(i).any(|e| {
                        let c = self.s.col(e);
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
        prog.entries(row).flat_map(move |e| {
            let c = prog.col(e);
            let resistor = (n..n + nr).contains(&c).then(|| c - n);
            let direct = resistor.is_none().then_some(FlowPath::Direct { e, col: c });
            let through = resistor.into_iter().flat_map(move |r| {
                let w = n + r;
                self.s
                    .entries(w)
                    .map(move |e2| (e2, self.s.col(e2)))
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
        if self.layout.vector.is_empty() {
            // every block one state: block b's entry is out[b]; the compact layout's passes
            for q in &self.layout.quadratic {
                out[q.block as usize] = q.k;
            }
            for b in &self.layout.scalar {
                out[b.block as usize] = b.law.hessian(x[b.state as usize]);
            }
            return;
        }
        let mut off = 0;
        for b in &self.energy {
            match (&b.law, b.quadratic) {
                // a quadratic one-state block's Hessian is its constant (no call through the law)
                (_, Some(k)) => out[off] = k,
                (super::EnergyLaw::Scalar(l), None) => out[off] = l.hessian(x[b.start]),
                (super::EnergyLaw::Vector(h), None) => {
                    h.hessian(&x[b.start..b.start + b.len], &mut out[off..off + b.len * b.len])
                }
            }
            off += b.len * b.len;
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::element::{Dissipator, Drive, Element, ElementKind, Source, Storage, StorageKind, Variable};
    use crate::laws::{ResistiveLaw, StorageLaw, TimeFunction};
    use crate::{BondGraph, Phs, compile};

    #[derive(Debug)]
    struct Quartic(f64);
    impl StorageLaw for Quartic {
        fn energy(&self, x: f64) -> f64 {
            0.5 * x * x + 0.25 * self.0 * x.powi(4)
        }
        fn gradient(&self, x: f64) -> f64 {
            x + self.0 * x.powi(3)
        }
        fn hessian(&self, x: f64) -> f64 {
            1.0 + 3.0 * self.0 * x * x
        }
    }

    /// `e = c f`, declared linear or not: the linear fast path must equal the general one.
    #[derive(Debug)]
    struct Viscous(f64, bool);
    impl ResistiveLaw for Viscous {
        fn effort(&self, flow: f64, _: &[f64]) -> (f64, f64) {
            (self.0 * flow, self.0)
        }
        fn linear(&self) -> Option<f64> {
            self.1.then_some(self.0)
        }
    }

    #[derive(Debug)]
    struct Constant(f64);
    impl TimeFunction for Constant {
        fn value(&self, _: f64) -> f64 {
            self.0
        }
    }

    fn storage(kind: StorageKind, law: impl StorageLaw + 'static, state: &'static str, x0: f64) -> Element {
        Element::new(
            ElementKind::Storage(Storage { kind, law: Arc::new(law), state: state.into(), initial: x0 }),
            "storage",
        )
    }

    /// A mass on a 1-junction with a quartic spring, a damper in series with a second spring
    /// behind a 0-junction (so the damper's input reads a co-energy through the structure),
    /// and a force source: every kind of flow path (direct, through a resistive port, to an
    /// input).
    fn network(linear_damper: bool) -> Phs {
        let mut g = BondGraph::new();
        let v = g.add_one("v").unwrap();
        let m = g.add("m", storage(StorageKind::I, Quartic(0.0), "p", 0.3)).unwrap();
        let k = g.add("k", storage(StorageKind::C, Quartic(2.0), "q", 0.5)).unwrap();
        let n = g.add_zero("n").unwrap();
        let w = g.add_one("w").unwrap();
        let d = g
            .add(
                "d",
                Element::new(
                    ElementKind::Resistor(Dissipator { law: Arc::new(Viscous(0.7, linear_damper)) }),
                    "damper",
                ),
            )
            .unwrap();
        let k2 = g.add("k2", storage(StorageKind::C, Quartic(0.0), "q", -0.2)).unwrap();
        let f = g
            .add(
                "f",
                Element::new(
                    ElementKind::Source(Source { kind: Variable::Effort, drive: Drive::Time(Arc::new(Constant(1.5))) }),
                    "se",
                ),
            )
            .unwrap();
        for (a, b) in [(f, v), (v, m), (v, k), (v, n), (n, k2), (n, w), (w, d)] {
            g.bond(a, b).unwrap();
        }
        compile(&g).unwrap()
    }

    fn flow(sys: &Phs, z: &[f64]) -> Vec<f64> {
        let mut ws = sys.workspace();
        let x = sys.initial_state();
        sys.update(0.0, &x, &[], &mut ws).unwrap();
        let mut out = vec![0.0; sys.n_states()];
        sys.flow_inplace(Some(z), &mut ws, &mut out).unwrap();
        out
    }

    /// The flow Jacobian's pattern and values, filled from an evaluation, are `∂ẋ/∂z` (the
    /// flow is linear in `z` for a linear damper, so a difference is exact up to round-off).
    #[test]
    fn the_flow_jacobian_is_the_derivative_of_the_flow() {
        let sys = network(true);
        let n = sys.n_states();
        let z0: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.2).collect();
        let jac = sys.flow_jacobian();
        let mut ws = sys.workspace();
        sys.update(0.0, &sys.initial_state(), &[], &mut ws).unwrap();
        let mut sink = vec![0.0; n];
        sys.flow_inplace(Some(&z0), &mut ws, &mut sink).unwrap();
        let mut values = vec![0.0; jac.nnz()];
        jac.fill(&ws, &mut values);
        let mut dense = vec![0.0; n * n];
        for i in 0..n {
            for (e, c) in jac.row(i) {
                dense[i * n + c] += values[e];
            }
        }
        let f0 = flow(&sys, &z0);
        for j in 0..n {
            let mut z = z0.clone();
            z[j] += 1.0;
            let f1 = flow(&sys, &z);
            for i in 0..n {
                assert!((f1[i] - f0[i] - dense[i * n + j]).abs() < 1e-12, "∂ẋ{i}/∂z{j}");
            }
        }
        assert!(!jac.products.is_empty() && !jac.direct.is_empty(), "paths through the damper and direct ones");
    }

    /// The input matrix is `∂ẋ/∂u`: the force reaches the mass's momentum alone.
    #[test]
    fn the_input_matrix_is_the_derivative_of_the_flow_in_the_input() {
        let sys = network(true);
        let b = sys.input_flow_matrix().expect("constant structure, linear damper");
        let p = sys.states().iter().position(|s| s.name == "m.p").unwrap();
        for i in 0..sys.n_states() {
            assert_eq!(b.get(i, 0), if i == p { 1.5 / 1.5 } else { 0.0 }, "row {i}");
        }
        assert!(network(false).input_flow_matrix().is_none(), "a damper not declared linear has no input matrix");
    }

    /// A source driving a capacitor through a resistor: the resistor is in conductance form
    /// (`f = e/R`), and the input matrix is the flow's derivative in the source's value.
    #[test]
    fn the_input_matrix_follows_a_resistor_in_conductance_form() {
        let rc = |u: f64| {
            let mut g = BondGraph::new();
            let j = g.add_one("j").unwrap();
            let se = Element::new(
                ElementKind::Source(Source { kind: Variable::Effort, drive: Drive::Time(Arc::new(Constant(u))) }),
                "se",
            );
            let src = g.add("src", se).unwrap();
            let r = g
                .add("r", Element::new(ElementKind::Resistor(Dissipator { law: Arc::new(Viscous(2.0, true)) }), "r"))
                .unwrap();
            let c = g.add("c", storage(StorageKind::C, Quartic(0.0), "q", 0.4)).unwrap();
            for (a, b) in [(src, j), (j, r), (j, c)] {
                g.bond(a, b).unwrap();
            }
            compile(&g).unwrap()
        };
        let (sys0, sys1) = (rc(1.0), rc(3.0));
        let z = [0.25];
        let (f0, f1) = (flow(&sys0, &z), flow(&sys1, &z));
        let b = sys0.input_flow_matrix().expect("constant structure, linear resistor");
        assert!(
            ((f1[0] - f0[0]) / 2.0 - b.get(0, 0)).abs() < 1e-15,
            "B = {}, ∂ẋ/∂u = {}",
            b.get(0, 0),
            (f1[0] - f0[0]) / 2.0
        );
    }

    /// The dense path for linear resistors gives the general path's flow, bit for bit, and
    /// names the element of a non-finite output.
    #[test]
    fn linear_resistors_evaluate_like_any_resistor() {
        let (fast, general) = (network(true), network(false));
        assert!(fast.linear_resistors.is_some() && general.linear_resistors.is_none());
        let z: Vec<f64> = (0..fast.n_states()).map(|i| 0.3 - 0.17 * i as f64).collect();
        assert_eq!(flow(&fast, &z), flow(&general, &z));
        // the second spring's effort drives the damper (through the 0-junction)
        let mut bad = z.clone();
        bad[fast.states().iter().position(|s| s.name == "k2.q").unwrap()] = f64::NAN;
        let mut ws = fast.workspace();
        fast.update(0.0, &fast.initial_state(), &[], &mut ws).unwrap();
        let mut out = vec![0.0; fast.n_states()];
        let e = fast.flow_inplace(Some(&bad), &mut ws, &mut out).unwrap_err();
        assert!(e.to_string().contains("'d'"), "{e}");
    }
}
