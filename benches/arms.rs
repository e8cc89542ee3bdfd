//! Steps of the discrete gradient on arms (`type = "arm"`), measured in one run:
//!
//! - `arm2/library` and `arm2/hand_written`: the 2-link arm of `examples/models/arm2_vertical.toml`
//!   through the library (`energy_columns = false`; `arm2/library_energy_columns` with them),
//!   against the same step written by hand in Rust (the closed-form
//!   `M(q)`, Gonzalez's discrete gradient, Newton on the midpoint Hessian by differences of
//!   the closed-form gradient: `hand::HandWritten`); `arm2/hand_written_library_policy` the
//!   same with the library's start (the last step's rate) and refresh policy;
//! - `arm7/free`: the 7-DOF arm of `examples/models/arm7.urdf` released under gravity, without
//!   the energy columns; `arm7/free_energy_columns` with them (the default of model files);
//! - `arm7/impedance`: the same with a Cartesian impedance at its tip (a spring and a damper on
//!   each of the tip's three ports: the tip Jacobian's 21 modulated transformers in the step);
//! - `arm7/mass_matrix`, `arm7/gradient`, `arm7/hessian`: the parts of a step (forward
//!   kinematics and `M(q)` by the composite rigid body algorithm; `∇H`; `∇²H` by dual numbers).
//!
//! Run: `cargo bench --bench arms`; `python3 .ci/bench_tables.py` writes the book's table.
// criterion's group macros define undocumented public functions
#![allow(missing_docs)]

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use phs::core::{BondGraph, Hamiltonian, compile};
use phs::elements::arm::{Arm, ArmEnergy, urdf};
use phs::elements::{Damper, Spring};
use phs::model::Model;

#[path = "support/hand.rs"]
mod hand;
#[path = "support/mod.rs"]
mod support;

const DT: f64 = 1e-3;
const ARM2_X0: [f64; 4] = [0.3, 0.5, 0.0, 0.0];
const ARM7_Q0: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];

/// The 2-link arm's constants: `M = [[a + 2b cos q₂, d + b cos q₂], [d + b cos q₂, d]]`.
const M: f64 = 1.0;
const L: f64 = 0.5;
const LC: f64 = 0.25;
const G: f64 = 9.81;
const A: f64 = M * LC * LC + M * L * L / 12.0 + M * (L * L + LC * LC) + M * L * L / 12.0;
const B: f64 = M * L * LC;
const D: f64 = M * LC * LC + M * L * L / 12.0;

fn velocities(q2: f64, p1: f64, p2: f64) -> (f64, f64) {
    let (m11, m12) = (A + 2.0 * B * q2.cos(), D + B * q2.cos());
    let det = m11 * D - m12 * m12;
    ((D * p1 - m12 * p2) / det, (m11 * p2 - m12 * p1) / det)
}

fn energy(x: &[f64]) -> f64 {
    let (v1, v2) = velocities(x[1], x[2], x[3]);
    let v = G * (M * LC * x[0].sin() + M * (L * x[0].sin() + LC * (x[0] + x[1]).sin()));
    0.5 * (x[2] * v1 + x[3] * v2) + v
}

fn gradient(x: &[f64], out: &mut [f64]) {
    let (q1, q2) = (x[0], x[1]);
    let (v1, v2) = velocities(q2, x[2], x[3]);
    out[0] = G * (M * LC * q1.cos() + M * (L * q1.cos() + LC * (q1 + q2).cos()));
    out[1] = B * q2.sin() * v1 * (v1 + v2) + G * M * LC * (q1 + q2).cos();
    out[2] = v1;
    out[3] = v2;
}

fn hessian(x: &[f64], out: &mut [f64]) {
    hand::hessian_by_differences(gradient, x, out);
}

/// The model file, with or without the energy columns (the hand-written step computes none).
fn arm2(energy_columns: bool) -> phs::core::Phs {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/arm2_vertical.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text =
        text.replace("initial = [0.3, 0.5]", &format!("initial = [0.3, 0.5]\nenergy_columns = {energy_columns}"));
    Model::from_toml(&text, "arm2_vertical.toml").unwrap().compile().unwrap()
}

fn arm7(tip: bool, energy_columns: bool) -> (phs::core::Phs, Vec<f64>) {
    let text = include_str!("../examples/models/arm7.urdf");
    let chain = urdf::parse(text, tip.then_some("flange"), [0.0; 3]).unwrap();
    let arm = Arm::new(chain).unwrap().with_initial(&ARM7_Q0, &[0.0; 7]).with_energy_columns(energy_columns);
    let mut g = BondGraph::new();
    let part = arm.add_to(&mut g, "arm").unwrap();
    if tip {
        for axis in ["x", "y", "z"] {
            let junction = g.add_one(&format!("tip_{axis}")).unwrap();
            g.bond(g.port_named(part, &format!("tip_{axis}")).unwrap(), junction).unwrap();
            let s = g.add(&format!("spring_{axis}"), Spring::new(500.0)).unwrap();
            let d = g.add(&format!("damper_{axis}"), Damper::new(50.0)).unwrap();
            g.bond(junction, s).unwrap();
            g.bond(junction, d).unwrap();
        }
    }
    let sys = compile(&g).unwrap();
    let x0 = sys.initial_state();
    (sys, x0)
}

/// The library and the hand-written step agree after 1000 steps.
fn check(sys: &phs::core::Phs) {
    let mut sim = phs::solvers::Simulation::new(
        sys,
        &ARM2_X0,
        phs::solvers::SimulationOptions::new(phs::solvers::Method::DiscreteGradient, DT, 1.0),
    )
    .unwrap();
    while sim.step().unwrap() {}
    let a = sim.state().to_vec();
    let mut y = ARM2_X0;
    let mut hw = hand::HandWritten::new(energy, gradient, hessian, DT);
    for _ in 0..1000 {
        hw.step(&mut y);
    }
    for i in 0..4 {
        assert!((a[i] - y[i]).abs() < 1e-9, "state {i}: {} {}", a[i], y[i]);
    }
}

fn bench(c: &mut Criterion) {
    let (two, two_columns) = (arm2(false), arm2(true));
    check(&two);
    let (free, x_free) = arm7(false, false);
    let (columns, x_columns) = arm7(false, true);
    let (imp, x_imp) = arm7(true, false);
    let mut group = c.benchmark_group("arm_steps");
    group.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    group.bench_function("arm2/library", |b| {
        b.iter_custom(|iters| support::time_library(&two, &ARM2_X0, DT, 10_000, iters))
    });
    group.bench_function("arm2/library_energy_columns", |b| {
        b.iter_custom(|iters| support::time_library(&two_columns, &ARM2_X0, DT, 10_000, iters))
    });
    group.bench_function("arm2/hand_written", |b| {
        let mut hw = hand::HandWritten::new(energy, gradient, hessian, DT);
        b.iter_custom(|iters| hw.time(&ARM2_X0, 10_000, iters))
    });
    group.bench_function("arm2/hand_written_library_policy", |b| {
        let mut hw = hand::HandWritten::new(energy, gradient, hessian, DT).with_library_policy();
        b.iter_custom(|iters| hw.time(&ARM2_X0, 10_000, iters))
    });
    group.bench_function("arm7/free", |b| {
        b.iter_custom(|iters| support::time_library(&free, &x_free, DT, 2_000, iters))
    });
    group.bench_function("arm7/free_energy_columns", |b| {
        b.iter_custom(|iters| support::time_library(&columns, &x_columns, DT, 2_000, iters))
    });
    group.bench_function("arm7/impedance", |b| {
        b.iter_custom(|iters| support::time_library(&imp, &x_imp, DT, 2_000, iters))
    });
    let energy7 =
        ArmEnergy::new(Arc::new(urdf::parse(include_str!("../examples/models/arm7.urdf"), None, [0.0; 3]).unwrap()));
    let x: Vec<f64> = ARM7_Q0.iter().copied().chain([0.1, -0.2, 0.3, 0.1, -0.1, 0.2, 0.05]).collect();
    let (mut grad, mut hess) = (vec![0.0; 14], vec![0.0; 196]);
    group.bench_function("arm7/energy", |b| b.iter(|| energy7.energy(black_box(&x))));
    group.bench_function("arm7/gradient", |b| b.iter(|| energy7.gradient(black_box(&x), &mut grad)));
    group.bench_function("arm7/hessian", |b| b.iter(|| energy7.hessian(black_box(&x), &mut hess)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
