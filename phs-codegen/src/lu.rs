//! The LU factorization of a matrix on a fixed pattern, without pivoting, worked out once at
//! generation: which entries fill in and which operations factor it, so that generated code
//! factors and solves with straight-line code (no loop, no index array), or solves with the
//! factor's numbers written in as constants.

use std::collections::BTreeMap;

/// The elimination of an `n × n` pattern in its natural order.
#[derive(Debug, Clone)]
pub(crate) struct Elimination {
    pub n: usize,
    /// Each entry's slot, `(row, column) → slot`, fill included.
    pub slots: BTreeMap<(usize, usize), usize>,
    /// The factorization's operations, in order.
    pub ops: Vec<Op>,
}

/// One operation of the factorization, on slots.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Op {
    /// The pivot `a[k][k]` (slot `kk`) is final: it must not vanish.
    Pivot { k: usize, kk: usize },
    /// `l[i][k] = a[i][k] / a[k][k]`.
    Divide { ik: usize, kk: usize },
    /// `a[i][j] -= l[i][k] · a[k][j]`.
    Update { ij: usize, ik: usize, kj: usize },
}

impl Elimination {
    /// The elimination of the pattern `entries` (the diagonal is added).
    pub fn new(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let mut pattern: Vec<Vec<bool>> = vec![vec![false; n]; n];
        for i in 0..n {
            pattern[i][i] = true;
        }
        for (i, j) in entries {
            pattern[i][j] = true;
        }
        let mut ops = Vec::new();
        // fill first (symbolically), so that every slot exists before the operations name it
        for k in 0..n {
            for i in k + 1..n {
                if pattern[i][k] {
                    for j in k + 1..n {
                        if pattern[k][j] {
                            pattern[i][j] = true;
                        }
                    }
                }
            }
        }
        let mut slots = BTreeMap::new();
        for i in 0..n {
            for j in 0..n {
                if pattern[i][j] {
                    let s = slots.len();
                    slots.insert((i, j), s);
                }
            }
        }
        let at = |i: usize, j: usize| slots[&(i, j)];
        for k in 0..n {
            ops.push(Op::Pivot { k, kk: at(k, k) });
            for i in k + 1..n {
                if !pattern[i][k] {
                    continue;
                }
                ops.push(Op::Divide { ik: at(i, k), kk: at(k, k) });
                for j in k + 1..n {
                    if pattern[k][j] {
                        ops.push(Op::Update { ij: at(i, j), ik: at(i, k), kj: at(k, j) });
                    }
                }
            }
        }
        Self { n, slots, ops }
    }

    /// Number of slots.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// The slot of `(i, j)`, when in the pattern.
    pub fn slot(&self, i: usize, j: usize) -> Option<usize> {
        self.slots.get(&(i, j)).copied()
    }

    /// Factors `a` (by slot) in place; `Err(k)` when pivot `k` is not larger than `tiny`
    /// times its row's largest entry before elimination.
    pub fn factor(&self, a: &mut [f64], tiny: f64) -> Result<(), usize> {
        let mut row_max = vec![0.0f64; self.n];
        for (&(i, _), &s) in &self.slots {
            row_max[i] = row_max[i].max(a[s].abs());
        }
        for op in &self.ops {
            match *op {
                Op::Pivot { k, kk } => {
                    if a[kk].is_nan() || a[kk].abs() <= tiny * row_max[k] {
                        return Err(k);
                    }
                }
                Op::Divide { ik, kk } => a[ik] /= a[kk],
                Op::Update { ij, ik, kj } => a[ij] -= a[ik] * a[kj],
            }
        }
        Ok(())
    }

    /// The forward substitution's terms `(i, k)`: `b[i] -= l[i][k] b[k]`, in order.
    pub fn lower(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for k in 0..self.n {
            for i in k + 1..self.n {
                if self.slot(i, k).is_some() {
                    out.push((i, k));
                }
            }
        }
        out
    }

    /// The back substitution's terms of row `k`: the columns `j > k` of `u[k][j]`.
    pub fn upper(&self, k: usize) -> Vec<usize> {
        (k + 1..self.n).filter(|&j| self.slot(k, j).is_some()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_and_solves_a_tridiagonal_matrix_without_fill() {
        let n = 5;
        let mut entries = Vec::new();
        for i in 0..n - 1 {
            entries.push((i, i + 1));
            entries.push((i + 1, i));
        }
        let e = Elimination::new(n, entries.clone());
        assert_eq!(e.len(), n + entries.len(), "a tridiagonal matrix fills nothing");
        let mut a = vec![0.0; e.len()];
        let dense = |i: usize, j: usize| {
            if i == j {
                4.0
            } else if i.abs_diff(j) == 1 {
                -1.0 - 0.1 * i as f64
            } else {
                0.0
            }
        };
        for (&(i, j), &s) in &e.slots {
            a[s] = dense(i, j);
        }
        e.factor(&mut a, 1e-12).unwrap();
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| dense(i, j) * x[j]).sum()).collect();
        for (i, k) in e.lower() {
            b[i] -= a[e.slot(i, k).unwrap()] * b[k];
        }
        for k in (0..n).rev() {
            for j in e.upper(k) {
                b[k] -= a[e.slot(k, j).unwrap()] * b[j];
            }
            b[k] /= a[e.slot(k, k).unwrap()];
        }
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
        }
    }

    #[test]
    fn an_arrow_fills_in_and_a_vanishing_pivot_is_named() {
        // the first row and column full: eliminating the first pivot fills the whole matrix
        let n = 4;
        let entries: Vec<_> = (1..n).flat_map(|i| [(0, i), (i, 0)]).collect();
        let e = Elimination::new(n, entries);
        assert_eq!(e.len(), n * n);
        let mut a = vec![0.0; e.len()];
        a[e.slot(0, 1).unwrap()] = 1.0;
        a[e.slot(1, 1).unwrap()] = 1.0;
        assert_eq!(e.factor(&mut a, 1e-12), Err(0));
    }
}
