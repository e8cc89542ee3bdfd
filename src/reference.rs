//! Reference systems shared by tests, examples, benchmarks and the book.
//!
//! Each function builds a bond graph with the element names the docs and tests use; the
//! hand-derived matrices of each are pinned in `tests/matrices.rs`.

use phs_core::{BondGraph, Result};
use phs_elements::{
    Capacitor, Damper, EffortSource, Gyrator, Inductor, Inertia, Mass, Profile, Resistor, RotationalDamper, Spring,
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
/// `mass{i-1}` and `mass{i}`, a damper `damper{i}` on every mass. Junctions `v{i}` (velocities)
/// and `c{i}` (spring forces). States, in order: `mass0.p, spring0.q, mass1.p, spring1.q, …`.
/// Mass `i` starts with momentum `p0[i % p0.len()]` (empty: at rest).
pub fn chain(n: usize, m: f64, k: f64, b: f64, p0: &[f64]) -> Result<BondGraph> {
    let mut g = BondGraph::new();
    let mut prev = None;
    for i in 0..n {
        let v = g.add_one(&format!("v{i}"))?;
        let init = if p0.is_empty() { 0.0 } else { p0[i % p0.len()] };
        let mass = g.add(&format!("mass{i}"), Mass::new(m).with_initial(init))?;
        let damper = g.add(&format!("damper{i}"), Damper::new(b))?;
        let spring = g.add(&format!("spring{i}"), Spring::new(k))?;
        g.bond(v, mass)?;
        g.bond(v, damper)?;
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
