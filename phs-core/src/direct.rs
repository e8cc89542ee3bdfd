//! A port-Hamiltonian system written directly: states, `H`, and the matrices `J`, `R`, `G`.
//!
//! ```text
//! ẋ = (J(x,m) − R(x,m)) ∇H(x) + G(x,m) u,     y = G(x,m)ᵀ ∇H(x)
//! ```
//!
//! Each matrix is constant or a function of the states and modulation signals `m` with a fixed
//! sparsity pattern. Port `j` (column `j` of `G`) is named and says which variable it takes as
//! input: an *effort* port takes a force/voltage `u` and returns the conjugate flow `y`, a *flow*
//! port takes a velocity/current and returns an effort.
//!
//! A direct PHS is also a multi-port element of a [`BondGraph`](crate::BondGraph) (see
//! [`BondGraph::add_direct`](crate::BondGraph::add_direct)); compiling it alone or bonding it to
//! other elements (or to another direct PHS) goes through the same compiler, which is how
//! [`interconnect`](crate::interconnect) joins two systems.

use std::fmt;
use std::sync::Arc;

use crate::constraint::Constraint;
use crate::element::Variable;
use crate::error::{PhsError, Result};
use crate::laws::{Hamiltonian, ParameterViolation};

/// Fills the values of a matrix pattern from the local states `x` and modulation signals `m`.
pub type FillFn = dyn Fn(&[f64], &[f64], &mut [f64]) + Send + Sync;

/// A matrix of a direct PHS: constant, or a function of `(x, m)` on a fixed sparsity pattern.
#[derive(Clone)]
pub enum Matrix {
    /// Constant entries (row, column, value); zeros need not be listed.
    Constant {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Nonzero entries.
        entries: Vec<(usize, usize, f64)>,
    },
    /// Entries on `pattern`, filled by a function of `(x, m)` in pattern order.
    Function {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// The positions that may be nonzero.
        pattern: Vec<(usize, usize)>,
        /// The filler.
        fill: Arc<FillFn>,
    },
}

impl fmt::Debug for Matrix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Matrix::Constant { rows, cols, entries } => {
                write!(f, "Matrix::Constant({rows}×{cols}, {entries:?})")
            }
            Matrix::Function { rows, cols, pattern, .. } => {
                write!(f, "Matrix::Function({rows}×{cols}, pattern {pattern:?})")
            }
        }
    }
}

impl Matrix {
    /// A constant matrix from rows (row-major literal, as one writes it on paper).
    pub fn from_rows(rows: &[&[f64]]) -> Self {
        let r = rows.len();
        let c = rows.first().map_or(0, |x| x.len());
        let mut entries = Vec::new();
        for (i, row) in rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    entries.push((i, j, v));
                }
            }
        }
        // ragged rows are caught by `shape_ok`
        let ragged = rows.iter().any(|x| x.len() != c);
        Matrix::Constant { rows: r, cols: if ragged { usize::MAX } else { c }, entries }
    }

    /// The `rows × cols` zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Matrix::Constant { rows, cols, entries: Vec::new() }
    }

    /// A matrix whose entries on `pattern` are computed by `fill(x, m, values)`.
    pub fn function(
        rows: usize,
        cols: usize,
        pattern: Vec<(usize, usize)>,
        fill: impl Fn(&[f64], &[f64], &mut [f64]) + Send + Sync + 'static,
    ) -> Self {
        Matrix::Function { rows, cols, pattern, fill: Arc::new(fill) }
    }

    /// (rows, cols).
    pub fn shape(&self) -> (usize, usize) {
        match self {
            Matrix::Constant { rows, cols, .. } | Matrix::Function { rows, cols, .. } => (*rows, *cols),
        }
    }

    /// Number of runtime-filled values (0 for constant matrices).
    pub fn fill_len(&self) -> usize {
        match self {
            Matrix::Constant { .. } => 0,
            Matrix::Function { pattern, .. } => pattern.len(),
        }
    }

    /// The dense matrix at `(x, m)`, column-major.
    pub fn dense_at(&self, x: &[f64], m: &[f64]) -> Vec<f64> {
        let (r, c) = self.shape();
        let mut out = vec![0.0; r * c];
        match self {
            Matrix::Constant { entries, .. } => {
                for &(i, j, v) in entries {
                    out[i + j * r] += v;
                }
            }
            Matrix::Function { pattern, fill, .. } => {
                let mut vals = vec![0.0; pattern.len()];
                fill(x, m, &mut vals);
                for (&(i, j), v) in pattern.iter().zip(vals) {
                    out[i + j * r] += v;
                }
            }
        }
        out
    }

    fn check(&self, what: &str, rows: usize, cols: usize) -> Result<()> {
        let (r, c) = self.shape();
        if r != rows {
            return Err(PhsError::DimensionMismatch { what: format!("{what}: rows"), expected: rows, found: r });
        }
        if c != cols {
            return Err(PhsError::DimensionMismatch { what: format!("{what}: columns"), expected: cols, found: c });
        }
        let bad = match self {
            Matrix::Constant { entries, .. } => entries.iter().any(|&(i, j, _)| i >= r || j >= c),
            Matrix::Function { pattern, .. } => pattern.iter().any(|&(i, j)| i >= r || j >= c),
        };
        if bad {
            return Err(PhsError::DimensionMismatch {
                what: format!("{what}: an entry lies outside the matrix"),
                expected: r * c,
                found: r * c + 1,
            });
        }
        Ok(())
    }
}

/// A named port of a direct PHS.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectPort {
    /// Name.
    pub name: String,
    /// The variable it takes as input.
    pub input: Variable,
}

/// A PHS given by its matrices. Build with [`DirectPhs::builder`].
#[derive(Debug, Clone)]
pub struct DirectPhs {
    states: Vec<String>,
    hamiltonian: Arc<dyn Hamiltonian>,
    j: Matrix,
    r: Matrix,
    g: Matrix,
    ports: Vec<DirectPort>,
    modulation: Vec<String>,
    initial: Vec<f64>,
    constraints: Vec<Constraint>,
}

impl DirectPhs {
    /// Starts a direct PHS with named states and a Hamiltonian.
    pub fn builder(states: &[&str], hamiltonian: impl Hamiltonian + 'static) -> DirectPhsBuilder {
        Self::builder_shared(states, Arc::new(hamiltonian))
    }
    /// [`builder`](Self::builder) with an energy that is shared (an element that keeps its
    /// energy and builds its PHS from it, such as a field).
    pub fn builder_shared(states: &[&str], hamiltonian: Arc<dyn Hamiltonian>) -> DirectPhsBuilder {
        let n = states.len();
        DirectPhsBuilder {
            states: states.iter().map(|s| (*s).to_owned()).collect(),
            hamiltonian,
            j: Matrix::zeros(n, n),
            r: Matrix::zeros(n, n),
            g_cols: Vec::new(),
            g: None,
            ports: Vec::new(),
            modulation: Vec::new(),
            initial: vec![0.0; n],
            constraints: Vec::new(),
        }
    }
    /// State names.
    pub fn states(&self) -> &[String] {
        &self.states
    }
    /// The Hamiltonian.
    pub fn hamiltonian(&self) -> &Arc<dyn Hamiltonian> {
        &self.hamiltonian
    }
    /// `J`.
    pub fn interconnection(&self) -> &Matrix {
        &self.j
    }
    /// `R`.
    pub fn dissipation(&self) -> &Matrix {
        &self.r
    }
    /// `G`.
    pub fn input_matrix(&self) -> &Matrix {
        &self.g
    }
    /// The ports (columns of `G`).
    pub fn ports(&self) -> &[DirectPort] {
        &self.ports
    }
    /// Names of the modulation inputs `m`.
    pub fn modulation_names(&self) -> &[String] {
        &self.modulation
    }
    /// Initial state.
    pub fn initial(&self) -> &[f64] {
        &self.initial
    }
    /// The holonomic constraints `g(x) = 0` on the states (see [`crate::constraint`]).
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }
}

/// Builder of a [`DirectPhs`].
pub struct DirectPhsBuilder {
    states: Vec<String>,
    hamiltonian: Arc<dyn Hamiltonian>,
    j: Matrix,
    r: Matrix,
    g_cols: Vec<Vec<f64>>,
    g: Option<Matrix>,
    ports: Vec<DirectPort>,
    modulation: Vec<String>,
    initial: Vec<f64>,
    constraints: Vec<Constraint>,
}

impl DirectPhsBuilder {
    /// Sets `J` (must be skew-symmetric).
    pub fn interconnection(mut self, j: Matrix) -> Self {
        self.j = j;
        self
    }
    /// Sets `R` (must be symmetric positive semi-definite).
    pub fn dissipation(mut self, r: Matrix) -> Self {
        self.r = r;
        self
    }
    /// Adds a port with a constant column of `G`.
    pub fn port(mut self, name: &str, input: Variable, g_column: &[f64]) -> Self {
        self.ports.push(DirectPort { name: name.to_owned(), input });
        self.g_cols.push(g_column.to_vec());
        self
    }
    /// Sets the whole `G` (overrides the columns given with [`port`](Self::port)); `ports` names
    /// its columns in order.
    pub fn input_matrix(mut self, g: Matrix, ports: &[(&str, Variable)]) -> Self {
        self.g = Some(g);
        self.ports = ports.iter().map(|(n, v)| DirectPort { name: (*n).to_owned(), input: *v }).collect();
        self
    }
    /// Declares modulation inputs `m` (passed to matrix functions; linked like MTF ratios).
    pub fn modulation(mut self, names: &[&str]) -> Self {
        self.modulation = names.iter().map(|s| (*s).to_owned()).collect();
        self
    }
    /// Sets the initial state.
    pub fn initial(mut self, x0: &[f64]) -> Self {
        self.initial = x0.to_vec();
        self
    }
    /// Adds a holonomic constraint `g(x) = 0` on the states: the system becomes a
    /// port-Hamiltonian DAE whose multiplier does no work over any step (see
    /// [`crate::constraint`]). The initial state must satisfy it.
    pub fn constraint(mut self, c: Constraint) -> Self {
        self.constraints.push(c);
        self
    }

    /// Checks sizes, skew-symmetry of `J` and symmetry / semi-definiteness of `R` (at the
    /// initial state, with every modulation signal at 1 and at 0), and builds the system.
    /// `name` is used in error messages.
    pub fn build(self, name: &str) -> Result<DirectPhs> {
        let n = self.states.len();
        let h = &self.hamiltonian;
        if h.dim() != n {
            return Err(PhsError::DimensionMismatch {
                what: format!("'{name}': Hamiltonian dimension"),
                expected: n,
                found: h.dim(),
            });
        }
        if self.initial.len() != n {
            return Err(PhsError::DimensionMismatch {
                what: format!("'{name}': initial state"),
                expected: n,
                found: self.initial.len(),
            });
        }
        // the start first: an energy checked at a NaN start would take the blame for it
        for (k, &x) in self.initial.iter().enumerate() {
            ParameterViolation::finite("initial", x).map_err(|v| {
                let v = ParameterViolation { parameter: format!("initial {}", self.states[k]), ..v };
                v.with_field("initial").into_error(name)
            })?;
        }
        if let Err(v) = h.validate() {
            return Err(v.into_error(name));
        }
        let m = self.ports.len();
        let g = match self.g {
            Some(g) => g,
            None => {
                let mut entries = Vec::new();
                for (j, col) in self.g_cols.iter().enumerate() {
                    if col.len() != n {
                        return Err(PhsError::DimensionMismatch {
                            what: format!("'{name}': column of G for port '{}'", self.ports[j].name),
                            expected: n,
                            found: col.len(),
                        });
                    }
                    entries.extend(col.iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(i, &v)| (i, j, v)));
                }
                Matrix::Constant { rows: n, cols: m, entries }
            }
        };
        self.j.check(&format!("'{name}': J"), n, n)?;
        self.r.check(&format!("'{name}': R"), n, n)?;
        g.check(&format!("'{name}': G"), n, m)?;
        for mval in [1.0, 0.0] {
            let mvec = vec![mval; self.modulation.len()];
            check_structure(name, &self.j, &self.r, &self.initial, &mvec)?;
        }
        // a state-dependent J must be skew, and R ⪰ 0, for every state: checked at states
        // spread around the initial one (a run checks R again wherever it evaluates it)
        if self.j.fill_len() + self.r.fill_len() > 0 {
            let mut seed = 0x9E37_79B9_7F4A_7C15u64;
            let mut x = self.initial.clone();
            let mvec = vec![1.0; self.modulation.len()];
            let states = &self.states;
            for k in 0..SAMPLED_STATES {
                for (i, xi) in x.iter_mut().enumerate() {
                    // xorshift: reproducible, spread over [−1, 1]·10^(k mod 3) around x0
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    let u = (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                    *xi = self.initial[i] + u * 10f64.powi((k % 3) as i32) * self.initial[i].abs().max(1.0);
                }
                let named = |x: &[f64]| {
                    let v: Vec<String> = states.iter().zip(x).map(|(s, v)| format!("{s} = {v:e}")).collect();
                    format!(" at {}", v.join(", "))
                };
                check_structure_at(name, &self.j, &self.r, &x, &mvec, named)?;
            }
        }
        for (k, c) in self.constraints.iter().enumerate() {
            if self.constraints[..k].iter().any(|o| o.name == c.name) {
                return Err(PhsError::DuplicateName { name: format!("{name}.{}", c.name) });
            }
        }
        crate::constraint::check_at(name, &self.states, &self.constraints, &self.initial)?;
        Ok(DirectPhs {
            constraints: self.constraints,
            states: self.states,
            hamiltonian: self.hamiltonian,
            j: self.j,
            r: self.r,
            g,
            ports: self.ports,
            modulation: self.modulation,
            initial: self.initial,
        })
    }
}

/// Checks `J = −Jᵀ`, `R = Rᵀ ⪰ 0` at one point (relative tolerance 1e-12).
pub(crate) fn check_structure(name: &str, j: &Matrix, r: &Matrix, x: &[f64], m: &[f64]) -> Result<()> {
    check_structure_at(name, j, r, x, m, |_| String::new())
}

/// [`check_structure`], naming the state in the error with `at` (empty for the initial state).
fn check_structure_at(
    name: &str,
    j: &Matrix,
    r: &Matrix,
    x: &[f64],
    m: &[f64],
    at: impl Fn(&[f64]) -> String,
) -> Result<()> {
    let n = j.shape().0;
    let jd = j.dense_at(x, m);
    let rd = r.dense_at(x, m);
    let scale = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1.0);
    let (sj, sr) = (scale(&jd), scale(&rd));
    for row in 0..n {
        for col in row..n {
            let d = jd[row + col * n] + jd[col + row * n];
            if d.abs() > 1e-12 * sj || !d.is_finite() {
                return Err(PhsError::NotSkewSymmetric { element: name.into(), row, col, defect: d, at: at(x) });
            }
            let d = rd[row + col * n] - rd[col + row * n];
            if d.abs() > 1e-12 * sr || !d.is_finite() {
                return Err(PhsError::NotSymmetric { element: name.into(), row, col, defect: d, at: at(x) });
            }
        }
    }
    // Cholesky first; the eigenvalues (for the message, and the final word) only when it fails
    if n > 0 && !crate::linalg::semidefinite_in_place(&mut rd.clone(), n) {
        let min = crate::linalg::min_eigenvalue(&rd, n);
        if !min.is_finite() {
            return Err(PhsError::NonFinite { element: name.into(), what: "eigenvalues of R".into() });
        }
        if min < -1e-12 * sr {
            return Err(PhsError::NotPositiveSemidefinite { element: name.into(), eigenvalue: min, at: at(x) });
        }
    }
    Ok(())
}

/// States at which a state-dependent `J` and `R` are checked when a direct PHS is built.
const SAMPLED_STATES: usize = 24;

/// `H(x) = ½ xᵀ Q x` with a constant symmetric `Q` (column-major).
#[derive(Debug, Clone, PartialEq)]
pub struct QuadraticEnergy {
    n: usize,
    q: Vec<f64>,
}

impl QuadraticEnergy {
    /// From rows of `Q` (must be symmetric; checked by `validate`).
    pub fn from_rows(rows: &[&[f64]]) -> Self {
        let n = rows.len();
        let mut q = vec![0.0; n * n];
        for (i, row) in rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate().take(n) {
                q[i + j * n] = v;
            }
        }
        Self { n, q }
    }
    /// A diagonal `Q`.
    pub fn diagonal(d: &[f64]) -> Self {
        let n = d.len();
        let mut q = vec![0.0; n * n];
        for (i, &v) in d.iter().enumerate() {
            q[i + i * n] = v;
        }
        Self { n, q }
    }
}

impl Hamiltonian for QuadraticEnergy {
    fn dim(&self) -> usize {
        self.n
    }
    fn energy(&self, x: &[f64]) -> f64 {
        let mut e = 0.0;
        for j in 0..self.n {
            for i in 0..self.n {
                e += x[i] * self.q[i + j * self.n] * x[j];
            }
        }
        0.5 * e
    }
    fn gradient(&self, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.n) {
            *o = (0..self.n).map(|j| self.q[i + j * self.n] * x[j]).sum();
        }
    }
    fn hessian(&self, _x: &[f64], out: &mut [f64]) {
        out[..self.q.len()].copy_from_slice(&self.q);
    }
    fn quadratic(&self) -> Option<Vec<f64>> {
        Some(self.q.clone())
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        for i in 0..self.n {
            for j in 0..self.n {
                let d = self.q[i + j * self.n] - self.q[j + i * self.n];
                if d != 0.0 || !self.q[i + j * self.n].is_finite() {
                    return Err(ParameterViolation::new(
                        &format!("Q[{i},{j}]"),
                        self.q[i + j * self.n],
                        "Q must be finite and symmetric",
                    )
                    .with_field("Q"));
                }
            }
        }
        Ok(())
    }
}
