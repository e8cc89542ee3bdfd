//! Sparse matrices whose entries are sums of monomials in the atoms, evaluated without
//! allocating: `value = Σ c · Π atomₖ^pₖ`.

use crate::compile::expr::{Known, Term};

/// A sparse matrix with symbolic entries on a fixed pattern (CSR, flat arrays).
#[derive(Debug, Clone, Default)]
pub(crate) struct SparseProgram {
    pub nrows: usize,
    /// 32-bit offsets and columns: a quarter less to read per entry in the flow rows, which
    /// every evaluation streams through (a model's entries number far below 2³²).
    row_start: Vec<u32>,
    col: Vec<u32>,
    mono_start: Vec<usize>,
    coef: Vec<f64>,
    fac_start: Vec<usize>,
    factors: Vec<(u32, i32)>,
    /// The entries that depend on an atom, in order, with their shapes: an evaluation
    /// recomputes only these ([`eval_varying`](Self::eval_varying)); a modulated structure is
    /// mostly junctions' ±1.
    varying: Vec<(u32, Shape)>,
    /// Each entry's shape (see [`Shape`]), for the entries evaluated one by one
    /// ([`entry`](Self::entry)); empty for a program of more than [`SHAPES_UP_TO`] entries.
    shapes: Vec<Shape>,
}

/// An entry of one monomial `c`, `c·a` or `c·a²` (nearly every entry: a junction's ±1, a
/// ratio, a gain), evaluated without walking the monomial and factor tables; `General` for the
/// rest. Each gives the bits of the general loop, `0 + c·(a or a·a)`.
#[derive(Debug, Clone, Copy)]
enum Shape {
    Constant(f64),
    Linear(f64, u32),
    Square(f64, u32),
    General,
}

/// A program larger than this keeps no [`Shape`] of every entry, only of those that vary: 16
/// bytes an entry on a 10⁶-element flow would be a tenth of the compiled system, and such a
/// program's constant entries are evaluated once, at a workspace's creation.
const SHAPES_UP_TO: usize = 4096;

impl SparseProgram {
    /// One row per linear combination (`row(i)`'s terms in normal form, `i < nrows`); `col_of`
    /// maps a known to its column (monotone in the order of [`Known`], so rows come out sorted
    /// by column).
    pub fn from_rows<'t>(nrows: usize, row: impl Fn(usize) -> &'t [Term], col_of: impl Fn(Known) -> usize) -> Self {
        let mut p = SparseProgram { nrows, ..Default::default() };
        let rows = || (0..nrows).map(&row);
        // sized once (a term at most opens a column and a monomial), not grown by doubling:
        // at 10⁶ elements the copies of growing were as much memory as the program itself
        let terms: usize = rows().map(<[Term]>::len).sum();
        let factors: usize = rows().flatten().map(|t| t.factors.len()).sum();
        p.row_start.reserve_exact(nrows + 1);
        p.col.reserve_exact(terms);
        p.mono_start.reserve_exact(terms + 1);
        p.coef.reserve_exact(terms);
        p.fac_start.reserve_exact(terms + 1);
        p.factors.reserve_exact(factors);
        p.row_start.push(0);
        p.mono_start.push(0);
        p.fac_start.push(0);
        for row in rows() {
            let mut last: Option<Known> = None;
            for t in row {
                if last != Some(t.var) {
                    if last.is_some() {
                        p.mono_start.push(p.coef.len());
                    }
                    p.col.push(index32(col_of(t.var)));
                    last = Some(t.var);
                }
                p.coef.push(t.coef);
                p.factors.extend_from_slice(&t.factors);
                p.fac_start.push(p.factors.len());
            }
            if last.is_some() {
                p.mono_start.push(p.coef.len());
            }
            p.row_start.push(index32(p.col.len()));
        }
        p.index_shapes();
        p
    }

    /// Fills [`varying`](Self::varying) and [`shapes`](Self::shapes) from the monomial tables.
    fn index_shapes(&mut self) {
        let nnz = self.col.len();
        let shape = |e: usize| {
            let (m0, m1) = (self.mono_start[e], self.mono_start[e + 1]);
            if m1 != m0 + 1 {
                return Shape::General;
            }
            let c = self.coef[m0];
            match self.factors[self.fac_start[m0]..self.fac_start[m0 + 1]] {
                [] => Shape::Constant(c),
                [(a, 1)] => Shape::Linear(c, a),
                [(a, 2)] => Shape::Square(c, a),
                _ => Shape::General,
            }
        };
        let varies =
            |e: usize| (self.mono_start[e]..self.mono_start[e + 1]).any(|m| self.fac_start[m + 1] > self.fac_start[m]);
        self.varying = (0..nnz).filter(|&e| varies(e)).map(|e| (index32(e), shape(e))).collect();
        if nnz <= SHAPES_UP_TO {
            self.shapes = (0..nnz).map(shape).collect();
        }
    }

    /// No entry depends on an atom: the values can be computed once.
    pub fn is_constant(&self) -> bool {
        self.varying.is_empty()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.col.len()
    }

    /// Evaluates every entry into `vals` (length `nnz`).
    pub fn eval(&self, atoms: &[f64], vals: &mut [f64]) {
        for (e, v) in vals.iter_mut().enumerate().take(self.col.len()) {
            *v = self.entry(e, atoms);
        }
    }

    /// Evaluates the entries that depend on an atom into `vals`, whose other entries hold their
    /// constant values already (an [`eval`](Self::eval) wrote them).
    pub fn eval_varying(&self, atoms: &[f64], vals: &mut [f64]) {
        for &(e, shape) in &self.varying {
            vals[e as usize] = self.shaped_entry(shape, e as usize, atoms);
        }
    }

    /// Value of entry `e`.
    ///
    /// The powers are nearly all 1 (a ratio, a gain) or 2: those are multiplied directly, which
    /// gives the bits `powi` gives (it multiplies the same way) without its call; a model's
    /// evaluation computes tens of entries, and the call was a fifth of a small model's step.
    #[inline]
    pub fn entry(&self, e: usize, atoms: &[f64]) -> f64 {
        self.shaped_entry(self.shapes.get(e).copied().unwrap_or(Shape::General), e, atoms)
    }

    /// Entry `e` of the given shape: `0.0 +` as the general loop's sum starts (a product of −0
    /// gives +0 there too).
    #[inline(always)]
    fn shaped_entry(&self, shape: Shape, e: usize, atoms: &[f64]) -> f64 {
        match shape {
            Shape::Constant(c) => 0.0 + c,
            Shape::Linear(c, a) => 0.0 + c * atoms[a as usize],
            Shape::Square(c, a) => {
                let x = atoms[a as usize];
                0.0 + c * (x * x)
            }
            Shape::General => self.general_entry(e, atoms),
        }
    }

    /// [`entry`](Self::entry) by walking its monomials and their factors.
    fn general_entry(&self, e: usize, atoms: &[f64]) -> f64 {
        let mut sum = 0.0;
        for m in self.mono_start[e]..self.mono_start[e + 1] {
            let mut v = self.coef[m];
            for &(a, k) in &self.factors[self.fac_start[m]..self.fac_start[m + 1]] {
                let x = atoms[a as usize];
                v *= match k {
                    1 => x,
                    2 => x * x,
                    _ => x.powi(k),
                };
            }
            sum += v;
        }
        sum
    }

    /// `Σ_e vals[e] x[col[e]]` over row `r`.
    #[inline]
    pub fn row_dot(&self, r: usize, vals: &[f64], x: &[f64]) -> f64 {
        let e = self.entries(r);
        self.col[e.clone()].iter().zip(&vals[e]).map(|(&c, v)| v * x[c as usize]).sum()
    }

    /// The entries of row `r` (positions into the values and [`col`](Self::col)).
    #[inline]
    pub fn entries(&self, r: usize) -> std::ops::Range<usize> {
        self.row_start[r] as usize..self.row_start[r + 1] as usize
    }

    /// The column of entry `e`.
    #[inline]
    pub fn col(&self, e: usize) -> usize {
        self.col[e] as usize
    }

    /// `out[k] = row_dot(first + k)` for every `k < out.len()`: one pass over the rows, whose
    /// bounds the loop checks once per row instead of once per call (flows have two or three
    /// entries per row, where a call's checks cost as much as the products).
    pub fn rows_dot(&self, first: usize, vals: &[f64], x: &[f64], out: &mut [f64]) {
        let starts = &self.row_start[first..=first + out.len()];
        let (col, vals) = (&self.col[..], &vals[..self.col.len()]);
        for (o, w) in out.iter_mut().zip(starts.windows(2)) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            let term = |e: usize| vals[e] * x[col[e] as usize];
            // rows of one to three entries (a junction structure's, nearly all of them) written
            // out, summed from 0.0 in the loop's order (so `-0.0` terms give `0.0` as it does)
            *o = match b.wrapping_sub(a) {
                1 => 0.0 + term(a),
                2 => (0.0 + term(a)) + term(a + 1),
                3 => ((0.0 + term(a)) + term(a + 1)) + term(a + 2),
                _ => {
                    let mut sum = 0.0;
                    for (&c, &v) in col[a..b].iter().zip(&vals[a..b]) {
                        sum += v * x[c as usize];
                    }
                    sum
                }
            };
        }
    }

    /// Like [`row_dot`](Self::row_dot) but evaluating the entries on the fly from `atoms`.
    #[inline]
    pub fn row_dot_atoms(&self, r: usize, atoms: &[f64], x: &[f64]) -> f64 {
        let mut s = 0.0;
        for e in self.entries(r) {
            s += self.entry(e, atoms) * x[self.col(e)];
        }
        s
    }

    /// Atoms used by row `r`.
    pub fn row_atoms(&self, r: usize) -> impl Iterator<Item = usize> + '_ {
        self.entries(r).flat_map(move |e| {
            (self.mono_start[e]..self.mono_start[e + 1]).flat_map(move |m| {
                self.factors[self.fac_start[m]..self.fac_start[m + 1]].iter().map(|&(a, _)| a as usize)
            })
        })
    }

    /// A readable formula of entry `e` (e.g. `-2·tf.ratio + 1`).
    pub fn describe_entry(&self, e: usize, atom_name: &dyn Fn(usize) -> String) -> String {
        let mut parts = Vec::new();
        for m in self.mono_start[e]..self.mono_start[e + 1] {
            let facs = &self.factors[self.fac_start[m]..self.fac_start[m + 1]];
            let c = self.coef[m];
            let mut s = if facs.is_empty() || (c != 1.0 && c != -1.0) {
                format!("{c}")
            } else if c == -1.0 {
                "-".into()
            } else {
                String::new()
            };
            for (i, &(a, k)) in facs.iter().enumerate() {
                if !(s.is_empty() || s == "-") || i > 0 {
                    s.push('·');
                }
                s.push_str(&atom_name(a as usize));
                if k != 1 {
                    s.push_str(&format!("^{k}"));
                }
            }
            parts.push(s);
        }
        parts.join(" + ").replace("+ -", "- ")
    }
}

/// A position as 32 bits: the compiled system's programs index entries and columns this way,
/// and its energy layout blocks and states (a system would not fit in memory long before 2³²).
pub(crate) fn index32(i: usize) -> u32 {
    u32::try_from(i).expect("a compiled system with more than 2³² entries, blocks or states")
}
