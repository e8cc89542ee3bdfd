//! Resistive algebraic loops closed in the flow Jacobian.
//!
//! The dampers of a loop `K` set each other's inputs: `w_K = S_Kz z + S_KK ζ_K (+ …)`,
//! `ζ_K = φ_K(w_K)`. Their outputs' derivative is not `D S_Kz` (what a path through one
//! resistor gives, `D = diag φ'`) but
//!
//! ```text
//! dζ_K/dz = (I − D S_KK)⁻¹ D S_Kz
//! ```
//!
//! [`LoopClosure`] adds the difference to every rate that reads a loop's output, so a Newton
//! matrix built from the flow Jacobian is exact on models with resistive loops too: with a loop
//! gain of 14 at 1 ms (dampers whose inputs feed each other, behind a light mass) Newton then
//! converges in a few iterations where the open Jacobian made it diverge.

use std::cell::RefCell;

use super::Phs;
use super::eval::Workspace;
use crate::linalg::DenseLu;

/// The recipe that closes the resistive loops in a flow Jacobian's values.
#[derive(Debug, Clone, Default)]
pub(crate) struct LoopClosure {
    /// The loop's resistive ports (sorted).
    k: Vec<usize>,
    /// `S_KK`: (row a, column b, entry of `S`), `a`, `b` positions in `k`.
    kk: Vec<(usize, usize, usize)>,
    /// `S_Kz`: (row a, column c, entry of `S`), `c` a position in `zcols`.
    kz: Vec<(usize, usize, usize)>,
    /// The co-energies the loop's inputs read.
    pub zcols: Vec<usize>,
    /// The rates that read a loop output: (state row, position a in `k`, entry of `S`).
    pub xk: Vec<(usize, usize, usize)>,
    /// Where each correction goes: (value index of the Jacobian, index into `xk`, column c).
    pub targets: Vec<(usize, usize, usize)>,
    /// `M = I − D S_KK` factored, `G = M⁻¹ D S_Kz − D S_Kz` (|K| × |zcols|, column-major), and
    /// one column of `D S_Kz` while it is solved.
    scratch: RefCell<(DenseLu, Vec<f64>, Vec<f64>)>,
}

impl LoopClosure {
    /// The closure of `sys`'s loops, without its targets (the flow Jacobian places them), or
    /// `None` without loops.
    pub(crate) fn new(sys: &Phs) -> Option<Self> {
        if sys.loop_set.is_empty() {
            return None;
        }
        let n = sys.n_states();
        let nr = sys.resistors.len();
        let k = sys.loop_set.clone();
        let pos = |r: usize| k.binary_search(&r).ok();
        let (mut kk, mut kz, mut zcols) = (Vec::new(), Vec::new(), Vec::<usize>::new());
        for (a, &r) in k.iter().enumerate() {
            for e in sys.s.entries(n + r) {
                let c = sys.s.col(e);
                if c < n {
                    let ci = match zcols.iter().position(|&z| z == c) {
                        Some(i) => i,
                        None => {
                            zcols.push(c);
                            zcols.len() - 1
                        }
                    };
                    kz.push((a, ci, e));
                } else if c < n + nr
                    && let Some(b) = pos(c - n)
                {
                    kk.push((a, b, e));
                }
            }
        }
        let mut xk = Vec::new();
        for i in 0..n {
            for e in sys.s.entries(i) {
                let c = sys.s.col(e);
                if c >= n
                    && c < n + nr
                    && let Some(a) = pos(c - n)
                {
                    xk.push((i, a, e));
                }
            }
        }
        let nk = k.len();
        let nc = zcols.len();
        Some(Self {
            k,
            kk,
            kz,
            zcols,
            xk,
            targets: Vec::new(),
            scratch: RefCell::new((DenseLu::new(nk), vec![0.0; nk * nc], vec![0.0; nk])),
        })
    }

    /// Adds the loops' closure to the flow Jacobian's `values` (filled open from `ws`).
    pub(crate) fn add_to(&self, ws: &Workspace, values: &mut [f64]) {
        let nk = self.k.len();
        let nc = self.zcols.len();
        let mut guard = self.scratch.borrow_mut();
        let (lu, g, open) = &mut *guard;
        let m = lu.matrix_mut();
        m.fill(0.0);
        for a in 0..nk {
            m[a + a * nk] = 1.0;
        }
        for &(a, b, e) in &self.kk {
            m[a + b * nk] -= ws.slope[self.k[a]] * ws.s_vals[e];
        }
        g.fill(0.0);
        for &(a, c, e) in &self.kz {
            g[a + c * nk] += ws.slope[self.k[a]] * ws.s_vals[e];
        }
        if !lu.factor() {
            // a singular loop: leave the open Jacobian (the evaluation reports the loop)
            return;
        }
        // G = M⁻¹ G0 − G0, one column at a time (G0 kept in `open` while the column is solved)
        for c in 0..nc {
            let col = &mut g[c * nk..(c + 1) * nk];
            open.copy_from_slice(col);
            lu.solve(col);
            for (v, o) in col.iter_mut().zip(open.iter()) {
                *v -= o;
            }
        }
        for &(v, x, c) in &self.targets {
            let (_, a, e) = self.xk[x];
            values[v] += ws.s_vals[e] * g[a + c * nk];
        }
    }
}
