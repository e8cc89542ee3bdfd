//! Steps per second of the discrete gradient on a chain of N masses, springs and dampers,
//! against a hand-written implicit-midpoint step for the same chain (tridiagonal, factored
//! once, Thomas algorithm): the fastest this linear problem can be stepped, as a baseline
//! measured in the same run.
//! Run: `cargo bench --bench steps` (add `-- --quick` for a short run).

use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use phs::core::compile;
use phs::reference::chain;
use phs::solvers::{Method, Simulation, SimulationOptions};

const M: f64 = 1.0;
const K: f64 = 100.0;
const B: f64 = 0.5;
const DT: f64 = 1e-3;

/// Implicit midpoint for the chain in the ordering y = (q0, p0, q1, p1, …), where
/// A = ∂ẏ/∂y is tridiagonal: (I − h/2 A) y' = (I + h/2 A) y.
struct Tridiagonal {
    lower: Vec<f64>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    // Thomas factorization of I − h/2 A
    c: Vec<f64>,
    denom: Vec<f64>,
    rhs: Vec<f64>,
}

impl Tridiagonal {
    fn new(n_masses: usize) -> Self {
        let n = 2 * n_masses;
        let (mut lower, mut diag, mut upper) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n_masses {
            let (q, p) = (2 * i, 2 * i + 1);
            // q̇_0 = v_0 (spring 0 to the wall), q̇_i = v_{i−1} − v_i
            if i == 0 {
                upper[q] = 1.0 / M;
            } else {
                lower[q] = 1.0 / M;
                upper[q] = -1.0 / M;
            }
            // ṗ_0 = −k q_0 − k q_1 − b v_0,  ṗ_i = k q_i − k q_{i+1} − b v_i
            lower[p] = if i == 0 { -K } else { K };
            diag[p] = -B / M;
            if i + 1 < n_masses {
                upper[p] = -K;
            }
        }
        let h2 = 0.5 * DT;
        let mut c = vec![0.0; n];
        let mut denom = vec![0.0; n];
        for r in 0..n {
            let (a, b, cc) = (-h2 * lower[r], 1.0 - h2 * diag[r], -h2 * upper[r]);
            let d = if r == 0 { b } else { b - a * c[r - 1] };
            denom[r] = d;
            c[r] = cc / d;
        }
        Self { lower, diag, upper, c, denom, rhs: vec![0.0; n] }
    }

    fn step(&mut self, y: &mut [f64]) {
        let n = y.len();
        let h2 = 0.5 * DT;
        for r in 0..n {
            let mut v = y[r] + h2 * self.diag[r] * y[r];
            if r > 0 {
                v += h2 * self.lower[r] * y[r - 1];
            }
            if r + 1 < n {
                v += h2 * self.upper[r] * y[r + 1];
            }
            self.rhs[r] = v;
        }
        for r in 0..n {
            let a = -h2 * self.lower[r];
            let prev = if r == 0 { 0.0 } else { self.rhs[r - 1] };
            self.rhs[r] = (self.rhs[r] - a * prev) / self.denom[r];
        }
        y[n - 1] = self.rhs[n - 1];
        for r in (0..n - 1).rev() {
            y[r] = self.rhs[r] - self.c[r] * y[r + 1];
        }
    }
}

fn p0(n: usize) -> Vec<f64> {
    (0..n).map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.5).collect()
}

/// The baseline agrees with the discrete gradient (which is implicit midpoint on this chain).
fn check_baseline(n: usize) {
    let sys = compile(&chain(n, M, K, B, &p0(n)).unwrap()).unwrap();
    let x0 = sys.initial_state();
    let mut sim = Simulation::new(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient, DT, 10.0 * DT)).unwrap();
    while sim.step().unwrap() {}
    // bond-graph order (p_i, q_i) → baseline order (q_i, p_i)
    let mut y: Vec<f64> = (0..n).flat_map(|i| [x0[2 * i + 1], x0[2 * i]]).collect();
    let mut tri = Tridiagonal::new(n);
    for _ in 0..10 {
        tri.step(&mut y);
    }
    let x = sim.state();
    let err = (0..n).map(|i| (x[2 * i] - y[2 * i + 1]).abs().max((x[2 * i + 1] - y[2 * i]).abs())).fold(0.0, f64::max);
    assert!(err < 1e-12, "baseline and discrete gradient differ by {err:e} for N = {n}");
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain_steps");
    group.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for n in [10usize, 1_000, 100_000] {
        check_baseline(n.min(1000));
        let sys = compile(&chain(n, M, K, B, &p0(n)).unwrap()).unwrap();
        let x0 = sys.initial_state();
        group.bench_with_input(BenchmarkId::new("discrete_gradient", n), &n, |b, _| {
            b.iter_custom(|iters| {
                let iters = iters as usize;
                let opts = SimulationOptions {
                    decimation: iters.max(1),
                    ..SimulationOptions::new(Method::DiscreteGradient, DT, (iters + 1) as f64 * DT)
                };
                let mut sim = Simulation::new(&sys, &x0, opts).unwrap();
                sim.step().unwrap(); // factorization, once per run
                let start = Instant::now();
                for _ in 0..iters {
                    sim.step().unwrap();
                }
                start.elapsed()
            })
        });
        group.bench_with_input(BenchmarkId::new("tridiagonal_midpoint", n), &n, |b, &n| {
            let mut tri = Tridiagonal::new(n);
            let mut y: Vec<f64> = (0..n).flat_map(|i| [x0[2 * i + 1], x0[2 * i]]).collect();
            b.iter(|| tri.step(&mut y))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
