//! `phs generate`: the module it writes compiles with rustc alone (no crate, no dependency)
//! and steps the model as the library's discrete gradient does, its ledger balanced.

use std::path::{Path, PathBuf};
use std::process::Command;

use phs_solvers::{Method, SimulationOptions, simulate};

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models")
}

/// Generates `model`, compiles it with a `main` that takes `steps` steps with the inputs `u`
/// (a Rust expression of the step's midpoint `t`) and prints the state and the ledger's worst
/// step and balance, and returns those lines.
fn run_generated(model: &Path, u: &str, steps: usize) -> Vec<String> {
    let dir = tempfile::tempdir().unwrap();
    let module = dir.path().join("model.rs");
    let out =
        Command::new(env!("CARGO_BIN_EXE_phs")).arg("generate").arg(model).arg("--out").arg(&module).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let main = format!(
        "mod model;\nfn main() {{\n    let mut x = model::INITIAL;\n    let mut ledger = model::Ledger::new();\n    \
         for k in 0..{steps} {{\n        let t = (k as f64 + 0.5) * model::DT;\n        let u: [f64; model::INPUTS] = {u};\n        \
         model::step(&mut x, &u, &mut ledger).unwrap();\n    }}\n    \
         for v in x {{\n        println!(\"{{v:e}}\");\n    }}\n    println!(\"{{:e}}\", ledger.worst_residual);\n    \
         println!(\"{{:e}}\", ledger.balance());\n}}\n"
    );
    std::fs::write(dir.path().join("main.rs"), main).unwrap();
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let built = Command::new(rustc)
        .current_dir(dir.path())
        .args(["--edition", "2021", "-O", "main.rs", "-o", "main"])
        .output()
        .expect("rustc runs");
    assert!(
        built.status.success(),
        "the generated module does not compile:\n{}",
        String::from_utf8_lossy(&built.stderr)
    );
    let ran = Command::new(dir.path().join("main")).output().unwrap();
    assert!(ran.status.success());
    String::from_utf8(ran.stdout).unwrap().lines().map(str::to_owned).collect()
}

fn library_end(model: &Path, steps: usize) -> (Vec<f64>, f64) {
    let m = phs_model::Model::from_file(model).unwrap();
    let sys = m.compile().unwrap();
    let dt = m.simulation_options().unwrap().dt;
    let run =
        simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, dt, steps as f64 * dt))
            .unwrap();
    (run.final_state, run.ledger.energy_scale())
}

#[test]
fn a_generated_module_compiles_alone_and_steps_as_the_library() {
    // a linear model with a step force (1 N from t = 0), a hardening spring written as an
    // expression, with a drag `e = 0.1*f`, and
    let functions = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/generate_functions.toml");
    let stall = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/generate_stall.toml");
    // the inputs as the module's `inputs(t)` gives them (the model's sources written out),
    // except for the stall model, whose ramp is also written by hand here
    for (model, u) in [
        (models().join("mass_spring_damper.toml"), "model::inputs(t)"),
        (models().join("hardening_spring.toml"), "model::inputs(t)"),
        // every function and operator of the expression language, through Newton's slopes
        (functions, "model::inputs(t)"),
        // a residual at the round-off floor of Newton's solve, a few 1e-12, over 3000 steps
        (stall, "[if t < 0.1 { 0.0 } else { 0.5 * (t - 0.1) }]"),
    ] {
        let name = model.file_name().unwrap().to_string_lossy().into_owned();
        let steps = if name == "generate_stall.toml" { 3000 } else { 500 };
        let lines = run_generated(&model, u, steps);
        let (end, energy) = library_end(&model, steps);
        assert_eq!(lines.len(), end.len() + 2, "{lines:?}");
        for (i, want) in end.iter().enumerate() {
            let got: f64 = lines[i].parse().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{name}: state {i}: generated {got}, library {want}"
            );
        }
        let (worst, balance): (f64, f64) = (lines[end.len()].parse().unwrap(), lines[end.len() + 1].parse().unwrap());
        assert!(
            worst <= 1e-13 * energy.max(1.0) && balance.abs() <= 1e-12 * energy.max(1.0),
            "{name}: {worst:e} {balance:e}"
        );
    }
}

#[test]
fn every_profile_kind_has_a_rust_form_that_computes_its_value() {
    use phs_core::TimeFunction;
    use phs_elements::Profile;
    let profiles = [
        Profile::Constant { value: -0.3 },
        Profile::Step { time: 0.25, before: 1.5, after: -2.0 },
        Profile::Ramp { start: 0.1, slope: 0.5, initial: 0.2 },
        Profile::Sine { amplitude: 2.0, frequency: 1.5, phase: 0.3, offset: -0.1 },
        Profile::MinimumJerk { start: 0.2, duration: 0.5, from: 1.0, to: -1.0 },
        Profile::HalfSine { start: 0.3, duration: 0.2, amplitude: -4.0 },
        Profile::PiecewiseLinear { points: vec![(0.0, 1.0), (0.3, -1.0), (0.5, 2.0), (0.9, 2.0)] },
        Profile::PiecewiseLinear { points: vec![] },
    ];
    let times: Vec<f64> = (0..=120).map(|k| -0.1 + k as f64 * 0.01).chain([0.25, 0.3, 0.5, 0.9]).collect();
    let mut program = String::from("fn main() {\n");
    for (k, p) in profiles.iter().enumerate() {
        let src = p.source().expect("every profile has a Rust form");
        program.push_str(&format!("    let f{k} = |t: f64| -> f64 {{ {src} }};\n"));
    }
    for &t in &times {
        for k in 0..profiles.len() {
            program.push_str(&format!("    println!(\"{{:e}}\", f{k}({}));\n", phs_core::rust_literal(t)));
        }
    }
    program.push_str("}\n");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("main.rs"), program).unwrap();
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let built = Command::new(rustc)
        .current_dir(dir.path())
        .args(["--edition", "2021", "main.rs", "-o", "main"])
        .output()
        .unwrap();
    assert!(built.status.success(), "{}", String::from_utf8_lossy(&built.stderr));
    let out = String::from_utf8(Command::new(dir.path().join("main")).output().unwrap().stdout).unwrap();
    let mut lines = out.lines();
    for &t in &times {
        for p in &profiles {
            let got: f64 = lines.next().unwrap().parse().unwrap();
            assert_eq!(
                got.to_bits(),
                p.value(t).to_bits(),
                "{p:?} at t = {t}: generated {got}, library {}",
                p.value(t)
            );
        }
    }
}
