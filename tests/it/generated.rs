//! Generated steps (`phs generate`, phs-codegen) against the library. The step bench runs
//! committed modules (`benches/generated/`): each is what the generator writes today
//! (`PHS_BLESS=1` rewrites them), and each steps the chain as the library's discrete gradient
//! does, to round-off, with a ledger that balances every step.

use std::path::PathBuf;

use phs::core::{Phs, compile};
use phs::solvers::{Method, SimulationOptions, simulate};
use phs_codegen::{Options, generate};
use phs_testkit::reference::{chain, hardening_chain};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "../../benches/generated/chain1.rs"]
mod chain1;
// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "../../benches/generated/chain10.rs"]
mod chain10;
// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "../../benches/generated/hardening1.rs"]
mod hardening1;
// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "../../benches/generated/hardening10.rs"]
mod hardening10;

// the step bench's chains (benches/steps.rs)
const M: f64 = 1.0;
const K: f64 = 100.0;
const B: f64 = 0.5;
const A: f64 = 1e4;
const DT: f64 = 1e-3;

fn p0(n: usize) -> Vec<f64> {
    (0..n).map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.5).collect()
}

/// The bench's systems, by the file their step is generated into.
fn systems() -> Vec<(&'static str, String, Phs)> {
    let mut out = Vec::new();
    for n in [1, 10] {
        let what = format!("the step bench's linear chain of {n} mass{}", if n > 1 { "es" } else { "" });
        out.push((
            if n == 1 { "chain1" } else { "chain10" },
            what,
            compile(&chain(n, M, K, B, &p0(n)).unwrap()).unwrap(),
        ));
        let what = format!("the step bench's hardening chain of {n} mass{}", if n > 1 { "es" } else { "" });
        out.push((
            if n == 1 { "hardening1" } else { "hardening10" },
            what,
            compile(&hardening_chain(n, M, K, A, B, &p0(n)).unwrap()).unwrap(),
        ));
    }
    out
}

#[test]
fn the_committed_modules_are_what_the_generator_writes() {
    let mut all: Vec<(PathBuf, String, Phs, f64)> = systems()
        .into_iter()
        .map(|(file, what, sys)| (root().join("benches/generated").join(format!("{file}.rs")), what, sys, DT))
        .collect();
    // the book's example, as `phs generate examples/models/mass_spring_damper.toml` writes it
    let model = phs::model::Model::from_file(&root().join("examples/models/mass_spring_damper.toml")).unwrap();
    let dt = model.simulation_options().unwrap().dt;
    all.push((
        root().join("examples/generated/mass_spring_damper.rs"),
        "`mass_spring_damper.toml`".into(),
        model.compile().unwrap(),
        dt,
    ));
    for (path, what, sys, dt) in all {
        let text = generate(&sys, &Options::new(dt, &what)).unwrap();
        if std::env::var_os("PHS_BLESS").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let committed = std::fs::read_to_string(&path).expect("the module (PHS_BLESS=1 writes it)");
        assert_eq!(committed, text, "{} is out of date: rerun with PHS_BLESS=1", path.display());
    }
}

/// Steps a generated module and the library 300 steps from the initial state: the states
/// agree to round-off, each step's balance closes, and each storage, dissipator and the whole
/// agree with the library's ledger.
macro_rules! agrees_with_the_library {
    ($module:ident, $sys:expr) => {{
        use $module as g;
        let sys: &Phs = $sys;
        let steps = 300;
        let run = simulate(
            sys,
            &sys.initial_state(),
            SimulationOptions::new(Method::DiscreteGradient, g::DT, steps as f64 * g::DT),
        )
        .unwrap();
        let mut x = g::INITIAL;
        assert_eq!(x.to_vec(), sys.initial_state());
        assert_eq!(g::STATE_NAMES.to_vec(), sys.state_names());
        let mut ledger = g::Ledger::new();
        let mut iterations = 0;
        for _ in 0..steps {
            iterations += g::step(&mut x, &[0.0; g::INPUTS], &mut ledger).unwrap();
        }
        let end = run.final_state.clone();
        let scale = end.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (i, (a, b)) in x.iter().zip(&end).enumerate() {
            assert!((a - b).abs() <= 1e-12 * scale, "{}: state {i}: generated {a}, library {b}", stringify!($module));
        }
        let energy = run.ledger.energy_scale();
        // the library's own worst step is of the same order (round-off of the energies)
        let worst = run.ledger.max_abs_residual();
        assert!(
            ledger.worst_residual <= 1e-13 * energy.max(1.0),
            "{}: {ledger:?}, library {worst:e}",
            stringify!($module)
        );
        assert!(ledger.balance().abs() <= 1e-13 * energy.max(1.0), "{}: {ledger:?}", stringify!($module));
        assert_eq!(ledger.steps, steps as u64);
        for (s, entry) in run.ledger.storage.iter().enumerate() {
            assert_eq!(g::STORAGE_NAMES[s], entry.element);
            let library = entry.last - entry.initial;
            assert!(
                (ledger.stored[s] - library).abs() <= 1e-12 * energy,
                "{}: {s}: {} vs {library}",
                g::STORAGE_NAMES[s],
                ledger.stored[s]
            );
        }
        for (k, entry) in run.ledger.dissipators.iter().enumerate() {
            assert_eq!(g::DISSIPATOR_NAMES[k], entry.name);
            assert!(ledger.dissipated[k] > 0.0);
            assert!(
                (ledger.dissipated[k] - entry.energy).abs() <= 1e-12 * energy,
                "{}: {} vs {}",
                entry.name,
                ledger.dissipated[k],
                entry.energy
            );
        }
        iterations
    }};
}

#[test]
fn generated_steps_agree_with_the_library() {
    let sys = systems();
    assert_eq!(agrees_with_the_library!(chain1, &sys[0].2), 0, "a linear step is one solve");
    assert_eq!(agrees_with_the_library!(chain10, &sys[2].2), 0);
    let it = agrees_with_the_library!(hardening1, &sys[1].2);
    assert!((300..=900).contains(&it), "{it} Newton iterations over 300 steps");
    agrees_with_the_library!(hardening10, &sys[3].2);
}

#[test]
fn a_step_whose_energies_overflow_is_an_error_that_books_nothing() {
    // the state is finite, its energy ½ k x² is not: the linear step must not book inf and NaN
    let mut x = [1e200, 1e200];
    let mut ledger = chain1::Ledger::new();
    assert_eq!(chain1::step(&mut x, &[], &mut ledger), Err(chain1::StepError::NotFinite));
    assert_eq!(x, [1e200, 1e200]);
    assert_eq!(ledger, chain1::Ledger::new());
    // and Newton's path alike; the next step from a sane state goes on
    let mut y = [1e200; hardening1::N];
    let mut ledger = hardening1::Ledger::new();
    assert!(hardening1::step(&mut y, &[], &mut ledger).is_err());
    assert_eq!(ledger, hardening1::Ledger::new());
    let mut y = hardening1::INITIAL;
    assert!(hardening1::step(&mut y, &[], &mut ledger).is_ok());
    assert_eq!(ledger.steps, 1);
}
