//! Networks of any size, for the scale tests and the benchmarks: chains of masses (linear or
//! hardening springs) and a star of springs on one junction.

use phs_core::{BondGraph, Element, IntoElement, JunctionKind, Result};
use phs_elements::{Damper, HardeningSpring, Mass, Spring};

/// A chain of `n` masses: spring `spring0` from the wall to `mass0`, spring `spring{i}` between
/// `mass{i-1}` and `mass{i}`, a damper `damper{i}` on every mass (none when `b = 0`: a chain of
/// masses and springs only). Junctions `v{i}` (velocities)
/// and `c{i}` (spring forces). States, in order: `mass0.p, spring0.q, mass1.p, spring1.q, …`.
/// Mass `i` starts with momentum `p0[i % p0.len()]` (empty: at rest).
pub fn chain(n: usize, m: f64, k: f64, b: f64, p0: &[f64]) -> Result<BondGraph> {
    chain_of(n, m, b, p0, || Spring::new(k).into_element())
}

/// [`chain`] with hardening springs, `H = k q²/2 + a q⁴/4` each: the nonlinear chain of the
/// `steps` benchmark (same names, same state order).
pub fn hardening_chain(n: usize, m: f64, k: f64, a: f64, b: f64, p0: &[f64]) -> Result<BondGraph> {
    chain_of(n, m, b, p0, || HardeningSpring::new(k, a).into_element())
}

/// The chain's elements go in with one [`BondGraph::add_all`] (names checked in one pass, which
/// keeps building a 10⁶-mass chain as cheap per element as a small one), then its bonds.
fn chain_of(n: usize, m: f64, b: f64, p0: &[f64], spring: impl Fn() -> Element) -> Result<BondGraph> {
    let damped = b > 0.0;
    // 5 elements and 6 bonds per mass (4 and 5 without dampers)
    let mut g = BondGraph::with_capacity(5 * n, 6 * n);
    let elements = (0..n).flat_map(|i| {
        let init = if p0.is_empty() { 0.0 } else { p0[i % p0.len()] };
        [
            Some((format!("v{i}"), Element::junction(JunctionKind::One))),
            Some((format!("mass{i}"), Mass::new(m).with_initial(init).into_element())),
            damped.then(|| (format!("damper{i}"), Damper::new(b).into_element())),
            Some((format!("spring{i}"), spring())),
            (i > 0).then(|| (format!("c{i}"), Element::junction(JunctionKind::Zero))),
        ]
        .into_iter()
        .flatten()
    });
    let ids = g.add_all(elements)?;
    let mut next = ids.iter().copied();
    let mut take = || next.next().expect("one id per element added");
    let mut prev = None;
    for i in 0..n {
        let (v, mass) = (take(), take());
        if damped {
            g.bond(v, take())?;
        }
        let spring = take();
        g.bond(v, mass)?;
        match prev {
            None => {
                g.bond(v, spring)?;
            }
            Some(pv) => {
                debug_assert!(i > 0);
                let c = take();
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
    let mut g = BondGraph::with_capacity(n + 3, n + 2);
    let v = g.add_one("v")?;
    let mass = g.add("mass", Mass::new(1.0).with_initial(1.0))?;
    let damper = g.add("damper", Damper::new(b))?;
    g.bond(v, mass)?;
    g.bond(v, damper)?;
    for s in g.add_all((0..n).map(|i| (format!("spring{i}"), Spring::new(k))))? {
        g.bond(v, s)?;
    }
    Ok(g)
}
