//! The linear oscillator, lossless and damped, and its analytic free response: the pair on
//! which the conformance tests measure every integrator's order of convergence.

use phs_core::{BondGraph, Result};
use phs_elements::{Damper, Mass, Spring};

/// Lossless oscillator: `mass` and `spring` on one 1-junction `v`, no damping, no input.
pub fn lossless_oscillator(m: f64, k: f64, q0: f64, p0: f64) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let mass = g.add("mass", Mass::new(m).with_initial(p0))?;
    let spring = g.add("spring", Spring::new(k).with_initial(q0))?;
    g.bond(v, mass)?;
    g.bond(v, spring)?;
    Ok(g)
}

/// Free mass–spring–damper (no input), released from `(q0, p0)`: `mass`, `spring`, `damper`
/// on one 1-junction `v`. Its exact response is [`mass_spring_damper_solution`].
pub fn damped_oscillator(m: f64, k: f64, b: f64, q0: f64, p0: f64) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let mass = g.add("mass", Mass::new(m).with_initial(p0))?;
    let spring = g.add("spring", Spring::new(k).with_initial(q0))?;
    let damper = g.add("damper", Damper::new(b))?;
    for e in [mass, spring, damper] {
        g.bond(v, e)?;
    }
    Ok(g)
}

/// The analytic free response `(q(t), p(t))` of the mass–spring–damper `m q̈ + b q̇ + k q = 0`
/// from `(q0, p0)` (any damping: under-, critically or over-damped).
pub fn mass_spring_damper_solution(m: f64, k: f64, b: f64, q0: f64, p0: f64, t: f64) -> (f64, f64) {
    let v0 = p0 / m;
    let alpha = b / (2.0 * m);
    let w0sq = k / m;
    let disc = w0sq - alpha * alpha;
    let e = (-alpha * t).exp();
    let (q, v) = if disc > 1e-14 * w0sq {
        let wd = disc.sqrt();
        let (c1, c2) = (q0, (v0 + alpha * q0) / wd);
        let (s, c) = (wd * t).sin_cos();
        let q = e * (c1 * c + c2 * s);
        let dq = e * (-alpha * (c1 * c + c2 * s) + (-c1 * wd * s + c2 * wd * c));
        (q, dq)
    } else if disc < -1e-14 * w0sq {
        let r = (-disc).sqrt();
        let (l1, l2) = (-alpha + r, -alpha - r);
        let c2 = (v0 - l1 * q0) / (l2 - l1);
        let c1 = q0 - c2;
        (c1 * (l1 * t).exp() + c2 * (l2 * t).exp(), c1 * l1 * (l1 * t).exp() + c2 * l2 * (l2 * t).exp())
    } else {
        let c2 = v0 + alpha * q0;
        (e * (q0 + c2 * t), e * (c2 - alpha * (q0 + c2 * t)))
    };
    (q, m * v)
}

/// The step sizes at which each integrator is in its asymptotic regime on
/// [`damped_oscillator`]`(1, 4, 0.4, 1, 0)` over 2 s: the observed order from `h` to `h/2` is the
/// nominal one (checked in `phs-solvers/tests/it/conformance.rs`, printed by `examples/integrators.rs`).
/// Each integrator by its name (`phs_solvers::Method`'s, which `str::parse` reads).
pub const ORDER_TEST_STEPS: [(&str, f64); 7] = [
    ("euler", 1e-3),
    ("discrete-gradient", 2e-2),
    ("discrete-gradient4", 1e-1),
    ("midpoint", 2e-2),
    ("gauss2", 1e-1),
    ("rk4", 5e-2),
    ("gauss3", 2e-1),
];
