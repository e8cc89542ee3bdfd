//! Diagnostics for model files: file, line, column, the offending line with a caret, and what
//! to do about it.
//!
//! Positions come in as byte spans (what the TOML parser reports) and are made safe here:
//! a span that starts or ends inside a multi-byte character is widened to whole characters,
//! a span past the end is clamped, `\n`, `\r\n` and a lone `\r` all end a line, and the
//! column counts characters. When the message is shown, tabs are expanded and wide characters
//! counted by their display width so that the caret stands under the culprit.
//!
//! (annotate-snippets would render this too; its output format differs from the one the
//! golden tests pin and the project needs one line and one caret, so the renderer stays small.)

use std::fmt;
use std::ops::Range;

use unicode_width::UnicodeWidthChar;

/// A message about a place in a model file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file (as given).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// What is wrong.
    pub message: String,
    /// What to do, if we know.
    pub help: Option<String>,
    /// The source line (without its line end).
    pub source_line: String,
    /// Length of the underline (characters, ≥ 1); 0 for a diagnostic about the file as a
    /// whole, which has no position to show.
    pub width: usize,
}

/// The largest char boundary of `s` at or before `i` (clamped to `s.len()`).
pub(crate) fn floor_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The smallest char boundary of `s` at or after `i` (clamped to `s.len()`).
pub(crate) fn ceil_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i += 1;
    }
    i
}

fn is_line_end(c: char) -> bool {
    c == '\n' || c == '\r'
}

impl Diagnostic {
    /// A diagnostic at byte span `span` of `src` (any span: it is clamped to `src` and widened
    /// to whole characters).
    pub fn at(file: &str, src: &str, span: Range<usize>, message: impl Into<String>) -> Self {
        let bytes = src.as_bytes();
        let mut start = floor_boundary(src, span.start);
        // the '\n' of a "\r\n" belongs to the line that the pair ends
        if start > 0 && bytes.get(start) == Some(&b'\n') && bytes.get(start - 1) == Some(&b'\r') {
            start -= 1;
        }
        let before = src.get(..start).unwrap_or_default();
        let mut line_start = before.rfind(is_line_end).map_or(0, |i| i + 1);
        // a byte-order mark is not a character of the first line
        if line_start == 0 && src.starts_with('\u{feff}') && start >= 3 {
            line_start = 3;
        }
        let lone_cr = before.match_indices('\r').filter(|(i, _)| bytes.get(i + 1) != Some(&b'\n')).count();
        let line = before.matches('\n').count() + lone_cr + 1;
        let rest = src.get(start..).unwrap_or_default();
        let line_end = rest.find(is_line_end).map_or(src.len(), |i| start + i);
        let column = src.get(line_start..start).unwrap_or_default().chars().count() + 1;
        let end = ceil_boundary(src, span.end.max(start)).min(line_end).max(start);
        let width = src.get(start..end).unwrap_or_default().chars().count().max(1);
        Self {
            file: file.to_owned(),
            line,
            column,
            message: message.into(),
            help: None,
            source_line: src.get(line_start..line_end).unwrap_or_default().to_owned(),
            width,
        }
    }

    /// A diagnostic about a file as a whole (it could not be read): line 1, column 1, no line.
    /// A diagnostic about a file as a whole (it cannot be read, it is not a regular file):
    /// line 1, column 1, no source line and width 0, shown without a position.
    pub(crate) fn whole_file(file: &str, message: impl Into<String>) -> Self {
        Self { width: 0, ..Self::at(file, "", 0..0, message) }
    }

    /// Adds a help line.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

/// Display width of a character as the source line shows it (tabs expand to [`TAB`] spaces,
/// control characters show as one replacement character).
fn shown(c: char) -> (char, usize) {
    if c == '\t' {
        (' ', TAB)
    } else if c.is_control() {
        ('\u{FFFD}', 1)
    } else {
        (c, c.width().unwrap_or(0))
    }
}

/// Spaces a tab expands to in a shown line.
const TAB: usize = 4;
/// Longest stretch of a line that a diagnostic shows (display columns); longer lines are cut
/// around the caret and marked with `…`.
const SHOWN_WIDTH: usize = 160;
/// How much of a long line is kept before the caret.
const SHOWN_BEFORE: usize = 60;

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.width == 0 {
            // about the file as a whole (it cannot be read, it is not a regular file): no line
            // to show, and no position to pretend
            write!(f, "error: {}\n  --> {}", self.message, self.file)?;
            if let Some(h) = &self.help {
                write!(f, "\n  = help: {h}")?;
            }
            return Ok(());
        }
        let chars: Vec<char> = self.source_line.chars().collect();
        let col0 = self.column.saturating_sub(1).min(chars.len());
        let end = col0.saturating_add(self.width.max(1)).min(chars.len());
        // display columns before each character (one pass: lines may be megabytes long)
        let mut before = Vec::with_capacity(chars.len() + 1);
        let mut w = 0usize;
        before.push(0);
        for &c in &chars {
            w += shown(c).1;
            before.push(w);
        }
        let at = |i: usize| before.get(i).copied().unwrap_or(w);
        let width_of = |r: Range<usize>| at(r.end).saturating_sub(at(r.start));
        // the window of the line to show
        let (mut lo, mut hi) = (0, chars.len());
        if w > SHOWN_WIDTH {
            lo = before.partition_point(|&x| x + SHOWN_BEFORE < at(col0)).min(col0);
            hi = before.partition_point(|&x| x <= at(lo) + SHOWN_WIDTH).saturating_sub(1).max(lo);
        }
        let mut line = String::new();
        if lo > 0 {
            line.push('…');
        }
        for &c in chars.get(lo..hi).unwrap_or_default() {
            match shown(c) {
                (' ', n) if c == '\t' => line.push_str(&" ".repeat(n)),
                (s, _) => line.push(s),
            }
        }
        if hi < chars.len() {
            line.push('…');
        }
        let pad = usize::from(lo > 0) + width_of(lo..col0);
        let carets = width_of(col0..end.min(hi).max(col0)).max(1);

        let num = self.line.to_string();
        let gutter = " ".repeat(num.len());
        writeln!(f, "error: {}", self.message)?;
        writeln!(f, "{gutter}--> {}:{}:{}", self.file, self.line, self.column)?;
        writeln!(f, "{gutter} |")?;
        writeln!(f, "{num} | {line}")?;
        write!(f, "{gutter} | {}{}", " ".repeat(pad), "^".repeat(carets))?;
        if let Some(h) = &self.help {
            write!(f, "\n{gutter} = help: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostic {}

/// Words longer than this (characters) get no "did you mean": no name is that long by
/// mistake, and the edit distance would cost time for nothing.
pub const MAX_SUGGESTED_LEN: usize = 64;

/// How many candidates "did you mean" looks at (the first ones): a model with millions of
/// names gets its suggestion in bounded time.
pub const MAX_CANDIDATES: usize = 10_000;

/// `" (did you mean 'X'?)"` for the [`nearest`] candidate, or nothing: the hint appended to
/// messages about an unknown name.
pub fn did_you_mean<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    nearest(word, candidates).map_or(String::new(), |n| format!(" (did you mean '{n}'?)"))
}

/// The closest of `candidates` to `word` (edit distance ≤ max(2, len/4), or a prefix), for
/// "did you mean". Bounded in cost: no suggestion for a word longer than
/// [`MAX_SUGGESTED_LEN`] characters, candidates whose length differs by more than the
/// allowed distance are skipped before any distance is computed, and only the first
/// [`MAX_CANDIDATES`] are looked at.
pub fn nearest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let n = word.chars().take(MAX_SUGGESTED_LEN + 1).count();
    if n == 0 || n > MAX_SUGGESTED_LEN {
        return None;
    }
    let limit = 2.max(n / 4);
    let mut best: Option<(usize, &str)> = None;
    for c in candidates.into_iter().take(MAX_CANDIDATES) {
        if c.is_empty() {
            continue;
        }
        // counted up to a bound: a 100k-character candidate costs no more than a short one
        let m = c.chars().take(2 * MAX_SUGGESTED_LEN + 1).count();
        let d = if c.starts_with(word) || word.starts_with(c) {
            m.abs_diff(n)
        } else if m.abs_diff(n) > limit {
            continue;
        } else {
            let d = strsim::levenshtein(word, c);
            if d > limit {
                continue;
            }
            d
        };
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

/// A name as a message quotes it, cut with `…` beyond [`MAX_SUGGESTED_LEN`] characters (a
/// 100k-character name makes a message of a line, not of 100 kB): the element library's
/// [`shown`](phs_elements::registry::shown), which its constructors' messages use too.
pub(crate) use phs_elements::registry::shown as short;

// a name quoted whole is one long enough to get a suggestion, in the library's messages as here
const _: () = assert!(MAX_SUGGESTED_LEN == phs_elements::registry::SHOWN_CHARS);

/// Names joined with ", ", at most `max` of them, then how many more (help lines stay short
/// when a model has thousands of parameters).
pub(crate) fn short_list<'a>(names: impl IntoIterator<Item = &'a str>, max: usize) -> String {
    let mut shown = Vec::new();
    let mut more = 0usize;
    for n in names {
        if shown.len() < max {
            shown.push(n);
        } else {
            more += 1;
        }
    }
    let mut s = shown.join(", ");
    if more > 0 {
        s.push_str(&format!(", … ({more} more)"));
    }
    s
}

/// An expression's error placed in the file `file` of text `src`: under the culprit's character
/// inside the quoted `text` at `span` when it is on one line, else at the whole field.
pub(crate) fn expression_at(
    file: &str,
    src: &str,
    span: &std::ops::Range<usize>,
    text: &str,
    e: &phs_elements::ExprError,
) -> Diagnostic {
    // point inside the quoted expression when it is on one line of the file
    // (inside its quotes: the key may read like the expression; with an escape in the string the
    // text is not found and the field is shown as a whole)
    let at = |span: std::ops::Range<usize>, message: String| Diagnostic::at(file, src, span, message);
    let field = src.get(span.clone()).unwrap_or_default();
    let inner = ['"', '\''].iter().find_map(|q| field.find(&format!("{q}{text}{q}")).map(|i| span.start + i + 1));
    match inner {
        Some(start) => {
            // the column counts characters: the caret goes under the whole character
            let col = text.char_indices().nth(e.column.saturating_sub(1)).map_or(text.len(), |(i, _)| i);
            let len = text.get(col..).and_then(|s| s.chars().next()).map_or(1, char::len_utf8);
            at(start + col..start + col + len, format!("in expression: {}", e.message))
        }
        None => at(span.clone(), format!("in expression `{text}`: {} (column {})", e.message, e.column)),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_order_mark_is_not_a_column() {
        let src = "\u{feff}name = 5\nx = 1\n";
        let five = src.find('5').unwrap();
        let d = Diagnostic::at("f.toml", src, five..five + 1, "m");
        assert_eq!((d.line, d.column, d.source_line.as_str()), (1, 8, "name = 5"));
        let x = src.find('x').unwrap();
        assert_eq!(Diagnostic::at("f.toml", src, x..x + 1, "m").column, 1);
        assert_eq!(Diagnostic::at("f.toml", src, 0..1, "m").line, 1);
    }

    #[test]
    fn boundaries_round_to_whole_characters() {
        let s = "aθb";
        assert_eq!((floor_boundary(s, 2), ceil_boundary(s, 2)), (1, 3));
        assert_eq!((floor_boundary(s, 99), ceil_boundary(s, 99)), (4, 4));
    }

    #[test]
    fn line_ends_of_every_kind_count() {
        let src = "a\rb\r\nc\nd";
        for (at, line, col, text) in [(0, 1, 1, "a"), (2, 2, 1, "b"), (4, 2, 2, "b"), (5, 3, 1, "c"), (7, 4, 1, "d")] {
            let d = Diagnostic::at("f", src, at..at + 1, "x");
            assert_eq!((d.line, d.column, d.source_line.as_str()), (line, col, text), "at {at}");
        }
    }
}
