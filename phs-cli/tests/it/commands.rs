//! The `phs` command, run as a user would (the real binary), and in-process.

use std::path::PathBuf;
use std::process::Command;

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/models")
}

fn phs(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_phs")).args(args).output().expect("the phs binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("phs-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn check_prints_the_compiled_system() {
    let m = models().join("mass_spring_damper.toml");
    let (code, out, err) = phs(&["check", m.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for needle in ["2 states", "mass.p", "spring.q", "dmass.p/dt", "force.e", "J at x0", "-1.0000", "R at x0", "ok"] {
        assert!(out.contains(needle), "check output lacks '{needle}':\n{out}");
    }
}

#[test]
fn check_shows_symbolic_coefficients_of_modulated_elements() {
    let m = models().join("energy_tank_a.toml");
    let (code, out, _) = phs(&["check", m.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(out.contains("ctrl.driver.u"), "the MTF ratio appears as a signal:\n{out}");
}

#[test]
fn simulate_writes_the_trace_and_a_plot() {
    let m = models().join("dc_motor.toml");
    let csv = std::env::temp_dir().join(format!("phs-cli-trace-{}.csv", std::process::id()));
    let svg = csv.with_extension("svg");
    let (code, _, err) = phs(&[
        "simulate",
        m.to_str().unwrap(),
        "--t-end",
        "0.5",
        "--integrator",
        "gauss2",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--columns",
        "rotor.p,H,supplied",
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().next().unwrap(), "t,rotor.p,H,supplied");
    assert_eq!(text.lines().count(), 502);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("rotor.p"));
    // the trace goes to stdout without --out
    let (code, out, _) = phs(&["simulate", m.to_str().unwrap(), "--t-end", "0.01", "--columns", "H"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("t,H\n0.0,0.0\n"), "{out}"); // zeros without sign, as floats
}

#[test]
fn audit_passes_for_the_discrete_gradient_and_fails_for_euler() {
    let m = models().join("energy_tank_a.toml");
    let (code, out, err) = phs(&["audit", m.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("verdict: balanced and passive") && out.contains("ctrl.mtf"), "{out}");
    let osc = models().join("hardening_spring.toml");
    let (code, out, err) = phs(&["audit", osc.to_str().unwrap(), "--integrator", "euler", "--t-end", "2"]);
    assert_eq!(code, 1, "a failed audit exits with 1:\n{out}\n{err}");
    assert!(out.contains("NOT") && err.contains("the audit failed"), "{out}\n{err}");
}

#[test]
fn graph_writes_dot_with_bonds_junctions_and_dashed_links() {
    let model = tmp("lever.toml", include_str!("../fixtures/commands_graph_dot.toml"));
    let (code, out, err) = phs(&["graph", model.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("digraph"), "{out}");
    assert!(out.contains("\"a\" [label=\"1\"]"), "{out}");
    assert!(out.contains("\"lever\" [label=\"MTF: lever\"]"), "{out}");
    // the mass is in integral causality: the stroke at its end, with the half arrow
    assert!(out.contains("\"a\" -> \"mass\" [dir=both, arrowhead=teelvee, arrowtail=none]"), "{out}");
    assert!(out.contains("\"arm\" -> \"lever\" [style=dashed, arrowhead=normal, label=\"value → ratio\"]"), "{out}");
    // an --out ending in .svg is drawn as SVG, without Graphviz
    let svg = model.with_extension("svg");
    let (code, _, err) = phs(&["graph", model.to_str().unwrap(), "--out", svg.to_str().unwrap(), "--numbers"]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.starts_with("<?xml") && svg.contains(">MTF: lever</text>") && svg.contains("class=\"causal-stroke\""));
    let (code, out, err) = phs(&["graph", model.to_str().unwrap(), "--format", "svg"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("<svg") && out.contains(r#"class="signal""#), "{out}");
    // and it compiles: the lever is a valid model
    let (code, _, err) = phs(&["check", model.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn invalid_models_and_bad_usage_exit_with_2_and_say_where() {
    let bad = tmp("bad.toml", "[[element]]\nname = \"s\"\ntype = \"sprng\"\n");
    let (code, _, err) = phs(&["check", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.toml:3:8") && err.contains("did you mean 'spring'?"), "{err}");
    let m = models().join("dc_motor.toml");
    let (code, _, err) = phs(&["simulate", m.to_str().unwrap(), "--columns", "rotr.p"]);
    assert_eq!(code, 2);
    assert!(err.contains("no column 'rotr.p'") && err.contains("did you mean 'rotor.p'"), "{err}");
    let (code, _, err) = phs(&["simulate", m.to_str().unwrap(), "--integrator", "rk45"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown integrator 'rk45'"), "{err}");
    let (code, _, err) = phs(&["frobnicate"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = phs(&["check", "/nonexistent/model.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read the file"), "{err}");
}

#[test]
fn help_is_complete() {
    let (code, out, _) = phs(&["--help"]);
    assert_eq!(code, 0);
    for needle in ["check", "simulate", "audit", "graph", "Exit codes: 0 success; 1", "2 bad usage"] {
        assert!(out.contains(needle), "--help lacks '{needle}':\n{out}");
    }
    for sub in ["check", "simulate", "audit", "graph"] {
        let (code, out, _) = phs(&[sub, "--help"]);
        assert_eq!(code, 0);
        assert!(out.contains("<MODEL>"), "{sub} --help:\n{out}");
    }
    let (_, out, _) = phs(&["simulate", "--help"]);
    for flag in ["--t-end", "--dt", "--integrator", "--mode", "--rate", "--out", "--plot", "--columns"] {
        assert!(out.contains(flag), "simulate --help lacks {flag}");
    }
}

#[test]
fn in_process_run_reports_the_same() {
    let m = models().join("series_rlc.toml");
    let mut out = Vec::new();
    phs_cli::run(["phs".to_owned(), "check".to_owned(), m.display().to_string()], &mut out).unwrap();
    assert!(String::from_utf8(out).unwrap().contains("inductor.p"));
    let e = phs_cli::run(["phs".to_owned(), "check".to_owned(), "/nonexistent.toml".to_owned()], &mut Vec::new())
        .unwrap_err();
    assert_eq!(e.code(), phs_cli::EXIT_INVALID);
}

#[test]
fn simulate_uses_the_columns_of_the_model_file() {
    let text = std::fs::read_to_string(models().join("mass_spring_damper.toml")).unwrap();
    let text = text.replace("t_end = 2.0", "t_end = 0.01\ncolumns = [\"spring.q\", \"H\"]");
    let m = tmp("cols.toml", &text);
    let (code, out, err) = phs(&["simulate", m.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("t,spring.q,H\n"), "{out}");
}

/// `--integrator` and `--mode` are parsed by the names model files use (`Method::NAMES`,
/// `SignalMode::NAMES`): every name is accepted, `--help` lists them, and a misspelling gets
/// the list and a "did you mean".
#[test]
fn integrator_and_mode_flags_take_the_model_files_names() {
    use phs_solvers::{Method, SignalMode};
    let m = models().join("mass_spring_damper.toml");
    let m = m.to_str().unwrap();
    for name in Method::NAMES {
        let (code, out, err) = phs(&["check", m, "--integrator", name]);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(out.contains(&format!("simulation: {name} with")), "{out}");
    }
    for name in SignalMode::NAMES {
        let (code, _, err) = phs(&["check", m, "--mode", name]);
        assert_eq!(code, 0, "{name}: {err}");
    }
    let (_, help, _) = phs(&["simulate", "--help"]);
    assert!(help.contains(&format!("[possible values: {}]", Method::NAMES.join(", "))), "{help}");
    assert!(help.contains("[possible values: continuous, sampled]"), "{help}");
    let (code, _, err) = phs(&["check", m, "--mode", "sampld"]);
    assert_eq!(code, 2);
    assert!(
        err.contains(
            "--mode sampld: unknown mode 'sampld'; expected one of: continuous, sampled (did you mean 'sampled'?)"
        ),
        "{err}"
    );
    let (code, _, err) = phs(&["check", m, "--integrator", "Gauss2"]);
    assert_eq!(code, 2);
    assert!(err.contains(&Method::NAMES.join(", ")) && err.contains("did you mean 'gauss2'"), "{err}");
}

#[test]
fn newtons_iteration_limit_is_an_option_of_the_file_and_the_command_line() {
    let m = models().join("hardening_spring.toml");
    let m = m.to_str().unwrap();
    // one iteration cannot solve a long step of the quartic spring; the default (50) can
    let (code, _, err) = phs(&["simulate", m, "--dt", "0.5", "--t-end", "1", "--max-iterations", "1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("after 1 iteration ("), "{err}");
    let (code, _, err) = phs(&["simulate", m, "--dt", "0.5", "--t-end", "1"]);
    assert_eq!(code, 0, "{err}");
    // the file's `max_iterations`, which the flag overrides
    let text = std::fs::read_to_string(m).unwrap().replace("[simulation]", "[simulation]\nmax_iterations = 1");
    let limited = tmp("limited.toml", &text);
    let limited = limited.to_str().unwrap();
    let (code, _, err) = phs(&["simulate", limited, "--dt", "0.5", "--t-end", "1"]);
    assert!(code == 1 && err.contains("after 1 iteration ("), "{err}");
    let (code, _, err) = phs(&["simulate", limited, "--dt", "0.5", "--t-end", "1", "--max-iterations", "50"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = phs(&["simulate", m, "--max-iterations", "0"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_fifo_given_as_out_is_written_as_a_stream_and_stays_a_fifo() {
    use std::os::unix::fs::FileTypeExt;
    let dir = std::env::temp_dir().join(format!("phs-cli-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("rows");
    let _ = std::fs::remove_file(&fifo);
    if !Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
        eprintln!("skipped: no mkfifo");
        return;
    }
    // the reader a FIFO needs, in a thread of its own
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(&fifo).unwrap())
    };
    let m = models().join("mass_spring_damper.toml");
    let (code, _, err) = phs(&["simulate", m.to_str().unwrap(), "--t-end", "0.1", "--out", fifo.to_str().unwrap()]);
    // a run that never opened the FIFO leaves the reader waiting: open it once without
    // blocking (O_NONBLOCK; it fails at once when the reader is gone), so the test cannot hang
    {
        use std::os::unix::fs::OpenOptionsExt;
        let _ = std::fs::OpenOptions::new().write(true).custom_flags(0o4000).open(&fifo);
    }
    assert_eq!(code, 0, "{err}");
    let text = reader.join().unwrap();
    assert!(text.starts_with("t,mass.p") && text.lines().count() > 10, "{text}");
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO is still a FIFO");
    let _ = std::fs::remove_dir_all(&dir);
}
