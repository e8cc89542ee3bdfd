//! What the CSV files `phs` reads share: a line split into its fields with the column where
//! each one starts (for messages located at line and column), and a field's text as a message
//! shows it. The body-region tables of `phs safety limits` ([`crate::limits`]) and the logs of
//! `phs replay` (`measurements.rs`) are read with them.

/// How many characters of a field a message shows.
pub(crate) const SHOWN_CHARS: usize = 40;

/// A field's text for a message: escaped, and cut after [`SHOWN_CHARS`] characters.
pub(crate) fn shown(text: &str) -> String {
    let mut s: String = text.chars().take(SHOWN_CHARS).flat_map(char::escape_debug).collect();
    if text.chars().nth(SHOWN_CHARS).is_some() {
        s.push('…');
    }
    s
}

/// The fields of a line with the column (1-based, in characters) where each one's text starts,
/// trimmed.
pub(crate) fn fields(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut column = 1;
    for piece in line.split(',') {
        let lead = piece.chars().take_while(|c| c.is_whitespace()).count();
        let text = piece.trim();
        out.push((if text.is_empty() { column } else { column + lead }, text));
        column += piece.chars().count() + 1;
    }
    out
}
