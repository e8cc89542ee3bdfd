//! Oscillators with energies that are not quadratic (no closed-form response: the tests compare
//! them with a fine Gauss 3 run).

use phs_core::{BondGraph, Result, StorageKind};
use phs_elements::{Damper, HardeningSpring, Inertia, Mass, NonlinearStorage};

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
