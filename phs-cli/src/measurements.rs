//! A log of measurements, read row by row: what `phs replay` feeds a controller, one row a
//! tick.
//!
//! The log is CSV: `#` comment lines and blank lines anywhere, then a header that names the
//! columns, then one row per tick. Each column the controller reads is found by its name
//! (`plant.f`, `x_d`), in any order, and must hold numbers; other columns (a time column, the
//! robot's own channels) are not parsed, and may hold any text without a comma (a field's
//! surrounding double quotes are stripped; quoting is not parsed). A number is anything Rust's
//! `f64` parser takes, `NaN` and `inf` included (the controller answers those with a fault).
//! Every error names the file, the line and, for a value, the column (1-based, in characters):
//! the fields and their columns are [`crate::csv`]'s, as for the body-region tables.
//!
//! The log is read as a stream: a regular file, a FIFO (a live robot writing into it) or `-`
//! (standard input); a directory, a device or a socket is refused, and so is a line longer
//! than [`MAX_LINE_BYTES`].

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use crate::csv::fields;

/// The longest line read, in bytes, its line ending included (1 MiB: some forty thousand
/// numbers).
pub const MAX_LINE_BYTES: usize = 1024 * 1024;

/// A log being read.
pub(crate) struct MeasurementLog {
    /// The file's name, for messages.
    shown: String,
    reader: Box<dyn BufRead>,
    /// For each of the log's columns, the position among the columns asked for of the one it
    /// holds (`None`: a column nobody reads, whose cells are not parsed).
    used: Vec<Option<usize>>,
    /// The log's time column (`t` or `time`, when nobody reads it as an input), and its value
    /// in the last row read.
    clock: Option<usize>,
    time: Option<f64>,
    /// The line last read (1-based).
    line: usize,
    buf: Vec<u8>,
}

/// A field (trimmed, starting at `column`) without the double quotes that some programs put
/// around every field, and the column where its text then starts.
fn unquoted((column, text): (usize, &str)) -> (usize, &str) {
    match text.strip_prefix('"').and_then(|t| t.strip_suffix('"')) {
        Some(inner) => (column + 1 + inner.chars().take_while(|c| c.is_whitespace()).count(), inner.trim()),
        None => (column, text),
    }
}

/// What the log is, checked before it is opened (a FIFO is opened, a device is not).
fn open(path: &Path, shown: &str) -> Result<Box<dyn Read>, String> {
    if path.as_os_str() == "-" {
        return Ok(Box::new(std::io::stdin()));
    }
    let io = |e: std::io::Error| format!("cannot read the log '{shown}': {e}");
    let meta = std::fs::metadata(path).map_err(io)?;
    let t = meta.file_type();
    #[cfg(unix)]
    let fifo = {
        use std::os::unix::fs::FileTypeExt;
        t.is_fifo()
    };
    #[cfg(not(unix))]
    let fifo = false;
    if !(t.is_file() || fifo) {
        let what = if t.is_dir() { "a directory" } else { "neither a regular file nor a FIFO" };
        return Err(format!("'{shown}' is {what}: a log of measurements is a file, a FIFO or - (standard input)"));
    }
    Ok(Box::new(File::open(path).map_err(io)?))
}

impl MeasurementLog {
    /// Opens the log at `path` and reads up to its header, which must name every one of
    /// `wanted` (the controller's inputs).
    pub(crate) fn open(path: &Path, wanted: &[&str]) -> Result<Self, String> {
        let shown = path.display().to_string();
        let reader = Box::new(BufReader::new(open(path, &shown)?));
        let mut log = Self { shown, reader, used: Vec::new(), clock: None, time: None, line: 0, buf: Vec::new() };
        let Some(header) = log.next_line()? else {
            return Err(format!("{}: no header: the log is empty (its first line names the columns)", log.shown));
        };
        // a byte-order mark some programs write before the first name
        let header = header.trim_start_matches('\u{feff}').to_owned();
        let columns: Vec<(usize, &str)> = fields(&header).into_iter().map(unquoted).collect();
        let names: Vec<&str> = columns.iter().map(|&(_, n)| n).collect();
        let at = |k: usize| columns.get(k).map_or(1, |&(c, _)| c);
        for (k, name) in names.iter().enumerate() {
            // a name the controller reads twice is ambiguous; other repeats are left alone
            if wanted.contains(name)
                && let Some(first) = names.iter().take(k).position(|n| n == name)
            {
                return Err(format!(
                    "{}:{}:{}: the column '{name}' again (field {}; first as field {}, at column {})",
                    log.shown,
                    log.line,
                    at(k),
                    k + 1,
                    first + 1,
                    at(first)
                ));
            }
        }
        let missing: Vec<&str> = wanted.iter().copied().filter(|w| !names.contains(w)).collect();
        if let Some(first) = missing.first() {
            let others = names.iter().copied().filter(|n| !wanted.contains(n) && !n.is_empty());
            let single = names.len() == 1 && (header.contains('\t') || header.contains(';'));
            // the header's column that looks like the input, if one does
            let close = match phs_model::nearest(first, others) {
                Some(n) if !single => format!(" (its '{n}' looks like it: misspelt?)"),
                _ => String::new(),
            };
            let nor = if missing.len() > 1 {
                format!(", nor {}", missing.iter().skip(1).copied().collect::<Vec<_>>().join(", "))
            } else {
                String::new()
            };
            let separator =
                if single { "; the log's values are separated by commas, not tabs or semicolons" } else { "" };
            return Err(format!(
                "{}:{}: the header has no column '{first}'{close}{nor} (the controller reads: {}){separator}",
                log.shown,
                log.line,
                wanted.join(", "),
            ));
        }
        log.used = names.iter().map(|n| wanted.iter().position(|w| w == n)).collect();
        log.clock = names.iter().position(|n| matches!(*n, "t" | "time") && !wanted.contains(n));
        Ok(log)
    }

    /// The time column's value in the last row read (`t` or `time`, when the log has one that
    /// is not an input), if it reads as a number.
    pub(crate) fn time(&self) -> Option<f64> {
        self.time
    }

    /// The line of the last row read (1-based).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// The next row's values of the columns asked for, in their order, into `row`; `false` at
    /// the end of the log. Only those cells (and the time column's) are read as numbers.
    pub(crate) fn next_row(&mut self, row: &mut [f64]) -> Result<bool, String> {
        let Some(text) = self.next_line()? else { return Ok(false) };
        let (name, line) = (&self.shown, self.line);
        let cells = fields(&text);
        self.time = None;
        for (k, &cell) in cells.iter().enumerate() {
            let (col, v) = unquoted(cell);
            if let Some(slot) = self.used.get(k).copied().flatten() {
                let value = v
                    .parse()
                    .map_err(|_| format!("{name}:{line}:{col}: '{}' is not a number", crate::csv::shown(v)))?;
                if let Some(r) = row.get_mut(slot) {
                    *r = value;
                }
            } else if Some(k) == self.clock {
                self.time = v.parse().ok();
            }
        }
        let (count, width) = (cells.len(), self.used.len());
        if count != width {
            let few = if count < width { "fewer" } else { "more" };
            let values = if count == 1 { "1 value".to_owned() } else { format!("{count} values") };
            return Err(format!("{name}:{line}: {values}, {few} than the header's {width} columns"));
        }
        Ok(true)
    }

    /// The next line that is neither blank nor a comment, without its line ending.
    fn next_line(&mut self) -> Result<Option<String>, String> {
        loop {
            self.buf.clear();
            let limit = (MAX_LINE_BYTES + 1) as u64;
            let n = (&mut self.reader)
                .take(limit)
                .read_until(b'\n', &mut self.buf)
                .map_err(|e| format!("{}: reading line {}: {e}", self.shown, self.line + 1))?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            if self.buf.len() > MAX_LINE_BYTES {
                return Err(format!("{}:{}: a line longer than {MAX_LINE_BYTES} bytes", self.shown, self.line));
            }
            let text = std::str::from_utf8(&self.buf).map_err(|e| {
                format!("{}:{}: not UTF-8 text (byte {} of the line)", self.shown, self.line, e.valid_up_to() + 1)
            })?;
            let text = text.trim_end_matches(['\n', '\r']);
            let t = text.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            return Ok(Some(text.to_owned()));
        }
    }
}
