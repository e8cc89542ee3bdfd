//! The flow Jacobian `A = ∂ẋ/∂z` on a fixed sparsity pattern, filled without allocating.
//!
//! `A = S_xz + S_xζ diag(φ') S_wz − R_d`, with the tangent slopes `φ'` of the resistive laws at
//! the last evaluation. Resistive algebraic loops are not closed here (`L ≈ I`): the implicit
//! integrators use `A` only to build Newton matrices, and their residuals are exact, so Newton
//! still converges to the exact solution (it may need one or two more iterations).

use std::collections::BTreeMap;

use super::Phs;
use super::eval::Workspace;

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
        let nr = self.resistors.len();
        let mut entries: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        let mut direct = Vec::new();
        let mut damping = Vec::new();
        let mut products = Vec::new();
        let key = |i: usize, k: usize, entries: &mut BTreeMap<(usize, usize), usize>| {
            let len = entries.len();
            *entries.entry((i, k)).or_insert(len)
        };
        for i in 0..n {
            for e in self.s.row_start[i]..self.s.row_start[i + 1] {
                let c = self.s.col[e];
                if c < n {
                    let a = key(i, c, &mut entries);
                    direct.push((a, e));
                } else if c < n + nr {
                    let r = c - n;
                    let row = n + r;
                    for e2 in self.s.row_start[row]..self.s.row_start[row + 1] {
                        let c2 = self.s.col[e2];
                        if c2 < n {
                            let a = key(i, c2, &mut entries);
                            products.push((a, e, r, e2));
                        }
                    }
                }
            }
            for e in self.r_direct.row_start[i]..self.r_direct.row_start[i + 1] {
                let a = key(i, self.r_direct.col[e], &mut entries);
                damping.push((a, e));
            }
        }
        // renumber entries in (row, column) order
        let mut order = vec![0; entries.len()];
        let mut col = Vec::with_capacity(entries.len());
        let mut row_start = vec![0; n + 1];
        for (pos, (&(i, k), &a)) in entries.iter().enumerate() {
            order[a] = pos;
            col.push(k);
            row_start[i + 1] = pos + 1;
        }
        for i in 0..n {
            row_start[i + 1] = row_start[i + 1].max(row_start[i]);
        }
        for d in &mut direct {
            d.0 = order[d.0];
        }
        for d in &mut damping {
            d.0 = order[d.0];
        }
        for p in &mut products {
            p.0 = order[p.0];
        }
        FlowJacobian { n, row_start, col, direct, damping, products }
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
                super::EnergyLaw::Scalar(l) => out[off] = l.hessian(x[b.start]),
                super::EnergyLaw::Vector(h) => {
                    h.hessian(&x[b.start..b.start + b.len], &mut out[off..off + b.len * b.len])
                }
            }
            off += b.len * b.len;
        }
    }
}
