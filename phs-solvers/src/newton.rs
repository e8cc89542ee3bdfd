//! Newton matrices `M = I − h (C ⊗ A H)` on a fixed pattern.
//!
//! `A = ∂ẋ/∂z` is the flow Jacobian of the compiled system and `H` the block-diagonal Hessian
//! of the energy. One stage (discrete gradient, midpoint) has `C = [½]` (the unknown is `x'`,
//! and `x̄ = (x + x')/2`); `s`-stage Gauss–Legendre has `C = (aᵢⱼ)`, its Butcher matrix. The
//! pattern and the recipe to fill it are built once; refreshing the values and refactoring
//! allocates nothing.
//!
//! `A` leaves out how the flow depends on `x` through signals (block outputs that read the
//! state) and state-dependent direct-PHS matrices. For the one-stage methods the pattern also
//! holds that block, `rows × states` of [`Phs::signal_coupling`] (for the continuous blocks),
//! which the stepper fills by finite differences; Gauss–Legendre goes without it.

use phs_core::{BlockSelection, FlowJacobian, Phs, SignalCoupling, Workspace};

use crate::gradient::{GradientScratch, Segment};
use crate::linear::LinearSolver;

#[derive(Debug)]
pub(crate) struct NewtonMatrix {
    n: usize,
    s: usize,
    coef: Vec<f64>,
    jac: FlowJacobian,
    a_vals: Vec<f64>,
    /// `a_vals` hold a constant flow Jacobian's values ([`FlowJacobian::is_constant`]).
    a_filled: bool,
    h_vals: Vec<f64>,
    /// Entry `p` of `P = A·H` is `Σ a_vals[a]·h_vals[h]` over `(a, h)` in
    /// `p_terms[p_start[p]..p_start[p + 1]]`: grouped by entry and in 32 bits, so that a
    /// refresh sums each entry in registers and writes it once (no clearing pass, no scatter).
    p_start: Vec<u32>,
    p_terms: Vec<(u32, u32)>,
    p_vals: Vec<f64>,
    /// stage pairs (si, sj) with nonzero coefficient
    pairs: Vec<(usize, usize)>,
    m_vals: Vec<f64>,
    lin: LinearSolver,
    /// offset of each energy block in `h_vals`
    hess_off: Vec<usize>,
    xbar: Vec<f64>,
    /// Scratch of the exact slope of Gonzalez's discrete gradient ([`prepare_dg`](Self::prepare_dg))
    slope: crate::gradient::SlopeScratch,
    /// The most terms summed in one row of the flow ([`FlowJacobian::max_row_len`]).
    pub longest_sum: usize,
    /// One-stage methods: the signal coupling whose `rows × states` block the caller fills
    /// by finite differences ([`set_coupling_column`](Self::set_coupling_column)); empty otherwise.
    pub coupling: SignalCoupling,
    /// Offset of the coupling block in `m_vals` (column-major: one run of `rows` per state).
    coupling_off: usize,
    /// The matrix, factored once for a linear model and not refreshed, is the exact Jacobian of
    /// the step's residual (no resistive loop, no signal reading the state).
    pub exact_as_factored: bool,
    /// A refreshed matrix is the exact Jacobian (as above, with the signal coupling included
    /// by finite differences, and one stage or a linear model).
    pub exact_when_refreshed: bool,
}

/// At most this many coupled states get finite-difference columns (each costs an evaluation
/// per refresh), and at most `4n + 4096` coupling entries; beyond either, the Newton matrix
/// leaves the coupling out and Newton converges linearly instead of quadratically.
pub(crate) const MAX_COUPLED_STATES: usize = 32;

impl NewtonMatrix {
    /// `coef` is `s × s`, row-major; `which` selects the blocks evaluated within a step (for
    /// the signal coupling of one-stage methods).
    pub fn new(sys: &Phs, s: usize, coef: &[f64], which: BlockSelection<'_>) -> Self {
        let n = sys.n_states();
        let jac = sys.flow_jacobian();
        let blocks = sys.energy_blocks();
        let mut hess_off = Vec::with_capacity(blocks.len());
        let mut off = 0;
        for b in blocks {
            hess_off.push(off);
            off += b.len * b.len;
        }
        let state_blocks = sys.state_blocks();
        // pattern of P = A·H, row by row
        let mut p_pos: Vec<(usize, usize)> = Vec::new();
        let mut contrib = Vec::new();
        let mut row_map: std::collections::BTreeMap<usize, usize> = std::collections::BTreeMap::new();
        for i in 0..n {
            row_map.clear();
            for (e, k) in jac.row(i) {
                let (b, kk) = state_blocks[k];
                let blk = &blocks[b];
                for l in 0..blk.len {
                    let col = blk.start + l;
                    let len = p_pos.len();
                    let p = *row_map.entry(col).or_insert_with(|| {
                        p_pos.push((i, col));
                        len
                    });
                    contrib.push((p, e, hess_off[b] + kk + l * blk.len));
                }
            }
        }
        let mut pairs = Vec::new();
        for si in 0..s {
            for sj in 0..s {
                if coef[si * s + sj] != 0.0 {
                    pairs.push((si, sj));
                }
            }
        }
        let mut pattern = Vec::with_capacity(pairs.len() * p_pos.len() + s * n);
        for &(si, sj) in &pairs {
            pattern.extend(p_pos.iter().map(|&(i, l)| (si * n + i, sj * n + l)));
        }
        pattern.extend((0..s * n).map(|i| (i, i)));
        let coupling_off = pattern.len();
        let full = sys.signal_coupling(which);
        let keep =
            s == 1 && full.states.len() <= MAX_COUPLED_STATES && full.rows.len() * full.states.len() <= 4 * n + 4096;
        // the matrix is the step's exact Jacobian only where nothing is left out: no signal
        // coupling, or (refreshed) all of it (the flow Jacobian closes resistive loops); and
        // for Gauss–Legendre only on a linear model (it takes one Hessian for all stages)
        let exact_as_factored = full.states.is_empty();
        let exact_when_refreshed = (full.states.is_empty() || keep) && (s == 1 || sys.is_linear());
        let coupling = if keep { full } else { SignalCoupling::default() };
        for &j in &coupling.states {
            pattern.extend(coupling.rows.iter().map(|&i| (i, j)));
        }
        let np = p_pos.len();
        // the contributions grouped by entry (a counting sort; each group keeps its order)
        let mut p_start = vec![0u32; np + 1];
        for &(p, _, _) in &contrib {
            p_start[p + 1] += 1;
        }
        for p in 0..np {
            p_start[p + 1] += p_start[p];
        }
        let mut fill: Vec<u32> = p_start[..np].to_vec();
        let mut p_terms = vec![(0u32, 0u32); contrib.len()];
        for &(p, a, hh) in &contrib {
            p_terms[fill[p] as usize] = (index32(a), index32(hh));
            fill[p] += 1;
        }
        drop(contrib);
        let longest_sum = jac.max_row_len();
        Self {
            n,
            s,
            coef: coef.to_vec(),
            a_vals: vec![0.0; jac.nnz()],
            a_filled: false,
            jac,
            h_vals: vec![0.0; off],
            p_start,
            p_terms,
            p_vals: vec![0.0; np],
            m_vals: vec![0.0; pattern.len()],
            lin: LinearSolver::new(s * n, &pattern),
            pairs,
            hess_off,
            xbar: vec![0.0; n],
            slope: crate::gradient::SlopeScratch::new(sys),
            longest_sum,
            coupling,
            coupling_off,
            exact_as_factored,
            exact_when_refreshed,
        }
    }

    /// Sets the coupling column of `coupling.states[c]` (`value(i)` for each row `i` of
    /// `coupling.rows`): `∂(x' − x − h f)/∂x'ⱼ` beyond `A∇²H`, written after [`prepare`](Self::prepare) and before
    /// [`factor`](Self::factor) (duplicates of the analytic entries are summed).
    pub fn set_coupling_column(&mut self, c: usize, value: impl Fn(usize) -> f64) {
        let r = self.coupling.rows.len();
        let off = self.coupling_off + c * r;
        for (v, &i) in self.m_vals[off..off + r].iter_mut().zip(&self.coupling.rows) {
            *v = value(i);
        }
    }

    /// Refreshes `M` from the flow Jacobian in `ws` and the Hessian at `x`, and factors it.
    /// Returns false if `M` is singular.
    pub fn refresh(&mut self, sys: &Phs, ws: &Workspace, x: &[f64], h: f64) -> bool {
        self.prepare(sys, ws, x, h);
        self.factor()
    }

    /// The values of `M` from the flow Jacobian in `ws` and the Hessian at `x`, without
    /// factoring; the coupling block is zeroed.
    pub fn prepare(&mut self, sys: &Phs, ws: &Workspace, x: &[f64], h: f64) {
        sys.hessian_blocks_inplace(x, &mut self.h_vals);
        self.assemble(ws, h);
    }

    /// As [`prepare`](Self::prepare) for the one-stage discrete-gradient step from `x` at the
    /// iterate `x1`: a one-state non-quadratic storage contributes the exact derivative of its
    /// quotient, `d∇̄H/dx' = (H'(x') − ∇̄H)/(x' − x)` (doubled, as the stage coefficient is ½),
    /// instead of `H''(x̄)`. For a kinked law (a one-sided contact spring `½ k max(0, δ)²`)
    /// `H''(x̄)` jumps between `0` and `k` while the quotient's slope varies continuously, so
    /// Newton converges where the midpoint Hessian makes it cycle across the kink. Quadratic
    /// storages are unchanged (both give `k`); below the quotient threshold the midpoint
    /// Hessian is kept, as in the gradient itself. A block of several states contributes the
    /// exact slope of Gonzalez's discrete gradient ([`crate::gradient::gonzalez_slope`]).
    /// `seg.h_x` and `grad.h_cand` hold the blocks' `H(x)` and `H(x1)`, `grad.g_mid` the
    /// vector blocks' `∇H(x̄)` (from the residual at `x1`).
    pub fn prepare_dg(&mut self, sys: &Phs, ws: &Workspace, seg: Segment<'_>, grad: &GradientScratch, h: f64) {
        let h_x1 = &grad.h_cand[..];
        let Segment { x, x1, h_x } = seg;
        for i in 0..self.n {
            self.xbar[i] = 0.5 * (x[i] + x1[i]);
        }
        sys.hessian_blocks_inplace(&self.xbar, &mut self.h_vals);
        // a block of several states: the exact slope of Gonzalez's discrete gradient
        let blocks = sys.energy_blocks();
        for &bi in &sys.energy_layout().vector {
            let (bi, blk) = (bi as usize, &blocks[bi as usize]);
            let phs_core::EnergyLaw::Vector(law) = &blk.law else { continue };
            if law.quadratic().is_some() {
                continue;
            }
            let (r, off) = (blk.start..blk.start + blk.len, self.hess_off[bi]);
            let hess = &mut self.h_vals[off..off + blk.len * blk.len];
            let step = crate::gradient::BlockStep {
                x: &x[r.clone()],
                x1: &x1[r.clone()],
                g_mid: &grad.g_mid[r],
                h_x: h_x[bi],
                h_x1: h_x1[bi],
            };
            crate::gradient::gonzalez_slope(law.as_ref(), step, hess, &mut self.slope);
        }
        for blk in &sys.energy_layout().scalar {
            let (b, i) = (blk.block as usize, blk.state as usize);
            let (a, c) = (x[i], x1[i]);
            let d = c - a;
            if d.abs() > crate::gradient::QUOTIENT_THRESHOLD * a.abs().max(c.abs()).max(1.0) {
                let q = (h_x1[b] - h_x[b]) / d;
                self.h_vals[self.hess_off[b]] = 2.0 * (blk.law.gradient(c) - q) / d;
            }
        }
        self.assemble(ws, h);
    }

    fn assemble(&mut self, ws: &Workspace, h: f64) {
        if !(self.a_filled && self.jac.is_constant()) {
            self.jac.fill(ws, &mut self.a_vals);
            self.a_filled = true;
        }
        let np = self.p_vals.len();
        let (a, hv, terms) = (&self.a_vals[..], &self.h_vals[..], &self.p_terms[..]);
        let entry = |p: usize| -> f64 {
            let run = &terms[self.p_start[p] as usize..self.p_start[p + 1] as usize];
            // from +0.0, as the entries were summed before (`Iterator::sum` starts from −0.0)
            run.iter().fold(0.0, |acc, &(ai, hi)| acc + a[ai as usize] * hv[hi as usize])
        };
        if let [(si, sj)] = self.pairs[..] {
            // one stage pair (the one-stage methods): M's block straight from the sums
            let c = -h * self.coef[si * self.s + sj];
            for (p, m) in self.m_vals[..np].iter_mut().enumerate() {
                *m = c * entry(p);
            }
        } else {
            for p in 0..np {
                self.p_vals[p] = entry(p);
            }
            for (q, &(si, sj)) in self.pairs.iter().enumerate() {
                let c = -h * self.coef[si * self.s + sj];
                for k in 0..np {
                    self.m_vals[q * np + k] = c * self.p_vals[k];
                }
            }
        }
        let base = self.pairs.len() * np;
        self.m_vals[base..base + self.s * self.n].fill(1.0);
        self.m_vals[self.coupling_off..].fill(0.0);
    }

    /// Factors the prepared `M`. Returns false if it is singular.
    pub fn factor(&mut self) -> bool {
        self.lin.factor(&self.m_vals)
    }

    /// Solves `M δ = r` in place.
    pub fn solve(&mut self, r: &mut [f64]) {
        self.lin.solve(r);
    }

    /// Solves `M y = src` into `dst[i] = map(i, y[i])`.
    pub fn solve_mapped(&mut self, src: &[f64], dst: &mut [f64], map: impl FnMut(usize, f64) -> f64) {
        self.lin.solve_mapped(src, dst, map);
    }
}

/// An index of the Newton matrix's recipe in 32 bits (its entries number far below 2³²: the
/// matrix itself would not fit in memory otherwise).
fn index32(i: usize) -> u32 {
    u32::try_from(i).expect("a Newton matrix with more than 2³² entries")
}
