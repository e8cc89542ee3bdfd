//! No input to the model layer panics, hangs or eats memory. What broke before:
//! - a Unicode character (`−`, `θ`, `·`) near an error made `Diagnostic::at` and the expression
//!   caret slice a string inside a character: a panic whose message dumped the whole file;
//!   carets drifted on lines with tabs, and a lone `\r` did not end a line;
//! - `Model::from_file` read a directory's error, `/dev/zero` or a FIFO forever, and any size;
//! - subsystem files were read and parsed again at every include and the model text copied
//!   into every inline subsystem: 8 small files instancing each other tenfold took >60 s and
//!   8 GB;
//! - "did you mean" ran a full edit distance per candidate: a 100k-character name took >60 s;
//! - a model without elements compiled to an empty system.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use phs_model::{Diagnostic, MAX_ELEMENTS, MAX_MODEL_BYTES, Model, nearest};
use unicode_width::UnicodeWidthChar;

const BASE: &str = concat!("[parameters]\nk = 2.0\n\n", phs_testkit::mass_on_junction!());

fn outcome(src: &str) -> Result<(), Box<Diagnostic>> {
    let m = Model::from_toml(src, "model.toml")?;
    m.simulation_options()?;
    m.compile().map(|_| ())
}

/// The file's lines, ended by `\n`, `\r\n` or a lone `\r`.
fn lines(src: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = src;
    loop {
        match rest.find(['\r', '\n']) {
            None => {
                out.push(rest);
                return out;
            }
            Some(i) => {
                out.push(&rest[..i]);
                let skip = if rest[i..].starts_with("\r\n") { 2 } else { 1 };
                rest = &rest[i + skip..];
            }
        }
    }
}

fn display_width(s: &str) -> usize {
    s.chars().map(|c| if c == '\t' { 4 } else { c.width().unwrap_or(1) }).sum()
}

/// The invariants every diagnostic keeps: its line is the file's line, its column is within
/// it, and the caret stands under the column's character (display columns, tabs expanded).
fn check(src: &str, d: &Diagnostic) {
    let ls = lines(src);
    let line = ls.get(d.line - 1).unwrap_or_else(|| panic!("line {} of {} ({d})", d.line, ls.len()));
    assert_eq!(*line, d.source_line, "{d}");
    let n = line.chars().count();
    assert!(d.column >= 1 && d.column <= n + 1, "column {} of {n}: {d}", d.column);
    assert!(d.width >= 1 && d.column - 1 + d.width <= n.max(d.column), "width {}: {d}", d.width);
    let shown = d.to_string();
    let text: Vec<&str> = shown.lines().collect();
    let gutter = d.line.to_string().len() + 3; // "12 | "
    let (src_line, caret_line) = (text[3], text[4]);
    assert!(!src_line.contains('\t') && !src_line.contains('\r'), "{shown:?}");
    if display_width(line) <= 160 {
        let prefix: String = line.chars().take(d.column - 1).collect();
        let caret_at = caret_line.find('^').expect("a caret");
        assert_eq!(caret_at - gutter, display_width(&prefix), "caret under column {}:\n{shown}", d.column);
        let under: String = src_line.chars().skip(gutter).collect();
        let mut w = 0;
        let at = under.chars().find(|c| {
            let here = w;
            w += c.width().unwrap_or(1);
            here >= display_width(&prefix) && c.width() != Some(0)
        });
        if let Some(c) = line.chars().nth(d.column - 1)
            && c != '\t'
            && c.width() != Some(0)
        {
            assert_eq!(at, Some(c), "the caret stands under '{c}':\n{shown}");
        }
    }
}

fn error_of(src: &str) -> Box<Diagnostic> {
    let d = outcome(src).expect_err("an error");
    check(src, &d);
    d
}

// ---- 1. Unicode and odd line endings in diagnostics -------------------------------------

#[test]
fn unicode_in_numbers_expressions_keys_values_and_names_gives_located_messages() {
    let cases: Vec<(String, &str, usize, usize)> = vec![
        // a Unicode minus in a number: a TOML error at the minus
        (format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstiffness = −2.0\n"), "", 20, 13),
        // in an expression: the caret under the minus (column in characters)
        (
            format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"0.5*k*q−1\"\n"),
            "unexpected '−'",
            21,
            13,
        ),
        (
            format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"θ^2\"\n"),
            "unknown variable 'θ'",
            21,
            6,
        ),
        (
            format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"2·q\"\n"),
            "unexpected '·'",
            21,
            7,
        ),
        // after a multi-byte character on the same line
        (
            format!(
                "{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"0.5*k*q^2\" # κ·θ\nstate = 1\n"
            ),
            "`state` of 's' must be a string",
            22,
            1,
        ),
        (
            format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"θθ\" # κ\n"),
            "unknown variable 'θθ'",
            21,
            6,
        ),
        // in a key
        (
            format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstiffness = 1.0\n\"θ\" = 1.0\n"),
            "unknown field `θ`",
            21,
            1,
        ),
        (
            format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstiffness = 1.0\nκθ = 1.0\n"),
            "invalid unquoted key",
            21,
            1,
        ),
        // in a value naming an element, and in a type
        (format!("{BASE}\n[[bond]]\nfrom = \"v\"\nto = \"θmass\"\n"), "no element called 'θmass'", 19, 6),
        (
            format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"spri·ng\"\nstiffness = 1.0\n"),
            "unknown element type 'spri·ng'",
            19,
            8,
        ),
        // in a name
        (format!("{BASE}\n[[element]]\nname = \"θ·spring\"\ntype = \"spring\"\nstiffness = −1\n"), "", 20, 13),
        (
            format!(
                "{BASE}\n[[element]]\nname = \"θ·spring\"\ntype = \"spring\"\nstiffness = -1.0\n\n[[bond]]\nfrom = \"v\"\nto = \"θ·spring\"\n"
            ),
            "θ·spring",
            20,
            1,
        ),
        // after an emoji and a combining accent before the culprit, on its line
        (
            format!(
                "{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nstate = \"e\u{301}😀\"\nH = \"e\u{301}😀 $\"\n"
            ),
            "unknown variable 'e'",
            22,
            6,
        ),
    ];
    for (src, message, line, column) in &cases {
        let d = error_of(src);
        assert!(d.message.contains(message), "{message}: {d}");
        assert_eq!((d.line, d.column), (*line, *column), "{d}");
    }
}

#[test]
fn a_unicode_character_at_every_position_of_every_line_never_panics() {
    let src = format!(
        "{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"0.5*k*q^2\"\n\n[[bond]]\nfrom = \"v\"\nto = \"s\"\n"
    );
    let chars: Vec<char> = src.chars().collect();
    let mut errors = 0;
    for insert in ['−', 'θ', '·', '😀', '\u{301}', '\t', '\r'] {
        for at in 0..=chars.len() {
            let mut c = chars.clone();
            c.insert(at, insert);
            let text: String = c.into_iter().collect();
            if let Err(d) = outcome(&text) {
                errors += 1;
                check(&text, &d);
            }
        }
    }
    assert!(errors > 500, "most insertions break the file ({errors} did)");
}

#[test]
fn spans_inside_characters_or_past_the_end_are_clamped() {
    let src = "a = \"θ·−\"\nb = 1\n";
    for start in 0..src.len() + 3 {
        for end in [start, start + 1, start + 2, 0, usize::MAX] {
            let d = Diagnostic::at("f.toml", src, start..end, "x");
            check(src, &d);
        }
    }
    let d = Diagnostic::at("f.toml", src, 6..7, "x"); // the second byte of θ
    assert_eq!((d.line, d.column, d.width), (1, 6, 1));
    let d = Diagnostic::at("f.toml", "", 5..9, "x");
    assert_eq!((d.line, d.column, d.source_line.as_str()), (1, 1, ""));
}

#[test]
fn carets_stay_aligned_after_tabs() {
    let src =
        format!("{BASE}\n[[element]]\n\tname = \"s\"\n\ttype = \"storage\"\n\tkind = \"c\"\n\tH = \"0.5*q^^2\"\n");
    let d = error_of(&src);
    assert_eq!((d.line, d.column), (21, 13), "{d}");
    let shown = d.to_string();
    let expected = format!("21 |     H = \"0.5*q^^2\"\n   | {}^", " ".repeat(4 + 11));
    assert!(shown.contains(&expected), "{shown}");
    // a tab inside the expression too
    let src = format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"q\t+\t$\"\n");
    let d = error_of(&src);
    assert_eq!(d.column, 10, "{d}");
}

#[test]
fn lone_cr_and_crlf_end_lines() {
    let base = format!("{BASE}\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstifness = 1.0\n");
    for end in ["\r\n", "\r"] {
        let src = base.replace('\n', end);
        let d = outcome(&src).unwrap_err();
        check(&src, &d);
        assert_eq!(d.line, if end == "\r" { 1 } else { 20 }, "{end:?}: {d}");
    }
    let crlf = base.replace('\n', "\r\n");
    let d = outcome(&crlf).unwrap_err();
    assert_eq!((d.line, d.column, d.source_line.as_str()), (20, 1, "stifness = 1.0"), "{d}");
    // a lone CR is not a TOML line end: the error stands at the end of the line it ends
    let d = outcome(&base.replace('\n', "\r")).unwrap_err();
    assert!(d.message.contains("carriage return"), "{d}");
    assert_eq!((d.line, d.column, d.source_line.as_str()), (1, 13, "[parameters]"), "{d}");
    let src = format!("{BASE}# a comment\rmore\n");
    let d = outcome(&src).unwrap_err();
    check(&src, &d);
    assert_eq!((d.line, d.column, d.source_line.as_str()), (16, 12, "# a comment"), "{d}");
}

#[test]
fn very_long_lines_are_shown_around_the_caret() {
    for pad in ["a", "θ", "😀", "\t"] {
        let src = format!("{BASE}name = \"{}\" junk\n", pad.repeat(200_000));
        let d = outcome(&src).unwrap_err();
        assert_eq!((d.line, d.column), (16, 200_011), "{}", d.message);
        let shown = d.to_string();
        assert!(shown.len() < 2000, "{}", shown.len());
        let text: Vec<&str> = shown.lines().collect();
        // the caret (after "16 | ") under the 'j' of junk
        let caret = text[4].find('^').unwrap() - 5;
        let line: String = text[3].chars().skip(5).collect();
        let mut w = 0;
        let under = line.chars().find(|c| {
            let here = w;
            w += c.width().unwrap_or(1);
            here >= caret
        });
        assert_eq!(under, Some('j'), "{shown}");
        assert!(text[3].contains('…'), "{shown}");
    }
}

// ---- 2. Size and kind of input files ------------------------------------------------------

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("phs-hardening-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn refused(path: &Path, says: &str) -> Box<Diagnostic> {
    let d = Model::from_file(path).expect_err("refused");
    let shown = d.to_string();
    assert!(d.message.contains(says), "{says}: {shown}");
    assert!(shown.contains(&path.display().to_string()), "names the path: {shown}");
    d
}

#[test]
fn only_regular_files_of_bounded_size_are_read() {
    let dir = temp_dir("kinds");
    refused(&dir, "is a directory");
    refused(Path::new("/dev/zero"), "a character device");
    refused(Path::new("/dev/urandom"), "a character device");
    refused(&dir.join("missing.toml"), "cannot read");
    let fifo = dir.join("fifo.toml");
    if std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
        refused(&fifo, "is a FIFO"); // never opened: opening would block
    }
    let big = dir.join("big.toml");
    std::fs::File::create(&big).unwrap().set_len(MAX_MODEL_BYTES + 1).unwrap(); // sparse
    let d = refused(&big, "model files are at most");
    assert!(d.message.contains(&MAX_MODEL_BYTES.to_string()), "{d}");
    // exactly at the limit is read (and then fails as TOML: NUL bytes)
    std::fs::File::create(&big).unwrap().set_len(1024).unwrap();
    let d = Model::from_file(&big).unwrap_err();
    assert!(d.message.starts_with("TOML syntax"), "{d}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn non_utf8_text_is_located() {
    let dir = temp_dir("utf8");
    let path = dir.join("latin1.toml");
    std::fs::write(&path, b"[[element]]\nname = \"caf\xe9\"\ntype = \"1\"\n").unwrap();
    let d = refused(&path, "not UTF-8");
    assert_eq!((d.line, d.column), (2, 12), "{d}");
    assert!(d.message.contains("0xE9"), "{d}");
    // in an included file: located in that file
    std::fs::write(dir.join("main.toml"), "[[subsystem]]\nname = \"c\"\nfile = \"latin1.toml\"\n").unwrap();
    let d = Model::from_file(&dir.join("main.toml")).unwrap_err();
    assert!(d.file.ends_with("latin1.toml") && d.line == 2, "{d}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn subsystem_includes_refuse_what_is_not_a_regular_file() {
    let dir = temp_dir("include-kinds");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    for (target, says) in [("sub", "is a directory"), ("/dev/zero", "a character device"), ("none.toml", "cannot read")]
    {
        let main = dir.join("main.toml");
        std::fs::write(&main, format!("{BASE}\n[[subsystem]]\nname = \"c\"\nfile = \"{target}\"\n")).unwrap();
        let d = Model::from_file(&main).unwrap_err();
        assert!(d.message.contains(says) && d.message.contains(target), "{target}: {d}");
        assert_eq!((d.line, d.column), (19, 8), "located at the file = …: {d}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---- 3. Subsystem files read once, shared; bounded instantiation ---------------------------

/// `n` files, each instancing the next `k` times; the last holds one mass on a 1-junction.
fn chain(dir: &Path, n: usize, k: usize) -> PathBuf {
    for i in 0..n {
        let mut s = String::new();
        if i + 1 == n {
            s.push_str("[[element]]\nname = \"v\"\ntype = \"1\"\n\n[[element]]\nname = \"m\"\ntype = \"mass\"\nmass = 1.0\n\n[[bond]]\nfrom = \"v\"\nto = \"m\"\n");
        } else {
            s.push_str(&format!("[[subsystem]]\nname = \"part\"\nfile = \"f{}.toml\"\n", i + 1));
            for j in 0..k {
                s.push_str(&format!("\n[[element]]\nname = \"p{j}\"\ntype = \"subsystem\"\nof = \"part\"\n"));
            }
        }
        std::fs::write(dir.join(format!("f{i}.toml")), s).unwrap();
    }
    dir.join("f0.toml")
}

#[test]
fn files_instancing_each_other_tenfold_are_refused_before_building() {
    let dir = temp_dir("blowup");
    let top = chain(&dir, 8, 10);
    let model = Model::from_file(&top).unwrap_or_else(|d| panic!("{d}"));
    // each file is one shared definition
    assert_eq!(model.sources().len(), 8);
    let d = model.compile().unwrap_err();
    let shown = d.to_string();
    assert!(d.message.contains(&MAX_ELEMENTS.to_string()) && d.message.contains("instance 'p"), "{shown}");
    // f7: 2 elements and a bond; f6: 10 × (1 + 3); …; f1: 4 111 110 (each instance of f2 is 411 111)
    assert!(d.message.contains("instance 'p4' (411111 elements)"), "{shown}");
    assert!(d.message.contains("it would instantiate 41111110"), "the count: {shown}");
    assert!(d.file.ends_with("f1.toml"), "where the instances add up past the cap: {shown}");
    assert!(d.help.as_deref().is_some_and(|h| h.contains("'p0'")), "{shown}");
    assert!(model.graph().is_err());
    // a small chain builds: 3 files, 10 × 10 masses
    let dir2 = temp_dir("small-chain");
    let small = Model::from_file(&chain(&dir2, 3, 10)).unwrap();
    assert_eq!(small.compile().unwrap().n_states(), 100);
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&dir2).unwrap();
}

#[test]
fn a_file_included_twice_is_parsed_once_and_shared() {
    let dir = temp_dir("shared");
    chain(&dir, 2, 1);
    std::fs::write(
        dir.join("main.toml"),
        "[[subsystem]]\nname = \"a\"\nfile = \"f1.toml\"\n\n[[subsystem]]\nname = \"b\"\nfile = \"./f1.toml\"\n\n[[element]]\nname = \"x\"\ntype = \"subsystem\"\nof = \"a\"\n\n[[element]]\nname = \"y\"\ntype = \"subsystem\"\nof = \"b\"\n",
    )
    .unwrap();
    let m = Model::from_file(&dir.join("main.toml")).unwrap();
    assert!(Arc::ptr_eq(&m.subsystems[0].1, &m.subsystems[1].1), "one definition for one file");
    assert_eq!(m.compile().unwrap().state_names(), ["x.m.p", "y.m.p"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn include_cycles_are_named() {
    let dir = temp_dir("cycle");
    std::fs::write(dir.join("a.toml"), "[[subsystem]]\nname = \"b\"\nfile = \"b.toml\"\n").unwrap();
    std::fs::write(dir.join("b.toml"), "[[subsystem]]\nname = \"a\"\nfile = \"a.toml\"\n").unwrap();
    std::fs::write(dir.join("self.toml"), "[[subsystem]]\nname = \"me\"\nfile = \"self.toml\"\n").unwrap();
    let d = Model::from_file(&dir.join("a.toml")).unwrap_err();
    assert!(d.message.contains("'a.toml' includes itself") && d.message.contains("b.toml → "), "{d}");
    assert!(d.file.ends_with("b.toml") && (d.line, d.column) == (3, 8), "{d}");
    let d = Model::from_file(&dir.join("self.toml")).unwrap_err();
    assert!(d.message.contains("'self.toml' includes itself"), "{d}");
    // a long chain of distinct files stops at the include depth
    let d = Model::from_file(&chain(&dir, 18, 1)).unwrap_err();
    assert!(d.message.contains("subsystem files nest deeper than 16") && d.file.ends_with("f16.toml"), "{d}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn models_built_in_rust_are_capped_too() {
    let mut def = Model::new("leaf").element("v", "1", &[]);
    for _ in 0..7 {
        let mut m = Model::new("level").subsystem("part", def);
        for j in 0..10 {
            m = m.element(&format!("p{j}"), "subsystem", &[("of", "part".into())]);
        }
        def = m;
    }
    let d = def.graph().unwrap_err();
    assert!(d.message.contains("past 2000000 elements"), "{d}");
}

#[test]
fn bonds_and_links_count_towards_the_cap() {
    let mut def = Model::new("knot").element("j", "0", &[]);
    for _ in 0..1000 {
        def = def.bond("j", "j");
    }
    let mut m = Model::new("many").subsystem("knot", def);
    for i in 0..2000 {
        m = m.element(&format!("p{i}"), "subsystem", &[("of", "knot".into())]);
    }
    // 2000 instances of 1 + 1001 (the junction and its bonds) is 2 004 000
    let d = m.graph().unwrap_err();
    assert!(d.message.contains("instance 'p1996' (1002 elements)") && d.message.contains("2004000"), "{d}");
}

// ---- 4. "Did you mean" bounded in cost ------------------------------------------------------

#[test]
fn did_you_mean_is_bounded_for_huge_names() {
    let word = "x".repeat(100_000);
    let names: Vec<String> = (0..1000).map(|i| format!("{}{i}", "x".repeat(99_990))).collect();
    assert_eq!(nearest(&word, names.iter().map(String::as_str)), None);
    let short: Vec<String> = (0..1000).map(|i| format!("name{i}")).collect();
    assert_eq!(nearest(&word, short.iter().map(String::as_str)), None);
    assert_eq!(nearest("name12", short.iter().map(String::as_str)), Some("name12"));
    assert_eq!(nearest("nme999", short.iter().map(String::as_str)), Some("name999"));
    assert_eq!(nearest("spirng", ["mass", "spring", "x".repeat(100_000).as_str()]), Some("spring"));
    assert_eq!(nearest("", ["a", "b"]), None);
    // in a model file: a 100k-character unknown element, no suggestion, promptly
    let src = format!("{BASE}\n[[bond]]\nfrom = \"v\"\nto = \"{word}\"\n");
    let d = error_of(&src);
    assert!(d.message.starts_with("no element called 'xxx") && d.message.len() < 200, "{}", d.message.len());
    assert_eq!(d.help.as_deref(), Some("declare it with [[element]] name = \"…\""));
    // the shown line is cut around the caret
    let shown = d.to_string();
    assert!(shown.len() < 1000 && shown.contains("19 | to = \"xxx") && shown.contains('…'), "{shown}");
}

// ---- 5. An empty model is an error -----------------------------------------------------------

#[test]
fn a_model_without_elements_is_an_error() {
    for src in ["", "name = \"nothing\"\n", "[parameters]\nk = 1.0\n\n[simulation]\ndt = 0.1\n"] {
        let m = Model::from_toml(src, "empty.toml").unwrap();
        let d = m.compile().unwrap_err();
        assert!(d.message.contains("no elements") && d.file == "empty.toml" && d.line == 1, "{d}");
        check(src, &d);
        assert!(m.graph().is_err());
    }
    assert!(Model::new("empty").compile().unwrap_err().message.contains("no elements"));
    // an instance of an empty definition is located at its `of`
    let src = format!(
        "{BASE}\n[[subsystem]]\nname = \"hollow\"\n\n[[element]]\nname = \"h\"\ntype = \"subsystem\"\nof = \"hollow\"\n"
    );
    let d = error_of(&src);
    assert!(d.message.contains("subsystem 'hollow' has no elements") && d.line == 23, "{d}");
}

// ---- 6. Model::sources ------------------------------------------------------------------------

#[test]
fn sources_name_every_file_the_model_was_read_from() {
    let dir = temp_dir("sources");
    let top = chain(&dir, 3, 2);
    let m = Model::from_file(&top).unwrap();
    let expected: Vec<PathBuf> =
        (0..3).map(|i| std::fs::canonicalize(dir.join(format!("f{i}.toml"))).unwrap()).collect();
    assert_eq!(m.sources(), expected);
    // text parsed in memory was read from no file, but the files it includes were
    let text = std::fs::read_to_string(&top).unwrap();
    let m = Model::from_toml(&text, &top.display().to_string()).unwrap();
    assert_eq!(m.sources(), expected[1..]);
    assert!(Model::from_toml(BASE, "x.toml").unwrap().sources().is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Of several mistakes, the one reported is the first in the file's order (the order a change
/// to how elements are added must keep): a repeated name before a bad field, a bad field
/// before a repeated name, a repeated name before an invalid one.
#[test]
fn the_first_mistake_in_the_file_is_the_one_reported() {
    let el = |name: &str, mass: &str| format!("[[element]]\nname = \"{name}\"\ntype = \"mass\"\nmass = {mass}\n");
    let read = |els: &[String]| {
        let text: String = els.concat();
        let e = Model::from_toml(&text, "m.toml").and_then(|m| m.graph().map(|_| ())).unwrap_err();
        (e.line, e.message)
    };
    let (line, msg) = read(&[el("a", "1.0"), el("a", "1.0"), el("b", "\"nope\"")]);
    assert_eq!(line, 6, "{msg}");
    assert!(msg.contains("'a'"), "{msg}");
    let (line, msg) = read(&[el("a", "1.0"), el("b", "\"nope\""), el("a", "1.0")]);
    assert_eq!(line, 8, "{msg}");
    assert!(msg.contains("nope"), "{msg}");
    let (line, msg) = read(&[el("a", "1.0"), el("a", "1.0"), el("c.d", "1.0")]);
    assert_eq!(line, 6, "{msg}");
    let (line, msg) = read(&[el("a", "1.0"), el("c.d", "1.0"), el("a", "1.0")]);
    assert_eq!(line, 6, "{msg}");
    assert!(msg.contains("c.d"), "{msg}");
}
