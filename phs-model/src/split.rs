//! Where a model file can be cut into pieces that parse on their own: before top-level table
//! headers.
//!
//! A TOML document parsed whole (the `toml` crate's spanned document) takes about fifty times
//! its text's size in memory. For a large model file that is hundreds of megabytes, touched
//! once and freed, and the time goes to page faults and cache misses, not to parsing. Parsed in
//! pieces of [`PIECE_BYTES`], each piece's document stays small and its memory is reused by the
//! next.
//!
//! This scan only proposes the cuts; it needs to be right for speed, not for correctness. A
//! cut is made after a newline, so each piece before it ends where the whole file's parser
//! would stand at that point: if that is inside a string, an array or an inline table, the
//! piece fails to parse, and the reader falls back to the whole file (see `parse::in_pieces`).

/// Roughly how much text one piece holds: its parsed document (about 50 bytes per byte of
/// text) then stays within a few megabytes.
pub(crate) const PIECE_BYTES: usize = 32 * 1024;

/// Where the pieces of `src` start: 0, then the first top-level table header (whatever its
/// form; the first piece holds only the file's top-level keys), then the next header of the
/// form `[key]` or `[[key]]` (one bare key) at least `piece` bytes after the previous cut,
/// and so on. A file without headers is one piece.
pub(crate) fn pieces(src: &str, piece: usize) -> Vec<usize> {
    let b = src.as_bytes();
    // the byte at `i`, or 0 past the end (0 is nothing the scan looks for)
    let at = |i: usize| b.get(i).copied().unwrap_or(0);
    let rest = |i: usize| b.get(i..).unwrap_or_default();
    let mut starts = vec![0];
    let mut depth = 0usize;
    let mut i = 0;
    let mut line_start = true;
    while i < b.len() {
        if line_start {
            line_start = false;
            // the line's start: its indentation goes with a header there
            let line = i;
            // a byte-order mark is read as TOML reads it, as nothing
            if i == 0 && b.starts_with("\u{feff}".as_bytes()) {
                i = 3;
            }
            while matches!(at(i), b' ' | b'\t') {
                i += 1;
            }
            let last = starts.last().copied().unwrap_or(0);
            if depth == 0 && at(i) == b'[' && (starts.len() == 1 || (line - last >= piece && simple_header(rest(i)))) {
                starts.push(line);
            }
            continue;
        }
        i = match at(i) {
            b'\n' => {
                line_start = true;
                i + 1
            }
            b'#' => end_of_line(b, i),
            b'"' if rest(i).starts_with(b"\"\"\"") => after_multiline(b, i + 3, b'"', true),
            b'\'' if rest(i).starts_with(b"\'\'\'") => after_multiline(b, i + 3, b'\'', false),
            b'"' => after_string(b, i + 1, b'"', true),
            b'\'' => after_string(b, i + 1, b'\'', false),
            b'[' | b'{' => {
                depth += 1;
                i + 1
            }
            b']' | b'}' => {
                depth = depth.saturating_sub(1);
                i + 1
            }
            // to the next byte the scan looks at
            _ => b.get(i..).and_then(|r| r.iter().position(|&c| special(c))).map_or(b.len(), |p| i + p),
        };
    }
    starts
}

/// The bytes that change the scan's state: newline, comment, quotes, brackets and braces.
fn special(c: u8) -> bool {
    matches!(c, b'\n' | b'#' | b'"' | b'\'' | b'[' | b']' | b'{' | b'}')
}

/// `[key]` or `[[key]]` with one bare key (letters, digits, `_`, `-`), spaces allowed inside
/// the brackets: a header whose table is a key of the file's top-level table, so that the
/// pieces on both sides of it combine by key.
fn simple_header(b: &[u8]) -> bool {
    let open = if b.starts_with(b"[[") { 2 } else { 1 };
    let mut rest = b.get(open..).unwrap_or_default();
    let blank = |c: &u8| *c == b' ' || *c == b'\t';
    let bare = |c: &u8| c.is_ascii_alphanumeric() || *c == b'_' || *c == b'-';
    rest = rest.get(rest.iter().take_while(|c| blank(c)).count()..).unwrap_or_default();
    let key = rest.iter().take_while(|c| bare(c)).count();
    rest = rest.get(key..).unwrap_or_default();
    rest = rest.get(rest.iter().take_while(|c| blank(c)).count()..).unwrap_or_default();
    key > 0 && rest.starts_with(if open == 2 { b"]]" } else { b"]" })
}

/// The index of the newline ending the line that `i` is on (or the end).
fn end_of_line(b: &[u8], i: usize) -> usize {
    b.get(i..).and_then(|r| r.iter().position(|&c| c == b'\n')).map_or(b.len(), |p| i + p)
}

/// Past a one-line string whose opening quote is before `i`; a newline ends it too (the
/// parser will report that).
fn after_string(b: &[u8], mut i: usize, quote: u8, escapes: bool) -> usize {
    while let Some(&c) = b.get(i) {
        match c {
            b'\\' if escapes => i += 2,
            b'\n' => return i,
            c if c == quote => return i + 1,
            _ => i += 1,
        }
    }
    b.len()
}

/// Past a multi-line string whose three opening quotes end before `i`.
fn after_multiline(b: &[u8], mut i: usize, quote: u8, escapes: bool) -> usize {
    let close = [quote; 3];
    while let Some(&c) = b.get(i) {
        if escapes && c == b'\\' {
            i += 2;
        } else if b.get(i..).is_some_and(|r| r.starts_with(&close)) {
            i += 3;
            // up to two more quotes belong to the content (`"""a"""""`)
            let mut extra = 0;
            while extra < 2 && b.get(i) == Some(&quote) {
                i += 1;
                extra += 1;
            }
            return i;
        } else {
            i += 1;
        }
    }
    b.len()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::string_slice, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn cuts_before_the_first_header_and_then_every_piece() {
        let src = "name = \"x\"\n[[element]]\nname = \"a\"\n[[element]]\nname = \"b\"\n[simulation]\ndt = 1\n";
        let first = src.find("[[element]]").unwrap();
        assert_eq!(pieces(src, usize::MAX), vec![0, first]);
        let cuts = pieces(src, 1);
        let texts: Vec<&str> =
            cuts.iter().zip(cuts.iter().skip(1).chain([&src.len()])).map(|(&a, &b)| &src[a..b]).collect();
        assert_eq!(
            texts,
            ["name = \"x\"\n", "[[element]]\nname = \"a\"\n", "[[element]]\nname = \"b\"\n", "[simulation]\ndt = 1\n"]
        );
        // a file that starts with a header has an empty first piece
        assert_eq!(pieces("[a]\nx = 1\n", 1), vec![0, 0]);
        assert_eq!(pieces("x = 1\n", 1), vec![0]);
    }

    #[test]
    fn never_cuts_inside_strings_arrays_or_before_dotted_headers() {
        let src = concat!(
            "[[element]]\n",
            "doc = \"\"\"\n[[element]]\n\\\"\"\"\n[x]\n\"\"\"\n",
            "lit = '''\n[[element]]\n'''\n",
            "a = [\n[1], # ]\n[2]]\n",
            "t = { x = \"[\" }\n",
            "s = \"]\"\n",
            "[[element.profile]]\n",
            "[ \"quoted\" ]\n",
            "  [[ bond ]]\n",
        );
        let bond = src.find("  [[ bond ]]").unwrap();
        assert_eq!(pieces(src, 1), vec![0, 0, bond]);
    }

    #[test]
    fn simple_headers() {
        assert!(simple_header(b"[a]"));
        assert!(simple_header(b"[[a_b-1]] # c"));
        assert!(simple_header(b"[ a ]"));
        assert!(!simple_header(b"[a.b]"));
        assert!(!simple_header(b"[[a]"));
        assert!(!simple_header(b"[\"a\"]"));
        assert!(!simple_header(b"[]"));
    }
}
