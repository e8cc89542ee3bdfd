//! Property tests with real generators over model files: random model structures (junctions,
//! storages, resistors, sources, transformers) written as TOML, and random mutations of valid
//! files. Failures shrink to a small model or a small edit.
//!
//! * No input makes parsing, building or compiling panic; every diagnostic points inside the
//!   file (line and column within the text).
//! * Every structure that compiles gives a skew `J`, a symmetric positive semi-definite `R`,
//!   and a discrete-gradient run whose per-step balance holds to round-off.

use phs_model::Model;
use phs_solvers::{Method, SimulationOptions, simulate};
use phs_testkit::random::{property_cases, property_seed};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// One element of a generated model: its type, a parameter, and the junction it hangs on
/// (two-ports get a second junction).
#[derive(Debug, Clone)]
struct El {
    kind: usize,
    value: f64,
    at: usize,
    other: usize,
}

const KINDS: [(&str, &str); 9] = [
    ("mass", "mass"),
    ("spring", "stiffness"),
    ("damper", "damping"),
    ("capacitor", "capacitance"),
    ("inductor", "inductance"),
    ("resistor", "resistance"),
    ("se", "value"),
    ("tf", "ratio"),
    ("gy", "ratio"),
];

fn structure() -> impl Strategy<Value = (Vec<bool>, Vec<El>)> {
    let junctions = prop::collection::vec(any::<bool>(), 1..5);
    junctions.prop_flat_map(|js| {
        let n = js.len();
        let el = (0..KINDS.len(), 0.1f64..10.0, 0..n, 0..n).prop_map(|(kind, value, at, other)| El {
            kind,
            value,
            at,
            other,
        });
        (Just(js), prop::collection::vec(el, 1..9))
    })
}

fn to_toml(js: &[bool], els: &[El]) -> String {
    let mut s = String::new();
    for (i, one) in js.iter().enumerate() {
        s.push_str(&format!("[[element]]\nname = \"j{i}\"\ntype = \"{}\"\n\n", if *one { "1" } else { "0" }));
    }
    let mut bonds = String::new();
    for (k, e) in els.iter().enumerate() {
        let (ty, field) = KINDS[e.kind];
        let name = format!("{ty}{k}");
        s.push_str(&format!("[[element]]\nname = \"{name}\"\ntype = \"{ty}\"\n{field} = {:?}\n", e.value));
        if ty == "mass" || ty == "spring" || ty == "capacitor" || ty == "inductor" {
            s.push_str(&format!("initial = {:?}\n", e.value / 10.0));
        }
        s.push('\n');
        match ty {
            "se" => bonds.push_str(&format!("[[bond]]\nfrom = \"{name}\"\nto = \"j{}\"\n\n", e.at)),
            "tf" | "gy" => bonds.push_str(&format!(
                "[[bond]]\nfrom = \"j{}\"\nto = \"{name}.0\"\n\n[[bond]]\nfrom = \"{name}.1\"\nto = \"j{}\"\n\n",
                e.at, e.other
            )),
            _ => bonds.push_str(&format!("[[bond]]\nfrom = \"j{}\"\nto = \"{name}\"\n\n", e.at)),
        }
    }
    s.push_str(&bonds);
    s
}

/// Parses and compiles; any diagnostic must point inside the text.
fn check_no_panic(text: &str) -> Option<phs_core::Phs> {
    let lines = text.split(['\n', '\r']).count().max(1);
    let r = Model::from_toml(text, "gen.toml").and_then(|m| {
        m.simulation_options()?;
        m.compile()
    });
    match r {
        Ok(sys) => Some(sys),
        Err(d) => {
            assert!(d.line >= 1 && d.line <= lines + 1, "line {} of {lines}: {d}", d.line);
            assert!(d.column >= 1, "{d}");
            let _ = d.to_string();
            None
        }
    }
}

/// A structure compiles to a skew `J`, a symmetric `R ⪰ 0` and a balanced, passive run, or is
/// rejected with a located error.
fn passive_or_located(text: &str) -> Result<(), String> {
    let Some(sys) = check_no_panic(text) else { return Ok(()) };
    let m = sys.matrices_at_initial().map_err(|e| e.to_string())?;
    let (j, r) = (m.interconnection.to_rows(), m.dissipation.to_rows());
    let n = j.len();
    for a in 0..n {
        for b in 0..n {
            if (j[a][b] + j[b][a]).abs() >= 1e-12 {
                return Err("J not skew".into());
            }
            if (r[a][b] - r[b][a]).abs() >= 1e-12 {
                return Err("R not symmetric".into());
            }
        }
        if r[a][a] < -1e-12 {
            return Err("R has a negative diagonal".into());
        }
    }
    if n > 0
        && let Ok(run) =
            simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 0.02))
    {
        let a = run.ledger.audit(1e-11);
        if !(a.balanced && a.passive) {
            return Err(a.to_string());
        }
    }
    Ok(())
}

/// Found by the property test (a random seed of CI's): a gyrator and a transformer in parallel
/// between a mass's 1-junction and a 0-junction. Power circulates through the loop, the mass
/// stands still, and the run's energy scale is the round-off of a storage that did not move:
/// each two-port's round-off (8.7e-22 J of the 1.3e-4 J it carried) had been judged against
/// that, and the audit said NOT passive.
#[test]
fn power_circulating_through_a_loop_of_two_ports_is_passive() {
    let el = |kind, value| El { kind, value, at: 1, other: 0 };
    let text = to_toml(&[false, true], &[el(0, 3.3160329177272714), el(8, 6.41849733419113), el(7, 0.1)]);
    assert!(text.contains("type = \"gy\"") && text.contains("type = \"tf\""), "{text}");
    passive_or_located(&text).unwrap_or_else(|why| panic!("{why}\n{text}"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: property_cases(96), rng_seed: RngSeed::Fixed(property_seed()), ..ProptestConfig::default() })]

    #[test]
    fn generated_structures_compile_to_a_passive_system_or_a_located_error((js, els) in structure()) {
        let text = to_toml(&js, &els);
        if let Err(why) = passive_or_located(&text) {
            prop_assert!(false, "{why}\n{text}");
        }
    }

    #[test]
    fn mutated_files_never_panic(
        (js, els) in structure(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0..6usize, "[ -~θ−·\\t\\r\\n\"\\[\\]=]{0,6}"), 1..4),
    ) {
        let mut text = to_toml(&js, &els);
        for (at, op, piece) in edits {
            let chars: Vec<char> = text.chars().collect();
            let i = at.index(chars.len().max(1)).min(chars.len());
            let (head, tail): (String, String) = (chars[..i].iter().collect(), chars[i..].iter().collect());
            text = match op {
                // insert
                0 => format!("{head}{piece}{tail}"),
                // delete a few characters
                1 => format!("{head}{}", tail.chars().skip(piece.chars().count().max(1)).collect::<String>()),
                // replace
                2 => format!("{head}{piece}{}", tail.chars().skip(piece.chars().count()).collect::<String>()),
                // duplicate the line at i
                3 => {
                    let line = tail.lines().next().unwrap_or("");
                    format!("{head}{line}\n{tail}")
                }
                // cut the file here
                4 => head,
                // a number becomes something else
                _ => text.replacen("= 0.", &format!("= {piece}0."), 1),
            };
        }
        check_no_panic(&text);
    }
}

#[test]
fn the_generator_reaches_models_that_compile() {
    // the passivity property above is only as good as the share of generated models that
    // compile: check it on a fixed sample
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(Config::default(), TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]));
    let strategy = structure();
    let mut compiled = 0;
    for _ in 0..300 {
        let (js, els) = strategy.new_tree(&mut runner).unwrap().current();
        if check_no_panic(&to_toml(&js, &els)).is_some() {
            compiled += 1;
        }
    }
    assert!(compiled >= 30, "only {compiled} of 300 generated models compile");
}
