//! The per-step path allocates nothing after set-up: a counting global allocator around a few
//! hundred steps of every integrator, on a model with a modulated transformer driven by a
//! state-dependent signal block (and in sampled mode), and on a large linear chain that takes
//! the sparse LU path.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use phs::core::compile;
use phs::reference;
use phs::solvers::{DENSE_LIMIT, Method, SignalMode, Simulation, SimulationOptions};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(steps: usize, sim: &mut Simulation<'_>) -> usize {
    ALLOCS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    for _ in 0..steps {
        sim.step().expect("step");
    }
    COUNTING.store(false, Ordering::SeqCst);
    ALLOCS.load(Ordering::SeqCst)
}

// one test function: the counter is global, so the cases must not run in parallel
#[test]
fn steps_do_not_allocate() {
    let lever = compile(&reference::modulated_lever().unwrap()).unwrap();
    for method in Method::ALL {
        for mode in [SignalMode::Continuous, SignalMode::Sampled { rate: 50.0 }] {
            let opts = SimulationOptions { mode, ..SimulationOptions::new(method, 1e-3, 1.0) };
            let mut sim = Simulation::new(&lever, &lever.initial_state(), opts).unwrap();
            let n = allocations_during(300, &mut sim);
            assert_eq!(n, 0, "{method} ({mode:?}): {n} allocations in 300 steps");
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
    let mut g = phs::core::BondGraph::new();
    let mut prev = None;
    for i in 0..masses {
        use phs::elements::{Damper, HardeningSpring, Mass};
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
}
