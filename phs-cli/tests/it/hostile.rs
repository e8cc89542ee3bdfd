//! The hostile-input suite: every case of `tests/hostile/cases.toml` run against the real
//! `phs` binary, each in its own temporary directory, with a timeout guard.
//!
//! A case is data (see the header of `cases.toml`): a model (inline text, a base model with
//! replacements, or a fixture file), extra files and odd setups (directories, FIFOs, sparse
//! files, symlinks), the command line with `{model}` and `{dir}` placeholders, the expected
//! exit code and message fragments, fragments that must not appear, and checks of the files
//! left behind. Cases marked `known_bug = "…"` are reported but not run. Every failing case
//! is collected and reported at once.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde::Deserialize;

/// A hang is a failure, not a stuck CI.
const TIMEOUT: Duration = Duration::from_secs(60);

/// Never acceptable in any output.
const ALWAYS_REJECTED: &[&str] = &["panicked", "internal error", "RUST_BACKTRACE", "stack backtrace"];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Suite {
    /// Base models, by name.
    base: BTreeMap<String, String>,
    case: Vec<Case>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Repeat {
    /// Replaced in the model text by `text` repeated `count` times.
    key: String,
    text: String,
    count: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
enum Setup {
    /// A directory at `path`.
    Dir { path: String },
    /// A FIFO at `path` (the case is skipped without `mkfifo`).
    Fifo { path: String },
    /// A sparse file of `size` bytes at `path`.
    Sparse { path: String, size: u64 },
    /// A symbolic link at `path` to `target`.
    Symlink { path: String, target: String },
    /// A device node of the case's own at `path` (`mknod path c|b major minor`; the case is
    /// skipped where device nodes cannot be made): the machine's /dev is never written.
    Device { path: String, node: String, major: u32, minor: u32 },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputCheck {
    /// The file (placeholders allowed).
    path: String,
    /// It must exist (default) or must not.
    #[serde(default = "yes")]
    exists: bool,
    /// At least this many data rows (CSV: lines after the header).
    min_rows: Option<usize>,
    /// The last row's first column (t) is below this.
    last_t_below: Option<f64>,
    /// The first line starts with this.
    header_starts: Option<String>,
    /// The file contains these fragments.
    #[serde(default)]
    contains: Vec<String>,
    /// What the path must still be afterwards, its links not followed: "regular", "symlink",
    /// "char_device", "block_device", "fifo". Only a regular file's content is read.
    file_type: Option<String>,
}

fn check_args() -> Vec<String> {
    vec!["check".into(), "{model}".into()]
}

fn yes() -> bool {
    true
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    /// The model: a base with `replace` pairs applied and `append` added ...
    base: Option<String>,
    #[serde(default)]
    replace: Vec<(String, String)>,
    #[serde(default)]
    append: String,
    /// ... or inline text ...
    model: Option<String>,
    /// ... or a file under tests/hostile/.
    fixture: Option<String>,
    /// Raw bytes appended to the model (for text TOML cannot hold: non-UTF-8).
    #[serde(default)]
    bytes: Vec<u8>,
    /// Raw bytes put before the model.
    #[serde(default)]
    prefix_bytes: Vec<u8>,
    #[serde(default)]
    repeat: Vec<Repeat>,
    /// The model file's name in the case directory (default `model.toml`).
    model_name: Option<String>,
    /// Further files in the case directory (placeholders allowed in their text).
    #[serde(default)]
    files: BTreeMap<String, String>,
    #[serde(default)]
    setup: Vec<Setup>,
    /// The command line (default `check {model}`).
    #[serde(default = "check_args")]
    args: Vec<String>,
    exit: i32,
    /// Each must appear in stderr or stdout.
    #[serde(default)]
    expect: Vec<String>,
    /// Each must appear in stderr.
    #[serde(default)]
    stderr: Vec<String>,
    /// Each must appear in stdout.
    #[serde(default)]
    stdout: Vec<String>,
    /// None may appear in stderr or stdout (besides [`ALWAYS_REJECTED`]).
    #[serde(default)]
    reject: Vec<String>,
    /// stderr must be empty.
    #[serde(default)]
    quiet: bool,
    /// Read this many lines of stdout, then close it.
    close_stdout_after: Option<usize>,
    /// stdout must be valid DOT (see [`check_dot`]).
    #[serde(default)]
    dot: bool,
    #[serde(default)]
    output: Vec<OutputCheck>,
    /// Files (placeholders allowed) whose content must be unchanged by the run.
    #[serde(default)]
    unchanged: Vec<String>,
    /// Skipped, and listed: the behaviour violates the contract.
    known_bug: Option<String>,
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn case_dir(name: &str) -> PathBuf {
    let safe: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
    std::env::temp_dir().join(format!("phs-hostile-{}-{safe}", std::process::id()))
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile")
}

/// `{model}`, `{dir}` and `{fixtures}` (this directory of the repository) filled in.
fn fill(s: &str, dir: &Path, model: &Path) -> String {
    s.replace("{model}", &model.display().to_string())
        .replace("{dir}", &dir.display().to_string())
        .replace("{fixtures}", &fixtures().display().to_string())
}

/// Waits for `child`, killing it after [`TIMEOUT`].
fn wait(mut child: Child) -> Result<Run, String> {
    let mut out = child.stdout.take();
    let mut err = child.stderr.take();
    let out_t = std::thread::spawn(move || {
        let mut s = Vec::new();
        if let Some(o) = out.as_mut() {
            let _ = o.read_to_end(&mut s);
        }
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = Vec::new();
        if let Some(e) = err.as_mut() {
            let _ = e.read_to_end(&mut s);
        }
        s
    });
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if start.elapsed() > TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("timed out after {} s (killed)", TIMEOUT.as_secs()));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(format!("waiting for phs: {e}")),
        }
    };
    let stdout = String::from_utf8_lossy(&out_t.join().unwrap_or_default()).into_owned();
    let stderr = String::from_utf8_lossy(&err_t.join().unwrap_or_default()).into_owned();
    Ok(Run { code: status.code(), stdout, stderr })
}

fn run_phs(args: &[String], dir: &Path, close_after: Option<usize>) -> Result<Run, String> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_phs"));
    cmd.args(args).current_dir(dir).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    cmd.env_remove("RUST_BACKTRACE");
    let mut child = cmd.spawn().map_err(|e| format!("spawning phs: {e}"))?;
    if let Some(n) = close_after {
        let stdout = child.stdout.take().ok_or("no stdout")?;
        let mut r = BufReader::new(stdout);
        let mut first = String::new();
        for _ in 0..n {
            r.read_line(&mut first).map_err(|e| format!("reading stdout: {e}"))?;
        }
        drop(r); // the reader goes away: phs must stop quietly
        let mut run = wait(child)?;
        run.stdout = first;
        return Ok(run);
    }
    wait(child)
}

/// A small DOT checker: a `digraph` whose statements are one per line, each ending in `;`
/// outside quoted strings, with balanced quotes (escapes honoured) and braces.
fn check_dot(dot: &str) -> Result<(), String> {
    let mut lines = dot.lines();
    let first = lines.next().ok_or("empty DOT")?;
    if !first.starts_with("digraph \"") || !first.ends_with('{') {
        return Err(format!("first line is not `digraph \"…\" {{`: {first:?}"));
    }
    check_quoted(first.trim_end_matches('{'))?;
    let mut closed = false;
    for l in lines {
        if closed {
            return Err(format!("text after the closing brace: {l:?}"));
        }
        if l == "}" {
            closed = true;
            continue;
        }
        let stmt = check_quoted(l)?;
        if !stmt.trim_end().ends_with(';') {
            return Err(format!("statement not ended by `;`: {l:?}"));
        }
    }
    if !closed {
        return Err("no closing brace".into());
    }
    Ok(())
}

/// Checks the quoted strings of one line; returns the line with them blanked.
fn check_quoted(l: &str) -> Result<String, String> {
    let mut outside = String::new();
    let mut chars = l.chars();
    while let Some(c) = chars.next() {
        if c != '"' {
            if c.is_control() {
                return Err(format!("control character outside a string: {l:?}"));
            }
            outside.push(c);
            continue;
        }
        outside.push_str("\"\"");
        loop {
            match chars.next() {
                None => return Err(format!("unterminated string: {l:?}")),
                Some('\\') => {
                    if chars.next().is_none() {
                        return Err(format!("dangling backslash: {l:?}"));
                    }
                }
                Some('"') => break,
                Some(c) if c.is_control() => return Err(format!("control character in a string: {l:?}")),
                Some(_) => {}
            }
        }
    }
    Ok(outside)
}

fn model_text(case: &Case, suite: &Suite, dir: &Path, model: &Path) -> Result<Vec<u8>, String> {
    let mut text = match (&case.base, &case.model, &case.fixture) {
        (Some(b), None, None) => suite.base.get(b).cloned().ok_or(format!("no base model '{b}'"))?,
        (None, Some(m), None) => m.clone(),
        (None, None, Some(f)) => {
            std::fs::read_to_string(fixtures().join(f)).map_err(|e| format!("fixture {f}: {e}"))?
        }
        (None, None, None) => String::new(),
        _ => return Err("give one of base, model, fixture".into()),
    };
    for (from, to) in &case.replace {
        if !text.contains(from.as_str()) {
            return Err(format!("replace: {from:?} is not in the model"));
        }
        text = text.replacen(from.as_str(), to, 1);
    }
    text.push_str(&case.append);
    for r in &case.repeat {
        if !text.contains(r.key.as_str()) {
            return Err(format!("repeat: {:?} is not in the model", r.key));
        }
        text = text.replace(r.key.as_str(), &r.text.repeat(r.count));
    }
    let text = fill(&text, dir, model);
    let mut bytes = case.prefix_bytes.clone();
    bytes.extend_from_slice(text.as_bytes());
    bytes.extend_from_slice(&case.bytes);
    Ok(bytes)
}

fn has_mkfifo() -> bool {
    Command::new("mkfifo").arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok()
}

/// Runs one case; `Err` lists what went wrong.
fn run_case(case: &Case, suite: &Suite) -> Result<(), String> {
    let dir = case_dir(&case.name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    let result = run_in(case, suite, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn run_in(case: &Case, suite: &Suite, dir: &Path) -> Result<(), String> {
    let model = dir.join(case.model_name.as_deref().unwrap_or("model.toml"));
    let has_model = case.base.is_some() || case.model.is_some() || case.fixture.is_some() || !case.bytes.is_empty();
    if has_model {
        std::fs::write(&model, model_text(case, suite, dir, &model)?).map_err(|e| format!("writing the model: {e}"))?;
    }
    for (name, text) in &case.files {
        let p = dir.join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("{e}"))?;
        }
        std::fs::write(&p, fill(text, dir, &model)).map_err(|e| format!("writing {name}: {e}"))?;
    }
    for s in &case.setup {
        match s {
            Setup::Dir { path } => std::fs::create_dir_all(fill(path, dir, &model)).map_err(|e| format!("{e}"))?,
            Setup::Fifo { path } => {
                if !has_mkfifo() {
                    eprintln!("{}: skipped (no mkfifo)", case.name);
                    return Ok(());
                }
                let st = Command::new("mkfifo").arg(fill(path, dir, &model)).status().map_err(|e| format!("{e}"))?;
                if !st.success() {
                    return Err("mkfifo failed".into());
                }
            }
            Setup::Sparse { path, size } => std::fs::File::create(fill(path, dir, &model))
                .and_then(|f| f.set_len(*size))
                .map_err(|e| format!("sparse file: {e}"))?,
            Setup::Symlink { path, target } => {
                std::os::unix::fs::symlink(fill(target, dir, &model), fill(path, dir, &model))
                    .map_err(|e| format!("symlink: {e}"))?
            }
            Setup::Device { path, node, major, minor } => {
                let st = Command::new("mknod")
                    .args([fill(path, dir, &model), node.clone(), major.to_string(), minor.to_string()])
                    .stderr(Stdio::null())
                    .status();
                if !st.is_ok_and(|s| s.success()) {
                    eprintln!("{}: skipped (no device nodes here)", case.name);
                    return Ok(());
                }
            }
        }
    }
    let before: Vec<(String, Option<Vec<u8>>)> = case
        .unchanged
        .iter()
        .map(|p| {
            let p = fill(p, dir, &model);
            let c = std::fs::read(&p).ok();
            (p, c)
        })
        .collect();
    let args: Vec<String> = case.args.iter().map(|a| fill(a, dir, &model)).collect();
    let run = run_phs(&args, dir, case.close_stdout_after)?;
    let mut problems = Vec::new();
    if run.code != Some(case.exit) {
        problems.push(format!("exit code {:?}, expected {}", run.code, case.exit));
    }
    let both = format!("{}\n{}", run.stderr, run.stdout);
    for f in &case.expect {
        if !both.contains(&fill(f, dir, &model)) {
            problems.push(format!("missing {f:?}"));
        }
    }
    for f in &case.stderr {
        if !run.stderr.contains(&fill(f, dir, &model)) {
            problems.push(format!("missing on stderr {f:?}"));
        }
    }
    for f in &case.stdout {
        if !run.stdout.contains(&fill(f, dir, &model)) {
            problems.push(format!("missing on stdout {f:?}"));
        }
    }
    for f in case.reject.iter().map(String::as_str).chain(ALWAYS_REJECTED.iter().copied()) {
        if both.contains(f) {
            problems.push(format!("must not say {f:?}"));
        }
    }
    if case.quiet && !run.stderr.is_empty() {
        problems.push("stderr must be empty".into());
    }
    if case.dot
        && let Err(e) = check_dot(&run.stdout)
    {
        problems.push(format!("invalid DOT: {e}"));
    }
    for o in &case.output {
        let p = fill(&o.path, dir, &model);
        if let Some(want) = &o.file_type {
            use std::os::unix::fs::FileTypeExt;
            let have = std::fs::symlink_metadata(&p).map(|m| {
                let t = m.file_type();
                match () {
                    _ if t.is_symlink() => "symlink",
                    _ if t.is_char_device() => "char_device",
                    _ if t.is_block_device() => "block_device",
                    _ if t.is_fifo() => "fifo",
                    _ if t.is_file() => "regular",
                    _ => "other",
                }
            });
            if have.as_ref().ok().copied() != Some(want.as_str()) {
                problems.push(format!("{p}: is {have:?}, must be {want}"));
            }
        }
        // a device is not read (a full device reads zeros forever)
        if std::fs::metadata(&p).is_ok_and(|m| !m.is_file()) {
            continue;
        }
        let content = std::fs::read_to_string(&p);
        match (&content, o.exists) {
            (Ok(_), false) => problems.push(format!("{p} must not exist")),
            (Err(e), true) => problems.push(format!("{p}: {e}")),
            _ => {}
        }
        let Ok(text) = content else { continue };
        let lines: Vec<&str> = text.lines().collect();
        if let Some(h) = &o.header_starts
            && !lines.first().is_some_and(|l| l.starts_with(h.as_str()))
        {
            problems.push(format!("{p}: header {:?} does not start with {h:?}", lines.first()));
        }
        let rows = lines.len().saturating_sub(1);
        if let Some(n) = o.min_rows
            && rows < n
        {
            problems.push(format!("{p}: {rows} rows, expected at least {n}"));
        }
        if let Some(limit) = o.last_t_below {
            let t = lines.last().and_then(|l| l.split(',').next()).and_then(|t| t.parse::<f64>().ok());
            match t {
                Some(t) if t < limit => {}
                _ => problems.push(format!("{p}: last t {t:?} is not below {limit}")),
            }
        }
        for f in &o.contains {
            if !text.contains(f.as_str()) {
                problems.push(format!("{p}: missing {f:?}"));
            }
        }
    }
    for (p, c) in before {
        if std::fs::read(&p).ok() != c {
            problems.push(format!("{p} was changed"));
        }
    }
    // no temporary files left behind
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if n.starts_with(".phs-") && n.ends_with(".part") {
                problems.push(format!("temporary file {n} left behind"));
            }
        }
    }
    if problems.is_empty() {
        return Ok(());
    }
    Err(format!(
        "{}\n  --- exit {:?}; stderr:\n{}\n  --- stdout (first 600 chars):\n{}",
        problems.join("\n  "),
        run.code,
        indent(&run.stderr),
        indent(&run.stdout.chars().take(600).collect::<String>())
    ))
}

fn indent(s: &str) -> String {
    s.lines().map(|l| format!("    | {l}")).collect::<Vec<_>>().join("\n")
}

fn suite() -> Suite {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile/cases.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn hostile_inputs() {
    let suite = suite();
    let only = std::env::var("HOSTILE_ONLY").ok();
    let mut names = std::collections::HashSet::new();
    let mut failures = Vec::new();
    let mut known = Vec::new();
    let mut ran = 0;
    for case in &suite.case {
        assert!(names.insert(case.name.as_str()), "two cases are called '{}'", case.name);
        if only.as_deref().is_some_and(|o| !case.name.contains(o)) {
            continue;
        }
        if let Some(why) = &case.known_bug {
            known.push(format!("{}: {why}", case.name));
            continue;
        }
        ran += 1;
        if let Err(e) = run_case(case, &suite) {
            failures.push(format!("[{}] {e}", case.name));
        }
    }
    eprintln!("{ran} hostile cases run, {} known bugs skipped:", known.len());
    for k in &known {
        eprintln!("  known bug: {k}");
    }
    assert!(suite.case.len() >= 120, "the suite has {} cases, fewer than 120", suite.case.len());
    assert!(failures.is_empty(), "{} of {ran} hostile cases failed:\n\n{}", failures.len(), failures.join("\n\n"));
}

#[test]
fn the_dot_checker_rejects_broken_dot() {
    assert!(check_dot("digraph \"m\" {\n  \"a\" -> \"b\";\n}\n").is_ok());
    assert!(check_dot("digraph \"m\" {\n  \"a\\\" -> \"b\";\n}\n").is_err());
    assert!(check_dot("digraph \"m\" {\n  \"a\n\" -> \"b\";\n}\n").is_err());
    assert!(check_dot("digraph \"m\" {\n  \"a\" -> \"b\"\n}\n").is_err());
    assert!(check_dot("digraph \"m\" {\n  \"a\" -> \"b\";\n").is_err());
}
