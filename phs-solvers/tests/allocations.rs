//! The per-step path allocates nothing after set-up: a counting global allocator around a few
//! hundred steps of every integrator, on a model with a modulated transformer driven by a
//! state-dependent signal block (and in sampled mode), and on a large linear chain that takes
//! the sparse LU path.
//!
//! Only the allocations of the thread that steps are counted: the test harness has threads of
//! its own (its output capture, other test binaries' work is in other processes) and they may
//! allocate at any moment, which once made this test fail one run in three on a loaded
//! machine. The step itself uses no other thread: every faer call in the solvers passes
//! `Par::Seq`, and the test checks that the runs start no thread.

use phs_core::compile;
use phs_solvers::{DENSE_LIMIT, Method, SignalMode, Simulation, SimulationOptions};
use phs_testkit::measure::{ThreadCountingAllocator, allocations_in};
use phs_testkit::reference;

/// A mass-spring whose force comes through a low-pass, an integrator, a rate limiter, a latch
/// and a sample-and-hold, at 100 Hz, 1 kHz, continuous and the run's default.
const BLOCKS: &str = include_str!("fixtures/allocations_blocks.toml");
const PENDULUM: &str = include_str!("fixtures/allocations_pendulum_cartesian.toml");

#[global_allocator]
static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;

fn allocations_during(steps: usize, sim: &mut Simulation<'_>) -> usize {
    allocations_in(|| {
        for _ in 0..steps {
            sim.step().expect("step");
        }
    })
    .1
}

/// The threads of this process, from /proc (Linux); `None` elsewhere.
fn thread_count() -> Option<usize> {
    std::fs::read_dir("/proc/self/task").ok().map(|d| d.count())
}

// The counter is per thread, so the harness's other threads cannot disturb it. This is the
// binary's only test, so the process's thread count is stable and shows that no step hands
// work to a thread pool (a pool starts its threads on first use).
#[test]
fn steps_do_not_allocate() {
    let threads_before = thread_count();
    let lever = compile(&reference::modulated_lever().unwrap()).unwrap();
    for method in Method::ALL {
        for mode in [SignalMode::Continuous, SignalMode::Sampled { rate: 50.0 }] {
            let opts = SimulationOptions { mode, ..SimulationOptions::new(method, 1e-3, 1.0) };
            let mut sim = Simulation::new(&lever, &lever.initial_state(), opts).unwrap();
            let n = allocations_during(300, &mut sim);
            assert_eq!(n, 0, "{method} ({mode:?}): {n} allocations in 300 steps");
        }
    }
    // the stateful blocks, at their own rates beside continuous ones (state committed per step
    // and per sample, outputs held): from a model file
    let blocks = phs_model::Model::from_toml(BLOCKS, "blocks.toml").unwrap().compile().unwrap();
    for method in [Method::DiscreteGradient, Method::Gauss2, Method::Rk4] {
        for mode in [SignalMode::Continuous, SignalMode::Sampled { rate: 250.0 }] {
            let opts = SimulationOptions { mode, ..SimulationOptions::new(method, 1e-3, 1.0) };
            let mut sim = Simulation::new(&blocks, &blocks.initial_state(), opts).unwrap();
            assert_eq!(sim.clock().rate_groups().len(), if mode == SignalMode::Continuous { 2 } else { 3 });
            let n = allocations_during(300, &mut sim);
            assert_eq!(n, 0, "stateful blocks, {method} ({mode:?}): {n} allocations in 300 steps");
        }
    }
    // constraints: a holonomic one (the Cartesian pendulum, from a model file) and a multiplier
    // (two masses rigidly joined, on a spring), each stepped with states and multipliers together
    let pendulum = phs_model::Model::from_toml(PENDULUM, "pendulum.toml").unwrap().compile().unwrap();
    let mut g = phs_core::BondGraph::new();
    {
        use phs_elements::{Mass, Spring};
        let v = g.add_one("v").unwrap();
        let m1 = g.add("m1", Mass::new(1.0).with_initial(0.5)).unwrap();
        let m2 = g.add("m2", Mass::new(2.0).with_initial(1.0)).unwrap();
        let k = g.add("k", Spring::new(40.0)).unwrap();
        for e in [m1, m2, k] {
            g.bond(v, e).unwrap();
        }
    }
    let rigid = compile(&g).unwrap();
    for (name, sys) in [("pendulum", &pendulum), ("rigid pair", &rigid)] {
        assert!(!sys.constraints().is_empty());
        for method in [Method::DiscreteGradient, Method::Midpoint] {
            let mut sim =
                Simulation::new(sys, &sys.initial_state(), SimulationOptions::new(method, 1e-2, 10.0)).unwrap();
            let n = allocations_during(300, &mut sim);
            assert_eq!(n, 0, "{name}, {method}: {n} allocations in 300 steps");
        }
    }
    // a linear chain above the dense limit: factored once by faer's sparse LU, then solves
    let masses = DENSE_LIMIT;
    let chain = compile(&reference::chain(masses, 1.0, 100.0, 0.5, &[0.1, -0.2, 0.3]).unwrap()).unwrap();
    assert!(chain.n_states() > DENSE_LIMIT);
    for method in [Method::DiscreteGradient, Method::Gauss2] {
        let mut sim =
            Simulation::new(&chain, &chain.initial_state(), SimulationOptions::new(method, 1e-3, 1.0)).unwrap();
        sim.step().unwrap(); // the first step factors
        let n = allocations_during(100, &mut sim);
        assert_eq!(n, 0, "{method} on a {}-state chain: {n} allocations in 100 steps", chain.n_states());
    }
    // a nonlinear chain: the sparse LU is refactored (numerically) at every step
    let mut g = phs_core::BondGraph::new();
    let mut prev = None;
    for i in 0..masses {
        use phs_elements::{Damper, HardeningSpring, Mass};
        let v = g.add_one(&format!("v{i}")).unwrap();
        let m = g.add(&format!("m{i}"), Mass::new(1.0).with_initial(0.1 * (i % 3) as f64)).unwrap();
        let d = g.add(&format!("d{i}"), Damper::new(0.5)).unwrap();
        let s = g.add(&format!("s{i}"), HardeningSpring::new(100.0, 1000.0)).unwrap();
        g.bond(v, m).unwrap();
        g.bond(v, d).unwrap();
        match prev {
            None => {
                g.bond(v, s).unwrap();
            }
            Some(p) => {
                let c = g.add_zero(&format!("c{i}")).unwrap();
                g.bond(p, c).unwrap();
                g.bond(c, s).unwrap();
                g.bond(c, v).unwrap();
            }
        }
        prev = Some(v);
    }
    let hard = compile(&g).unwrap();
    assert!(!hard.is_linear());
    let mut sim =
        Simulation::new(&hard, &hard.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 1.0))
            .unwrap();
    sim.step().unwrap();
    let n = allocations_during(50, &mut sim);
    assert_eq!(n, 0, "nonlinear {}-state chain: {n} allocations in 50 steps", hard.n_states());
    // an arm (its energy's scratch kept inside it) with its tip held by springs: the tip
    // Jacobian's modulated transformers and the Hessian's dual numbers in every step
    let mut r = phs_testkit::random::Xorshift::new(9);
    let arm = phs_elements::Arm::new(phs_testkit::arms::random_chain(&mut r, 4))
        .unwrap()
        .with_initial(&[0.3, -0.2, 0.1, 0.4], &[0.5, 0.0, -0.5, 0.2])
        .with_damping(&[0.1; 4]);
    let mut g = phs_core::BondGraph::new();
    let part = arm.add_to(&mut g, "arm").unwrap();
    for axis in ["x", "y", "z"] {
        let s = g.add(&format!("spring_{axis}"), phs_elements::Spring::new(50.0)).unwrap();
        g.bond(g.port_named(part, &format!("tip_{axis}")).unwrap(), s).unwrap();
    }
    let arm = compile(&g).unwrap();
    for method in [Method::DiscreteGradient, Method::Gauss2] {
        let mut sim = Simulation::new(&arm, &arm.initial_state(), SimulationOptions::new(method, 1e-3, 1.0)).unwrap();
        sim.step().unwrap();
        let n = allocations_during(100, &mut sim);
        assert_eq!(n, 0, "{method} on an arm of 4 joints: {n} allocations in 100 steps");
    }
    if let (Some(before), Some(after)) = (threads_before, thread_count()) {
        assert_eq!(after, before, "the runs started {} thread(s)", after.saturating_sub(before));
    }
}
