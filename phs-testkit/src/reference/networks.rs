//! Networks of any size, for the scale tests and the benchmarks: chains of masses (linear or
//! hardening springs) and a star of springs on one junction.

use std::fmt::Write as _;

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

/// The model file of [`chain`]`(n, m, k, b, &[])`: the same elements, in the same order, and
/// the same bonds, written as `[[element]]` and `[[bond]]` tables (what the `compile` bench and
/// `examples/scale` read back to time parsing).
pub fn chain_file(n: usize, m: f64, k: f64, b: f64) -> String {
    let mut s = String::from("name = \"chain\"\n");
    let element = |s: &mut String, name: &str, kind: &str, field: Option<(&str, f64)>| {
        let _ = write!(s, "[[element]]\nname = \"{name}\"\ntype = \"{kind}\"\n");
        if let Some((key, value)) = field {
            let _ = writeln!(s, "{key} = {value:?}");
        }
    };
    let bond = |s: &mut String, from: &str, to: &str| {
        let _ = write!(s, "[[bond]]\nfrom = \"{from}\"\nto = \"{to}\"\n");
    };
    for i in 0..n {
        let (v, mass, damper, spring, c) =
            (format!("v{i}"), format!("mass{i}"), format!("damper{i}"), format!("spring{i}"), format!("c{i}"));
        element(&mut s, &v, "1", None);
        element(&mut s, &mass, "mass", Some(("mass", m)));
        if b > 0.0 {
            element(&mut s, &damper, "damper", Some(("damping", b)));
        }
        element(&mut s, &spring, "spring", Some(("stiffness", k)));
        if i > 0 {
            element(&mut s, &c, "0", None);
        }
        if b > 0.0 {
            bond(&mut s, &v, &damper);
        }
        bond(&mut s, &v, &mass);
        if i == 0 {
            bond(&mut s, &v, &spring);
        } else {
            bond(&mut s, &format!("v{}", i - 1), &c);
            bond(&mut s, &c, &spring);
            bond(&mut s, &c, &v);
        }
    }
    s
}

/// The model file of [`star`]`(n, k, b)`: the same elements, in the same order, and the same
/// bonds.
pub fn star_file(n: usize, k: f64, b: f64) -> String {
    let mut s = format!(
        "name = \"star\"\n[[element]]\nname = \"v\"\ntype = \"1\"\n\
         [[element]]\nname = \"mass\"\ntype = \"mass\"\nmass = 1.0\ninitial = 1.0\n\
         [[element]]\nname = \"damper\"\ntype = \"damper\"\ndamping = {b:?}\n\
         [[bond]]\nfrom = \"v\"\nto = \"mass\"\n[[bond]]\nfrom = \"v\"\nto = \"damper\"\n"
    );
    for i in 0..n {
        let _ = write!(
            s,
            "[[element]]\nname = \"spring{i}\"\ntype = \"spring\"\nstiffness = {k:?}\n[[bond]]\nfrom = \"v\"\nto = \"spring{i}\"\n"
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use phs_model::Model;

    /// A bond by the names and ports of its ends.
    type NamedBond = (String, usize, String, usize);

    /// The element names in order and the bonds of a graph.
    fn shape(g: &BondGraph) -> (Vec<String>, Vec<NamedBond>) {
        let name = |id| g.name(id).expect("an element of the graph").to_owned();
        let elements = g.elements().map(|(_, n, _)| n.to_owned()).collect();
        let bonds = g.bonds().into_iter().map(|b| (name(b.from), b.from_port, name(b.to), b.to_port)).collect();
        (elements, bonds)
    }

    /// The model files read back into the graphs the builders make, and compile to the same
    /// system (states, matrices, initial state).
    #[test]
    fn the_model_files_are_the_built_networks() {
        for (text, built) in [
            (chain_file(4, 1.0, 100.0, 0.5), chain(4, 1.0, 100.0, 0.5, &[]).unwrap()),
            (chain_file(3, 2.0, 10.0, 0.0), chain(3, 2.0, 10.0, 0.0, &[]).unwrap()),
            (star_file(5, 3.0, 0.25), star(5, 3.0, 0.25).unwrap()),
        ] {
            let read = Model::from_toml(&text, "network.toml").unwrap().graph().unwrap();
            assert_eq!(shape(&read), shape(&built));
            let (a, b) = (phs_core::compile(&read).unwrap(), phs_core::compile(&built).unwrap());
            assert_eq!(a.state_names(), b.state_names());
            assert_eq!(a.initial_state(), b.initial_state());
            let x: Vec<f64> = (0..a.n_states()).map(|i| 0.1 * i as f64 - 0.2).collect();
            assert_eq!(a.hamiltonian(&x), b.hamiltonian(&x));
            let rate = |sys: &phs_core::Phs| {
                let mut xdot = vec![0.0; sys.n_states()];
                sys.rhs(0.0, &x, &sys.initial_block_state(), &mut sys.workspace(), &mut xdot).unwrap();
                xdot
            };
            assert_eq!(rate(&a), rate(&b));
        }
    }
}
