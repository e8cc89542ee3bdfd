//! The workspace's one dense LU: partial pivoting, column-major, in place, allocation-free
//! after construction. The resistive-loop Newton in [`Phs`](crate::Phs) evaluation and the
//! implicit integrators' small Newton matrices (in `phs-solvers`) both factor with it.

/// An `n × n` dense LU factorization with partial pivoting (`P A = L U`).
#[derive(Debug, Clone, Default)]
pub struct DenseLu {
    n: usize,
    a: Vec<f64>,
    piv: Vec<usize>,
}

impl DenseLu {
    /// Storage for an `n × n` matrix (all zeros).
    pub fn new(n: usize) -> Self {
        Self { n, a: vec![0.0; n * n], piv: vec![0; n] }
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The matrix to fill before [`factor`](Self::factor), column-major (`(i, j)` at
    /// `i + j n`); after it, the factors.
    pub fn matrix_mut(&mut self) -> &mut [f64] {
        &mut self.a
    }

    /// Factors the matrix in place. Returns false (leaving it partly eliminated) if it is
    /// singular or not finite.
    pub fn factor(&mut self) -> bool {
        // the sizes of a controller's or a small plant's Newton matrix get the loops unrolled
        // at their size (the same operations in the same order, so the same bits): the general
        // loops' set-up cost more than a 2 × 2 or 3 × 3 elimination itself
        match self.n {
            1 => factor_in_place(1, &mut self.a, &mut self.piv),
            2 => factor_in_place(2, &mut self.a, &mut self.piv),
            3 => factor_in_place(3, &mut self.a, &mut self.piv),
            4 => factor_in_place(4, &mut self.a, &mut self.piv),
            n => factor_in_place(n, &mut self.a, &mut self.piv),
        }
    }

    /// Solves `A x = b` in place with the last successful [`factor`](Self::factor).
    pub fn solve(&self, b: &mut [f64]) {
        match self.n {
            1 => solve_in_place(1, &self.a, &self.piv, b),
            2 => solve_in_place(2, &self.a, &self.piv, b),
            3 => solve_in_place(3, &self.a, &self.piv, b),
            4 => solve_in_place(4, &self.a, &self.piv, b),
            n => solve_in_place(n, &self.a, &self.piv, b),
        }
    }
}

/// [`DenseLu::factor`] of the `n × n` column-major `a`; inlined into each call so that a
/// constant `n` unrolls it.
#[inline(always)]
fn factor_in_place(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
    let (a, piv) = (&mut a[..n * n], &mut piv[..n]);
    for col in 0..n {
        let mut p = col;
        for r in col + 1..n {
            if a[r + col * n].abs() > a[p + col * n].abs() {
                p = r;
            }
        }
        piv[col] = p;
        let pv = a[p + col * n];
        if pv == 0.0 || !pv.is_finite() {
            return false;
        }
        if p != col {
            for c in 0..n {
                a.swap(col + c * n, p + c * n);
            }
        }
        for r in col + 1..n {
            a[r + col * n] /= pv;
        }
        for c in col + 1..n {
            let f = a[col + c * n];
            if f != 0.0 {
                for r in col + 1..n {
                    a[r + c * n] -= a[r + col * n] * f;
                }
            }
        }
    }
    true
}

/// [`DenseLu::solve`] with the factors `a` and pivots `piv`; inlined as
/// [`factor_in_place`] is.
#[inline(always)]
fn solve_in_place(n: usize, a: &[f64], piv: &[usize], b: &mut [f64]) {
    let (a, piv, b) = (&a[..n * n], &piv[..n], &mut b[..n]);
    // the factorization swaps whole rows (the multipliers already stored included), so
    // the whole permutation goes first: interleaving the swaps with the elimination
    // would use multipliers from rows that later swaps moved
    for col in 0..n {
        b.swap(col, piv[col]);
    }
    for col in 0..n {
        let bc = b[col];
        if bc != 0.0 {
            for r in col + 1..n {
                b[r] -= a[r + col * n] * bc;
            }
        }
    }
    for col in (0..n).rev() {
        b[col] /= a[col + col * n];
        let bc = b[col];
        if bc != 0.0 {
            for r in 0..col {
                b[r] -= a[r + col * n] * bc;
            }
        }
    }
}

/// `A ⪰ 0` for a symmetric `A` (column-major `n × n`): a Cholesky factorisation of `A + δI`,
/// `δ = 10⁻¹² · max|Aᵢⱼ| · n` (round-off of a semi-definite matrix), succeeds. In place: the
/// lower triangle becomes the factor. A zero matrix is semi-definite.
pub(crate) fn semidefinite_in_place(a: &mut [f64], n: usize) -> bool {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return true;
    }
    let delta = 1e-12 * scale * n as f64;
    for j in 0..n {
        let mut d = a[j + j * n] + delta;
        for k in 0..j {
            d -= a[j + k * n] * a[j + k * n];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j + j * n] = d;
        for i in j + 1..n {
            let mut s = a[i + j * n];
            for k in 0..j {
                s -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = s / d;
        }
    }
    true
}

/// The smallest eigenvalue of a symmetric `A` (column-major `n × n`), for messages: only
/// after [`semidefinite_in_place`] said no (faer's eigensolver runs on faer's global
/// parallelism, which a check on every run must not start).
pub(crate) fn min_eigenvalue(a: &[f64], n: usize) -> f64 {
    let m = faer::Mat::<f64>::from_fn(n, n, |i, k| a[i + k * n]);
    m.self_adjoint_eigenvalues(faer::Side::Lower)
        .map_or(f64::NAN, |ev| ev.iter().copied().fold(f64::INFINITY, f64::min))
}

#[cfg(test)]
mod tests {
    use super::DenseLu;

    #[test]
    fn solves_with_pivoting_and_refuses_singular_matrices() {
        // [[0, 2], [3, 1]] x = [4, 5] → x = [1, 2]; the zero pivot needs a row swap
        let mut lu = DenseLu::new(2);
        lu.matrix_mut().copy_from_slice(&[0.0, 3.0, 2.0, 1.0]);
        assert!(lu.factor());
        let mut b = [4.0, 5.0];
        lu.solve(&mut b);
        assert!((b[0] - 1.0).abs() < 1e-15 && (b[1] - 2.0).abs() < 1e-15, "{b:?}");
        let mut singular = DenseLu::new(2);
        singular.matrix_mut().copy_from_slice(&[1.0, 2.0, 2.0, 4.0]);
        assert!(!singular.factor());
        // several row swaps (each column's largest entry below the diagonal): A x reproduces b
        let n = 4;
        let a: Vec<f64> =
            (0..n * n).map(|k| (((k * 7 + 3) % 11) as f64 - 5.0) * if k % 5 == 0 { 0.01 } else { 1.0 }).collect();
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a[i + j * n] * x[j]).sum()).collect();
        let mut lu = DenseLu::new(n);
        lu.matrix_mut().copy_from_slice(&a);
        assert!(lu.factor());
        lu.solve(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "x[{i}] = {} ≠ {}", b[i], x[i]);
        }
        let mut nan = DenseLu::new(1);
        nan.matrix_mut()[0] = f64::NAN;
        assert!(!nan.factor());
    }
}
