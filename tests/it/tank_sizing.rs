//! Sizing the tank for a plant with potential energy (the paper chapter's section): the energy
//! limit bounds `E_tot` (kinetic and virtual-spring energy), not what the tank gives against
//! gravity; the tank's own energy is what bounds that.

use std::path::PathBuf;

use phs::model::Model;

/// (final angle, energy the tank gave, largest E_tot, friction's loss) of the pendulum held by
/// the tank controller, from a tank of `h0` joules, over 4 s.
pub(crate) fn pendulum(h0: f64) -> (f64, f64, f64, f64) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/pendulum_tank.toml");
    let mut model = Model::from_file(&path).unwrap();
    model.set("H0", h0).unwrap();
    model.simulation.get_or_insert_with(Default::default).t_end = Some(4.0);
    let run = model.simulate().unwrap();
    let q = run.trace.column("gravity.q").unwrap();
    let s = run.trace.column("ctrl.tank.s").unwrap();
    let e_tot = run.trace.column("ctrl.law.E_tot").unwrap();
    let friction = run.ledger.dissipators.iter().find(|d| d.name == "friction").unwrap().energy;
    let given = h0 - 0.5 * s[s.len() - 1].powi(2);
    (q[q.len() - 1], given, e_tot.iter().copied().fold(f64::NEG_INFINITY, f64::max), friction)
}

#[test]
fn the_energy_limit_does_not_bound_what_the_tank_gives_against_gravity() {
    let potential = |q: f64| 2.0 * 9.81 * 0.5 * (1.0 - q.cos());
    // a 2 J tank: it runs dry at 0.644 rad, having given H0 − ε
    let (q, given, e_tot, _) = pendulum(2.0);
    assert!((q - 0.6439).abs() < 1e-4 && (given - 1.99).abs() < 1e-9 && e_tot <= 2.0 + 1e-9, "{q} {given} {e_tot}");
    // a 6 J tank: the bob settles where the virtual spring holds it against gravity,
    // 100 (1 − q) = m g l sin q at q = 0.9218 rad, and the tank has given 3.91 J while E_tot
    // never exceeded its 2 J limit
    let (q, given, e_tot, friction) = pendulum(6.0);
    assert!((q - 0.9218).abs() < 1e-4 && (100.0 * (1.0 - q) - 9.81 * q.sin()).abs() < 1e-2, "{q}");
    assert!((given - 3.913).abs() < 1e-3 && e_tot <= 2.0 + 1e-9, "{given} {e_tot}");
    // what it gave is the bob's height and the friction's loss
    assert!((given - potential(q) - friction).abs() < 1e-3, "{given} {} {friction}", potential(q));
    // sized for the task (its potential energy, the loss and ε, with a margin), 4.5 J does the same
    let (q45, given45, _, _) = pendulum(4.5);
    assert!((q45 - q).abs() < 1e-9 && (given45 - given).abs() < 1e-9);
}
