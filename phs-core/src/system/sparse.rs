//! A small compressed-sparse-row matrix, the form in which `J`, `R`, `G` are handed out.
//!
//! Kept deliberately simple (build from triplets, transpose, add, multiply, look up), with
//! conversions to faer's dense [`faer::Mat`] and sparse [`faer::sparse::SparseColMat`] for
//! anything heavier.

/// A real sparse matrix in CSR form, rows sorted by column, no explicit zeros.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SparseMatrix {
    nrows: usize,
    ncols: usize,
    row_start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl SparseMatrix {
    /// From (row, col, value) triplets; duplicates are summed, exact zeros dropped.
    pub fn from_triplets(nrows: usize, ncols: usize, triplets: impl IntoIterator<Item = (usize, usize, f64)>) -> Self {
        let mut t: Vec<(usize, usize, f64)> = triplets.into_iter().collect();
        debug_assert!(t.iter().all(|&(i, j, _)| i < nrows && j < ncols), "triplet outside {nrows}×{ncols}");
        // a stable sort keeps duplicates in input order, so their sum is the same as before
        t.sort_by_key(|&(i, j, _)| (i, j));
        let mut m = Self { nrows, ncols, row_start: Vec::with_capacity(nrows + 1), col: Vec::new(), val: Vec::new() };
        m.row_start.push(0);
        let mut k = 0;
        for r in 0..nrows {
            while k < t.len() && t[k].0 == r {
                let j = t[k].1;
                let mut v = 0.0;
                while k < t.len() && t[k].0 == r && t[k].1 == j {
                    v += t[k].2;
                    k += 1;
                }
                if v != 0.0 {
                    m.col.push(j);
                    m.val.push(v);
                }
            }
            m.row_start.push(m.col.len());
        }
        m
    }

    /// The `n × n` identity.
    pub fn identity(n: usize) -> Self {
        Self::from_triplets(n, n, (0..n).map(|i| (i, i, 1.0)))
    }

    /// The zero matrix.
    pub fn zeros(nrows: usize, ncols: usize) -> Self {
        Self::from_triplets(nrows, ncols, std::iter::empty())
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Number of stored nonzeros.
    pub fn nnz(&self) -> usize {
        self.val.len()
    }

    /// Entry `(i, j)` (0 where nothing is stored).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (s, e) = (self.row_start[i], self.row_start[i + 1]);
        match self.col[s..e].binary_search(&j) {
            Ok(k) => self.val[s + k],
            Err(_) => 0.0,
        }
    }

    /// Nonzeros of row `i` as (column, value).
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (s, e) = (self.row_start[i], self.row_start[i + 1]);
        self.col[s..e].iter().copied().zip(self.val[s..e].iter().copied())
    }

    /// All nonzeros as (row, column, value), row by row.
    pub fn triplets(&self) -> Vec<(usize, usize, f64)> {
        (0..self.nrows).flat_map(|i| self.row(i).map(move |(j, v)| (i, j, v))).collect()
    }

    /// The transpose.
    pub fn transpose(&self) -> Self {
        Self::from_triplets(self.ncols, self.nrows, self.triplets().into_iter().map(|(i, j, v)| (j, i, v)))
    }

    /// `a·self + b·other`.
    pub fn add_scaled(&self, a: f64, other: &Self, b: f64) -> Self {
        assert_eq!((self.nrows, self.ncols), (other.nrows, other.ncols), "shapes differ");
        let t = self.triplets().into_iter().map(|(i, j, v)| (i, j, a * v));
        let u = other.triplets().into_iter().map(|(i, j, v)| (i, j, b * v));
        Self::from_triplets(self.nrows, self.ncols, t.chain(u))
    }

    /// The product `self · other`.
    pub fn mul(&self, other: &Self) -> Self {
        assert_eq!(self.ncols, other.nrows, "inner dimensions differ");
        let mut trip = Vec::new();
        for i in 0..self.nrows {
            for (k, a) in self.row(i) {
                for (j, b) in other.row(k) {
                    trip.push((i, j, a * b));
                }
            }
        }
        Self::from_triplets(self.nrows, other.ncols, trip)
    }

    /// `self · diag(d)` (scales column j by `d[j]`).
    pub fn scale_columns(&self, d: &[f64]) -> Self {
        Self::from_triplets(self.nrows, self.ncols, self.triplets().into_iter().map(|(i, j, v)| (i, j, v * d[j])))
    }

    /// `y = self · x`.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        (0..self.nrows).map(|i| self.row(i).map(|(j, v)| v * x[j]).sum()).collect()
    }

    /// Largest absolute entry (0 for an empty matrix).
    pub fn max_abs(&self) -> f64 {
        self.val.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    }

    /// A dense faer copy.
    pub fn to_dense(&self) -> faer::Mat<f64> {
        let mut m = faer::Mat::<f64>::zeros(self.nrows, self.ncols);
        for (i, j, v) in self.triplets() {
            m[(i, j)] = v;
        }
        m
    }

    /// Dense rows, convenient in tests (`assert_eq!(j.to_rows(), vec![vec![0.0, 1.0], ...])`).
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        let mut rows = vec![vec![0.0; self.ncols]; self.nrows];
        for (i, j, v) in self.triplets() {
            rows[i][j] = v;
        }
        rows
    }

    /// A faer sparse (column-major) copy.
    pub fn to_faer(&self) -> faer::sparse::SparseColMat<usize, f64> {
        let trip: Vec<faer::sparse::Triplet<usize, usize, f64>> =
            self.triplets().into_iter().map(|(i, j, v)| faer::sparse::Triplet::new(i, j, v)).collect();
        faer::sparse::SparseColMat::try_new_from_triplets(self.nrows, self.ncols, &trip)
            .expect("indices are in range and the shape is small enough for usize")
    }
}
