//! `J`, `R`, `G` of a compiled system at a point, derived from the junction structure.
//!
//! With the resistive laws replaced by their secant `ζ = D w` at the point (exact for linear
//! resistors, where `D` is the constant resistance or conductance) and the resistive algebraic
//! loops closed, `w = L (S_wz z + S_wu u)` with `L = (I − S_wζ D)⁻¹`, the system reads
//!
//! ```text
//! ẋ = A z + B u,   y = C z + D_y u,
//! A = S_xz + S_xζ D L S_wz − R_d,   B = S_xu + S_xζ D L S_wu,   C = S_yz + S_yζ D L S_wz
//! ```
//!
//! and `J = (A − Aᵀ)/2`, `R = −(A + Aᵀ)/2`, `G = B`. For the usual networks (no resistor
//! between an input and the rest) `C = Gᵀ` and `D_y = 0`, the form `y = Gᵀ∇H`.

use super::eval::Workspace;
use super::{Phs, SparseMatrix};
use crate::error::Result;
use crate::linalg::DenseLu;

/// The matrices of a PHS at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct PhsMatrices {
    /// `J`, skew-symmetric.
    pub interconnection: SparseMatrix,
    /// `R`, symmetric positive semi-definite.
    pub dissipation: SparseMatrix,
    /// `G`.
    pub input: SparseMatrix,
    /// `C` in `y = C z + D_y u` (equals `Gᵀ` for the usual networks).
    pub output: SparseMatrix,
    /// `D_y` in `y = C z + D_y u` (zero for the usual networks).
    pub feedthrough: SparseMatrix,
}

impl PhsMatrices {
    /// `J − R`.
    pub fn state_matrix(&self) -> SparseMatrix {
        self.interconnection.add_scaled(1.0, &self.dissipation, -1.0)
    }
}

impl Phs {
    /// `J`, `R`, `G` at `(t, x)` (with the blocks' discrete state `block_state`).
    pub fn matrices(&self, t: f64, x: &[f64], block_state: &[f64], ws: &mut Workspace) -> Result<PhsMatrices> {
        let n = self.n_states();
        let mut xdot = vec![0.0; n];
        self.rhs(t, x, block_state, ws, &mut xdot)?;
        Ok(self.matrices_from_workspace(ws))
    }

    /// `J`, `R`, `G` at the initial state and t = 0.
    pub fn matrices_at_initial(&self) -> Result<PhsMatrices> {
        let mut ws = self.workspace();
        self.matrices(0.0, &self.initial, &self.initial_block_state(), &mut ws)
    }

    /// `J`, `R`, `G` for the structure and resistor operating point held in `ws` (after
    /// [`update`](Self::update) and [`flow_inplace`](Self::flow_inplace)).
    pub fn matrices_from_workspace(&self, ws: &Workspace) -> PhsMatrices {
        let n = self.n_states();
        let nr = self.resistors.len();
        let ni = self.inputs.len();
        // split S into its nine blocks
        let mut blocks: [[Vec<(usize, usize, f64)>; 3]; 3] = Default::default();
        let part = |i: usize| {
            if i < n {
                (0, i)
            } else if i < n + nr {
                (1, i - n)
            } else {
                (2, i - n - nr)
            }
        };
        for row in 0..self.s.nrows {
            let (rb, ri) = part(row);
            for e in self.s.entries(row) {
                let (cb, ci) = part(self.s.col(e));
                blocks[rb][cb].push((ri, ci, ws.s_vals[e]));
            }
        }
        let dims = [n, nr, ni];
        let m = |rb: usize, cb: usize| SparseMatrix::from_triplets(dims[rb], dims[cb], blocks[rb][cb].iter().copied());
        // secant resistances / conductances
        let d: Vec<f64> = (0..nr)
            .map(|k| {
                let (w, z) = (ws.w[k], ws.v[n + k]);
                if w != 0.0 { z / w } else { ws.slope[k] }
            })
            .collect();
        let dl = self.loop_operator(&m(1, 1), &d);
        let (sxz, sxr, sxu) = (m(0, 0), m(0, 1), m(0, 2));
        let (swz, swu) = (m(1, 0), m(1, 2));
        let (syz, syr, syu) = (m(2, 0), m(2, 1), m(2, 2));
        let xr = sxr.mul(&dl);
        let yr = syr.mul(&dl);
        let mut rd = Vec::new();
        for i in 0..n {
            for e in self.r_direct.entries(i) {
                rd.push((i, self.r_direct.col(e), ws.r_vals[e]));
            }
        }
        let r_direct = SparseMatrix::from_triplets(n, n, rd);
        let a = sxz.add_scaled(1.0, &xr.mul(&swz), 1.0).add_scaled(1.0, &r_direct, -1.0);
        let at = a.transpose();
        PhsMatrices {
            interconnection: a.add_scaled(0.5, &at, -0.5),
            dissipation: a.add_scaled(-0.5, &at, -0.5),
            input: sxu.add_scaled(1.0, &xr.mul(&swu), 1.0),
            output: syz.add_scaled(1.0, &yr.mul(&swz), 1.0),
            feedthrough: syu.add_scaled(1.0, &yr.mul(&swu), 1.0),
        }
    }

    /// `D L = D (I − S_wζ D)⁻¹`; the inverse is only dense on the loop resistors.
    fn loop_operator(&self, swr: &SparseMatrix, d: &[f64]) -> SparseMatrix {
        let nr = d.len();
        let diag = SparseMatrix::from_triplets(nr, nr, d.iter().enumerate().map(|(k, &v)| (k, k, v)));
        let nk = self.loop_set.len();
        if nk == 0 {
            return diag;
        }
        let mut a = vec![0.0; nk * nk];
        for (p, &k) in self.loop_set.iter().enumerate() {
            a[p + p * nk] += 1.0;
            for (c, v) in swr.row(k) {
                if let Ok(q) = self.loop_set.binary_search(&c) {
                    a[p + q * nk] -= v * d[c];
                }
            }
        }
        let mut trip: Vec<(usize, usize, f64)> =
            (0..nr).filter(|k| self.loop_set.binary_search(k).is_err()).map(|k| (k, k, 1.0)).collect();
        let mut lu = DenseLu::new(nk);
        lu.matrix_mut().copy_from_slice(&a);
        if lu.factor() {
            for q in 0..nk {
                let mut col = vec![0.0; nk];
                col[q] = 1.0;
                lu.solve(&mut col);
                for (p, v) in col.into_iter().enumerate() {
                    trip.push((self.loop_set[p], self.loop_set[q], v));
                }
            }
        }
        diag.mul(&SparseMatrix::from_triplets(nr, nr, trip))
    }
}

impl Phs {
    /// The junction structure `S` at the last [`update`](Self::update), in the convention
    /// `[ẋ; w; −y] = S [z; ζ; u]`. It is skew-symmetric for every modulation: this is the
    /// structural reason why the compiled system is power-conserving apart from its resistors.
    pub fn junction_structure(&self, ws: &Workspace) -> SparseMatrix {
        let n = self.n_states();
        let nr = self.resistors.len();
        let dim = n + nr + self.inputs.len();
        let mut trip = Vec::with_capacity(self.s.nnz());
        for row in 0..self.s.nrows {
            let sign = if row >= n + nr { -1.0 } else { 1.0 };
            for e in self.s.entries(row) {
                trip.push((row, self.s.col(e), sign * ws.s_vals[e]));
            }
        }
        SparseMatrix::from_triplets(dim, dim, trip)
    }
}
