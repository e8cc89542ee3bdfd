//! Reference systems shared by tests, examples, benchmarks and the book.
//!
//! Each function builds a bond graph with the element names the docs and tests use; the
//! hand-derived matrices of each are pinned in `tests/matrices.rs`.

use phs_core::{BondGraph, Result, StorageKind};
use phs_elements::{
    Capacitor, Damper, EffortSource, Gyrator, HardeningSpring, Inductor, Inertia, Mass, NonlinearStorage, Profile,
    Resistor, RotationalDamper, Spring,
};

/// Mass–spring–damper against a wall, pushed by `force`:
/// one 1-junction `v` with `force` (Se), `mass`, `spring`, `damper`. States `mass.p`, `spring.q`.
pub fn mass_spring_damper(m: f64, k: f64, b: f64, force: Profile) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let f = g.add("force", EffortSource::new(force))?;
    let mass = g.add("mass", Mass::new(m))?;
    let spring = g.add("spring", Spring::new(k))?;
    let damper = g.add("damper", Damper::new(b))?;
    g.bond(f, v)?;
    for e in [mass, spring, damper] {
        g.bond(v, e)?;
    }
    Ok(g)
}

/// Series RLC circuit driven by a voltage source: one 1-junction `i` with `source`,
/// `inductor`, `capacitor`, `resistor`. States `inductor.p` (flux), `capacitor.q` (charge).
pub fn series_rlc(r: f64, l: f64, c: f64, voltage: Profile) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let i = g.add_one("i")?;
    let s = g.add("source", EffortSource::new(voltage))?;
    let ind = g.add("inductor", Inductor::new(l))?;
    let cap = g.add("capacitor", Capacitor::new(c))?;
    let res = g.add("resistor", Resistor::new(r))?;
    g.bond(s, i)?;
    for e in [ind, cap, res] {
        g.bond(i, e)?;
    }
    Ok(g)
}

/// Parameters of [`dc_motor`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotor {
    /// Armature resistance (Ω).
    pub resistance: f64,
    /// Armature inductance (H).
    pub inductance: f64,
    /// Torque constant (N·m/A = V·s/rad).
    pub torque_constant: f64,
    /// Rotor inertia (kg·m²).
    pub inertia: f64,
    /// Viscous friction (N·m·s/rad).
    pub friction: f64,
}

impl Default for DcMotor {
    fn default() -> Self {
        Self { resistance: 1.0, inductance: 0.5, torque_constant: 0.01, inertia: 0.01, friction: 0.1 }
    }
}

/// DC motor: `voltage` → 1-junction `i` (`armature_r`, `armature_l`) → gyrator `motor` →
/// 1-junction `w` (`rotor`, `friction`). States `armature_l.p` (flux), `rotor.p` (ang. momentum).
pub fn dc_motor(p: DcMotor, voltage: Profile) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let i = g.add_one("i")?;
    let w = g.add_one("w")?;
    let v = g.add("voltage", EffortSource::new(voltage))?;
    let ra = g.add("armature_r", Resistor::new(p.resistance))?;
    let la = g.add("armature_l", Inductor::new(p.inductance))?;
    let gy = g.add("motor", Gyrator::new(p.torque_constant))?;
    let rotor = g.add("rotor", Inertia::new(p.inertia))?;
    let fr = g.add("friction", RotationalDamper::new(p.friction))?;
    g.bond(v, i)?;
    g.bond(i, ra)?;
    g.bond(i, la)?;
    g.bond(i, gy.port(0))?;
    g.bond(gy.port(1), w)?;
    g.bond(w, rotor)?;
    g.bond(w, fr)?;
    Ok(g)
}

/// A chain of `n` masses: spring `spring0` from the wall to `mass0`, spring `spring{i}` between
/// `mass{i-1}` and `mass{i}`, a damper `damper{i}` on every mass (none when `b = 0`: a chain of
/// masses and springs only). Junctions `v{i}` (velocities)
/// and `c{i}` (spring forces). States, in order: `mass0.p, spring0.q, mass1.p, spring1.q, …`.
/// Mass `i` starts with momentum `p0[i % p0.len()]` (empty: at rest).
pub fn chain(n: usize, m: f64, k: f64, b: f64, p0: &[f64]) -> Result<BondGraph> {
    chain_of(n, m, b, p0, |g, name| g.add(name, Spring::new(k)))
}

/// [`chain`] with hardening springs, `H = k q²/2 + a q⁴/4` each: the nonlinear chain of the
/// `steps` benchmark (same names, same state order).
pub fn hardening_chain(n: usize, m: f64, k: f64, a: f64, b: f64, p0: &[f64]) -> Result<BondGraph> {
    chain_of(n, m, b, p0, |g, name| g.add(name, HardeningSpring::new(k, a)))
}

fn chain_of(
    n: usize,
    m: f64,
    b: f64,
    p0: &[f64],
    spring: impl Fn(&mut BondGraph, &str) -> Result<phs_core::ElementId>,
) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let mut prev = None;
    for i in 0..n {
        let v = g.add_one(&format!("v{i}"))?;
        let init = if p0.is_empty() { 0.0 } else { p0[i % p0.len()] };
        let mass = g.add(&format!("mass{i}"), Mass::new(m).with_initial(init))?;
        if b > 0.0 {
            let damper = g.add(&format!("damper{i}"), Damper::new(b))?;
            g.bond(v, damper)?;
        }
        let spring = spring(&mut g, &format!("spring{i}"))?;
        g.bond(v, mass)?;
        match prev {
            None => {
                g.bond(v, spring)?;
            }
            Some(pv) => {
                let c = g.add_zero(&format!("c{i}"))?;
                g.bond(pv, c)?;
                g.bond(c, spring)?;
                g.bond(c, v)?;
            }
        }
        prev = Some(v);
    }
    Ok(g)
}

/// A star: one 1-junction `v` carrying `mass` (released with momentum 1), `damper` (`b`) and
/// `n` springs `spring{i}` (`k` each), all sharing the mass's velocity: `n + 1` states, and
/// one junction with `n + 2` bonds (the shape that exposes per-bond scans).
pub fn star(n: usize, k: f64, b: f64) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let mass = g.add("mass", Mass::new(1.0).with_initial(1.0))?;
    let damper = g.add("damper", Damper::new(b))?;
    g.bond(v, mass)?;
    g.bond(v, damper)?;
    for i in 0..n {
        let s = g.add(&format!("spring{i}"), Spring::new(k))?;
        g.bond(v, s)?;
    }
    Ok(g)
}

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

/// Hardening (Duffing) oscillator: `mass`, `spring` (`H = k q²/2 + a q⁴/4`) and `damper`
/// (`b`, may be 0) on one 1-junction, released from `q0`.
pub fn hardening_oscillator(m: f64, k: f64, a: f64, b: f64, q0: f64) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let mass = g.add("mass", Mass::new(m))?;
    let spring = g.add("spring", HardeningSpring::new(k, a).with_initial(q0))?;
    let damper = g.add("damper", Damper::new(b))?;
    g.bond(v, mass)?;
    g.bond(v, spring)?;
    g.bond(v, damper)?;
    Ok(g)
}

/// Pendulum, `H = p²/(2 m l²) − m g l cos q`: an `arm` inertia `m l²` and a `gravity`
/// potential (a nonlinear C element with `H'(q) = m g l sin q`) on one 1-junction, released
/// from the angle `q0` (rad).
pub fn pendulum(m: f64, l: f64, gravity: f64, q0: f64) -> Result<BondGraph> {
    let mgl = m * gravity * l;
    let mut g = BondGraph::new();
    let w = g.add_one("w")?;
    let arm = g.add("arm", Inertia::new(m * l * l))?;
    let pot = NonlinearStorage::new(
        StorageKind::C,
        move |q: f64| mgl * (1.0 - q.cos()),
        move |q: f64| mgl * q.sin(),
        move |q: f64| mgl * q.cos(),
    )
    .with_initial(q0)
    .with_description(&format!("{mgl}·(1 − cos q)"));
    let gravity = g.add("gravity", pot)?;
    g.bond(w, arm)?;
    g.bond(w, gravity)?;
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

/// A lever whose ratio varies: a `force` (sine, 1 N at 0.5 Hz) drives `mass` and `damper` on
/// the 1-junction `a`; the MTF `lever` (port 0 on `a`) drives `spring`. Its ratio, set by the
/// block `law`, is `1 + 0.5 sin(3t) + 0.2 q` with `q` the spring's state: it changes every
/// step and depends on the state, so an implicit step sees it change inside Newton.
pub fn modulated_lever() -> Result<BondGraph> {
    use phs_core::Measure;
    use phs_elements::{FnBlock, ModulatedTransformer};
    let mut g = BondGraph::new();
    let a = g.add_one("a")?;
    let force = g.add("force", EffortSource::new(Profile::sine(1.0, 0.5)))?;
    let mass = g.add("mass", Mass::new(1.0).with_initial(0.3))?;
    let damper = g.add("damper", Damper::new(0.2))?;
    let lever = g.add("lever", ModulatedTransformer)?;
    let spring = g.add("spring", Spring::new(9.0).with_initial(0.1))?;
    let law = g.add_block(
        "law",
        FnBlock::new(&["q"], &["ratio"], |t, u, out| {
            out[0] = 1.0 + 0.5 * (3.0 * t).sin() + 0.2 * u[0];
            Ok(())
        }),
    )?;
    g.bond(force, a)?;
    g.bond(a, mass)?;
    g.bond(a, damper)?;
    g.bond(a, lever.port(0))?;
    g.bond(lever.port(1), spring)?;
    g.link(Measure::state(spring), law, "q")?;
    g.link(Measure::output(law, "ratio"), lever, "ratio")?;
    Ok(g)
}

/// The step sizes at which each integrator is in its asymptotic regime on
/// [`damped_oscillator`]`(1, 4, 0.4, 1, 0)` over 2 s: the observed order from `h` to `h/2` is the
/// nominal one (checked in `tests/conformance.rs`, printed by `examples/integrators.rs`).
pub const ORDER_TEST_STEPS: [(phs_solvers::Method, f64); 7] = [
    (phs_solvers::Method::Euler, 1e-3),
    (phs_solvers::Method::DiscreteGradient, 2e-2),
    (phs_solvers::Method::DiscreteGradient4, 1e-1),
    (phs_solvers::Method::Midpoint, 2e-2),
    (phs_solvers::Method::Gauss2, 1e-1),
    (phs_solvers::Method::Rk4, 5e-2),
    (phs_solvers::Method::Gauss3, 2e-1),
];
