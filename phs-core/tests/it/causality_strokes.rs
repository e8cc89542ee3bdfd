//! `phs_core::causality`: the causal stroke of every bond (at the end that receives the
//! effort) and every causal problem by name, also for graphs that do not compile.

use phs_core::{BondEnd, PhsError, causality};
use phs_core::{BondGraph, Variable, compile};
use phs_elements::*;

#[test]
fn mass_spring_damper_has_integral_causality_at_both_storages() -> Result<(), PhsError> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let force = g.add("force", EffortSource::new(1.0))?;
    let mass = g.add("mass", Mass::new(1.0))?;
    let spring = g.add("spring", Spring::new(100.0))?;
    let damper = g.add("damper", Damper::new(2.0))?;
    let b_force = g.bond(force, v)?;
    let b_mass = g.bond(v, mass)?;
    let b_spring = g.bond(v, spring)?;
    let b_damper = g.bond(v, damper)?;
    let c = causality(&g)?;
    assert!(c.problems.is_empty(), "{:?}", c.problems);
    let stroke = |b| c.bond(b).and_then(|x| x.stroke);
    // Se imposes the effort on the junction; the mass (I, integral) takes the effort and sets
    // the common flow; spring (C, integral) and damper receive that flow and set their efforts
    assert_eq!(stroke(b_force), Some(BondEnd::Head));
    assert_eq!(stroke(b_mass), Some(BondEnd::Head));
    assert_eq!(stroke(b_spring), Some(BondEnd::Tail));
    assert_eq!(stroke(b_damper), Some(BondEnd::Tail));
    assert_eq!(c.bond(b_spring).and_then(|x| x.effort_set_by()), Some(BondEnd::Head));
    // one entry per bond, in the graph's order
    let ids: Vec<_> = c.bonds.iter().map(|b| b.bond).collect();
    assert_eq!(ids, g.bonds().iter().map(|b| b.id).collect::<Vec<_>>());
    Ok(())
}

#[test]
fn two_rigidly_joined_masses_are_a_dependent_storage_with_strokes() -> Result<(), PhsError> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let m1 = g.add("m1", Mass::new(1.0))?;
    let m2 = g.add("m2", Mass::new(2.0))?;
    let b1 = g.bond(v, m1)?;
    let b2 = g.bond(v, m2)?;
    let c = causality(&g)?;
    // no problem: a storage in derivative causality compiles to a constraint
    assert!(c.problems.is_empty(), "{:?}", c.problems);
    assert_eq!(c.dependent.len(), 1, "{:?}", c.dependent);
    let p = &c.dependent[0];
    assert_eq!(p.culprit, "m2");
    assert!(p.involved.contains(&"m1".to_owned()), "{p:?}");
    assert!(matches!(p.error, PhsError::DerivativeCausality { ref element, .. } if element == "m2"));
    assert!(compile(&g).is_ok());
    // refused when asked, with exactly this error
    assert_eq!(phs_core::compile_with(&g, phs_core::ConstraintMode::Refuse).err(), Some(p.error.clone()));
    // m1 integral (stroke at the mass), m2 derivative (stroke at the junction)
    assert_eq!(c.bond(b1).and_then(|x| x.stroke), Some(BondEnd::Head));
    assert_eq!(c.bond(b2).and_then(|x| x.stroke), Some(BondEnd::Tail));
    Ok(())
}

#[test]
fn two_effort_sources_on_one_junction_conflict_at_the_junction() -> Result<(), PhsError> {
    let mut g = BondGraph::new();
    let j = g.add_zero("j")?;
    let a = g.add("a", EffortSource::new(1.0))?;
    let b = g.add("b", EffortSource::new(2.0))?;
    let c_ = g.add("cap", Capacitor::new(1.0))?;
    g.bond(a, j)?;
    let second = g.bond(b, j)?;
    g.bond(j, c_)?;
    let c = causality(&g)?;
    assert!(!c.problems.is_empty());
    assert_eq!(c.problems[0].culprit, "j");
    assert_eq!(compile(&g).err(), Some(c.problems[0].error.clone()));
    // the junction already imposes the first source's effort on the second one: that stroke
    // (at the source) is the conflict the drawing shows
    assert_eq!(c.bond(second).and_then(|x| x.stroke), Some(BondEnd::Tail));
    assert_eq!(c.problems[0].involved, ["a", "b"]);
    // and the capacitor on that junction cannot have integral causality either (a dependent
    // storage, listed apart: it alone would compile to a constraint)
    assert_eq!(c.problems.len(), 1, "{:?}", c.problems);
    assert_eq!(c.dependent.len(), 1, "{:?}", c.dependent);
    assert_eq!(c.dependent[0].culprit, "cap");
    Ok(())
}

#[test]
fn a_dangling_port_has_no_causality_to_show() -> Result<(), PhsError> {
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    g.add("mass", Mass::new(1.0))?;
    let s = g.add("spring", Spring::new(1.0))?;
    g.bond(v, s)?;
    assert!(matches!(causality(&g), Err(PhsError::DanglingPort { ref element, .. }) if element == "mass"));
    Ok(())
}

#[test]
fn bonds_to_a_part_get_strokes_and_culprits_inside_it_are_named_hierarchically() -> Result<(), PhsError> {
    // a part whose port feeds a mass rigidly joined to an outer mass
    let mut inner = BondGraph::new();
    let port = inner.add_port("p", Variable::Flow)?;
    let j = inner.add_one("j")?;
    let m = inner.add("m", Mass::new(1.0))?;
    inner.bond(port, j)?;
    inner.bond(j, m)?;
    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let outer = g.add("outer", Mass::new(1.0))?;
    let part = g.add_subsystem("part", inner)?;
    let b_outer = g.bond(v, outer)?;
    let b_part = g.bond(v, part.port(0))?;
    let c = causality(&g)?;
    assert_eq!(c.bonds.len(), 2);
    assert_eq!(c.bond(b_outer).and_then(|x| x.stroke), Some(BondEnd::Head));
    assert!(c.bond(b_part).and_then(|x| x.stroke).is_some());
    assert!(c.problems.is_empty(), "{:?}", c.problems);
    assert_eq!(c.dependent.len(), 1, "{:?}", c.dependent);
    assert_eq!(c.dependent[0].culprit, "part.m");
    // compiled, the inner mass's multiplier is named hierarchically
    let sys = compile(&g)?;
    assert_eq!(sys.constraints()[0].name, "part.m.constraint");
    Ok(())
}

/// `inner`: port `p` → 1 → C; `mid`: port `q` → `inner.p`; top: Se → 1 → I and 1 → `mid.q`.
fn nested() -> Result<BondGraph, PhsError> {
    let mut inner = BondGraph::new();
    let p = inner.add_port("p", Variable::Flow)?;
    let v = inner.add_one("v")?;
    let spring = inner.add("spring", Spring::new(4.0))?;
    inner.bond(p, v)?;
    inner.bond(v, spring)?;
    let mut mid = BondGraph::new();
    let q = mid.add_port("q", Variable::Flow)?;
    let i = mid.add_subsystem("inner", inner)?;
    mid.bond(q, mid.port_named(i, "p")?)?;
    let mut g = BondGraph::new();
    let force = g.add("force", EffortSource::new(1.0))?;
    let w = g.add_one("w")?;
    let mass = g.add("mass", Mass::new(1.0))?;
    let m = g.add_subsystem("mid", mid)?;
    g.bond(force, w)?;
    g.bond(w, mass)?;
    g.bond(w, g.port_named(m, "q")?)?;
    Ok(g)
}

#[test]
fn bonds_inside_parts_get_the_strokes_of_the_flattened_model() -> Result<(), PhsError> {
    let g = nested()?;
    let c = causality(&g)?;
    assert!(c.problems.is_empty(), "{:?}", c.problems);
    let strokes = |path: &str| -> Vec<Option<BondEnd>> {
        c.part(path).unwrap_or_else(|| panic!("no part {path}")).iter().map(|b| b.stroke).collect()
    };
    // the same graph flattened by hand, each port a two-bond 0-junction
    let mut f = BondGraph::new();
    let force = f.add("force", EffortSource::new(1.0))?;
    let w = f.add_one("w")?;
    let mass = f.add("mass", Mass::new(1.0))?;
    let q = f.add_zero("q")?;
    let p = f.add_zero("p")?;
    let v = f.add_one("v")?;
    let spring = f.add("spring", Spring::new(4.0))?;
    let [b_pv, b_vs, b_qp] = [f.bond(p, v)?, f.bond(v, spring)?, f.bond(q, p)?];
    f.bond(force, w)?;
    f.bond(w, mass)?;
    f.bond(w, q)?;
    let flat = causality(&f)?;
    let s = |b| flat.bond(b).and_then(|x| x.stroke);
    assert_eq!(strokes("mid.inner"), vec![s(b_pv), s(b_vs)]);
    assert_eq!(strokes("mid"), vec![s(b_qp)]);
    // the spring in integral causality: it receives the flow, the stroke at the junction
    assert_eq!(strokes("mid.inner"), vec![Some(BondEnd::Tail), Some(BondEnd::Tail)]);
    // the part's own bond ids, in its order
    let inner = g.subsystem_at("mid.inner").unwrap();
    let ids: Vec<_> = c.part("mid.inner").unwrap().iter().map(|b| b.bond).collect();
    assert_eq!(ids, inner.bonds().iter().map(|b| b.id).collect::<Vec<_>>());
    assert!(c.part("mid.nothing").is_none() && c.part("force").is_none());
    Ok(())
}
