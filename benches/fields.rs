//! Steps per second of the discrete gradient on a field: the double pendulum
//! (`examples/models/double_pendulum.toml`, `H = ½ pᵀ M(θ)⁻¹ p + V(θ)`, non-separable), against
//! the same step written by hand in Rust, measured in the same run:
//!
//! - `model_file`: the model file, its `H` an expression (gradient and Hessian by automatic
//!   differentiation);
//! - `rust_field`: a `Field` whose energy is Rust code (closed-form energy and gradient, the
//!   Hessian by central differences of the gradient);
//! - `hand_written`: Gonzalez's discrete gradient and Newton on `I − h/2 J ∇²H(x̄)` (the same
//!   Hessian), a 4×4 elimination per iteration, stopping at the library's tolerance: Newton from
//!   `x`, the matrix refreshed at every iteration, as one writes it by hand;
//! - `hand_written_library_policy`: the same with the library's start (the last step's rate)
//!   and refresh policy (the first iteration, and when the residual falls by less than 4×).
//!
//! Each is checked against the others first. Run: `cargo bench --bench fields`.
// criterion's group macros define undocumented public functions
#![allow(missing_docs)]

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use phs::core::{BondGraph, Hamiltonian, StorageKind, compile};
use phs::elements::field::Field;
use phs::model::Model;
use phs::solvers::{Method, Simulation, SimulationOptions};

#[path = "support/hand.rs"]
mod hand;
#[path = "support/mod.rs"]
mod support;

const DT: f64 = 1e-3;
const X0: [f64; 4] = [1.2, -0.4, 0.0, 0.0];
const G: f64 = 9.81;
const M1: f64 = 1.0;
const M2: f64 = 2.0;
const L1: f64 = 1.0;
const L2: f64 = 0.5;

/// `H` and `∇H` of the double pendulum, absolute angles, in closed form.
fn energy(x: &[f64]) -> f64 {
    let [t1, t2, p1, p2] = [x[0], x[1], x[2], x[3]];
    let (c, s) = ((t1 - t2).cos(), (t1 - t2).sin());
    let n = M2 * L2 * L2 * p1 * p1 + (M1 + M2) * L1 * L1 * p2 * p2 - 2.0 * M2 * L1 * L2 * c * p1 * p2;
    let d = 2.0 * M2 * L1 * L1 * L2 * L2 * (M1 + M2 * s * s);
    n / d + (M1 + M2) * G * L1 * (1.0 - t1.cos()) + M2 * G * L2 * (1.0 - t2.cos())
}

fn gradient(x: &[f64], out: &mut [f64]) {
    let [t1, t2, p1, p2] = [x[0], x[1], x[2], x[3]];
    let (c, s) = ((t1 - t2).cos(), (t1 - t2).sin());
    let d = M2 * L1 * L1 * L2 * L2 * (M1 + M2 * s * s);
    let n = M2 * L2 * L2 * p1 * p1 + (M1 + M2) * L1 * L1 * p2 * p2 - 2.0 * M2 * L1 * L2 * c * p1 * p2;
    let dn = 2.0 * M2 * L1 * L2 * s * p1 * p2;
    let dd = M2 * L1 * L1 * L2 * L2 * 2.0 * M2 * s * c;
    let dt = (dn * d - n * dd) / (2.0 * d * d);
    out[0] = dt + (M1 + M2) * G * L1 * t1.sin();
    out[1] = -dt + M2 * G * L2 * t2.sin();
    out[2] = (M2 * L2 * L2 * p1 - M2 * L1 * L2 * c * p2) / d;
    out[3] = ((M1 + M2) * L1 * L1 * p2 - M2 * L1 * L2 * c * p1) / d;
}

/// `∇²H` by central differences of the closed-form gradient.
fn hessian(x: &[f64], out: &mut [f64]) {
    hand::hessian_by_differences(gradient, x, out);
}

#[derive(Debug)]
struct DoublePendulum;

impl Hamiltonian for DoublePendulum {
    fn dim(&self) -> usize {
        4
    }
    fn energy(&self, x: &[f64]) -> f64 {
        energy(x)
    }
    fn gradient(&self, x: &[f64], out: &mut [f64]) {
        gradient(x, out);
    }
    fn hessian(&self, x: &[f64], out: &mut [f64]) {
        hessian(x, out);
    }
}

fn rust_field() -> BondGraph {
    let mut g = BondGraph::new();
    let (c, i) = (StorageKind::C, StorageKind::I);
    let arm = Field::new(&["theta1", "theta2", "p1", "p2"], &[c, c, i, i], DoublePendulum)
        .with_initial(&X0)
        .add_to(&mut g, "arm")
        .unwrap();
    for (k, name) in ["joint1", "joint2"].iter().enumerate() {
        let j = g.add(name, phs::core::Element::junction(phs::core::JunctionKind::One)).unwrap();
        g.bond(j, arm.port(k)).unwrap();
        g.bond(j, arm.port(k + 2)).unwrap();
    }
    g
}

fn model_file() -> phs::core::Phs {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/double_pendulum.toml");
    Model::from_file(&path).unwrap().compile().unwrap()
}

/// The four agree after 1000 steps.
fn check(file: &phs::core::Phs, code: &phs::core::Phs) {
    let run = |sys: &phs::core::Phs| {
        let mut sim = Simulation::new(sys, &X0, SimulationOptions::new(Method::DiscreteGradient, DT, 1.0)).unwrap();
        while sim.step().unwrap() {}
        sim.state().to_vec()
    };
    let (a, b) = (run(file), run(code));
    let (mut y, mut w) = (X0, X0);
    let mut hw = hand::HandWritten::new(energy, gradient, hessian, DT);
    let mut hl = hand::HandWritten::new(energy, gradient, hessian, DT).with_library_policy();
    for _ in 0..1000 {
        hw.step(&mut y);
        hl.step(&mut w);
    }
    for i in 0..4 {
        let close = |v: f64| (a[i] - v).abs() < 1e-9;
        assert!(close(b[i]) && close(y[i]) && close(w[i]), "state {i}: {} {} {} {}", a[i], b[i], y[i], w[i]);
    }
}

fn bench(c: &mut Criterion) {
    let (file, code) = (model_file(), compile(&rust_field()).unwrap());
    check(&file, &code);
    let mut group = c.benchmark_group("field_steps");
    group.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    group.bench_function("model_file", |b| b.iter_custom(|iters| support::time_library(&file, &X0, DT, 10_000, iters)));
    group.bench_function("rust_field", |b| b.iter_custom(|iters| support::time_library(&code, &X0, DT, 10_000, iters)));
    group.bench_function("hand_written", |b| {
        let mut hw = hand::HandWritten::new(energy, gradient, hessian, DT);
        b.iter_custom(|iters| hw.time(&X0, 10_000, iters))
    });
    group.bench_function("hand_written_library_policy", |b| {
        let mut hw = hand::HandWritten::new(energy, gradient, hessian, DT).with_library_policy();
        b.iter_custom(|iters| hw.time(&X0, 10_000, iters))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
