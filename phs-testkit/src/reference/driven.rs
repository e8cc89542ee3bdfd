//! Systems driven by a source: a forced mass–spring–damper, a series RLC circuit, a DC motor and
//! a lever with a state-dependent modulated ratio. The hand-derived matrices of the first three
//! are pinned in `phs-core/tests/it/matrices.rs`; none has a closed-form response here.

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
