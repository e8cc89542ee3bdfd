//! Model files: the shipped examples compile to the systems the Rust builder makes, the
//! paper's scenario simulated from its file equals the Rust example, and a model built in
//! Rust survives a round trip through TOML.

use std::path::PathBuf;

use phs::model::{Model, Value};
use phs::prelude::*;
use phs::solvers::simulate;
use phs_scenarios::energy_tank::{RunOptions, Scenario, run};
use phs_testkit::reference::{self, DcMotor};

fn file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models").join(name)
}

fn mats(sys: &Phs) -> PhsMatrices {
    sys.matrices_at_initial().unwrap()
}

#[test]
fn shipped_models_match_the_rust_reference_systems() {
    let cases: Vec<(&str, BondGraph)> = vec![
        ("mass_spring_damper.toml", reference::mass_spring_damper(1.0, 100.0, 2.0, Profile::step(0.0, 1.0)).unwrap()),
        ("series_rlc.toml", reference::series_rlc(2.0, 0.1, 0.01, Profile::sine(5.0, 5.0)).unwrap()),
        ("dc_motor.toml", reference::dc_motor(DcMotor::default(), Profile::step(0.0, 12.0)).unwrap()),
    ];
    for (name, g) in cases {
        let model = Model::from_file(&file(name)).unwrap_or_else(|d| panic!("{d}"));
        let from_file = model.compile().unwrap_or_else(|d| panic!("{d}"));
        let from_rust = compile(&g).unwrap();
        assert_eq!(from_file.state_names(), from_rust.state_names(), "{name}");
        assert_eq!(mats(&from_file), mats(&from_rust), "{name}");
        let opts = model.simulation_options().unwrap();
        let a = simulate(&from_file, &from_file.initial_state(), opts).unwrap();
        let b = simulate(&from_rust, &from_rust.initial_state(), opts).unwrap();
        assert_eq!(a.final_state, b.final_state, "{name}");
    }
}

#[test]
fn hardening_spring_model_uses_the_expression_law() {
    let model = Model::from_file(&file("hardening_spring.toml")).unwrap();
    let sys = model.compile().unwrap();
    let x = [0.3, 0.8];
    // H = p²/2 + k q²/2 + a q⁴/4 with k = 4, a = 50
    assert!((sys.hamiltonian(&x) - (0.045 + 2.0 * 0.64 + 12.5 * 0.8f64.powi(4))).abs() < 1e-12);
    assert_eq!(sys.gradient(&x)[1], 4.0 * 0.8 + 50.0 * 0.8f64.powi(3));
    let run = simulate(&sys, &sys.initial_state(), model.simulation_options().unwrap()).unwrap();
    phs::solvers::assert_power_balance(&run, 1e-12);
}

#[test]
fn energy_tank_model_file_gives_the_rust_example_trace() {
    let model = Model::from_file(&file("energy_tank_a.toml")).unwrap();
    let sys = model.compile().unwrap();
    let from_file = simulate(&sys, &sys.initial_state(), model.simulation_options().unwrap()).unwrap();
    let rust = run(&RunOptions::new(Scenario::A)).unwrap();
    for col in ["mass.p", "ctrl.position.q", "ctrl.tank.s", "ctrl.law.E_tot", "ctrl.law.P_c", "ctrl.driver.u"] {
        assert_eq!(from_file.trace.column(col), rust.result.trace.column(col), "{col}");
    }
}

/// The RLC teaching example is driven at its resonance (5 Hz against f₀ = 5.03 Hz): after the
/// transient the current's amplitude is V/R = 2.5 A and the mean power V²/2R = 6.25 W, what
/// the teaching chapter says; at 2 Hz and 10 Hz the current is about a third of it.
#[test]
fn the_rlc_example_is_driven_at_its_resonance() {
    use crate::support::rlc_current_and_power;
    let (i, p) = rlc_current_and_power(5.0);
    assert!((i - 2.499).abs() < 1e-3 && (p - 6.247).abs() < 1e-3, "{i} A, {p} W");
    for off in [2.0, 10.0] {
        let (i_off, _) = rlc_current_and_power(off);
        assert!(i_off > 0.25 * i && i_off < 0.45 * i, "{off} Hz: {i_off} A");
    }
}

/// The ledger's `through` of the tank's MTF is what it carried either way: the tank trades
/// energy with it alone, so it equals the sum of the tank's |ΔH| over the steps, while its net
/// `routed` is round-off (the tank ends where it started).
#[test]
fn the_tanks_mtf_books_what_went_through_it_either_way() {
    let run = Model::from_file(&file("energy_tank_a.toml")).unwrap().simulate().unwrap();
    let mtf = run.ledger.two_ports.iter().find(|m| m.element == "ctrl.mtf").unwrap();
    let s = run.trace.column("ctrl.tank.s").unwrap();
    let h: Vec<f64> = s.iter().map(|s| 0.5 * s * s).collect();
    let moved: f64 = h.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    assert!((mtf.through - moved).abs() < 1e-12 * moved, "{} against {moved}", mtf.through);
    assert!(moved > 2.0 && mtf.routed.abs() < 1e-13, "{moved} {}", mtf.routed);
}

/// A constant gyrator is booked like a modulated one: the DC motor's `motor` carries into the
/// rotor exactly what the rotor stores and its friction dissipates, keeps nothing, and under a
/// 12 V step from rest power only ever flows from the circuit to the rotor, so its gross
/// `through` is its net `routed`.
#[test]
fn a_constant_gyrator_books_what_it_carried() {
    let run = Model::from_file(&file("dc_motor.toml")).unwrap().simulate().unwrap();
    let gy = run.ledger.two_ports.iter().find(|m| m.element == "motor").expect("the gyrator is booked");
    let rotor = run.ledger.storage.iter().find(|s| s.element == "rotor").unwrap();
    let friction = run.ledger.dissipators.iter().find(|d| d.name == "friction").unwrap();
    let mechanical = (rotor.last - rotor.initial) + friction.energy;
    assert!((gy.routed - mechanical).abs() < 1e-10 * mechanical, "{} against {mechanical}", gy.routed);
    assert!(gy.net.abs() < 1e-12 * gy.routed && (gy.through - gy.routed).abs() < 1e-12 * gy.routed, "{gy:?}");
}

#[test]
fn a_model_built_in_rust_round_trips_through_toml() {
    let cell = Model::new("cell")
        .parameter("m", 1.0)
        .element("left", "port", &[("variable", "effort".into())])
        .element("right", "port", &[("variable", "effort".into())])
        .element("v", "1", &[])
        .element("mass", "mass", &[("mass", "m".into()), ("initial", 0.25.into())])
        .element("damper", "damper", &[("damping", 0.5.into())])
        .bond("left", "v")
        .bond("v", "mass")
        .bond("v", "damper")
        .bond("v", "right");
    let model = Model::new("two cells")
        .parameter("m", 1.5)
        .subsystem("cell", cell)
        .element(
            "force",
            "se",
            &[(
                "value",
                Value::Table(
                    [
                        ("kind".to_owned(), "sine".into()),
                        ("amplitude".to_owned(), 2.0.into()),
                        ("frequency".to_owned(), 1.0.into()),
                    ]
                    .into(),
                ),
            )],
        )
        .element(
            "a",
            "subsystem",
            &[("of", "cell".into()), ("params", Value::Table([("m".to_owned(), "m".into())].into()))],
        )
        .element("c", "0", &[])
        .element("spring", "storage", &[("kind", "c".into()), ("H", "0.5*10*q^2 + q^4".into())])
        .element("b", "subsystem", &[("of", "cell".into())])
        .element("wall", "spring", &[("stiffness", 20.0.into())])
        .bond("force", "a.left")
        .bond("a.right", "c")
        .bond("c", "spring")
        .bond("c", "b.left")
        .bond("b.right", "wall");
    let direct = model.compile().unwrap();
    let text = model.to_toml();
    let back = Model::from_toml(&text, "roundtrip.toml").unwrap_or_else(|d| panic!("{d}\n{text}"));
    assert_eq!(back.to_toml(), text, "writing is stable");
    let reread = back.compile().unwrap();
    assert_eq!(direct.state_names(), reread.state_names());
    assert_eq!(direct.state_names(), ["a.mass.p", "spring.q", "b.mass.p", "wall.q"]);
    let x = [0.1, 0.2, 0.3, 0.4];
    assert_eq!(direct.hamiltonian(&x), reread.hamiltonian(&x));
    let (mut wa, mut wb) = (direct.workspace(), reread.workspace());
    let (mut fa, mut fb) = ([0.0; 4], [0.0; 4]);
    direct.rhs(0.3, &x, &[], &mut wa, &mut fa).unwrap();
    reread.rhs(0.3, &x, &[], &mut wb, &mut fb).unwrap();
    assert_eq!(fa, fb);
}

#[test]
fn subsystems_come_from_other_files_and_are_instantiated_twice() {
    let dir = std::env::temp_dir().join(format!("phs-include-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("cell.toml"), include_str!("../fixtures/model_files_cell.toml")).unwrap();
    let main = include_str!("../fixtures/model_files_two_cells.toml");
    std::fs::write(dir.join("main.toml"), main).unwrap();
    let model = Model::from_file(&dir.join("main.toml")).unwrap_or_else(|d| panic!("{d}"));
    let sys = model.compile().unwrap();
    assert_eq!(sys.state_names(), ["a.mass.p", "spring.q", "b.mass.p", "wall_spring.q"]);
    let m = sys.matrices_at_initial().unwrap();
    assert_eq!(m.dissipation.get(0, 0), 0.5);
    assert_eq!(m.dissipation.get(2, 2), 0.5);
    // an error inside the included file points into that file
    std::fs::write(dir.join("cell.toml"), "[parameters]\nm = 1.0\n\n[[element]]\nname = \"v\"\ntype = \"one\"\n")
        .unwrap();
    let d = Model::from_file(&dir.join("main.toml")).unwrap().compile().unwrap_err();
    assert!(d.file.ends_with("cell.toml") && d.line == 6, "{d}");
    // a part that uses a parameter of the including model without declaring it is an error
    // naming it (it would fail when the part is run alone)
    std::fs::write(
        dir.join("cell.toml"),
        include_str!("../fixtures/model_files_cell.toml").replace("m = 1.0 ", "# m = 1.0 "),
    )
    .unwrap();
    let main_without = main.replace("params = { m = \"m\" }\n", "");
    std::fs::write(dir.join("main.toml"), main_without).unwrap();
    let d = Model::from_file(&dir.join("main.toml")).unwrap().compile().unwrap_err();
    assert!(d.file.ends_with("cell.toml") && d.message.contains("unknown parameter 'm'"), "{d}");
    assert!(d.help.as_deref().is_some_and(|h| h.contains("declare it")), "{d}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_phs_written_as_matrices_in_a_file_joins_a_bond_graph() {
    // the direct mass–spring–damper of phs-core/tests/it/matrices.rs, driven by a force source in the file
    let text = include_str!("../fixtures/model_files_direct_msd.toml");
    let model = Model::from_toml(text, "direct.toml").unwrap_or_else(|d| panic!("{d}"));
    let sys = model.compile().unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(sys.state_names(), ["msd.p", "msd.q"]);
    let rust = compile(&reference::mass_spring_damper(2.0, 50.0, 3.0, Profile::constant(2.0)).unwrap()).unwrap();
    assert_eq!(mats(&sys), mats(&rust));
    assert_eq!(sys.initial_state(), vec![0.0, 0.1]);
    // a non-skew J is caught and located
    let bad = text.replace("J = [[0.0, -1.0], [1.0, 0.0]]", "J = [[0.0, 1.0], [1.0, 0.0]]");
    let d = Model::from_toml(&bad, "direct.toml").unwrap().compile().unwrap_err();
    assert!(d.message.contains("not skew-symmetric") && d.line == 7, "{d}"); // at `J`
}

#[test]
fn a_control_law_written_in_the_file_equals_the_rust_impedance_controller() {
    let text = include_str!("../fixtures/model_files_impedance_law.toml");
    let model = Model::from_toml(text, "law.toml").unwrap_or_else(|d| panic!("{d}"));
    let sys = model.compile().unwrap_or_else(|d| panic!("{d}"));
    let from_file = simulate(&sys, &sys.initial_state(), model.simulation_options().unwrap()).unwrap();
    let rust = run(&RunOptions {
        controller: phs_scenarios::energy_tank::Controller::Constant,
        ..RunOptions::new(Scenario::A)
    })
    .unwrap();
    let (a, b) = (from_file.trace.column("position.q").unwrap(), rust.result.trace.column("ctrl.position.q").unwrap());
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "file and Rust controllers differ by {worst:e}");
    assert_eq!(
        model.simulation.as_ref().unwrap().columns.as_deref(),
        Some(&["position.q".to_owned(), "law.F".to_owned()][..])
    );
    // and the round trip keeps the block and the columns
    let back = Model::from_toml(&model.to_toml(), "law2.toml").unwrap();
    assert_eq!(back.to_toml(), model.to_toml());
    // an expression error inside the outputs table points into it
    let bad = text.replace("k*(xd - x) - b*v", "k*(xd - x) - c*v");
    let d = Model::from_toml(&bad, "law.toml").unwrap().compile().unwrap_err();
    assert!(d.message.contains("unknown variable 'c'") && d.source_line.contains("outputs"), "{d}");
}

/// The paper's computational unit, eqs. (7)–(11), as ONE `expression_block`: locals and
/// outputs in the file's order (deliberately not alphabetical, so a lost order would fail).
const TANK_LAW: &str = concat!(
    include_str!("../fixtures/model_files_tank_law_head.toml"),
    phs_testkit::tank_law_locals!(),
    "\n",
    phs_testkit::tank_law_outputs!(),
    r#", E_tot = "0.5*k_c*x_e*x_e + 0.5*kin2", P_c = "F_c*v" }
"#
);

fn law_block(model: &Model) -> std::sync::Arc<dyn phs::core::SignalBlock> {
    let g = model.graph().unwrap_or_else(|d| panic!("{d}"));
    let (_, _, el) = g.elements().find(|(_, n, _)| *n == "law").expect("the block");
    match &el.kind {
        phs::core::ElementKind::Block(b) => b.clone(),
        _ => panic!("law is not a block"),
    }
}

#[test]
fn the_energy_tank_law_is_one_expression_block_in_a_file() {
    use phs::elements::controllers::{LAW_OUTPUTS, TankLaw, TankParams};
    let model = Model::from_toml(TANK_LAW, "tank_law.toml").unwrap_or_else(|d| panic!("{d}"));
    // written back, the order survives (and the written file builds the same block)
    let back = Model::from_toml(&model.to_toml(), "tank_law2.toml").unwrap();
    assert_eq!(back.to_toml(), model.to_toml());
    for m in [&model, &back] {
        let block = law_block(m);
        assert_eq!(block.outputs(), ["k_c", "b", "F_c", "E_tot", "P_c"]);
        assert_eq!(block.inputs(), ["x", "v", "x_d"]);
        let index = |n: &str| LAW_OUTPUTS.iter().position(|o| *o == n).unwrap();
        let mut rng = phs_testkit::random::Xorshift::new(0x9E37_79B9_7F4A_7C15);
        let mut uniform = |lo: f64, hi: f64| rng.uniform(lo, hi);
        let (mut energy_limited, mut power_limited) = (0, 0);
        for _ in 0..3000 {
            let (t, x, v, xd) = (uniform(0.0, 2.0), uniform(-0.6, 0.9), uniform(-3.0, 3.0), uniform(-0.6, 0.9));
            let law = TankLaw {
                params: TankParams { plant_inertia: 1.3, reference: Profile::constant(xd), ..TankParams::default() },
            };
            let mut want = [0.0; LAW_OUTPUTS.len()];
            law.law(t, x, v, &mut want);
            let mut got = [0.0; 5];
            block.evaluate(&phs::core::SignalContext { time: t, inputs: &[x, v, xd], state: &[] }, &mut got).unwrap();
            for (g, name) in got.iter().zip(["k_c", "b", "F_c", "E_tot", "P_c"]) {
                let w = want[index(name)];
                assert!((g - w).abs() <= 1e-12 * w.abs().max(1.0), "{name} at x={x}, v={v}, x_d={xd}: {g} vs {w}");
            }
            energy_limited += want[index("energy_limited")] as usize;
            power_limited += want[index("power_limited")] as usize;
        }
        // both limits bind at some of the points, and not at all of them
        assert!(
            energy_limited > 300 && energy_limited < 2700 && power_limited > 75,
            "{energy_limited} {power_limited}"
        );
    }
}

#[test]
fn block_definitions_are_evaluated_in_the_order_written() {
    // F uses P, written after it: a located error naming both
    let bad = TANK_LAW.replace("P_c = \"F_c*v\"", "P_c = \"F_c*v + late\", late = \"1\"");
    let d = Model::from_toml(&bad, "tank_law.toml").unwrap().graph().unwrap_err();
    assert!(d.message.starts_with("in output 'P_c' of 'law': 'late' is defined later"), "{d}");
    assert_eq!(d.source_line, bad.lines().find(|l| l.starts_with("outputs")).unwrap());
    let col = bad.lines().find(|l| l.starts_with("outputs")).unwrap().find("late\"").unwrap();
    assert_eq!(d.column, bad.lines().find(|l| l.starts_with("outputs")).unwrap()[..col].chars().count() + 1);
    // a model built in Rust has sorted tables: E_tot before k_c, so the same law is refused
    let outputs = Value::Table(
        [("k_c", "k_co"), ("E_tot", "0.5*k_c")].into_iter().map(|(k, v)| (k.to_owned(), Value::from(v))).collect(),
    );
    let rust = Model::new("law").parameter("k_co", 1.0).element(
        "law",
        "expression_block",
        &[("inputs", Value::Array(vec![Value::from("x")])), ("outputs", outputs)],
    );
    let d = rust.graph().unwrap_err();
    assert!(d.message.contains("'k_c' is defined later"), "{d}");
}

/// `pendulum_gravity` (an element type added in one file, beside its element): the shipped
/// pendulum keeps its energy to round-off and swings with the period of the pendulum equation,
/// `T = 2π √(l/g) (1 + θ₀²/16 + 11 θ₀⁴/3072 + …)` (the series of the elliptic integral; its next
/// term is 3e-9 of T at θ₀ = 0.1 rad).
#[test]
fn the_pendulum_file_swings_with_the_period_of_the_pendulum_equation() {
    let run = Model::from_file(&file("pendulum.toml")).unwrap().simulate().unwrap();
    let (t, q) = (run.trace.column("t").unwrap(), run.trace.column("gravity.q").unwrap());
    let h = run.trace.column("H").unwrap();
    let h0 = h[0];
    assert!((h0 - 2.0 * 9.81 * 0.5 * (1.0 - 0.1f64.cos())).abs() < 1e-15, "H(0) = {h0}");
    assert!(h.iter().all(|v| (v - h0).abs() <= 1e-13 * h0), "energy kept to round-off");
    // the downward zero crossings of θ, interpolated: T/4 and 5T/4
    let down: Vec<f64> = (1..q.len())
        .filter(|&k| q[k - 1] > 0.0 && q[k] <= 0.0)
        .map(|k| t[k - 1] + (t[k] - t[k - 1]) * q[k - 1] / (q[k - 1] - q[k]))
        .collect();
    assert!(down.len() >= 2, "two downward crossings in 3 s: {down:?}");
    let (q0, w0): (f64, f64) = (0.1, (9.81f64 / 0.5).sqrt());
    let period = 2.0 * std::f64::consts::PI / w0 * (1.0 + q0 * q0 / 16.0 + 11.0 * q0.powi(4) / 3072.0);
    let measured = down[1] - down[0];
    // the discrete gradient's phase error at ω dt = 4.4e-3 is (ω dt)²/12 = 1.6e-6 of T
    assert!((measured / period - 1.0).abs() < 1e-5, "period {measured} s against {period} s");
}
