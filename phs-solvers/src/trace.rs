//! The trace of a simulation: one row per recorded step, named columns, CSV export.

use std::io::{self, Write};

use phs_core::Phs;

use crate::error::SolverError;
use crate::output::{Columns, CsvSink, Sink};

/// The names of the columns every trace has (besides the model's states, inputs, outputs and
/// signals); see [`Trace`].
pub mod columns {
    /// Time (s).
    pub const TIME: &str = "t";
    /// Total stored energy `H(x(t))` (J).
    pub const ENERGY: &str = "H";
    /// Energy dissipated since the start (J).
    pub const DISSIPATED: &str = "dissipated";
    /// Energy supplied through the inputs since the start (J).
    pub const SUPPLIED: &str = "supplied";
    /// The step's `ΔH + D − S` (J).
    pub const RESIDUAL: &str = "residual";
}

/// A column of a [`Trace`] borrowed in place ([`Trace::column_view`], [`Trace::view`]): the
/// trace keeps its rows one after another, so a column is every `stride`-th value.
#[derive(Debug, Clone, Copy)]
pub struct ColumnView<'a> {
    data: &'a [f64],
    stride: usize,
    offset: usize,
}

impl<'a> ColumnView<'a> {
    /// The number of rows.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.stride).unwrap_or(0)
    }
    /// True when the trace has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The value in row `i`.
    pub fn get(&self, i: usize) -> Option<f64> {
        (i < self.len()).then(|| self.data[i * self.stride + self.offset])
    }
    /// The first value.
    pub fn first(&self) -> Option<f64> {
        self.get(0)
    }
    /// The last value.
    pub fn last(&self) -> Option<f64> {
        self.len().checked_sub(1).and_then(|i| self.get(i))
    }
    /// The values, row by row.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = f64> + 'a {
        let (data, stride, offset) = (self.data, self.stride, self.offset);
        (0..self.len()).map(move |i| data[i * stride + offset])
    }
    /// The values, copied.
    pub fn to_vec(&self) -> Vec<f64> {
        self.iter().collect()
    }
}

/// A column of a [`Trace`], resolved once by name ([`Trace::column_id`], [`Trace::require`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ColumnId(usize);

impl ColumnId {
    /// The column's position among [`Trace::names`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// A column a reader needs is not in the trace (not recorded, or a model without it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the trace has no column '{column}'")]
pub struct MissingColumn {
    /// The name that was asked for.
    pub column: String,
}

/// Recorded values, row-major, with the model's names as column names.
///
/// # Columns
///
/// In this order (a run may select a subset; `t` always comes first):
///
/// | column | kind | definition |
/// |---|---|---|
/// | `t` | point | time of the row: exactly `t_start + k·dt` for the `k`-th step (computed, not accumulated); only a last step shortened to land on `t_end` ends elsewhere, at `t_end` |
/// | a state (`mass.p`, `tank.s`) | point | the state at `t` |
/// | an input (`force.e`, `source.f`) | step average | `ū`, the scheme's discrete input over the step ending at `t` (the quadrature of the method: the midpoint value for the discrete gradient and the midpoint rule); on the first row the input at `t_start` |
/// | its output (`force.f`, `source.e`) | step average | `ȳ`, the conjugate output over the same step, so that `dt·ū·ȳ` is the energy the input supplied in it |
/// | a signal (`law.k_c`) | point | in continuous mode the block's output at the row's `(t, x)`; in sampled mode the value held since the last sample; blocks marked continuous always at `(t, x)` |
/// | a probe (`w.flow`, `spring.effort`) | point | a measured effort or flow (a 1-junction's common flow, a 0-junction's common effort, a port's), asked for by a model's `[simulation] probes` or a column selection that names it, at the row's `(t, x)` with the step's inputs, in every mode |
/// | `H` | point | the total stored energy `H(x(t))`, evaluated at the recorded state |
/// | `dissipated` | cumulative | energy dissipated since `t_start` (J, ≥ 0 for passive resistors) |
/// | `supplied` | cumulative | energy supplied through the inputs since `t_start` (J; positive into the system) |
/// | `residual` | per step | `ΔH + D − S` of the step ending at `t` (J, absolute); the structure-preserving methods keep it at round-off of the energy scale; 0 on the first row |
///
/// With these definitions an outside reader rebuilds the balance from the CSV alone:
/// `H(t_k) − H(t_{k−1}) + (dissipated_k − dissipated_{k−1}) − (supplied_k − supplied_{k−1}) =
/// residual_k`, and, for the one-stage methods (discrete gradient, midpoint, Euler), the
/// supplied energy of a step is `dt_k Σ ū·ȳ` (the multi-stage methods book `dt Σᵢ bᵢ uᵢ·yᵢ`
/// over their stages, which the averages alone do not give). `phs-solvers/tests/it/trace_columns.rs` rebuilds
/// the balance this way.
///
/// Signs: power flows in a bond's direction; an input's `ū·ȳ > 0` means it supplies energy.
#[derive(Clone, PartialEq, Default)]
pub struct Trace {
    names: Vec<String>,
    data: Vec<f64>,
}

/// Short: the columns (the first few), the number of rows and the last row's first values.
impl std::fmt::Debug for Trace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::debug::Abbrev;
        let cols = self.names.len();
        let last = if cols > 0 && self.data.len() >= cols { &self.data[self.data.len() - cols..] } else { &[] };
        f.debug_struct("Trace")
            .field("columns", &Abbrev(&self.names))
            .field("rows", &self.len())
            .field("last_row", &Abbrev(last))
            .finish()
    }
}

impl Trace {
    /// An empty trace with these column names.
    pub fn new(names: Vec<String>) -> Self {
        Self { names, data: Vec::new() }
    }

    /// Appends a row; returns false (and appends nothing) if its length is not the number of
    /// columns.
    pub fn push(&mut self, row: &[f64]) -> bool {
        if row.len() != self.names.len() {
            return false;
        }
        self.data.extend_from_slice(row);
        true
    }

    /// Sets the column names of an empty trace (a [`Sink`]'s `begin`).
    pub(crate) fn set_names(&mut self, names: &[String]) {
        if self.data.is_empty() {
            self.names = names.to_vec();
        }
    }

    /// Drops rows 1, 3, 5, … (keeps 0, 2, 4, …).
    pub(crate) fn keep_every_other_row(&mut self) {
        let n = self.names.len();
        if n == 0 {
            return;
        }
        let rows = self.len();
        for (dst, src) in (0..rows).step_by(2).enumerate() {
            self.data.copy_within(src * n..(src + 1) * n, dst * n);
        }
        self.data.truncate(rows.div_ceil(2) * n);
    }

    /// Reserves room for `rows` more rows.
    pub(crate) fn reserve_rows(&mut self, rows: usize) {
        self.data.reserve(rows.saturating_mul(self.names.len().max(1)));
    }

    /// Column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        if self.names.is_empty() { 0 } else { self.data.len() / self.names.len() }
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of a column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A whole column, copied ([`column_view`](Self::column_view) borrows it in place).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        self.column_id(name).map(|c| self.values(c))
    }

    /// A whole column, borrowed in place: no copy of a run's rows to read one column.
    pub fn column_view(&self, name: &str) -> Option<ColumnView<'_>> {
        self.column_id(name).map(|c| self.view(c))
    }

    /// The column `id`, borrowed in place (empty for an id that is not a column of this trace).
    pub fn view(&self, id: ColumnId) -> ColumnView<'_> {
        let stride = self.names.len();
        let data = if id.0 < stride { &self.data[..] } else { &[] };
        ColumnView { data, stride, offset: id.0 }
    }

    /// The column called `name`.
    pub fn column_id(&self, name: &str) -> Option<ColumnId> {
        self.column_index(name).map(ColumnId)
    }

    /// The column called `name`, or an error naming it: for readers to which a missing column
    /// is a mistake (never read as zeros).
    pub fn require(&self, name: &str) -> Result<ColumnId, MissingColumn> {
        self.column_id(name).ok_or_else(|| MissingColumn { column: name.to_owned() })
    }

    /// The whole column `id`, copied (empty for an id that is not a column of this trace).
    pub fn values(&self, id: ColumnId) -> Vec<f64> {
        self.view(id).to_vec()
    }

    /// The whole column called `name`, or an error naming it ([`require`](Self::require) +
    /// [`values`](Self::values)).
    pub fn require_values(&self, name: &str) -> Result<Vec<f64>, MissingColumn> {
        self.require(name).map(|c| self.values(c))
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.names.len();
        &self.data[i * n..(i + 1) * n]
    }

    /// The value of column `name` in row `i`.
    pub fn get(&self, i: usize, name: &str) -> Option<f64> {
        self.column_index(name).map(|c| self.row(i)[c])
    }

    /// The last row.
    pub fn last(&self) -> Option<&[f64]> {
        (!self.is_empty()).then(|| self.row(self.len() - 1))
    }

    /// Writes CSV: one header row of names, then the rows (shortest exact decimal form; see
    /// [`CsvSink`]).
    pub fn write_csv(&self, w: impl Write) -> io::Result<()> {
        self.write_to(&mut CsvSink::new(w))
    }

    /// Replays the rows into another sink.
    pub fn write_to(&self, sink: &mut dyn Sink) -> io::Result<()> {
        sink.begin(&self.names)?;
        for i in 0..self.len() {
            sink.row(self.row(i))?;
        }
        sink.finish()
    }

    /// The CSV as a string.
    pub fn to_csv_string(&self) -> String {
        let mut v = Vec::new();
        self.write_csv(&mut v).expect("writing to memory");
        String::from_utf8(v).expect("CSV is UTF-8")
    }
}

impl Sink for Trace {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.set_names(names);
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        if self.push(values) {
            Ok(())
        } else {
            Err(io::Error::new(io::ErrorKind::InvalidInput, "row length differs from the number of columns"))
        }
    }
    fn rows(&self) -> usize {
        self.len()
    }
}

/// Keeps at most about `2 × points` evenly spaced rows of some columns, whatever the length of
/// the run (for figures): when full it drops every other row kept and keeps every second one
/// from then on. The last row received is always kept.
#[derive(Debug, Clone, PartialEq)]
pub struct Thinned {
    wanted: Vec<String>,
    idx: Vec<usize>,
    points: usize,
    stride: usize,
    seen: usize,
    kept: Trace,
    last: Vec<f64>,
    last_kept: bool,
}

impl Thinned {
    /// Keeps `t` and the columns `wanted` (those the run has), about `points` to `2 × points` rows.
    pub fn new(wanted: Vec<String>, points: usize) -> Self {
        Self {
            wanted,
            idx: Vec::new(),
            points: points.max(2),
            stride: 1,
            seen: 0,
            kept: Trace::default(),
            last: Vec::new(),
            last_kept: false,
        }
    }

    /// The rows kept, as a trace (`t` first, then the wanted columns the run had).
    pub fn into_trace(mut self) -> Trace {
        if !self.last_kept && !self.last.is_empty() {
            self.kept.push(&self.last);
        }
        self.kept
    }
}

impl Sink for Thinned {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        let t = names.iter().position(|n| n == "t").unwrap_or(0);
        self.idx =
            std::iter::once(t).chain(self.wanted.iter().filter_map(|w| names.iter().position(|n| n == w))).collect();
        let kept: Vec<String> = self.idx.iter().filter_map(|&i| names.get(i).cloned()).collect();
        self.kept = Trace::new(kept);
        self.last = vec![0.0; self.idx.len()];
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        for (l, &i) in self.last.iter_mut().zip(&self.idx) {
            *l = values.get(i).copied().unwrap_or(f64::NAN);
        }
        self.last_kept = self.seen.is_multiple_of(self.stride);
        if self.last_kept {
            self.kept.push(&self.last);
            if self.kept.len() >= 2 * self.points {
                self.kept.keep_every_other_row();
                self.stride *= 2;
            }
        }
        self.seen += 1;
        Ok(())
    }
    fn rows(&self) -> usize {
        self.seen
    }
}

/// The names of every trace column of `sys`, in order (see [`Trace`]).
pub fn trace_columns(sys: &Phs) -> Vec<String> {
    use crate::trace::columns::{DISSIPATED, ENERGY, RESIDUAL, SUPPLIED, TIME};
    let mut names = vec![TIME.to_owned()];
    names.extend(sys.state_names());
    names.extend(sys.inputs().iter().map(|i| i.name.to_string()));
    names.extend(sys.inputs().iter().map(|i| i.output.to_string()));
    names.extend(sys.signal_names().iter().map(|n| n.to_string()));
    for c in holonomic(sys) {
        names.push(format!("{}.g", c.name));
        names.push(format!("{}.lambda", c.name));
    }
    names.extend([ENERGY, DISSIPATED, SUPPLIED, RESIDUAL].map(String::from));
    names
}

/// The holonomic constraints, in order: each has two trace columns, its residual and its
/// multiplier.
pub(crate) fn holonomic(sys: &Phs) -> impl Iterator<Item = &phs_core::SystemConstraint> {
    sys.constraints().iter().filter(|c| matches!(c.kind, phs_core::ConstraintKind::Holonomic { .. }))
}

/// Every trace column of `sys` with a one-line definition (the table in [`Trace`]'s docs,
/// per column), for `phs check` and documentation.
pub fn trace_column_definitions(sys: &Phs) -> Vec<(String, String)> {
    use crate::trace::columns::{DISSIPATED, ENERGY, RESIDUAL, SUPPLIED, TIME};
    let mut v = vec![(TIME.to_owned(), "time (s): t_start + k·dt exactly; a short last step ends at t_end".to_owned())];
    for st in sys.states() {
        v.push((st.name.to_string(), format!("state of '{}' at t", st.element)));
    }
    for i in sys.inputs() {
        v.push((
            i.name.to_string(),
            "input ū: step average over the step ending at t (the scheme's quadrature)".into(),
        ));
    }
    for i in sys.inputs() {
        v.push((
            i.output.to_string(),
            format!("output ȳ conjugate to {}: step average; dt·ū·ȳ is the step's supply", i.name),
        ));
    }
    let probes: Vec<String> = sys.block_names().filter_map(phs_core::probe_column).collect();
    for n in sys.signal_names() {
        let doc = if probes.iter().any(|p| p == n.as_str()) {
            "probe: the measured effort or flow at (t, x), with the step's inputs"
        } else {
            "signal: block output at (t, x), or the value held since the last sample"
        };
        v.push((n.to_string(), doc.into()));
    }
    for c in holonomic(sys) {
        v.push((format!("{}.g", c.name), format!("constraint residual g(x) at t ({})", c.equation)));
        v.push((
            format!("{}.lambda", c.name),
            "multiplier λ over the step ending at t (its force on the states is −λ ∇̄g; 0 on the first row)".into(),
        ));
    }
    v.push((ENERGY.into(), "total stored energy H(x(t)) (J), evaluated at the recorded state".into()));
    v.push((DISSIPATED.into(), "energy dissipated since t_start (J), cumulative".into()));
    v.push((
        SUPPLIED.into(),
        "energy supplied through the inputs since t_start (J, + into the system), cumulative".into(),
    ));
    v.push((RESIDUAL.into(), "ΔH + D − S of the step ending at t (J, absolute), 0 on the first row".into()));
    v
}

/// Resolves a column selection into indices of the full row (`t` first).
pub(crate) fn resolve(all: &[String], columns: &Columns) -> Result<Option<Vec<usize>>, SolverError> {
    let Columns::Only(names) = columns else { return Ok(None) };
    let mut idx = vec![0];
    for c in names {
        if c == "t" {
            continue;
        }
        let i = all
            .iter()
            .position(|n| n == c)
            .ok_or_else(|| SolverError::UnknownColumn { name: c.clone(), columns: all.to_vec() })?;
        idx.push(i);
    }
    Ok(Some(idx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_column_view_reads_the_column_in_place_as_the_copy_does() {
        let mut tr = Trace::new(vec!["t".into(), "x".into(), "y".into()]);
        assert!(tr.column_view("x").unwrap().is_empty());
        for k in 0..4 {
            let k = k as f64;
            assert!(tr.push(&[k, 10.0 + k, -k]));
        }
        let v = tr.column_view("x").unwrap();
        assert_eq!(v.len(), 4);
        assert_eq!(v.to_vec(), tr.column("x").unwrap());
        assert_eq!((v.first(), v.last(), v.get(2), v.get(4)), (Some(10.0), Some(13.0), Some(12.0), None));
        assert_eq!(tr.column_view("y").unwrap().iter().sum::<f64>(), -6.0);
        assert!(tr.column_view("z").is_none());
        assert!(tr.view(ColumnId(7)).is_empty());
    }

    #[test]
    fn a_missing_column_is_an_error_naming_it() {
        let mut t = Trace::new(vec!["t".into(), "mass.p".into()]);
        assert!(t.push(&[0.0, 1.0]) && t.push(&[0.1, 0.5]));
        let p = t.require("mass.p").expect("recorded");
        assert_eq!((p.index(), t.values(p)), (1, vec![1.0, 0.5]));
        assert_eq!(t.require("mass.q"), Err(MissingColumn { column: "mass.q".into() }));
        assert_eq!(t.require_values("ctrl.tank.s").unwrap_err().to_string(), "the trace has no column 'ctrl.tank.s'");
        assert!(t.values(ColumnId(7)).is_empty());
    }
}
