//! Random networks with derivative causality (issue 29): trees of junctions carrying masses,
//! springs, capacitors-like storages, dampers, sources and gyrators, with at least one pair of
//! storages that a junction joins rigidly (two masses on a 1-junction, two springs on a
//! 0-junction) or through a transformer. Each compiles to a port-Hamiltonian DAE; started from a
//! random state projected onto its constraints, every discrete-gradient step balances to
//! round-off, the run is passive, and every constraint's residual (the multiplier's output over
//! the step) stays at round-off. Eliminated, the same network is an ODE that keeps the
//! constraints too.

use phs_core::{BondGraph, ConstraintKind, ConstraintMode, ElementId, compile, compile_with};
use phs_elements::*;
use phs_solvers::{Method, SimulationOptions, StartMode, assert_passive, assert_power_balance, simulate};
use phs_testkit::random::Xorshift;

fn below(r: &mut Xorshift, n: u64) -> u64 {
    r.next_u64() % n
}

/// A random tree of junctions with elements, and rigid pairs that put storages in derivative
/// causality.
fn network(seed: u64) -> BondGraph {
    let mut r = Xorshift::new(seed);
    let mut g = BondGraph::new();
    let nj = 2 + below(&mut r, 4) as usize;
    let mut js: Vec<(ElementId, bool)> = Vec::new();
    for i in 0..nj {
        let one = below(&mut r, 2) == 0;
        let j = if one { g.add_one(&format!("j{i}")) } else { g.add_zero(&format!("j{i}")) };
        js.push((j.unwrap(), one));
    }
    for i in 1..nj {
        let parent = js[below(&mut r, i as u64) as usize].0;
        g.bond(parent, js[i].0).unwrap();
    }
    let mut k = 0;
    let mut name = |p: &str| {
        k += 1;
        format!("{p}{k}")
    };
    for &(j, one) in &js {
        // a storage that gives the junction its variable, then a rigid partner of the same kind
        let m = r.uniform(0.5, 3.0);
        if one {
            let a = g.add(&name("m"), Mass::new(m)).unwrap();
            g.bond(j, a).unwrap();
            if below(&mut r, 2) == 0 {
                let b = g.add(&name("m"), Mass::new(r.uniform(0.5, 3.0))).unwrap();
                g.bond(j, b).unwrap();
            } else {
                // a rigid gear to a second mass
                let tf = g.add(&name("tf"), Transformer::new(r.uniform(0.3, 3.0))).unwrap();
                let b = g.add(&name("m"), Mass::new(r.uniform(0.5, 3.0))).unwrap();
                g.bond(j, tf.port(0)).unwrap();
                g.bond(tf.port(1), b).unwrap();
            }
        } else {
            let a = g.add(&name("k"), Spring::new(m * 10.0)).unwrap();
            g.bond(j, a).unwrap();
            let b = g.add(&name("k"), Spring::new(r.uniform(5.0, 30.0))).unwrap();
            g.bond(j, b).unwrap();
        }
        match below(&mut r, 4) {
            0 => {
                let d = g.add(&name("d"), Damper::new(r.uniform(0.1, 2.0))).unwrap();
                g.bond(j, d).unwrap();
            }
            1 => {
                let value = r.uniform(-1.0, 1.0);
                let s = if one {
                    g.add(&name("se"), EffortSource::new(value)).unwrap()
                } else {
                    g.add(&name("sf"), FlowSource::new(value)).unwrap()
                };
                g.bond(s, j).unwrap();
            }
            2 => {
                // a gyrator to a storage of the other kind, with its own junction
                let gy = g.add(&name("gy"), Gyrator::new(r.uniform(0.3, 3.0))).unwrap();
                let e: ElementId = if one {
                    g.add(&name("k"), Spring::new(r.uniform(5.0, 30.0))).unwrap()
                } else {
                    g.add(&name("m"), Mass::new(r.uniform(0.5, 3.0))).unwrap()
                };
                g.bond(j, gy.port(0)).unwrap();
                g.bond(gy.port(1), e).unwrap();
            }
            _ => {}
        }
    }
    g
}

/// The largest |multiplier output| over the run's rows, relative to the largest co-energy-like
/// trace value (the constraint's residual over each step).
fn constraint_residual(r: &phs_solvers::SimulationResult, sys: &phs_core::Phs) -> f64 {
    let mut worst = 0.0f64;
    for c in sys.constraints() {
        if let ConstraintKind::Multiplier { input, .. } = c.kind {
            let col = r.trace.column(&sys.inputs()[input].output).unwrap();
            worst = worst.max(col.iter().skip(1).fold(0.0f64, |m, v| m.max(v.abs())));
        }
    }
    worst
}

#[test]
fn random_networks_with_derivative_causality_balance_are_passive_and_keep_their_constraints() {
    let mut dae = 0;
    for seed in 1..=60u64 {
        let g = network(seed * 7919);
        let sys = match compile(&g) {
            Ok(s) => s,
            // two sources of one kind on a junction: not what this test is about
            Err(phs_core::PhsError::CausalConflict { .. } | phs_core::PhsError::JunctionLoop { .. }) => continue,
            Err(e) => panic!("seed {seed}: {e}"),
        };
        if sys.constraints().is_empty() {
            continue;
        }
        dae += 1;
        let mut rng = Xorshift::new(seed);
        let x0: Vec<f64> = (0..sys.n_states()).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let opts = SimulationOptions {
            start: StartMode::Project,
            ..SimulationOptions::new(Method::DiscreteGradient, 1e-2, 0.3)
        };
        let run = simulate(&sys, &x0, opts).unwrap_or_else(|f| panic!("seed {seed}: {}", f.error));
        assert_power_balance(&run, 1e-11);
        assert_passive(&run);
        let scale = run.final_state.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let res = constraint_residual(&run, &sys);
        assert!(res <= 1e-10 * scale, "seed {seed}: a constraint's residual reached {res:e}");
        // solved out: an ODE from the same projected start keeps the constraints too
        let ode = compile_with(&g, ConstraintMode::Eliminate).unwrap();
        let run = simulate(&ode, &x0, opts).unwrap_or_else(|f| panic!("seed {seed} (eliminated): {}", f.error));
        assert_power_balance(&run, 1e-11);
        let res = constraint_residual(&run, &ode);
        assert!(res <= 1e-10 * scale, "seed {seed} (eliminated): a constraint's residual reached {res:e}");
    }
    eprintln!("{dae} of 60 random networks were DAEs");
    assert!(dae >= 20, "only {dae} of 60 random networks had derivative causality");
}
