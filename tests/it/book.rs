//! The book (`book/`) cannot drift from the code:
//!
//! * its figures and generated tables are what `examples/book_figures.rs` produces today, and
//!   the claims its prose makes about them hold;
//! * every `{{#include}}` resolves (files, anchors, and the line ranges of the golden error
//!   file land on whole messages);
//! * every Rust block is an included example or part of a chapter doctested by `src/lib.rs`;
//! * every TOML block is an included model file that parses, compiles and simulates with an
//!   exact energy balance (the deliberately broken ones under `models/broken/` must fail);
//! * the examples the book includes make the claims the book says they make.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use phs::model::Model;
use phs::solvers::{Method, assert_power_balance, simulate};

use phs_book as book_figures;
#[path = "../../examples/book_first_model.rs"]
#[allow(dead_code)]
mod book_first_model;
#[path = "../../examples/book_paper.rs"]
#[allow(dead_code)]
mod book_paper;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn src() -> PathBuf {
    root().join("book/src")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Every Markdown file the author writes (not the generated ones).
fn chapters() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                // included tables: generated/ (rewritten and compared by the tests) and measured/
                // (release runs: timings from the benchmarks and `examples/scale.rs`, which are
                // machine-dependent, and the accuracy table of a release-only test)
                if p.file_name().is_some_and(|n| n != "generated" && n != "measured") {
                    walk(&p, out);
                }
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut v = Vec::new();
    walk(&src(), &mut v);
    v.sort();
    v
}

/// A fenced code block: its info string, its lines, and the line after the closing fence.
struct Block {
    lang: String,
    body: Vec<String>,
    after: Option<String>,
}

fn blocks(text: &str) -> Vec<Block> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if let Some(info) = lines[i].trim_start().strip_prefix("```") {
            let mut body = Vec::new();
            i += 1;
            while i < lines.len() && !lines[i].trim_start().starts_with("```") {
                body.push(lines[i].to_owned());
                i += 1;
            }
            out.push(Block { lang: info.trim().to_owned(), body, after: lines.get(i + 1).map(|s| (*s).to_owned()) });
        }
        i += 1;
    }
    out
}

/// `{{#include PATH}}` directives: (path, the part after the first ':' if any).
fn includes(text: &str) -> Vec<(String, Option<String>)> {
    let mut v = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("{{#include ") {
        let tail = &rest[k + "{{#include ".len()..];
        let end = tail.find("}}").expect("unclosed include");
        let arg = tail[..end].trim();
        match arg.split_once(':') {
            Some((p, a)) => v.push((p.to_owned(), Some(a.to_owned()))),
            None => v.push((arg.to_owned(), None)),
        }
        rest = &tail[end..];
    }
    v
}

#[test]
fn summary_lists_every_chapter_and_no_stub() {
    let summary = read(&src().join("SUMMARY.md"));
    let mut listed = BTreeSet::new();
    for line in summary.lines().filter(|l| l.contains("](")) {
        let (title, rest) = line.split_once("](").expect("a link");
        let title = &title[title.rfind('[').expect("a link's text") + 1..];
        let target = &rest[..rest.find(')').expect("a link")];
        assert!(src().join(target).is_file(), "SUMMARY.md lists {target}, which does not exist");
        // the sidebar and the page call a chapter the same
        let heading = read(&src().join(target)).lines().next().unwrap_or_default().trim_start_matches("# ").to_owned();
        assert_eq!(heading, title, "{target}: its heading is not its title in SUMMARY.md");
        listed.insert(src().join(target));
    }
    for ch in chapters() {
        if ch.ends_with("SUMMARY.md") {
            continue;
        }
        assert!(listed.contains(&ch), "{} is not in SUMMARY.md", ch.display());
        let text = read(&ch);
        for stub in ["TODO", "TBD", "FIXME", "placeholder", "coming soon"] {
            assert!(
                !text.contains(stub),
                "{} contains '{stub}': leave a chapter out rather than stub it",
                ch.display()
            );
        }
        assert!(text.lines().filter(|l| !l.trim().is_empty()).count() > 10, "{} is a stub", ch.display());
    }
}

#[test]
fn every_include_resolves() {
    let golden = read(&root().join("phs-model/tests/golden/model_errors.txt"));
    let golden: Vec<&str> = golden.lines().collect();
    for ch in chapters() {
        let text = read(&ch);
        let dir = ch.parent().unwrap();
        for (path, arg) in includes(&text) {
            let file = dir.join(&path);
            assert!(file.is_file(), "{}: include {path}: no such file", ch.display());
            let Some(arg) = arg else { continue };
            if let Some((a, b)) = arg.split_once(':') {
                // a line range: only for the golden file of error messages, and only on whole
                // messages, named in a `<!-- golden: NAME -->` comment right after the block
                assert!(
                    path.ends_with("phs-model/tests/golden/model_errors.txt"),
                    "{}: line range into {path}",
                    ch.display()
                );
                let (a, b): (usize, usize) = (a.parse().unwrap(), b.parse().unwrap());
                let header = golden[a - 2];
                let name = header.strip_prefix("=== ").unwrap_or_else(|| {
                    panic!(
                        "{}: lines {a}:{b} of the golden file do not start a message (line {} is '{header}'); \
                         the golden file changed: run `python3 .ci/book_golden_ranges.py`",
                        ch.display(),
                        a - 1
                    )
                });
                assert!(
                    golden[b].is_empty() && !golden[a - 1..b].iter().any(|l| l.starts_with("===")),
                    "{}: lines {a}:{b} are not one whole message ({name})",
                    ch.display()
                );
                let marker = format!("{{{{#include {path}:{arg}}}}}");
                let block = blocks(&text).into_iter().find(|bl| bl.body.iter().any(|l| l.trim() == marker)).unwrap();
                assert_eq!(
                    block.after.as_deref(),
                    Some(format!("<!-- golden: {name} -->").as_str()),
                    "{}: lines {a}:{b}",
                    ch.display()
                );
            } else {
                let src = read(&file);
                for tag in [format!("ANCHOR: {arg}"), format!("ANCHOR_END: {arg}")] {
                    assert!(src.contains(&tag), "{}: {path} has no '{tag}'", ch.display());
                }
            }
        }
    }
}

#[test]
fn rust_blocks_are_included_examples_or_doctested() {
    let lib = read(&root().join("src/lib.rs"));
    for ch in chapters() {
        let name = ch.strip_prefix(root()).unwrap().to_string_lossy().into_owned();
        let doctested = lib.contains(&format!("include_str!(\"../{name}\")"));
        for b in blocks(&read(&ch)) {
            assert!(!b.lang.is_empty(), "{name}: a code block without a language");
            if !b.lang.starts_with("rust") {
                continue;
            }
            let included = match b.body.as_slice() {
                [one] => includes(one)
                    .iter()
                    // compiled code: an example, or the book's own generator
                    .any(|(p, a)| {
                        (p.starts_with("../../examples/") || p.starts_with("../../phs-book/src/"))
                            && p.ends_with(".rs")
                            && a.is_some()
                    }),
                _ => false,
            };
            if included {
                assert!(!doctested, "{name}: an include inside a doctested chapter would not compile as a doctest");
            } else {
                assert!(doctested, "{name}: an inline Rust block in a chapter that src/lib.rs does not doctest");
            }
        }
    }
}

#[test]
fn python_blocks_are_tested_listings() {
    for ch in chapters() {
        let name = ch.strip_prefix(root()).unwrap().to_string_lossy().into_owned();
        for b in blocks(&read(&ch)) {
            if b.lang != "python" {
                continue;
            }
            // a listing of the pytest suite (run against the wheel by .ci/run) or an example script
            let [one] = b.body.as_slice() else { panic!("{name}: an inline Python block; include a tested listing") };
            let inc = includes(one);
            let [(path, Some(anchor))] = inc.as_slice() else {
                panic!("{name}: a Python block that is not one anchored include")
            };
            assert!(
                (path.starts_with("../../phs-python/tests/") || path.starts_with("../../examples/python/"))
                    && path.ends_with(".py"),
                "{name}: {path} is not a tested Python file"
            );
            let src = read(&ch.parent().unwrap().join(path));
            assert!(src.contains(&format!("ANCHOR: {anchor}")), "{name}: {path} has no anchor {anchor}");
        }
    }
}

#[test]
fn toml_blocks_are_tested_model_files() {
    let mut files = BTreeSet::new();
    for ch in chapters() {
        for b in blocks(&read(&ch)) {
            if b.lang != "toml" {
                continue;
            }
            let [one] = b.body.as_slice() else {
                panic!("{}: an inline TOML block; include a model file", ch.display())
            };
            let inc = includes(one);
            let [(path, None)] = inc.as_slice() else {
                panic!("{}: a TOML block that is not one include", ch.display())
            };
            let file = std::fs::canonicalize(ch.parent().unwrap().join(path)).unwrap();
            assert!(
                file.starts_with(root().join("examples/models")) || file.starts_with(root().join("book/src/models")),
                "{}: {path} is not a model file of examples/models or book/src/models",
                ch.display()
            );
            files.insert(file);
        }
    }
    assert!(files.len() >= 5, "{files:?}");
    for file in files {
        let model = Model::from_file(&file).unwrap_or_else(|d| panic!("{d}"));
        if file.components().any(|c| c.as_os_str() == "broken") {
            assert!(model.compile().is_err(), "{} is meant to fail to compile", file.display());
            continue;
        }
        let sys = model.compile().unwrap_or_else(|d| panic!("{d}"));
        let opts = model.simulation_options().unwrap_or_else(|d| panic!("{d}"));
        let run = simulate(&sys, &sys.initial_state(), opts).unwrap_or_else(|f| panic!("{}: {f}", file.display()));
        assert_eq!(opts.method, Method::DiscreteGradient, "{}", file.display());
        assert!(run.stats.steps > 0);
        assert_power_balance(&run, 1e-12);
    }
}

#[test]
fn every_image_exists() {
    for ch in chapters() {
        let text = read(&ch);
        // an image is one line, `![alt](target)`; a `vec![` in a listing is not one
        for part in text.split("![").skip(1).map(|p| p.lines().next().unwrap_or_default()) {
            let Some(k) = part.find("](") else { continue };
            let Some(end) = part[k + 2..].find(')') else { continue };
            let target = &part[k + 2..k + 2 + end];
            let file = ch.parent().unwrap().join(target);
            assert!(file.is_file(), "{}: image {target} missing", ch.display());
            assert!(target.ends_with(".svg"), "{}: {target}: figures are SVG from book_figures", ch.display());
        }
    }
}

#[test]
fn trace_columns_reference_is_the_trace_docs() {
    let committed = read(&src().join("generated/trace_columns.md"));
    assert_eq!(
        committed,
        book_figures::trace_columns_doc().unwrap(),
        "the docs of phs_solvers::Trace changed: regenerate with \
         `cargo run --release --example book_figures -- book/src`"
    );
}

/// Regenerates every figure and table into a temporary directory and compares them with the
/// committed ones, then checks the claims the prose makes about them and the figures' axes.
#[test]
fn figures_and_tables_are_what_the_generator_produces() {
    let tmp = tempfile::tempdir().unwrap();
    let claims = book_figures::generate(tmp.path()).unwrap();
    for sub in ["figures", "generated"] {
        let names = |d: &Path| -> BTreeSet<String> {
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect()
        };
        let (fresh, committed) = (tmp.path().join(sub), src().join(sub));
        assert_eq!(names(&fresh), names(&committed), "book/src/{sub}: files added or removed");
        for n in names(&fresh) {
            let (a, b) = (std::fs::read(fresh.join(&n)).unwrap(), std::fs::read(committed.join(&n)).unwrap());
            assert!(
                a == b,
                "book/src/{sub}/{n} is not what the generator produces today: rerun \
                 `cargo run --release --example book_figures -- book/src` and review the diff"
            );
        }
    }
    check_claims(&claims);
    // every plotted figure is legible: two or more distinct ticks per axis, no `-0`
    let mut illegible = Vec::new();
    for e in std::fs::read_dir(src().join("figures")).unwrap() {
        let path = e.unwrap().path();
        let problems = phs_draw::plot::lint(&read(&path));
        illegible.extend(problems.into_iter().map(|p| format!("{}: {p}", path.display())));
    }
    assert!(illegible.is_empty(), "figures with unreadable axes:\n{}", illegible.join("\n"));
}

fn check_claims(c: &book_figures::Claims) {
    // why_port_hamiltonian.md: Euler creates energy, RK4 leaks it, the discrete gradient keeps it
    assert!(c.euler_energy_ratio > 100.0, "{c:?}");
    assert!(c.rk4_relative_drift < -1e-8, "{c:?}");
    assert!(c.dg_max_relative_drift < 1e-13, "{c:?}");
    // integrators.md, orders: observed = nominal
    assert_eq!(c.orders.len(), 7);
    for &(m, nominal, observed) in &c.orders {
        assert!((observed - f64::from(nominal)).abs() < 0.1, "{m}: {observed}");
    }
    // integrators.md, switched law: the discrete gradient keeps its order 2, the fourth-order
    // methods fall to between 2 and 3
    assert_eq!(c.switched_orders.len(), 4);
    assert!(c.switched_dg_residual < 1e-13, "the DG balances across the kink: {}", c.switched_dg_residual);
    for &(m, _, observed) in &c.switched_orders {
        match m {
            Method::DiscreteGradient => assert!((observed - 2.0).abs() < 0.1, "{m}: {observed}"),
            _ => assert!((1.8..3.0).contains(&observed), "{m}: {observed}"),
        }
    }
    // integrators.md, residuals
    for &(system, m, r) in &c.residuals {
        let quadratic = matches!(system, "lossless oscillator" | "driven RLC");
        match m {
            Method::DiscreteGradient | Method::DiscreteGradient4 => assert!(r < 1e-13, "{system} {m}: {r}"),
            Method::Midpoint | Method::Gauss2 if quadratic => assert!(r < 1e-13, "{system} {m}: {r}"),
            Method::Midpoint | Method::Gauss2 => assert!(r > 1e-11, "{system} {m}: {r}"),
            Method::Gauss3 => assert!(r < 1e-13, "{system} {m}: {r}"),
            Method::Rk4 | Method::Euler => assert!(r > 1e-13, "{system} {m}: {r}"),
        }
    }
    // integrators.md, long run: bounded for the symplectic methods, growing for RK4, none for DG
    for &(m, first, second, last) in &c.long_run {
        match m {
            Method::DiscreteGradient => assert!(first.max(second) < 1e-10, "{m}: {first} {second}"),
            Method::Midpoint | Method::Gauss2 => assert!(second < 1.1 * first && first > 1e-8, "{m}: {first} {second}"),
            Method::Rk4 => assert!(second > 1.5 * first && last < 0.0, "{m}: {first} {second} {last}"),
            _ => panic!("unexpected method {m}"),
        }
    }
    // paper.md: the order of the limits, the limits hold, the loop is lossless
    assert!(c.limits_first.0 < c.limits_first.1, "{c:?}");
    let (e, p, drift) = c.scenario_a;
    assert!(e <= 6.0 * (1.0 + 1e-9) && e > 6.0 * (1.0 - 1e-9), "E_tot reaches E_max: {e}");
    assert!(p <= 4.0 * (1.0 + 1e-9) && p > 4.0 * (1.0 - 1e-9), "P_c reaches P_cmax: {p}");
    assert!(drift < 1e-12 * 6.0, "{drift}");
    // paper.md, decision 7: with the damper's energy lost the tank runs down to ε, the target
    // is not reached
    assert!(c.damper_lost.0 <= 0.01 + 1e-6 && c.damper_lost.1.abs() > 0.1, "{:?}", c.damper_lost);
    // signals.md: sampled delivers P_c + F²T/2m, continuous meets the limit
    let mut last_excess = 0.0;
    for &(rate, delivered, excess, estimate) in &c.sampled {
        match rate {
            None => assert!(delivered <= 4.0 * (1.0 + 1e-9), "{delivered}"),
            Some(_) => {
                assert!(delivered > 4.0, "{rate:?}: {delivered}");
                assert!((excess - estimate).abs() <= 1e-3 * estimate, "{rate:?}: {excess} vs {estimate}");
                assert!(excess > last_excess, "the excess grows with the sample period");
                last_excess = excess;
            }
        }
    }
    // parts.md: the part's output column is its inner signal; both runs settle on the target
    let (q, gap, q_stiff) = c.parts;
    assert_eq!(gap, 0.0, "ctrl.F_c differs from ctrl.law.F");
    assert!((q - 1.0).abs() < 1e-2 && (q_stiff - 1.0).abs() < 1e-2, "{:?}", c.parts);
    // experiments.md: exp1, the tank holds E_max and P_cmax, the constant controller exceeds
    // them (more than twice and four times) and tracks tighter; head: a third of the work,
    // less than half the peak force, a tenth of the HIC
    let m = |s: phs_scenarios::energy_tank::Scenario, name: &str| {
        c.experiments.iter().find(|e| e.0 == s && e.1 == name).map(|e| (e.2, e.3)).unwrap()
    };
    use phs_scenarios::energy_tank::Scenario::{Exp1, Head};
    let (e_t, e_c) = m(Exp1, "max_E_tot");
    assert!(e_t <= 0.05 * (1.0 + 1e-9) && e_c > 2.0 * 0.05, "{e_t} {e_c}");
    let (p_t, p_c) = m(Exp1, "max_P_c");
    assert!(p_t <= 0.1 * (1.0 + 1e-9) && p_c > 4.0 * 0.1, "{p_t} {p_c}");
    let (x_t, x_c) = m(Exp1, "max_tracking_error");
    assert!(x_t > 2.0 * x_c && x_t < 3.0 * x_c, "{x_t} {x_c}");
    // experiments.md, exp2: against the obstacle the tank holds both limits, the constant
    // controller passes them
    use phs_scenarios::energy_tank::Scenario::Exp2;
    let (e_t, e_c) = m(Exp2, "max_E_tot");
    assert!(e_t <= 0.075 * (1.0 + 1e-9) && e_c > 1.5 * 0.075, "{e_t} {e_c}");
    let (p_t, p_c) = m(Exp2, "max_P_c");
    assert!(p_t <= 0.15 * (1.0 + 1e-9) && p_c > 3.0 * 0.15, "{p_t} {p_c}");
    let (o_t, o_c) = m(Exp2, "energy_into_obstacle");
    let (f_t, f_c) = m(Exp2, "peak_contact_force");
    let (h_t, h_c) = m(Exp2, "energy_from_human");
    assert!(o_t < 0.5 * o_c && f_t < f_c && h_t > h_c, "{o_t} {o_c} {f_t} {f_c} {h_t} {h_c}");
    let (w_t, w_c) = m(Head, "work_on_head");
    assert!(w_t < 0.4 * w_c && w_t > 0.25 * w_c, "{w_t} {w_c}");
    let (f_t, f_c) = m(Head, "peak_contact_force");
    assert!(f_t < 0.5 * f_c, "{f_t} {f_c}");
    let (h_t, h_c) = m(Head, "HIC15");
    assert!(h_t < 0.12 * h_c && h_t > 0.08 * h_c, "{h_t} {h_c}");
    // sweeps.md: a header and six runs; the two shards concatenated are the whole table
    assert_eq!(c.sweep, (7, true));
    // porting.md: the tank gave copper + friction + stored (nothing, at rest), the copper losses
    // dominate, both limits bind (and hold), the rotor reaches its target
    let d = c.dc_motor;
    assert!((d.given - d.copper - d.friction - d.stored).abs() < 1e-12, "{d:?}");
    assert!(d.copper > d.friction && d.copper > 0.5 * d.given, "{d:?}");
    let binds = |v: f64, limit: f64| (v - limit).abs() <= 1e-9 * limit;
    assert!(binds(d.max_e_tot, 0.05) && binds(d.max_p_c, 0.1), "both limits bind: {d:?}");
    assert!(d.stored.abs() < 1e-12, "at rest at the end: {d:?}");
    assert!((d.theta_end - 1.0).abs() < 1e-2, "{d:?}");
    // first_model.md: the step response has the closed form's peak, its time and its end,
    // and the force's energy is what is stored plus what the damper took
    let f = c.first_model;
    assert!((f.peak.0 - f.peak_exact.0).abs() < 1e-4 * f.peak_exact.0, "{f:?}");
    assert!((f.peak.1 - f.peak_exact.1).abs() <= 1e-3, "{f:?}");
    assert!((f.final_q.0 - f.final_q.1).abs() < 1e-4 * f.final_q.1, "{f:?}");
    assert!((f.supplied - f.stored - f.dissipated).abs() < 1e-12, "{f:?}");
    // teaching.md: the pendulum keeps H, the chain and the hardening spring lose energy, the
    // circuit starts empty and is filled
    assert_eq!(c.teaching.len(), 4);
    for &(file, h0, h_end, dev) in &c.teaching {
        match file {
            f if f.ends_with("pendulum.toml") => assert!(dev < 1e-12 * h0, "{file}: {dev}"),
            f if f.ends_with("series_rlc.toml") => assert!(h0 == 0.0 && dev > 0.0, "{file}: {h0} {dev}"),
            _ => assert!(h_end < h0, "{file}: {h0} → {h_end}"),
        }
    }
}

#[test]
fn the_first_model_as_a_file_and_in_rust_agree() {
    let (m_rust, run_rust) = book_first_model::run_rust().unwrap();
    let (m_file, run_file) = book_first_model::run_file().unwrap();
    assert_eq!(m_rust, m_file);
    assert_eq!(run_rust.trace, run_file.trace);
}

#[test]
fn the_paper_part_makes_the_claims_of_the_chapter() {
    let (_, f) = book_paper::scenario_a().unwrap();
    assert!(f.power_limit_first < f.energy_limit_first, "{f:?}");
    assert!(f.max_e_tot <= 6.0 * (1.0 + 1e-9), "{f:?}");
    assert!(f.max_p_c <= 4.0 * (1.0 + 1e-9), "{f:?}");
    assert!(f.final_error < 1e-6, "{f:?}");
    assert!(f.energy_drift < 1e-12 * 6.0, "{f:?}");
}

/// The model-file reference lists every integrator the parser accepts (a new one is easy to
/// forget in a hand-written table).
#[test]
fn the_model_format_lists_every_integrator() {
    let text = read(&src().join("reference/model_format.md"));
    let row = text.lines().find(|l| l.starts_with("| `integrator` |")).expect("the integrator row");
    for name in Method::NAMES {
        assert!(row.contains(&format!("`{name}`")) || row.contains(&format!("\"{name}\"")), "{name} missing: {row}");
    }
}
