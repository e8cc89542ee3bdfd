//! The audit's verdict must be true: an energy not bounded below is never called passive, an
//! explicit integrator that breaks the balance is named as the cause, an active source inside
//! the loop (a source driven by the model's own state) is energy the model created, an energy
//! offset changes no verdict, and a large storage that takes no part hides no active element.

use phs_model::Model;
use phs_solvers::{
    AUDIT_TOLERANCE, Finding, Method, Simulation, SimulationOptions, assert_no_external_supply, assert_passive,
    assert_passive_wrt, simulate,
};

fn compile(text: &str) -> phs_core::Phs {
    Model::from_toml(text, "test.toml").unwrap().compile().unwrap()
}

const OSCILLATOR_WITH: &str = include_str!("../fixtures/audit_verdicts_oscillator_with.toml");

fn with_storage(h: &str) -> String {
    format!("{OSCILLATOR_WITH}\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"{h}\"\n")
}

#[test]
fn energies_not_bounded_below_are_not_passive() {
    for h in ["-0.5*q^2", "2*q", "-log(1 + q^2)*q^2"] {
        let sys = compile(&with_storage(h));
        let bad = sys.unbounded_storages();
        assert_eq!(bad.len(), 1, "H = {h}: {bad:?}");
        assert_eq!(bad[0].element, "s");
        let run =
            simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 0.5)).unwrap();
        let audit = run.ledger.audit(AUDIT_TOLERANCE);
        assert!(audit.balanced, "the balance itself holds for H = {h}");
        assert!(!audit.passive, "H = {h} must not pass as passive:\n{audit}");
        assert!(
            audit.findings.iter().any(|f| matches!(f, Finding::NotBoundedBelow { element, .. } if element == "s")),
            "{audit}"
        );
        assert!(audit.to_string().contains("storage 's' has an energy that is not bounded below"), "{audit}");
    }
    // bounded ones (even with negative values or a double well) are fine
    // a shifted quadratic is never negative: the probe's decades (to 1e16) pass its minimum
    for h in ["0.5*q^2", "0.25*q^4 - 0.5*q^2", "1 - exp(-q^2)", "0.5*(q - 1e9)^2"] {
        let sys = compile(&with_storage(h));
        assert!(sys.unbounded_storages().is_empty(), "H = {h}");
    }
    // a singular well near the initial state is met by the probe around it
    let well = with_storage("0.5*q^2 + log(abs(q - 2))") + "initial = 1.9\n";
    let bad = compile(&well).unbounded_storages();
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(bad[0].reason.contains("-inf") && bad[0].reason.contains("s.q = 2"), "{bad:?}");
    // a pole between two probes: `1/q` from −0.5 falls without bound towards q = 0⁻, which
    // the probes at −0.5 ± 10ᵏ step over
    let pole = with_storage("1/q") + "initial = -0.5\n";
    let bad = compile(&pole).unbounded_storages();
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(bad[0].reason.contains("s.q = -"), "{bad:?}");
    // a smooth well off the probes is not a pole
    let well = with_storage("0.5*(q - 0.3)^2 - 1/(1 + 1e4*(q - 0.3)^2)") + "initial = -0.5\n";
    assert!(compile(&well).unbounded_storages().is_empty());
}

#[test]
fn a_constrained_energy_is_judged_on_its_constraint_set() {
    // two masses on rods: far probes projected back onto the rods land anywhere on them, and
    // their energies' last digits once read as a fall without bound ("NOT passive")
    let pendulum = compile(include_str!("../../../examples/models/double_pendulum_cartesian.toml"));
    assert!(pendulum.unbounded_storages().is_empty(), "{:?}", pendulum.unbounded_storages());
    let run =
        simulate(&pendulum, &pendulum.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 0.05))
            .unwrap();
    let audit = run.ledger.audit(AUDIT_TOLERANCE);
    assert!(audit.balanced && audit.passive, "{audit}");
    // a saddle held to the line where it falls is still not bounded below
    let saddle = compile(include_str!("../fixtures/audit_verdicts_constrained_saddle.toml"));
    let bad = saddle.unbounded_storages();
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert_eq!(bad[0].element, "saddle");
}

#[test]
fn a_direct_phs_with_indefinite_q_is_not_passive() {
    let text = include_str!("../fixtures/audit_verdicts_indefinite_q.toml");
    let sys = compile(text);
    assert_eq!(sys.unbounded_storages().len(), 1);
    let run =
        simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 0.2)).unwrap();
    assert!(!run.ledger.audit(AUDIT_TOLERANCE).passive);
    // the same kind of energy written as an expression, positive along both axes and both
    // diagonals, falling only along x ≈ −11y: the probe looks where ∇²H curves down
    let expression = text.replace("Q = [[1.0, 2.0], [2.0, 1.0]]", "H = \"0.5*a^2 + 11*a*b + 50*b^2\"");
    let bad = compile(&expression).unbounded_storages();
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(bad[0].reason.contains("along a direction where ∇²H < 0"), "{bad:?}");
}

#[test]
fn an_explicit_method_that_breaks_the_balance_is_named() {
    let sys = compile(&with_storage("0.5*q^2"));
    let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::Euler, 1e-2, 1.0)).unwrap();
    let audit = run.ledger.audit(AUDIT_TOLERANCE);
    assert!(!audit.balanced);
    let text = audit.to_string();
    assert!(text.contains("the integrator euler is not energy-consistent"), "{text}");
    assert!(text.contains("use discrete-gradient"), "{text}");
    // the discrete gradient on the same model is balanced: the model is not to blame
    let dg = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 1.0)).unwrap();
    assert!(dg.ledger.audit(AUDIT_TOLERANCE).ok());
    // midpoint on a non-quadratic energy is told the same
    let hard = compile(&with_storage("0.5*q^2 + 0.25*10*q^4"));
    let mp = simulate(&hard, &hard.initial_state(), SimulationOptions::new(Method::Midpoint, 5e-2, 2.0)).unwrap();
    let a = mp.ledger.audit(1e-12);
    assert!(!a.balanced, "midpoint does not keep a quartic energy's balance: {a}");
    assert!(a.to_string().contains("only for quadratic energies"), "{a}");
}

/// A mass on a spring (H(0) = 0.5 J) pushed by an MSe with positive velocity feedback F = c·v.
const ACTIVE_FEEDBACK: &str = include_str!("../fixtures/audit_verdicts_active_feedback.toml");

#[test]
fn an_active_source_in_the_loop_is_caught() {
    let text = ACTIVE_FEEDBACK.replace("[[element]]\nname = \"w\"\ntype = \"0\"\n", "");
    let sys = compile(&text);
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-2, 5.0);
    let mut sim = Simulation::new(&sys, &sys.initial_state(), opts).unwrap();
    sim.watch_ports(&["drive.e"]).unwrap();
    let run = sim.run().unwrap();
    let h = run.trace.column("H").unwrap();
    assert!((h[0] - 0.5).abs() < 1e-15 && h[h.len() - 1] > 5.0, "H rises from 0.5 to {}", h[h.len() - 1]);
    // the source is driven by the model's own velocity: an element, not a port; the standard
    // audit names it as energy the model created
    assert!(run.ledger.inputs.iter().any(|i| i.name == "push.e" && i.internal));
    let default = run.ledger.audit(AUDIT_TOLERANCE);
    assert!(!default.passive, "{default}");
    assert!(
        default.findings.iter().any(|f| matches!(f, Finding::InternalSource { input, .. } if input == "push.e")),
        "{default}"
    );
    assert!(default.to_string().contains("driven by the model's own state"), "{default}");
    let msg = std::panic::catch_unwind(|| assert_passive(&run)).expect_err("not passive");
    assert!(msg.downcast_ref::<String>().cloned().unwrap_or_default().contains("push.e"));
    // counted as a port by name, it is booked as supply: passive with respect to every input
    let every = run.ledger.audit_wrt(AUDIT_TOLERANCE, &["drive.e", "push.e"]).unwrap();
    assert!(every.passive, "{every}");
    // nothing came from outside through the declared port `drive`
    let closed = run.ledger.audit_wrt(AUDIT_TOLERANCE, &[]).unwrap();
    assert!(!closed.passive, "{closed}");
    assert!(
        closed.findings.iter().any(|f| matches!(f, Finding::Supplied { input, .. } if input == "push.e")),
        "{closed}"
    );
    let wrt = run.ledger.audit_wrt(AUDIT_TOLERANCE, &["drive.e"]).unwrap();
    assert!(!wrt.passive, "{wrt}");
    let push = run.ledger.inputs.iter().find(|i| i.name == "push.e").unwrap();
    assert!(push.energy > 4.5, "the ledger books the source's supply with its sign: {}", push.energy);
    for check in [
        std::panic::catch_unwind(|| assert_no_external_supply(&run)),
        std::panic::catch_unwind(|| assert_passive_wrt(&run, &["drive.e"])),
    ] {
        let msg = check.expect_err("must fail");
        let msg = msg.downcast_ref::<String>().cloned().unwrap_or_default();
        assert!(msg.contains("push.e"), "{msg}");
    }
    // a set that was not watched is refused with what to do
    let msg = std::panic::catch_unwind(|| assert_passive_wrt(&run, &["push.e"])).expect_err("not watched");
    assert!(msg.downcast_ref::<String>().unwrap().contains("watch_ports"));
}

#[test]
fn a_passive_closed_system_passes_every_check() {
    let text = include_str!("../fixtures/audit_verdicts_closed_passive.toml");
    let sys = compile(text);
    let run =
        simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 5.0)).unwrap();
    assert_passive(&run);
    assert_no_external_supply(&run);
    assert!(run.ledger.audit_wrt(AUDIT_TOLERANCE, &[]).unwrap().ok());
}

#[test]
fn one_tolerance_for_the_command_and_the_assertions() {
    // `phs audit`'s default is the constant the assertions use
    let help = {
        let mut out = Vec::new();
        phs_cli::run(["phs", "audit", "--help"].map(String::from), &mut out).unwrap();
        String::from_utf8(out).unwrap()
    };
    assert!(help.contains(&format!("[default: {AUDIT_TOLERANCE}]")), "{help}");
}

/// The verdicts of issue 25 §2: a model's audit does not depend on an energy offset, and a large
/// storage that takes no part hides nothing (each element is judged by the energy it moved).
fn audit_of(fixture: &str) -> phs_solvers::Audit {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(fixture);
    let m = Model::from_file(&path).unwrap_or_else(|d| panic!("{d}"));
    m.simulate().unwrap_or_else(|e| panic!("{e}")).ledger.audit(AUDIT_TOLERANCE)
}

#[test]
fn an_energy_offset_is_the_same_system() {
    let text = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/verdict_offset.toml"),
    )
    .unwrap();
    // (an offset far above the energy that moves, 1e6 here, costs the discrete gradient's
    // quotient its digits: Newton then stalls near 1e-9; the audit is not the limit there)
    for offset in ["- 0.5", "- 10", "+ 100", "- 1000", "+ 1e4", ""] {
        let t = text.replace("- 0.5\"", &format!("{offset}\""));
        let run = Model::from_toml(&t, "offset.toml").unwrap().simulate().unwrap();
        let a = run.ledger.audit(AUDIT_TOLERANCE);
        assert!(a.ok(), "H = ½ k q² {offset}: {a}");
        assert!(a.findings.is_empty(), "{a}");
    }
}

#[test]
fn a_large_unrelated_storage_hides_no_active_element() {
    for (fixture, element) in
        [("verdict_flywheel_active_damper.toml", "damper"), ("verdict_flywheel_band_dissipator.toml", "band")]
    {
        let a = audit_of(fixture);
        assert!(!a.passive, "{fixture}: {a}");
        assert!(
            a.findings.iter().any(|f| matches!(f, Finding::DissipatorReturned { element: e, .. } if e == element)),
            "{fixture}: {a}"
        );
    }
    // a wider band (0.25 < |f| < 0.4, the issue's) is refused before the run: the compiler
    // samples 16 flows per decade; this one (0.28 < |f| < 0.31) lies between two samples, and
    // the run's audit finds it
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/verdict_flywheel_band_dissipator.toml");
    let wide = std::fs::read_to_string(&path).unwrap().replace("> 0.28 and abs(f) < 0.31", "> 0.25 and abs(f) < 0.4");
    let d = Model::from_toml(&wide, "band.toml").unwrap().compile().unwrap_err();
    assert!(d.to_string().contains("resistive element 'band' is not passive"), "{d}");
    let a = audit_of("verdict_flywheel_feedback.toml");
    assert!(!a.passive, "{a}");
    assert!(a.findings.iter().any(|f| matches!(f, Finding::InternalSource { input, .. } if input == "push.e")), "{a}");
}

#[test]
fn a_bouncing_ball_is_balanced_and_its_unbounded_gravity_named() {
    // H = 9.81 q is not bounded below (the contact keeps the ball up, not the energy): the
    // balance holds, and the only finding is that one
    let a = audit_of("verdict_bouncing_ball.toml");
    assert!(a.balanced, "{a}");
    assert_eq!(a.findings.len(), 1, "{a}");
    assert!(matches!(&a.findings[0], Finding::NotBoundedBelow { element, .. } if element == "gravity"), "{a}");
}

/// Energy that moves inside one storage counts for the audit's scale: an arm released at rest
/// from where its potential is 0 (`T + V` stays near 0 while 2 J move between them), and a
/// field whose well cancels its other terms. Both are balanced and passive (the scale was `|H|`,
/// about 10⁻¹³ J for the arm: a round-off residual of 10⁻¹⁴ J failed).
#[test]
fn energy_moving_inside_one_storage_sets_the_scale() {
    let arm = "[[element]]\nname = \"arm\"\ntype = \"arm\"\nlengths = [0.5, 0.5]\nmasses = [1.0, 1.0]\n";
    let field = "[[element]]\nname = \"body\"\ntype = \"field\"\nstates = [\"x\", \"p\"]\nkinds = [\"c\", \"i\"]\n\
                 H = \"x^2/2 + p^2/2 - 100*exp(-1000*(x-0.3)^2)\"\ninitial = [0.5, 0.0]\n\n\
                 [[element]]\nname = \"j\"\ntype = \"1\"\n\n[[bond]]\nfrom = \"j\"\nto = \"body.x\"\n\n\
                 [[bond]]\nfrom = \"j\"\nto = \"body.p\"\n";
    for (what, text, moved) in [("the arm", arm, 1.0), ("the field", field, 10.0)] {
        let sys = compile(text);
        let run =
            simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 2.0)).unwrap();
        let audit = run.ledger.audit(AUDIT_TOLERANCE);
        assert!(audit.balanced && audit.passive, "{what}:\n{audit}");
        assert!(run.ledger.energy_scale() > moved, "{what}: scale {}", run.ledger.energy_scale());
    }
}

#[test]
fn a_storage_whose_energy_moves_below_its_last_digit_still_sets_the_scale() {
    // a field near its equilibrium: its 0.012 J changes by less than an ulp a step while its
    // damper dissipates 1e-32 J; the residual of that order is round-off of 0.012 J, which the
    // scale once left out (the block's energy had not changed), failing the balance at 1e-40 J
    let text = include_str!("../fixtures/audit_verdicts_field_at_rest.toml");
    let sys = compile(text);
    let run =
        simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 2.0)).unwrap();
    let audit = run.ledger.audit(AUDIT_TOLERANCE);
    assert!(audit.balanced && audit.passive, "{audit}");
    assert!(run.ledger.energy_scale() > 0.01, "scale {}", run.ledger.energy_scale());
    // at its equilibrium to the last digit (the efforts cancel on the junction: no state moves
    // at all), while the damper still books 1e-37 J a step; this energy is not bounded below,
    // which the audit says, but its balance holds
    let at_rest = text
        .replace("10*(x+y)^2 + 0.3*(x-y)^2", "x^4 + y^4 - 3*x^2*y^2")
        .replace("initial = [0.1, -0.09999999999999998]", "initial = [0.1, 0.2]");
    let sys = compile(&at_rest);
    let run =
        simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 2.0)).unwrap();
    let audit = run.ledger.audit(AUDIT_TOLERANCE);
    assert!(audit.balanced, "{audit}");
}
