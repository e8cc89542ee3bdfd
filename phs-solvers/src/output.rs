//! Where the recorded rows of a run go: an output [`Sink`].
//!
//! The simulation loop hands every recorded row — after column selection ([`Columns`]) and
//! decimation — to a sink, as it is computed. A run therefore needs memory for its states and
//! for what the sink keeps, never for its number of steps:
//!
//! * [`Trace`](crate::Trace) keeps the rows in memory (the default of [`Simulation::new`](crate::Simulation::new));
//! * [`CsvSink`] streams CSV to any writer (a file, stdout);
//! * [`JsonLinesSink`] streams one JSON object per row;
//! * [`Discard`] counts the rows and keeps nothing (when only the ledger matters).
//!
//! A sink's I/O error stops the run with [`SolverError::Output`](crate::SolverError::Output);
//! the rows written until then stay written.

use std::io::{self, Write};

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

/// A sink behind a reference or a box is a sink: every method forwards.
macro_rules! forward_sink {
    ($($wrapper:ty),*) => {$(
        impl<S: Sink + ?Sized> Sink for $wrapper {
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
    )*};
}

forward_sink!(&mut S, Box<S>);

/// The trace's columns to record.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Columns {
    /// Every column (see [`Trace`](crate::Trace) for the list).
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

/// Appends `v` in its shortest exact decimal form (`{:?}`: `4.0`, `0.1`, `1e-300`), zeros as
/// `0.0` like every other whole number of a float column, non-finite values as `NaN`, `inf`,
/// `-inf`.
pub fn push_number(line: &mut String, v: f64) {
    use std::fmt::Write as _;
    if v == 0.0 {
        // also −0.0: a sign on zero means nothing to a reader of the file
        line.push_str("0.0");
    } else {
        let _ = write!(line, "{v:?}");
    }
}

/// A sink that writes one line of text per row, in a [`LineFormat`], to any writer (wrap files
/// in a `BufWriter`): [`CsvSink`] and [`JsonLinesSink`]. The line is kept and reused, so a row
/// allocates nothing once the first has been written.
#[derive(Debug)]
pub struct LineSink<W: Write, F: LineFormat> {
    out: W,
    format: F,
    rows: usize,
    line: String,
}

/// How a [`LineSink`] writes its header and its rows.
pub trait LineFormat {
    /// Writes the header for `names` into `line` (empty), or keeps what the rows need; a line
    /// left empty is not written.
    fn header(&mut self, names: &[String], line: &mut String);
    /// Writes one row into `line` (empty), ending with a line break.
    fn row(&self, values: &[f64], line: &mut String);
}

impl<W: Write, F: LineFormat> LineSink<W, F> {
    /// A sink writing `format` on `out`.
    pub fn with_format(out: W, format: F) -> Self {
        Self { out, format, rows: 0, line: String::new() }
    }
    /// The writer back.
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write, F: LineFormat> Sink for LineSink<W, F> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        self.line.clear();
        self.format.header(names, &mut self.line);
        self.out.write_all(self.line.as_bytes())
    }
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        self.line.clear();
        self.format.row(values, &mut self.line);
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

/// CSV: a header of names, then one line per row (shortest exact decimals, so that a value read
/// back is the value computed). Names that contain a comma, a quote or a line break are quoted.
#[derive(Debug, Clone, Copy, Default)]
pub struct Csv;

impl LineFormat for Csv {
    fn header(&mut self, names: &[String], line: &mut String) {
        for (k, n) in names.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            csv_field(line, n);
        }
        line.push('\n');
    }
    fn row(&self, values: &[f64], line: &mut String) {
        for (k, &v) in values.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            push_number(line, v);
        }
        line.push('\n');
    }
}

/// Streams rows as CSV ([`Csv`]).
pub type CsvSink<W> = LineSink<W, Csv>;

impl<W: Write> CsvSink<W> {
    /// A CSV writer on `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self::with_format(out, Csv)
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

/// JSON lines: one object `{"t": …, "mass.p": …, …}` per row, no header. Non-finite values are
/// written as `null` (JSON has no NaN).
#[derive(Debug, Clone, Default)]
pub struct JsonLines {
    keys: Vec<String>,
}

impl LineFormat for JsonLines {
    fn header(&mut self, names: &[String], _line: &mut String) {
        // quoted once; serde_json escapes whatever a name holds
        self.keys = names.iter().map(|n| serde_json::Value::from(n.as_str()).to_string()).collect();
    }
    fn row(&self, values: &[f64], line: &mut String) {
        line.push('{');
        for (k, (key, &v)) in self.keys.iter().zip(values).enumerate() {
            if k > 0 {
                line.push(',');
            }
            line.push_str(key);
            line.push(':');
            if v.is_finite() {
                push_number(line, v);
            } else {
                line.push_str("null");
            }
        }
        line.push_str("}\n");
    }
}

/// Streams rows as JSON lines ([`JsonLines`]).
pub type JsonLinesSink<W> = LineSink<W, JsonLines>;

impl<W: Write> JsonLinesSink<W> {
    /// A JSON-lines writer on `out`.
    pub fn new(out: W) -> Self {
        Self::with_format(out, JsonLines::default())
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
