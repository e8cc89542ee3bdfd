//! Steps per second of the discrete gradient on a chain of N masses, springs and dampers,
//! against hand-written code for the same chain, measured in the same run:
//!
//! - linear springs: implicit midpoint (which the discrete gradient is on a quadratic `H`)
//!   with the tridiagonal matrix factored once (Thomas algorithm): the fastest this linear
//!   problem can be stepped;
//! - hardening springs (`H = k q²/2 + a q⁴/4`): the same discrete gradient (the quotient in
//!   closed form), by Newton with the exact tridiagonal Jacobian, one Thomas solve per
//!   iteration.
//!
//! N = 1, 10, 10³, 10⁵ and 10⁶ masses (2N states); at N = 1 and 10 also the step `phs generate`
//! writes for the same chain (`generated/`, checked against the generator and the library by
//! `tests/it/generated.rs`), booking its ledger as it goes. And scenario A's closed loop (the paper's 1 kg
//! mass, the tank, the law of eqs. (7)–(14) in continuous mode, 3000 steps of 1 ms) against the
//! same loop written by hand (`support/scenario_a.rs`). Each baseline is checked against the
//! library first. Run: `cargo bench --bench steps` (add `-- --quick` for a short run).
// criterion's group macros define undocumented public functions
#![allow(missing_docs)]

use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use phs::core::compile;
use phs::solvers::{Method, Simulation, SimulationOptions};
use phs_testkit::reference::{chain, hardening_chain};

// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "generated/chain1.rs"]
mod chain1;
// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "generated/chain10.rs"]
mod chain10;
// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "generated/hardening1.rs"]
mod hardening1;
// generated: compared byte for byte with what the generator writes, so rustfmt leaves it
#[rustfmt::skip]
#[path = "generated/hardening10.rs"]
mod hardening10;
#[path = "support/scenario_a.rs"]
mod scenario_a;
#[path = "support/mod.rs"]
mod support;

const M: f64 = 1.0;
const K: f64 = 100.0;
const B: f64 = 0.5;
const DT: f64 = 1e-3;
/// Hardening coefficient of the nonlinear chain (N/m³).
const A: f64 = 1e4;
/// Newton tolerance of the hand-written nonlinear step (the library's default).
const TOL: f64 = 1e-12;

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

/// The discrete gradient for the hardening chain, y = (q0, p0, q1, p1, …): Newton on
/// r(y') = y' − y − h f(ȳ, F̄) with F̄ᵢ = (H(qᵢ') − H(qᵢ))/(qᵢ' − qᵢ) = k q̄ᵢ + a (qᵢ + qᵢ')(qᵢ² + qᵢ'²)/4,
/// whose Jacobian is tridiagonal; one Thomas solve per iteration.
struct HardeningNewton {
    n: usize,
    r: Vec<f64>,
    lower: Vec<f64>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    force: Vec<f64>,
    slope: Vec<f64>,
    c: Vec<f64>,
    iterations: usize,
}

impl HardeningNewton {
    fn new(n_masses: usize) -> Self {
        let n = 2 * n_masses;
        let z = || vec![0.0; n];
        Self {
            n: n_masses,
            r: z(),
            lower: z(),
            diag: z(),
            upper: z(),
            force: vec![0.0; n_masses],
            slope: vec![0.0; n_masses],
            c: z(),
            iterations: 0,
        }
    }

    /// Residual at the iterate `y1`; returns max |r| / max(|y|, |y1|).
    fn residual(&mut self, y: &[f64], y1: &[f64]) -> f64 {
        let nm = self.n;
        for i in 0..nm {
            let (q, q1) = (y[2 * i], y1[2 * i]);
            self.force[i] = K * 0.5 * (q + q1) + A * 0.25 * (q + q1) * (q * q + q1 * q1);
            self.slope[i] = 0.5 * K + 0.25 * A * ((q * q + q1 * q1) + 2.0 * q1 * (q + q1));
        }
        let v = |i: usize| 0.5 * (y[2 * i + 1] + y1[2 * i + 1]) / M;
        let (mut norm, mut scale) = (0.0f64, 0.0f64);
        for i in 0..nm {
            let qdot = if i == 0 { v(0) } else { v(i - 1) - v(i) };
            let f_next = if i + 1 < nm { self.force[i + 1] } else { 0.0 };
            let pdot = if i == 0 { -self.force[0] - f_next } else { self.force[i] - f_next } - B * v(i);
            let (rq, rp) = (y1[2 * i] - y[2 * i] - DT * qdot, y1[2 * i + 1] - y[2 * i + 1] - DT * pdot);
            self.r[2 * i] = rq;
            self.r[2 * i + 1] = rp;
            norm = norm.max(rq.abs()).max(rp.abs());
            scale = scale.max(y[2 * i].abs()).max(y[2 * i + 1].abs()).max(y1[2 * i].abs()).max(y1[2 * i + 1].abs());
        }
        norm / scale.max(f64::MIN_POSITIVE)
    }

    /// ∂r/∂y' (tridiagonal) at the last residual, factored and applied to r (into r).
    fn newton_direction(&mut self) {
        let nm = self.n;
        let h2m = 0.5 * DT / M;
        for i in 0..nm {
            let (q, p) = (2 * i, 2 * i + 1);
            // q-row: q̇ᵢ = v̄ᵢ₋₁ − v̄ᵢ (q̇₀ = v̄₀)
            self.diag[q] = 1.0;
            self.lower[q] = if i == 0 { 0.0 } else { -h2m };
            self.upper[q] = if i == 0 { -h2m } else { h2m };
            // p-row: ṗᵢ = ±F̄ᵢ − F̄ᵢ₊₁ − b v̄ᵢ
            self.lower[p] = DT * self.slope[i] * if i == 0 { 1.0 } else { -1.0 };
            self.diag[p] = 1.0 + B * h2m;
            self.upper[p] = if i + 1 < nm { DT * self.slope[i + 1] } else { 0.0 };
        }
        let n = 2 * nm;
        for k in 0..n {
            let d = if k == 0 { self.diag[0] } else { self.diag[k] - self.lower[k] * self.c[k - 1] };
            self.c[k] = self.upper[k] / d;
            let prev = if k == 0 { 0.0 } else { self.r[k - 1] };
            self.r[k] = (self.r[k] - self.lower[k] * prev) / d;
        }
        for k in (0..n - 1).rev() {
            self.r[k] -= self.c[k] * self.r[k + 1];
        }
    }

    fn step(&mut self, y: &[f64], y1: &mut [f64]) {
        y1.copy_from_slice(y);
        while self.residual(y, y1) > TOL {
            self.newton_direction();
            for (a, d) in y1.iter_mut().zip(&self.r) {
                *a -= d;
            }
            self.iterations += 1;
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

/// The hand-written hardening step agrees with the library's discrete gradient.
fn check_hardening_baseline(n: usize) {
    let sys = compile(&hardening_chain(n, M, K, A, B, &p0(n)).unwrap()).unwrap();
    let x0 = sys.initial_state();
    let mut sim = Simulation::new(&sys, &x0, SimulationOptions::new(Method::DiscreteGradient, DT, 10.0 * DT)).unwrap();
    while sim.step().unwrap() {}
    let mut y: Vec<f64> = (0..n).flat_map(|i| [x0[2 * i + 1], x0[2 * i]]).collect();
    let mut y1 = y.clone();
    let mut hw = HardeningNewton::new(n);
    for _ in 0..10 {
        hw.step(&y, &mut y1);
        std::mem::swap(&mut y, &mut y1);
    }
    let x = sim.state();
    let err = (0..n).map(|i| (x[2 * i] - y[2 * i + 1]).abs().max((x[2 * i + 1] - y[2 * i]).abs())).fold(0.0, f64::max);
    assert!(err < 1e-9, "hand-written and library hardening steps differ by {err:e} for N = {n}");
}

/// Every run restarts from the initial state after this many steps (10 s): the damped chain
/// would otherwise decay into subnormal numbers over a long benchmark, whose arithmetic is
/// many times slower and would measure the hardware instead of the code.
const RESTART: u64 = 10_000;

/// Times `iters` generated steps from `x0`, restarting every [`RESTART`] (the ledger too).
macro_rules! time_generated {
    ($module:ident, $iters:expr) => {{
        use $module as g;
        let (mut total, mut left) = (Duration::ZERO, $iters);
        while left > 0 {
            let chunk = left.min(RESTART);
            let mut x = g::INITIAL;
            let mut ledger = g::Ledger::new();
            let start = Instant::now();
            for _ in 0..chunk {
                g::step(std::hint::black_box(&mut x), &[0.0; g::INPUTS], &mut ledger).unwrap();
            }
            total += start.elapsed();
            std::hint::black_box(&ledger);
            left -= chunk;
        }
        total
    }};
}

/// Times `iters` calls of `step` on a copy of `y0`, restarting from `y0` every [`RESTART`].
fn time_baseline(y0: &[f64], iters: u64, mut step: impl FnMut(&mut Vec<f64>)) -> Duration {
    let mut y = y0.to_vec();
    let (mut total, mut left) = (Duration::ZERO, iters);
    while left > 0 {
        let chunk = left.min(RESTART);
        y.copy_from_slice(y0);
        let start = Instant::now();
        for _ in 0..chunk {
            step(&mut y);
        }
        total += start.elapsed();
        left -= chunk;
    }
    total
}

fn bench(c: &mut Criterion) {
    let sizes = [1usize, 10, 1_000, 100_000, 1_000_000];
    let mut group = c.benchmark_group("chain_steps");
    group.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for n in sizes {
        check_baseline(n.min(1000));
        let sys = compile(&chain(n, M, K, B, &p0(n)).unwrap()).unwrap();
        let x0 = sys.initial_state();
        group.bench_with_input(BenchmarkId::new("discrete_gradient", n), &n, |b, _| {
            b.iter_custom(|iters| support::time_library(&sys, &x0, DT, RESTART, iters))
        });
        match n {
            1 => group
                .bench_function(BenchmarkId::new("generated", n), |b| b.iter_custom(|i| time_generated!(chain1, i))),
            10 => group
                .bench_function(BenchmarkId::new("generated", n), |b| b.iter_custom(|i| time_generated!(chain10, i))),
            _ => &mut group,
        };
        group.bench_with_input(BenchmarkId::new("tridiagonal_midpoint", n), &n, |b, &n| {
            let mut tri = Tridiagonal::new(n);
            let y0: Vec<f64> = (0..n).flat_map(|i| [x0[2 * i + 1], x0[2 * i]]).collect();
            b.iter_custom(|iters| time_baseline(&y0, iters, |y| tri.step(y)))
        });
    }
    group.finish();
    let mut group = c.benchmark_group("hardening_chain_steps");
    group.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for n in sizes {
        check_hardening_baseline(n.min(1000));
        let sys = compile(&hardening_chain(n, M, K, A, B, &p0(n)).unwrap()).unwrap();
        let x0 = sys.initial_state();
        group.bench_with_input(BenchmarkId::new("discrete_gradient", n), &n, |b, _| {
            b.iter_custom(|iters| support::time_library(&sys, &x0, DT, RESTART, iters))
        });
        match n {
            1 => group.bench_function(BenchmarkId::new("generated", n), |b| {
                b.iter_custom(|i| time_generated!(hardening1, i))
            }),
            10 => group.bench_function(BenchmarkId::new("generated", n), |b| {
                b.iter_custom(|i| time_generated!(hardening10, i))
            }),
            _ => &mut group,
        };
        group.bench_with_input(BenchmarkId::new("newton_tridiagonal", n), &n, |b, &n| {
            let mut hw = HardeningNewton::new(n);
            let y0: Vec<f64> = (0..n).flat_map(|i| [x0[2 * i + 1], x0[2 * i]]).collect();
            let mut y1 = y0.clone();
            b.iter_custom(|iters| {
                time_baseline(&y0, iters, |y| {
                    hw.step(y, &mut y1);
                    std::mem::swap(y, &mut y1);
                })
            })
        });
    }
    group.finish();
}

/// The library's scenario A (`examples/models/energy_tank_a.toml`) and the hand-written loop
/// agree over its 3 s.
fn check_scenario_a(sys: &phs::core::Phs) {
    let opts = SimulationOptions::new(Method::DiscreteGradient, DT, 3.0);
    let mut sim = Simulation::new(sys, &sys.initial_state(), opts).unwrap();
    while sim.step().unwrap() {}
    let mut y = scenario_a::start();
    for k in 0..3000 {
        scenario_a::step(&mut y, k as f64 * DT, DT);
    }
    let x = sim.state();
    for i in 0..3 {
        assert!((x[i] - y[i]).abs() < 1e-9, "scenario A, state {i}: library {} by hand {}", x[i], y[i]);
    }
}

fn bench_scenario_a(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/energy_tank_a.toml");
    let sys = phs::model::Model::from_file(&path).unwrap().compile().unwrap();
    check_scenario_a(&sys);
    let x0 = sys.initial_state();
    let mut group = c.benchmark_group("scenario_a_steps");
    group.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    group.bench_function("discrete_gradient", |b| {
        b.iter_custom(|iters| support::time_library(&sys, &x0, DT, 3000, iters))
    });
    group.bench_function("hand_written", |b| b.iter_custom(|iters| scenario_a::time(DT, 3000, iters)));
    group.finish();
}

criterion_group!(benches, bench, bench_scenario_a);
criterion_main!(benches);
