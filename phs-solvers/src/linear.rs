//! Linear solves for Newton: the workspace's dense LU ([`phs_core::DenseLu`]) for small
//! systems; for large ones a band LU when the pattern reorders to a small bandwidth
//! ([`crate::banded`]), and otherwise faer's sparse LU with the symbolic analysis done once and
//! the numeric factorization refreshed in place.
//!
//! All three work on a fixed list of (row, column) positions whose values the caller refreshes;
//! after setup none allocates (the sparse path reuses faer's numeric storage and a
//! preallocated scratch stack).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par};

use crate::banded::BandedLu;

/// Systems up to this size use the dense LU.
pub const DENSE_LIMIT: usize = 160;

/// Below this many unknowns a dense LU always serves (it is a few hundred operations); from it
/// on, a matrix whose reordered band is at most a quarter of its size takes the band LU.
const SMALL_BAND_FROM: usize = 16;

/// A square linear system on a fixed pattern.
#[derive(Debug)]
pub(crate) enum LinearSolver {
    Dense(PatternDenseLu),
    Banded(Box<BandedLu>),
    Sparse(Box<SparseLu>),
}

impl LinearSolver {
    /// Prepares for an `n × n` matrix with nonzeros at `pattern` (duplicates are summed).
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Self {
        if n < SMALL_BAND_FROM {
            return LinearSolver::Dense(PatternDenseLu::new(n, pattern));
        }
        match BandedLu::try_new(n, pattern) {
            // a chain of ten masses: 20 unknowns, a solve on its band is a tenth of a dense one
            Some(band) if n > DENSE_LIMIT || band.width() * 4 <= n => LinearSolver::Banded(Box::new(band)),
            _ if n <= DENSE_LIMIT => LinearSolver::Dense(PatternDenseLu::new(n, pattern)),
            _ => LinearSolver::Sparse(Box::new(SparseLu::new(n, pattern))),
        }
    }

    /// Factors the matrix with `values` (in pattern order). False if singular.
    pub fn factor(&mut self, values: &[f64]) -> bool {
        match self {
            LinearSolver::Dense(d) => d.factor(values),
            LinearSolver::Banded(b) => b.factor(values),
            LinearSolver::Sparse(s) => s.factor(values),
        }
    }

    /// Solves in place with the last factorization.
    pub fn solve(&mut self, rhs: &mut [f64]) {
        match self {
            LinearSolver::Dense(d) => d.solve(rhs),
            LinearSolver::Banded(b) => b.solve(rhs),
            LinearSolver::Sparse(s) => s.solve(rhs),
        }
    }

    /// Solves `M y = src` into `dst[i] = map(i, y[i])` (`src` is left as it is).
    pub fn solve_mapped(&mut self, src: &[f64], dst: &mut [f64], mut map: impl FnMut(usize, f64) -> f64) {
        if let LinearSolver::Banded(b) = self
            && b.is_tridiagonal()
        {
            return b.solve_tridiagonal_mapped(src, dst, map);
        }
        dst.copy_from_slice(src);
        self.solve(dst);
        for (i, d) in dst.iter_mut().enumerate() {
            *d = map(i, *d);
        }
    }
}

/// [`phs_core::DenseLu`] on a fixed pattern: entry `k` of the values goes to `pos[k]`.
#[derive(Debug)]
pub(crate) struct PatternDenseLu {
    pos: Vec<usize>,
    lu: phs_core::DenseLu,
}

impl PatternDenseLu {
    fn new(n: usize, pattern: &[(usize, usize)]) -> Self {
        Self { pos: pattern.iter().map(|&(i, j)| i + j * n).collect(), lu: phs_core::DenseLu::new(n) }
    }

    fn factor(&mut self, values: &[f64]) -> bool {
        let a = self.lu.matrix_mut();
        a.fill(0.0);
        for (&p, &v) in self.pos.iter().zip(values) {
            a[p] += v;
        }
        self.lu.factor()
    }

    fn solve(&mut self, b: &mut [f64]) {
        self.lu.solve(b);
    }
}

/// faer sparse LU with a reused symbolic factorization.
pub(crate) struct SparseLu {
    n: usize,
    mat: SparseColMat<usize, f64>,
    /// CSC position of each pattern entry.
    pos: Vec<usize>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    stack: MemBuffer,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SparseLu(n = {}, nnz = {})", self.n, self.pos.len())
    }
}

impl SparseLu {
    fn new(n: usize, pattern: &[(usize, usize)]) -> Self {
        let pairs: Vec<Pair<usize, usize>> = pattern.iter().map(|&(i, j)| Pair::new(i, j)).collect();
        let (sym, _) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs).expect("pattern indices are in range");
        let col_ptr = sym.col_ptr().to_vec();
        let row_idx = sym.row_idx().to_vec();
        let pos = pattern
            .iter()
            .map(|&(i, j)| {
                col_ptr[j] + row_idx[col_ptr[j]..col_ptr[j + 1]].binary_search(&i).expect("entry in pattern")
            })
            .collect();
        let nnz = row_idx.len();
        let symbolic =
            factorize_symbolic_lu(sym.as_ref(), Default::default()).expect("symbolic LU of a square pattern");
        let mat = SparseColMat::new(sym, vec![0.0; nnz]);
        let req = symbolic
            .factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        Self { n, mat, pos, symbolic, numeric: NumericLu::new(), stack: MemBuffer::new(req) }
    }

    fn factor(&mut self, values: &[f64]) -> bool {
        let vals = self.mat.val_mut();
        vals.fill(0.0);
        for (&p, &v) in self.pos.iter().zip(values) {
            vals[p] += v;
        }
        if vals.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                self.mat.as_ref(),
                Par::Seq,
                MemStack::new(&mut self.stack),
                Default::default(),
            )
            .is_ok()
    }

    fn solve(&mut self, rhs: &mut [f64]) {
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let m = MatMut::from_column_major_slice_mut(rhs, self.n, 1);
        lu.solve_in_place_with_conj(Conj::No, m, Par::Seq, MemStack::new(&mut self.stack));
    }
}

#[cfg(test)]
mod tests {
    use super::{DENSE_LIMIT, LinearSolver};

    /// Beyond the tridiagonal band (here two sub- and super-diagonals, past the dense limit so
    /// that the band LU takes it) the mapped solve is the in-place solve followed by the map.
    #[test]
    fn mapped_solve_on_a_pentadiagonal_band() {
        let n: usize = DENSE_LIMIT + 40;
        let (mut pattern, mut values) = (Vec::new(), Vec::new());
        for i in 0..n {
            for (j, v) in [(i.wrapping_sub(2), 0.3), (i.wrapping_sub(1), -1.0), (i, 4.0), (i + 1, -1.2), (i + 2, 0.2)] {
                if j < n {
                    pattern.push((i, j));
                    values.push(v + 0.001 * i as f64);
                }
            }
        }
        let mut lu = LinearSolver::new(n, &pattern);
        assert!(matches!(&lu, LinearSolver::Banded(b) if !b.is_tridiagonal()));
        assert!(lu.factor(&values));
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
        let mut b = rhs.clone();
        lu.solve(&mut b);
        let mut mapped = vec![0.0; n];
        lu.solve_mapped(&rhs, &mut mapped, |i, y| y + i as f64);
        for i in 0..n {
            assert_eq!(mapped[i].to_bits(), (b[i] + i as f64).to_bits(), "row {i}");
        }
    }

    /// Which LU a matrix gets: dense when small or wide, the band LU from 16 unknowns on when its
    /// band is narrow (a chain of ten masses), the band or sparse LU beyond the dense limit.
    #[test]
    fn the_lu_follows_the_size_and_the_band() {
        let tridiagonal = |n: usize| -> Vec<(usize, usize)> {
            (0..n).flat_map(|i| [(i, i.saturating_sub(1)), (i, i), (i, (i + 1).min(n - 1))]).collect()
        };
        let full = |n: usize| -> Vec<(usize, usize)> { (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).collect() };
        assert!(matches!(LinearSolver::new(10, &tridiagonal(10)), LinearSolver::Dense(_)));
        assert!(matches!(LinearSolver::new(20, &tridiagonal(20)), LinearSolver::Banded(b) if b.is_tridiagonal()));
        assert!(matches!(LinearSolver::new(40, &full(40)), LinearSolver::Dense(_)));
        assert!(matches!(LinearSolver::new(DENSE_LIMIT + 1, &full(DENSE_LIMIT + 1)), LinearSolver::Sparse(_)));
    }
}
