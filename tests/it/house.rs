//! The house rules of ARCHITECTURE.md, checked over the sources: no library file over 600
//! lines, no `too_many_arguments` allowance, and no import loop between the files of a crate
//! except the composite's own recursion (phs-core's `element`, `graph` and `direct`).

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

const CRATES: [&str; 13] = [
    "src",
    "phs-core/src",
    "phs-elements/src",
    "phs-solvers/src",
    "phs-model/src",
    "phs-draw/src",
    "phs-cli/src",
    "phs-scenarios/src",
    "phs-testkit/src",
    "phs-book/src",
    "phs-runtime/src",
    "phs-capi/src",
    "phs-python/src",
];

/// The one loop ARCHITECTURE.md allows: a subsystem is an element holding a graph.
const ALLOWED_LOOP: (&str, [&str; 3]) = ("phs-core/src", ["direct", "element", "graph"]);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `a/b/mod.rs` → `a::b`, `a/c.rs` → `a::c`, `lib.rs` → `crate`.
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    let parts: Vec<&str> = parts.iter().map(String::as_str).filter(|p| *p != "mod").collect();
    if parts == ["lib"] || parts == ["main"] { "crate".to_owned() } else { parts.join("::") }
}

/// The code of a file without its unit tests and comment lines.
fn code(text: &str) -> String {
    let text = text.find("#[cfg(test)]").map_or(text, |i| &text[..i]);
    text.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n")
}

/// The module paths after `prefix` (`crate::a::b::Item` → `["a", "b", "Item"]`).
fn paths_after<'a>(code: &'a str, prefix: &str) -> Vec<Vec<&'a str>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).unwrap_or(rest.len());
        out.push(rest[..end].split("::").filter(|s| !s.is_empty()).collect());
    }
    out
}

/// The longest prefix of `parts` that names a module of the crate.
fn target(modules: &BTreeSet<String>, parts: &[&str]) -> Option<String> {
    (1..=parts.len()).rev().map(|k| parts[..k].join("::")).find(|m| modules.contains(m))
}

fn edges(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let texts: BTreeMap<String, String> =
        files.iter().map(|f| (module_of(src, f), code(&fs::read_to_string(f).unwrap()))).collect();
    let modules: BTreeSet<String> = texts.keys().cloned().collect();
    let mut edges = BTreeMap::new();
    for (m, text) in &texts {
        let parent: Vec<&str> = m.split("::").collect();
        let parent = &parent[..parent.len() - 1];
        let mut to = BTreeSet::new();
        for p in paths_after(text, "crate::") {
            to.extend(target(&modules, &p));
        }
        for p in paths_after(text, "super::") {
            let full: Vec<&str> = parent.iter().copied().chain(p).collect();
            to.extend(target(&modules, &full).or_else(|| Some(parent.join("::")).filter(|s| modules.contains(s))));
        }
        to.remove(m);
        to.remove("crate");
        edges.insert(m.clone(), to);
    }
    edges
}

/// The strongly connected components with more than one module (Tarjan).
fn loops(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<BTreeSet<String>> {
    struct T<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        found: Vec<BTreeSet<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        for w in &t.edges[v] {
            let w = w.as_str();
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                t.low.entry(v).and_modify(|l| *l = (*l).min(lw));
            } else if t.stack.contains(&w) {
                let iw = t.index[w];
                t.low.entry(v).and_modify(|l| *l = (*l).min(iw));
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = BTreeSet::new();
            while let Some(w) = t.stack.pop() {
                comp.insert(w.to_owned());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                t.found.push(comp);
            }
        }
    }
    let mut t = T { edges, index: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), found: Vec::new() };
    for v in edges.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.found
}

#[test]
fn no_import_loop_but_the_composite() {
    for krate in CRATES {
        let found = loops(&edges(&root().join(krate)));
        let allowed: BTreeSet<String> = ALLOWED_LOOP.1.iter().map(|s| (*s).to_owned()).collect();
        if krate == ALLOWED_LOOP.0 {
            // the reader of the sources sees the composite's recursion, so it reads imports at all
            assert!(found.contains(&allowed), "{krate}: the composite's loop {allowed:?} not found in {found:?}");
        }
        for comp in found {
            assert!(
                krate == ALLOWED_LOOP.0 && comp == allowed,
                "{krate}: the files {comp:?} import each other in a loop"
            );
        }
    }
}

#[test]
fn the_loop_finder_finds_a_loop() {
    let e: BTreeMap<String, BTreeSet<String>> = [("a", "b"), ("b", "c"), ("c", "a"), ("d", "a")]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), BTreeSet::from([v.to_owned()])))
        .collect();
    assert_eq!(loops(&e), vec![BTreeSet::from(["a".to_owned(), "b".to_owned(), "c".to_owned()])]);
}

#[test]
fn library_files_are_short_and_take_few_arguments() {
    for krate in CRATES {
        let mut files = Vec::new();
        rust_files(&root().join(krate), &mut files);
        for f in files {
            let text = fs::read_to_string(&f).unwrap();
            let lines = text.lines().count();
            assert!(lines <= 600, "{} has {lines} lines (at most 600)", f.display());
            assert!(!text.contains("too_many_arguments"), "{} allows too_many_arguments", f.display());
        }
    }
}
