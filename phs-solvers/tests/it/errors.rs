//! Every error variant, triggered on purpose; each message must name the culprit.

use phs_core::{
    BondGraph, DirectPhs, ElementId, Interconnection, Matrix, Measure, QuadraticEnergy, SignalError, Variable, compile,
};
use phs_core::{PhsError, StorageKind};
use phs_elements::*;

fn msg(e: &PhsError) -> String {
    e.to_string()
}

/// A 1-junction `v` with a mass, for tests that need a valid neighbour.
fn base() -> (BondGraph, ElementId) {
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let m = g.add("mass", Mass::new(1.0)).unwrap();
    g.bond(v, m).unwrap();
    (g, v)
}

#[test]
fn duplicate_and_invalid_names() {
    let (mut g, _) = base();
    let e = g.add("mass", Mass::new(2.0)).unwrap_err();
    assert!(matches!(e, PhsError::DuplicateName { ref name } if name == "mass"), "{e}");
    let e = g.add("a.b", Spring::new(1.0)).unwrap_err();
    assert!(matches!(e, PhsError::InvalidName { .. }) && msg(&e).contains("a.b"), "{e}");
    let e = g.add("", Spring::new(1.0)).unwrap_err();
    assert!(matches!(e, PhsError::InvalidName { .. }), "{e}");
}

#[test]
fn unknown_element() {
    let (g, _) = base();
    let e = g.expect_id("masss").unwrap_err();
    assert!(matches!(e, PhsError::UnknownElement { .. }) && msg(&e).contains("masss"), "{e}");
}

#[test]
fn no_such_port() {
    let (mut g, v) = base();
    let tf = g.add("lever", Transformer::new(2.0)).unwrap();
    let e = g.bond(v, tf.port(2)).unwrap_err();
    assert!(matches!(e, PhsError::NoSuchPort { .. }) && msg(&e).contains("lever"), "{e}");
    let sub = g.add_subsystem("sub", BondGraph::new()).unwrap();
    let e = g.port_named(sub, "plant").unwrap_err();
    assert!(matches!(e, PhsError::NoSuchPort { .. }) && msg(&e).contains("plant"), "{e}");
}

#[test]
fn port_connected_twice() {
    let (mut g, _) = base();
    let w = g.add_one("w").unwrap();
    let mass = g.expect_id("mass").unwrap();
    let e = g.bond(w, mass).unwrap_err();
    assert!(matches!(e, PhsError::PortConnectedTwice { .. }), "{e}");
    assert!(msg(&e).contains("mass") && msg(&e).contains("'v'"), "{e}");
}

#[test]
fn dangling_ports() {
    let (mut g, _) = base();
    g.add("spring", Spring::new(1.0)).unwrap();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, PhsError::DanglingPort { .. }) && msg(&e).contains("spring"), "{e}");

    // a subsystem port left open outside
    let mut inner = BondGraph::new();
    let p = inner.add_port("plant", Variable::Effort).unwrap();
    let m = inner.add("m", Mass::new(1.0)).unwrap();
    inner.bond(p, m).unwrap();
    let mut g = BondGraph::new();
    g.add_subsystem("ctrl", inner).unwrap();
    let e = compile(&g).unwrap_err();
    assert!(
        matches!(e, PhsError::DanglingPort { ref element, ref port } if element == "ctrl" && port == "plant"),
        "{e}"
    );
}

#[test]
fn wrong_port_kinds() {
    let (mut g, v) = base();
    let blk = g.add_block("gain", Gain::new(2.0)).unwrap();
    let e = g.bond(v, blk).unwrap_err();
    assert!(matches!(e, PhsError::WrongPortKind { .. }) && msg(&e).contains("gain"), "{e}");
    let tf = g.add("lever", Transformer::new(2.0)).unwrap();
    let e = g.bond(v, tf).unwrap_err();
    assert!(matches!(e, PhsError::WrongPortKind { .. }) && msg(&e).contains(".port(k)"), "{e}");
    let mass = g.expect_id("mass").unwrap();
    let e = g.link(Measure::state(mass), mass, "ratio").unwrap_err();
    assert!(matches!(e, PhsError::WrongPortKind { .. }) && msg(&e).contains("mass"), "{e}");
    let e = g.bond(v, v).unwrap_err();
    assert!(matches!(e, PhsError::SelfBond { .. }) && msg(&e).contains("to itself"), "{e}");
}

/// A junction that nothing can set the common variable of is named as such, not as a loop.
#[test]
fn a_lone_spring_on_a_one_junction_is_undetermined_not_a_loop() {
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let s = g.add("s", Spring::new(1.0)).unwrap();
    g.bond(v, s).unwrap();
    let e = phs_core::compile(&g).unwrap_err();
    assert!(
        matches!(&e, PhsError::UndeterminedJunction { junction, variable, .. } if junction == "v" && variable == "flow"),
        "{e}"
    );
}

fn compile_one(element: impl phs_core::IntoElement) -> PhsError {
    let (mut g, v) = base();
    let x = g.add("culprit", element).unwrap();
    g.bond(v, x).unwrap();
    compile(&g).unwrap_err()
}

#[test]
fn non_physical_parameters() {
    for (e, param) in [
        (compile_one(Spring::new(-1.0)), "stiffness"),
        (compile_one(Spring::new(f64::NAN)), "stiffness"),
        (compile_one(Damper::new(-0.5)), "damping"),
        (compile_one(Capacitor::new(0.0)), "capacitance"),
        (compile_one(HardeningSpring::new(1.0, -2.0)), "hardening"),
    ] {
        assert!(matches!(e, PhsError::NonPhysicalParameter { .. }), "{e}");
        assert!(msg(&e).contains("culprit") && msg(&e).contains(param), "{e}");
    }
    // a mass ≤ 0 (a second mass on its own junction avoids derivative causality)
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let m = g.add("heavy", Mass::new(0.0)).unwrap();
    g.bond(v, m).unwrap();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, PhsError::NonPhysicalParameter { ref element, .. } if element == "heavy"), "{e}");
    assert!(msg(&e).contains("mass m [kg]") && msg(&e).contains("> 0"), "{e}");
    // NaN in a source profile
    let e = compile_one(EffortSource::new(Profile::Step { time: f64::NAN, before: 0.0, after: 1.0 }));
    assert!(matches!(e, PhsError::NonPhysicalParameter { .. }) && msg(&e).contains("time"), "{e}");
    // a minimum-jerk move of zero duration
    let e = compile_one(EffortSource::new(Profile::minimum_jerk(0.0, 1.0, 0.0)));
    assert!(msg(&e).contains("duration"), "{e}");
}

#[test]
fn zero_ratio_where_the_transformer_divides() {
    // spring (sets effort) on port 0, mass (sets flow) on port 1: e₁ = e₀ / n
    let mut g = BondGraph::new();
    let s = g.add("spring", Spring::new(1.0)).unwrap();
    let tf = g.add("lever", Transformer::new(0.0)).unwrap();
    let m = g.add("mass", Mass::new(1.0)).unwrap();
    g.bond(s, tf.port(0)).unwrap();
    g.bond(tf.port(1), m).unwrap();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, PhsError::NonPhysicalParameter { ref element, .. } if element == "lever"), "{e}");
    assert!(msg(&e).contains("divides"), "{e}");
}

#[test]
fn unconnected_modulation_and_double_links() {
    let (mut g, v) = base();
    let mtf = g.add("mtf", ModulatedTransformer).unwrap();
    let s = g.add("spring", Spring::new(1.0)).unwrap();
    g.bond(v, mtf.port(0)).unwrap();
    g.bond(mtf.port(1), s).unwrap();
    let e = compile(&g).unwrap_err();
    assert!(
        matches!(e, PhsError::UnconnectedModulation { ref element, ref input } if element == "mtf" && input == "ratio"),
        "{e}"
    );
    let c = g.add_block("c", Constant::new(1.0)).unwrap();
    g.link(Measure::output(c, "value"), mtf, "ratio").unwrap();
    let e = g.link(Measure::output(c, "value"), mtf, "ratio").unwrap_err();
    assert!(matches!(e, PhsError::InputLinkedTwice { .. }) && msg(&e).contains("mtf"), "{e}");
    assert!(compile(&g).is_ok());
}

#[test]
fn derivative_causality_refused_names_both_masses() {
    let mut g = BondGraph::new();
    let v = g.add_one("rigid").unwrap();
    let m1 = g.add("m1", Mass::new(1.0)).unwrap();
    let m2 = g.add("m2", Mass::new(2.0)).unwrap();
    g.bond(v, m1).unwrap();
    g.bond(v, m2).unwrap();
    // kept as a constraint by default; refused when asked
    let sys = compile(&g).unwrap();
    assert_eq!(sys.constraints().len(), 1);
    assert_eq!(sys.constraints()[0].element, "m2");
    let e = phs_core::compile_with(&g, phs_core::ConstraintMode::Refuse).unwrap_err();
    match &e {
        PhsError::DerivativeCausality { element, forced_by, via, .. } => {
            assert_eq!(element, "m2");
            assert_eq!(forced_by, "m1");
            assert!(via.contains("rigid"));
        }
        other => panic!("expected derivative causality, got {other}"),
    }
    assert!(msg(&e).contains("Hint"), "{e}");
}

#[test]
fn causal_conflict_of_two_effort_sources() {
    let mut g = BondGraph::new();
    let j = g.add_zero("node").unwrap();
    let a = g.add("battery_a", EffortSource::new(1.0)).unwrap();
    let b = g.add("battery_b", EffortSource::new(2.0)).unwrap();
    let r = g.add("load", phs_elements::Resistor::new(1.0)).unwrap();
    g.bond(a, j).unwrap();
    g.bond(b, j).unwrap();
    g.bond(j, r).unwrap();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, PhsError::CausalConflict { .. }), "{e}");
    assert!(msg(&e).contains("battery_a") && msg(&e).contains("battery_b") && msg(&e).contains("node"), "{e}");
}

#[test]
fn undetermined_junction_loop() {
    // a spring with two parallel bonds to a 1-junction: the loop flow is undetermined
    let mut g = BondGraph::new();
    let c = g.add_zero("c").unwrap();
    let one = g.add_one("loop").unwrap();
    let s = g.add("spring", Spring::new(1.0)).unwrap();
    g.bond(s, c).unwrap();
    g.bond(c, one).unwrap();
    g.bond(c, one).unwrap();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, PhsError::JunctionLoop { ref elements } if elements.contains(&"loop".to_string())), "{e}");
}

#[test]
fn signal_loop() {
    let (mut g, _) = base();
    let a = g.add_block("a", Gain::new(1.0)).unwrap();
    let b = g.add_block("b", Gain::new(1.0)).unwrap();
    g.link(Measure::output(a, "value"), b, "input").unwrap();
    g.link(Measure::output(b, "value"), a, "input").unwrap();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, PhsError::SignalLoop { ref blocks } if blocks.len() == 2), "{e}");
}

#[test]
fn direct_phs_structure_checks() {
    let h = || QuadraticEnergy::diagonal(&[1.0, 1.0]);
    let e = DirectPhs::builder(&["a", "b"], h())
        .interconnection(Matrix::from_rows(&[&[0.0, 1.0], &[1.0, 0.0]]))
        .build("bad_j")
        .unwrap_err();
    assert!(matches!(e, PhsError::NotSkewSymmetric { ref element, row: 0, col: 1, .. } if element == "bad_j"), "{e}");
    let e = DirectPhs::builder(&["a", "b"], h())
        .dissipation(Matrix::from_rows(&[&[1.0, 0.5], &[0.0, 1.0]]))
        .build("asym_r")
        .unwrap_err();
    assert!(matches!(e, PhsError::NotSymmetric { .. }) && msg(&e).contains("asym_r"), "{e}");
    let e = DirectPhs::builder(&["a", "b"], h())
        .dissipation(Matrix::from_rows(&[&[1.0, 2.0], &[2.0, 1.0]]))
        .build("active_r")
        .unwrap_err();
    assert!(
        matches!(e, PhsError::NotPositiveSemidefinite { eigenvalue, .. } if (eigenvalue + 1.0).abs() < 1e-12),
        "{e}"
    );
    // a state-dependent J that stops being skew away from zero is caught at the initial state
    let e = DirectPhs::builder(&["a", "b"], h())
        .interconnection(Matrix::function(2, 2, vec![(0, 1), (1, 0)], |x, _, v| {
            v[0] = 1.0 + x[0];
            v[1] = -1.0;
        }))
        .initial(&[0.5, 0.0])
        .build("bad_fn")
        .unwrap_err();
    assert!(matches!(e, PhsError::NotSkewSymmetric { .. }) && msg(&e).contains("bad_fn"), "{e}");
}

#[test]
fn dimension_mismatch() {
    let e = DirectPhs::builder(&["a", "b"], QuadraticEnergy::diagonal(&[1.0, 1.0]))
        .initial(&[1.0])
        .build("short")
        .unwrap_err();
    assert!(matches!(e, PhsError::DimensionMismatch { expected: 2, found: 1, .. }) && msg(&e).contains("short"), "{e}");
    let e = DirectPhs::builder(&["a"], QuadraticEnergy::diagonal(&[1.0, 1.0])).build("h").unwrap_err();
    assert!(matches!(e, PhsError::DimensionMismatch { .. }) && msg(&e).contains("Hamiltonian"), "{e}");
}

#[test]
fn not_passive_resistor() {
    let e = compile_one(NonlinearResistor::new(|f| (-f, -1.0)));
    assert!(matches!(e, PhsError::NotPassive { ref element, .. } if element == "culprit"), "{e}");
}

#[test]
fn unknown_system_port() {
    let spring = DirectPhs::builder(&["q"], QuadraticEnergy::diagonal(&[1.0]))
        .port("end", Variable::Flow, &[1.0])
        .build("spring")
        .unwrap();
    let mut ic = Interconnection::new();
    ic.add("s", spring).unwrap();
    let e = ic.connect("s.tip", "s.end").unwrap_err();
    assert!(
        matches!(e, PhsError::UnknownSystemPort { ref port, ref available, .. } if port == "tip" && available == "end"),
        "{e}"
    );
}

#[test]
fn unmeasurable_signal() {
    let (mut g, v) = base();
    let d = g.add("damper", Damper::new(1.0)).unwrap();
    g.bond(v, d).unwrap();
    let blk = g.add_block("sensor", Gain::new(1.0)).unwrap();
    g.link(Measure::effort(d), blk, "input").unwrap();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, PhsError::UnmeasurableSignal { ref block, .. } if block == "sensor"), "{e}");
    assert!(msg(&e).contains("damper"), "{e}");
}

#[test]
fn non_finite_and_failing_blocks_at_evaluation() {
    type Law = fn(f64, &[f64], &mut [f64]) -> Result<(), SignalError>;
    let build = |f: Law| {
        let mut g = BondGraph::new();
        let v = g.add_one("v").unwrap();
        let m = g.add("mass", Mass::new(1.0)).unwrap();
        let s = g.add("spring", Spring::new(1.0)).unwrap();
        let mse = g.add("push", ModulatedEffortSource).unwrap();
        g.bond(mse, v).unwrap();
        g.bond(v, m).unwrap();
        g.bond(v, s).unwrap();
        let blk = g.add_block("law", FnBlock::new(&["v"], &["force"], f)).unwrap();
        g.link(Measure::flow(v), blk, "v").unwrap();
        g.link(Measure::output(blk, "force"), mse, "value").unwrap();
        compile(&g).unwrap()
    };
    let sys = build(|_, _, out| {
        out[0] = f64::NAN;
        Ok(())
    });
    let mut ws = sys.workspace();
    let e = sys.update(0.0, &[0.0, 0.0], &[], &mut ws).unwrap_err();
    assert!(matches!(e, PhsError::NonFinite { ref element, .. } if element == "law"), "{e}");
    assert!(msg(&e).contains("law.force"), "{e}");
    let sys = build(|t, _, _| Err(SignalError::new(format!("sensor dropout at t = {t}"))));
    let mut ws = sys.workspace();
    let e = sys.update(0.5, &[0.0, 0.0], &[], &mut ws).unwrap_err();
    assert!(matches!(e, PhsError::SignalBlock { ref block, .. } if block == "law") && msg(&e).contains("0.5"), "{e}");
}

#[test]
fn resistive_loop_that_cannot_converge() {
    // two resistors on a 1-junction form a loop; a law that reports a wrong (zero) slope
    // leaves Newton with an infinite conductance and no way forward
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let m = g.add("mass", Mass::new(1.0).with_initial(1.0)).unwrap();
    let c = g.add_zero("c").unwrap();
    let sr = g.add_one("series").unwrap();
    let s = g.add("spring", Spring::new(1.0).with_initial(1.0)).unwrap();
    let d1 = g.add("sticky", NonlinearResistor::new(|f: f64| (10.0 * f, 0.0))).unwrap();
    let d2 = g.add("sticky2", NonlinearResistor::new(|f: f64| (10.0 * f, 0.0))).unwrap();
    g.bond(v, m).unwrap();
    g.bond(v, c).unwrap();
    g.bond(c, s).unwrap();
    g.bond(c, sr).unwrap();
    g.bond(sr, d1).unwrap();
    g.bond(sr, d2).unwrap();
    let sys = compile(&g).unwrap();
    let mut ws = sys.workspace();
    let mut xdot = [0.0; 2];
    let e = sys.rhs(0.0, &sys.initial_state(), &[], &mut ws, &mut xdot).unwrap_err();
    assert!(matches!(e, PhsError::ResistiveLoopDiverged { ref elements, .. } if elements.len() == 2), "{e}");
    assert!(msg(&e).contains("sticky"), "{e}");
}

#[test]
fn nonlinear_storage_is_accepted_and_evaluated() {
    // not an error: the positive control for the checks above
    let law = NonlinearStorage::new(StorageKind::C, |q| q.powi(4) / 4.0, |q| q.powi(3), |q| 3.0 * q * q);
    let (mut g, v) = base();
    let s = g.add("quartic", law.with_initial(2.0)).unwrap();
    g.bond(v, s).unwrap();
    let sys = compile(&g).unwrap();
    assert_eq!(sys.hamiltonian(&sys.initial_state()), 4.0);
}

#[test]
fn a_state_that_overflows_is_named() {
    // explicit Euler far beyond its stability limit (ω h = 10³): the oscillation grows about a
    // thousandfold per step until a state overflows; 2 and 20 states (the step's energy sums are
    // formed in order below 16 terms and in lanes above)
    for n in [1, 10] {
        let sys = compile(&phs_testkit::reference::chain(n, 1.0, 1e6, 0.0, &[1.0]).unwrap()).unwrap();
        let opts = phs_solvers::SimulationOptions::new(phs_solvers::Method::Euler, 1.0, 1e3);
        let failed = phs_solvers::simulate(&sys, &sys.initial_state(), opts).unwrap_err();
        match &failed.error {
            phs_solvers::SolverError::NonFinite { state, step, .. } => {
                assert!(sys.state_id(state).is_some(), "n = {n}: not a state: {state}");
                assert!((50..500).contains(step), "n = {n}: at step {step}");
                // what was computed before is returned, finite
                assert_eq!(failed.partial.final_time, *step as f64);
                assert!(failed.partial.final_state.iter().all(|v| v.is_finite()));
            }
            e => panic!("n = {n}: {e}"),
        }
    }
}
