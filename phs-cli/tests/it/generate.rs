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
    // a linear model with a step force (1 N from t = 0: every step's midpoint sees 1), a
    // hardening spring written as an expression, with a drag `e = 0.1*f`, and
    let functions = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/generate_functions.toml");
    let stall = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/generate_stall.toml");
    for (model, u) in [
        (models().join("mass_spring_damper.toml"), "[1.0]"),
        (models().join("hardening_spring.toml"), "[0.0; 0]"),
        // every function and operator of the expression language, through Newton's slopes
        (functions, "[0.0; 0]"),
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
