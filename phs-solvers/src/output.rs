//! Where the recorded rows of a run go: an output [`Sink`].
//!
//! The simulation loop hands every recorded row — after column selection ([`Columns`]) and
//! decimation — to a sink, as it is computed. A run therefore needs memory for its states and
//! for what the sink keeps, never for its number of steps:
//!
//! * [`Trace`] keeps the rows in memory (the default of [`Simulation::new`](crate::Simulation::new));
//! * [`CsvSink`] streams CSV to any writer (a file, stdout);
//! * [`JsonLinesSink`] streams one JSON object per row;
//! * [`Discard`] counts the rows and keeps nothing (when only the ledger matters).
//!
//! A sink's I/O error stops the run with [`SolverError::Output`](crate::SolverError::Output);
//! the rows written until then stay written.

use std::io::{self, Write};

use crate::trace::Trace;

/// Receives the recorded rows of a run.
pub trait Sink {
    /// Called once, before the first row, with the names of the selected columns.
    fn begin(&mut self, names: &[String]) -> io::Result<()>;
    /// One recorded row, in the order of the names given to [`begin`](Self::begin).
    fn row(&mut self, values: &[f64]) -> io::Result<()>;
    /// After the last row, also after a failed step: flush what is buffered.
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
    /// Rows received so far.
    fn rows(&self) -> usize;
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        (**self).begin(names)
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        (**self).row(values)
    }
    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
    fn rows(&self) -> usize {
        (**self).rows()
    }
}

impl<S: Sink + ?Sized> Sink for Box<S> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        (**self).begin(names)
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        (**self).row(values)
    }
    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
    fn rows(&self) -> usize {
        (**self).rows()
    }
}

/// The trace's columns to record.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Columns {
    /// Every column (see [`Trace`] for the list).
    #[default]
    All,
    /// `t` and these columns, in this order (`t` is always first, named or not).
    Only(Vec<String>),
}

impl Columns {
    /// `t` and these columns.
    pub fn only<S: AsRef<str>>(names: &[S]) -> Self {
        Columns::Only(names.iter().map(|s| s.as_ref().to_owned()).collect())
    }
}

/// Appends `v` in its shortest exact decimal form (`{:?}`), zeros as `0`, non-finite values as
/// `NaN`, `inf`, `-inf`.
pub fn push_number(line: &mut String, v: f64) {
    use std::fmt::Write as _;
    if v == 0.0 {
        // also −0.0: a sign on zero means nothing to a reader of the file
        line.push('0');
    } else {
        let _ = write!(line, "{v:?}");
    }
}

/// Streams rows as CSV: a header of names, then one line per row (shortest exact decimals, so
/// that a value read back is the value computed). Names that contain a comma, a quote or a line
/// break are quoted.
#[derive(Debug)]
pub struct CsvSink<W: Write> {
    out: W,
    rows: usize,
    line: String,
}

impl<W: Write> CsvSink<W> {
    /// A CSV writer on `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self { out, rows: 0, line: String::new() }
    }
    /// The writer back.
    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Appends a CSV field, quoted when it holds a comma, a quote or a line break.
pub fn csv_field(line: &mut String, name: &str) {
    if name.contains([',', '"', '\n', '\r']) {
        line.push('"');
        line.push_str(&name.replace('"', "\"\""));
        line.push('"');
    } else {
        line.push_str(name);
    }
}

impl<W: Write> Sink for CsvSink<W> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.line.clear();
        for (k, n) in names.iter().enumerate() {
            if k > 0 {
                self.line.push(',');
            }
            csv_field(&mut self.line, n);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        self.line.clear();
        for (k, &v) in values.iter().enumerate() {
            if k > 0 {
                self.line.push(',');
            }
            push_number(&mut self.line, v);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())?;
        self.rows += 1;
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
    fn rows(&self) -> usize {
        self.rows
    }
}

/// Streams rows as JSON lines: one object `{"t": …, "mass.p": …, …}` per line. Non-finite
/// values are written as `null` (JSON has no NaN).
#[derive(Debug)]
pub struct JsonLinesSink<W: Write> {
    out: W,
    keys: Vec<String>,
    rows: usize,
    line: String,
}

impl<W: Write> JsonLinesSink<W> {
    /// A JSON-lines writer on `out`.
    pub fn new(out: W) -> Self {
        Self { out, keys: Vec::new(), rows: 0, line: String::new() }
    }
    /// The writer back.
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> Sink for JsonLinesSink<W> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        // quoted once; serde_json escapes whatever a name holds
        self.keys = names.iter().map(|n| serde_json::Value::from(n.as_str()).to_string()).collect();
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        self.line.clear();
        self.line.push('{');
        for (k, (key, &v)) in self.keys.iter().zip(values).enumerate() {
            if k > 0 {
                self.line.push(',');
            }
            self.line.push_str(key);
            self.line.push(':');
            if v.is_finite() {
                push_number(&mut self.line, v);
            } else {
                self.line.push_str("null");
            }
        }
        self.line.push_str("}\n");
        self.out.write_all(self.line.as_bytes())?;
        self.rows += 1;
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
    fn rows(&self) -> usize {
        self.rows
    }
}

/// Keeps nothing; counts the rows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Discard {
    rows: usize,
}

impl Sink for Discard {
    fn begin(&mut self, _names: &[String]) -> io::Result<()> {
        Ok(())
    }
    fn row(&mut self, _values: &[f64]) -> io::Result<()> {
        self.rows += 1;
        Ok(())
    }
    fn rows(&self) -> usize {
        self.rows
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

/// Hands every row to two sinks (a file and a plot, say). Its row count is the first's.
#[derive(Debug, Default)]
pub struct Tee<A, B>(pub A, pub B);

impl<A: Sink, B: Sink> Sink for Tee<A, B> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.0.begin(names)?;
        self.1.begin(names)
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        self.0.row(values)?;
        self.1.row(values)
    }
    fn finish(&mut self) -> io::Result<()> {
        let a = self.0.finish();
        let b = self.1.finish();
        a.and(b)
    }
    fn rows(&self) -> usize {
        self.0.rows()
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
