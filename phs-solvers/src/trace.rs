//! The trace of a simulation: one row per recorded step, named columns, CSV export.

use std::io::{self, Write};

/// Recorded values, row-major, with the model's names as column names.
///
/// Columns, in order: `t`, every state, every input `ū` (the scheme's discrete input over the
/// step ending at `t`), every output `ȳ`, every signal (in continuous mode evaluated at the
/// row's `(t, x)`, in sampled mode the values held since the last sample; continuous blocks
/// always at `(t, x)`), then `H` (total stored energy),
/// `dissipated` and `supplied` (cumulative energies since the start) and `residual` (the
/// power-balance residual `ΔH + D − S` of the step ending at `t`, 0 on the first row).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    names: Vec<String>,
    data: Vec<f64>,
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

    pub(crate) fn with_capacity(names: Vec<String>, rows: usize) -> Self {
        let data = Vec::with_capacity(rows * names.len());
        Self { names, data }
    }

    pub(crate) fn push_row(&mut self) -> &mut [f64] {
        let n = self.names.len();
        let start = self.data.len();
        self.data.resize(start + n, 0.0);
        &mut self.data[start..]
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

    /// A whole column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.column_index(name)?;
        Some(self.data.chunks(self.names.len()).map(|r| r[c]).collect())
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

    /// Writes CSV: one header row of names, then the rows (shortest exact decimal form).
    pub fn write_csv(&self, mut w: impl Write) -> io::Result<()> {
        writeln!(w, "{}", self.names.join(","))?;
        let mut line = String::new();
        for i in 0..self.len() {
            line.clear();
            for (k, v) in self.row(i).iter().enumerate() {
                if k > 0 {
                    line.push(',');
                }
                line.push_str(&format!("{v:?}"));
            }
            writeln!(w, "{line}")?;
        }
        Ok(())
    }

    /// The CSV as a string.
    pub fn to_csv_string(&self) -> String {
        let mut v = Vec::new();
        self.write_csv(&mut v).expect("writing to memory");
        String::from_utf8(v).expect("CSV is UTF-8")
    }
}
