//! What the step benches share: timing the library's discrete gradient in runs that restart.

use std::time::{Duration, Instant};

use phs::solvers::{Method, Simulation, SimulationOptions};

/// Times `iters` steps of the library's discrete gradient at `dt` from `x0`, in runs of at most
/// `restart` steps; the set-up of each run (compile excluded, symbolic and first numeric
/// factorization included) stays outside the timing.
pub fn time_library(sys: &phs::core::Phs, x0: &[f64], dt: f64, restart: u64, iters: u64) -> Duration {
    let (mut total, mut left) = (Duration::ZERO, iters);
    while left > 0 {
        let chunk = left.min(restart);
        let opts = SimulationOptions {
            decimation: usize::MAX / 2,
            ..SimulationOptions::new(Method::DiscreteGradient, dt, (chunk + 1) as f64 * dt)
        };
        let mut sim = Simulation::new(sys, x0, opts).unwrap();
        sim.step().unwrap();
        let start = Instant::now();
        for _ in 0..chunk {
            sim.step().unwrap();
        }
        total += start.elapsed();
        left -= chunk;
    }
    total
}
