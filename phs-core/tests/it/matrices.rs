//! Hand-derived J, R, G and H of the reference systems, compared entry by entry.

use phs_core::{
    BondGraph, DirectPhs, Interconnection, Matrix, Measure, Phs, PhsMatrices, QuadraticEnergy, Variable, compile,
};
use phs_elements::*;
use phs_testkit::reference::{self, DcMotor};

fn mats(sys: &Phs) -> PhsMatrices {
    sys.matrices_at_initial().expect("evaluates")
}

/// `y = Gᵀ∇H` with no feedthrough.
fn assert_collocated(m: &PhsMatrices) {
    assert_eq!(m.output, m.input.transpose(), "output matrix must be Gᵀ");
    assert_eq!(m.feedthrough.nnz(), 0, "no feedthrough expected");
}

#[test]
fn mass_spring_damper_against_a_wall() {
    let (mass, k, b) = (2.0, 50.0, 3.0);
    let sys = compile(&reference::mass_spring_damper(mass, k, b, Profile::constant(1.0)).unwrap()).unwrap();
    assert_eq!(sys.state_names(), ["mass.p", "spring.q"]);
    let m = mats(&sys);
    assert_eq!(m.interconnection.to_rows(), vec![vec![0.0, -1.0], vec![1.0, 0.0]]);
    assert_eq!(m.dissipation.to_rows(), vec![vec![b, 0.0], vec![0.0, 0.0]]);
    assert_eq!(m.input.to_rows(), vec![vec![1.0], vec![0.0]]);
    assert_collocated(&m);
    let x = [0.4, -0.1];
    assert_eq!(sys.hamiltonian(&x), 0.4f64.powi(2) / (2.0 * mass) + 0.5 * k * 0.01);
    assert_eq!(sys.gradient(&x), vec![0.4 / mass, k * -0.1]);
    assert_eq!(sys.hessian(&x).to_rows(), vec![vec![1.0 / mass, 0.0], vec![0.0, k]]);
    assert_eq!(sys.inputs()[0].name, "force.e");
    assert_eq!(sys.inputs()[0].output, "force.f");
    assert!(sys.is_linear());
}

#[test]
fn series_rlc_driven_by_a_voltage_source() {
    let (r, l, c) = (2.0, 0.5, 0.1);
    let sys = compile(&reference::series_rlc(r, l, c, Profile::sine(1.0, 50.0)).unwrap()).unwrap();
    assert_eq!(sys.state_names(), ["inductor.p", "capacitor.q"]);
    let m = mats(&sys);
    // ṗ = V − q/C − R p/L, q̇ = p/L
    assert_eq!(m.interconnection.to_rows(), vec![vec![0.0, -1.0], vec![1.0, 0.0]]);
    assert_eq!(m.dissipation.to_rows(), vec![vec![r, 0.0], vec![0.0, 0.0]]);
    assert_eq!(m.input.to_rows(), vec![vec![1.0], vec![0.0]]);
    assert_collocated(&m);
    assert_eq!(sys.hamiltonian(&[1.0, 0.2]), 1.0 / (2.0 * l) + 0.04 / (2.0 * c));
}

#[test]
fn dc_motor_with_gyrator() {
    let p = DcMotor { resistance: 1.5, inductance: 0.2, torque_constant: 0.05, inertia: 0.02, friction: 0.3 };
    let sys = compile(&reference::dc_motor(p, Profile::constant(12.0)).unwrap()).unwrap();
    assert_eq!(sys.state_names(), ["armature_l.p", "rotor.p"]);
    let m = mats(&sys);
    // z = (i, ω): L di/dt = V − R i − K ω,  J dω/dt = K i − b ω
    let kt = p.torque_constant;
    assert_eq!(m.interconnection.to_rows(), vec![vec![0.0, -kt], vec![kt, 0.0]]);
    assert_eq!(m.dissipation.to_rows(), vec![vec![p.resistance, 0.0], vec![0.0, p.friction]]);
    assert_eq!(m.input.to_rows(), vec![vec![1.0], vec![0.0]]);
    assert_collocated(&m);
}

#[test]
fn two_mass_chain() {
    let (mass, k, b) = (1.5, 40.0, 0.7);
    let sys = compile(&reference::chain(2, mass, k, b, &[]).unwrap()).unwrap();
    assert_eq!(sys.state_names(), ["mass0.p", "spring0.q", "mass1.p", "spring1.q"]);
    let m = mats(&sys);
    // z = (v0, F0, v1, F1): ṗ0 = −F0 − b v0 − F1, q̇0 = v0, ṗ1 = F1 − b v1, q̇1 = v0 − v1
    let j =
        vec![vec![0.0, -1.0, 0.0, -1.0], vec![1.0, 0.0, 0.0, 0.0], vec![0.0, 0.0, 0.0, 1.0], vec![1.0, 0.0, -1.0, 0.0]];
    assert_eq!(m.interconnection.to_rows(), j);
    let mut r = vec![vec![0.0; 4]; 4];
    r[0][0] = b;
    r[2][2] = b;
    assert_eq!(m.dissipation.to_rows(), r);
    assert_eq!((m.input.nrows(), m.input.ncols()), (4, 0));
}

/// A lever: force on a mass at the input side, a spring on the output side of a TF.
fn lever(modulated: bool, n: f64) -> BondGraph {
    let mut g = BondGraph::new();
    let a = g.add_one("a").unwrap();
    let f = g.add("force", EffortSource::new(1.0)).unwrap();
    let mass = g.add("mass", Mass::new(2.0)).unwrap();
    let tf = if modulated {
        let tf = g.add("lever", ModulatedTransformer).unwrap();
        let c = g.add_block("arm", Constant::new(n)).unwrap();
        g.link(Measure::output(c, "value"), tf, "ratio").unwrap();
        tf
    } else {
        g.add("lever", Transformer::new(n)).unwrap()
    };
    let spring = g.add("spring", Spring::new(30.0)).unwrap();
    g.bond(f, a).unwrap();
    g.bond(a, mass).unwrap();
    g.bond(a, tf.port(0)).unwrap();
    g.bond(tf.port(1), spring).unwrap();
    g
}

#[test]
fn lever_transformer() {
    let n = 0.25;
    let sys = compile(&lever(false, n)).unwrap();
    let m = mats(&sys);
    // ṗ = F − n k q, q̇ = n p/m
    assert_eq!(m.interconnection.to_rows(), vec![vec![0.0, -n], vec![n, 0.0]]);
    assert_eq!(m.dissipation.nnz(), 0);
    assert_eq!(m.input.to_rows(), vec![vec![1.0], vec![0.0]]);
    assert!(sys.has_constant_structure());
}

#[test]
fn modulated_transformer_with_constant_signal_equals_the_transformer() {
    let n = 0.25;
    let tf = compile(&lever(false, n)).unwrap();
    let mtf = compile(&lever(true, n)).unwrap();
    assert!(!mtf.has_constant_structure(), "the MTF's ratio is a signal");
    assert_eq!(mats(&tf), mats(&mtf));
    assert_eq!(mtf.signal_names(), ["arm.value"]);
    assert!(mtf.describe().contains("arm.value"), "{}", mtf.describe());
}

/// A cell: port `left` → 1-junction `v` with `mass` and `damper` → port `right`.
fn cell(m: f64, b: f64) -> BondGraph {
    let mut g = BondGraph::new();
    let l = g.add_port("left", Variable::Effort).unwrap();
    let r = g.add_port("right", Variable::Effort).unwrap();
    let v = g.add_one("v").unwrap();
    let mass = g.add("mass", Mass::new(m)).unwrap();
    let damper = g.add("damper", Damper::new(b)).unwrap();
    g.bond(l, v).unwrap();
    g.bond(v, mass).unwrap();
    g.bond(v, damper).unwrap();
    g.bond(v, r).unwrap();
    g
}

#[test]
fn subsystem_used_twice() {
    let (m, b, k1, k2) = (1.0, 0.5, 10.0, 20.0);
    let c = cell(m, b);
    let mut g = BondGraph::new();
    let force = g.add("force", EffortSource::new(1.0)).unwrap();
    let a = g.add_subsystem("a", c.clone()).unwrap();
    let j = g.add_zero("c").unwrap();
    let spring = g.add("spring", Spring::new(k1)).unwrap();
    let bb = g.add_subsystem("b", c).unwrap();
    let wall = g.add("wall_spring", Spring::new(k2)).unwrap();
    g.bond(force, g.port_named(a, "left").unwrap()).unwrap();
    g.bond(g.port_named(a, "right").unwrap(), j).unwrap();
    g.bond(j, spring).unwrap();
    g.bond(j, g.port_named(bb, "left").unwrap()).unwrap();
    g.bond(g.port_named(bb, "right").unwrap(), wall).unwrap();
    let sys = compile(&g).unwrap();
    assert_eq!(sys.state_names(), ["a.mass.p", "spring.q", "b.mass.p", "wall_spring.q"]);
    let mm = mats(&sys);
    // z = (va, F1, vb, F2): ṗa = F − b va − F1, q̇1 = va − vb, ṗb = F1 − b vb − F2, q̇2 = vb
    let jm =
        vec![vec![0.0, -1.0, 0.0, 0.0], vec![1.0, 0.0, -1.0, 0.0], vec![0.0, 1.0, 0.0, -1.0], vec![0.0, 0.0, 1.0, 0.0]];
    assert_eq!(mm.interconnection.to_rows(), jm);
    let mut r = vec![vec![0.0; 4]; 4];
    r[0][0] = b;
    r[2][2] = b;
    assert_eq!(mm.dissipation.to_rows(), r);
    assert_eq!(mm.input.to_rows(), vec![vec![1.0], vec![0.0], vec![0.0], vec![0.0]]);
    let names: Vec<&str> = sys.resistive_ports().iter().map(|r| r.element.as_str()).collect();
    assert_eq!(names, ["a.damper", "b.damper"]);
}

fn direct_msd(m: f64, k: f64, b: f64) -> DirectPhs {
    DirectPhs::builder(&["p", "q"], QuadraticEnergy::diagonal(&[1.0 / m, k]))
        .interconnection(Matrix::from_rows(&[&[0.0, -1.0], &[1.0, 0.0]]))
        .dissipation(Matrix::from_rows(&[&[b, 0.0], &[0.0, 0.0]]))
        .port("force", Variable::Effort, &[1.0, 0.0])
        .build("msd")
        .unwrap()
}

#[test]
fn direct_phs_equals_the_bond_graph() {
    let (m, k, b) = (2.0, 50.0, 3.0);
    let graph = compile(&reference::mass_spring_damper(m, k, b, Profile::constant(0.0)).unwrap()).unwrap();
    let direct = direct_msd(m, k, b).compile("msd").unwrap();
    assert_eq!(direct.state_names(), ["msd.p", "msd.q"]);
    assert_eq!(mats(&graph), mats(&direct));
    // and the same right-hand side at an arbitrary point
    let x = [0.3, -0.2];
    let (mut wg, mut wd) = (graph.workspace(), direct.workspace());
    let (mut fg, mut fd) = ([0.0; 2], [0.0; 2]);
    graph.rhs(0.0, &x, &[], &mut wg, &mut fg).unwrap();
    direct.rhs(0.0, &x, &[], &mut wd, &mut fd).unwrap();
    assert_eq!(fg, fd);
    assert_eq!(graph.hamiltonian(&x), direct.hamiltonian(&x));
}

#[test]
fn interconnection_of_two_phs() {
    let (m, k) = (2.0, 8.0);
    // a mass with a force port `f` (to be connected) and an open force port `push`
    let mass = DirectPhs::builder(&["p"], QuadraticEnergy::diagonal(&[1.0 / m]))
        .port("f", Variable::Effort, &[1.0])
        .port("push", Variable::Effort, &[1.0])
        .build("mass")
        .unwrap();
    // a spring driven by a velocity, returning its force
    let spring = DirectPhs::builder(&["q"], QuadraticEnergy::diagonal(&[k]))
        .port("end", Variable::Flow, &[1.0])
        .build("spring")
        .unwrap();
    let mut ic = Interconnection::new();
    ic.add("a", mass).unwrap();
    ic.add("b", spring).unwrap();
    ic.connect("b.end", "a.f").unwrap();
    let sys = ic.compile().unwrap();
    assert_eq!(sys.state_names(), ["a.p", "b.q"]);
    let mm = mats(&sys);
    // power leaves the spring into the mass: ṗ = k q + push, q̇ = −p/m
    assert_eq!(mm.interconnection.to_rows(), vec![vec![0.0, 1.0], vec![-1.0, 0.0]]);
    assert_eq!(mm.dissipation.nnz(), 0);
    assert_eq!(mm.input.to_rows(), vec![vec![1.0], vec![0.0]]);
    assert_eq!(sys.inputs()[0].name, "a_push.e");
    assert_collocated(&mm);
}

#[test]
fn graph_and_direct_phs_interconnected() {
    // the bond-graph mass–spring–damper's force port driven by a direct spring
    let mut plant = BondGraph::new();
    let port = plant.add_port("port", Variable::Effort).unwrap();
    let v = plant.add_one("v").unwrap();
    let mass = plant.add("mass", Mass::new(1.0)).unwrap();
    let damper = plant.add("damper", Damper::new(2.0)).unwrap();
    plant.bond(port, v).unwrap();
    plant.bond(v, mass).unwrap();
    plant.bond(v, damper).unwrap();
    let spring = DirectPhs::builder(&["q"], QuadraticEnergy::diagonal(&[5.0]))
        .port("end", Variable::Flow, &[1.0])
        .build("spring")
        .unwrap();
    let mut ic = Interconnection::new();
    ic.add("plant", plant).unwrap();
    ic.add("spring", spring).unwrap();
    ic.connect("spring.end", "plant.port").unwrap();
    let sys = ic.compile().unwrap();
    assert_eq!(sys.state_names(), ["plant.mass.p", "spring.q"]);
    let mm = mats(&sys);
    assert_eq!(mm.interconnection.to_rows(), vec![vec![0.0, 1.0], vec![-1.0, 0.0]]);
    assert_eq!(mm.dissipation.to_rows(), vec![vec![2.0, 0.0], vec![0.0, 0.0]]);
    assert_eq!(sys.n_inputs(), 0);
}

#[test]
fn resistive_loop_is_solved() {
    // two dampers in series between a mass and the wall: 1/(1/b1 + 1/b2) in effect
    let (b1, b2) = (3.0, 6.0);
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let mass = g.add("mass", Mass::new(1.0)).unwrap();
    let j = g.add_zero("j").unwrap();
    let d1 = g.add("d1", Damper::new(b1)).unwrap();
    let s = g.add_one("s").unwrap();
    let d2 = g.add("d2", Damper::new(b2)).unwrap();
    let spring = g.add("spring", Spring::new(4.0)).unwrap();
    g.bond(v, mass).unwrap();
    g.bond(v, spring).unwrap();
    g.bond(v, j).unwrap();
    g.bond(j, s).unwrap();
    g.bond(j, d1).unwrap();
    g.bond(s, d2).unwrap();
    let sys = compile(&g).unwrap();
    let mm = mats(&sys);
    // a 0-junction shares the force: the dampers are in series, b = b1 b2 / (b1 + b2)
    let r = mm.dissipation.get(0, 0);
    assert!((r - b1 * b2 / (b1 + b2)).abs() < 1e-12, "R = {r}");
    assert!(sys.resistive_ports().iter().any(|p| p.form == phs_core::ResistiveForm::Conductance));

    // two dampers on one 1-junction (common velocity, forces add) behind a 0-junction: their
    // causality is free and they form an algebraic loop, which the compiler solves
    let mut g = BondGraph::new();
    let v = g.add_one("v").unwrap();
    let mass = g.add("mass", Mass::new(1.0)).unwrap();
    let c = g.add_zero("c").unwrap();
    let sr = g.add_one("series").unwrap();
    let d1 = g.add("d1", Damper::new(b1)).unwrap();
    let d2 = g.add("d2", Damper::new(b2)).unwrap();
    let spring = g.add("spring", Spring::new(4.0)).unwrap();
    g.bond(v, mass).unwrap();
    g.bond(v, c).unwrap();
    g.bond(c, spring).unwrap();
    g.bond(c, sr).unwrap();
    g.bond(sr, d1).unwrap();
    g.bond(sr, d2).unwrap();
    let sys = compile(&g).unwrap();
    assert!(sys.notes().iter().any(|n| n.contains("algebraic loop")), "{:?}", sys.notes());
    let mm = mats(&sys);
    // the spring force F drives the damper pair: F = (b1 + b2) f, so q̇ = v − F/(b1 + b2)
    let expected = 1.0 / (b1 + b2);
    let r = mm.dissipation.get(1, 1);
    assert!((r - expected).abs() < 1e-12, "R = {r}, expected {expected}");
}

#[test]
fn subsystems_nest_to_any_depth() {
    // a pair of cells is itself a subsystem; two pairs in series make four masses
    let mut pair = BondGraph::new();
    let l = pair.add_port("left", Variable::Effort).unwrap();
    let r = pair.add_port("right", Variable::Effort).unwrap();
    let a = pair.add_subsystem("a", cell(1.0, 0.5)).unwrap();
    let b = pair.add_subsystem("b", cell(2.0, 0.5)).unwrap();
    let c = pair.add_zero("c").unwrap();
    let s = pair.add("spring", Spring::new(10.0)).unwrap();
    pair.bond(l, pair.port_named(a, "left").unwrap()).unwrap();
    pair.bond(pair.port_named(a, "right").unwrap(), c).unwrap();
    pair.bond(c, s).unwrap();
    pair.bond(c, pair.port_named(b, "left").unwrap()).unwrap();
    pair.bond(pair.port_named(b, "right").unwrap(), r).unwrap();
    let mut g = BondGraph::new();
    let force = g.add("force", EffortSource::new(1.0)).unwrap();
    let p1 = g.add_subsystem("p1", pair.clone()).unwrap();
    let j = g.add_zero("j").unwrap();
    let k = g.add("link", Spring::new(20.0)).unwrap();
    let p2 = g.add_subsystem("p2", pair).unwrap();
    let wall = g.add("wall", Spring::new(30.0)).unwrap();
    g.bond(force, g.port_named(p1, "left").unwrap()).unwrap();
    g.bond(g.port_named(p1, "right").unwrap(), j).unwrap();
    g.bond(j, k).unwrap();
    g.bond(j, g.port_named(p2, "left").unwrap()).unwrap();
    g.bond(g.port_named(p2, "right").unwrap(), wall).unwrap();
    let sys = compile(&g).unwrap();
    assert_eq!(
        sys.state_names(),
        ["p1.a.mass.p", "p1.b.mass.p", "p1.spring.q", "link.q", "p2.a.mass.p", "p2.b.mass.p", "p2.spring.q", "wall.q"]
    );
    let mm = mats(&sys);
    // a chain of four masses: the spring between masses i and i+1 has q̇ = v_i − v_{i+1}
    let j_rows = mm.interconnection.to_rows();
    for (q, (left, right)) in [(2, (0, 1)), (3, (1, 4)), (6, (4, 5))] {
        assert_eq!(j_rows[q][left], 1.0, "spring {q}");
        assert_eq!(j_rows[q][right], -1.0, "spring {q}");
    }
    assert_eq!(j_rows[7][5], 1.0);
    assert_eq!(sys.subsystem_ports().len(), 12, "{:?}", sys.subsystem_ports());
    assert!(sys.subsystem_ports().contains(&("p2.b".to_string(), "right".to_string())));
}
