//! The equation builder: every bond effort and flow as a linear combination of the knowns.
//!
//! With causality fixed, each bond variable is computed by exactly one end: the effort by the
//! node that sets it, the flow by the other. The rules, with `σ = +1` for a bond pointing into
//! the node and `−1` otherwise (an element's port flow is `σ f_b`, so power into it is `e f`):
//!
//! * C: `e = z`; I: `f = σ z`; resistor `e = ζ` (resistance form) or `f = σ ζ` (conductance);
//!   effort source / port `e = u`, flow source / port `f = −σ u` (sources count power *out*).
//! * 0-junction with strong bond s: `e_b = e_s`, `f_s = −σ_s Σ_{b≠s} σ_b f_b`;
//!   1-junction dually.
//! * TF (`e₁ = n e₂`, `f₂ᵉˡ = −n f₁ᵉˡ`) and GY (`e₁ = −r f₂ᵉˡ`, `e₂ = r f₁ᵉˡ`), either causality.
//! * direct PHS: `y = Gᵀ z` on its ports.
//!
//! The builder evaluates what is asked (state rates, resistor inputs, outputs, measurements)
//! with an explicit stack, so chains of 10⁵ elements do not recurse; a cycle is a zero-order
//! algebraic loop in the junction structure and is reported with the elements on it.

use super::expr::{self, Factors, Known, LinComb, Scale, Term};
use super::layout::{Coef, DirectMatrix, Layout};
use crate::element::{JunctionKind, Ratio, StorageKind, Variable};
use crate::error::{PhsError, Result};
use crate::graph::{FlatKind, FlatModel};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Var {
    E(usize),
    F(usize),
}

pub(crate) struct Equations<'a> {
    m: &'a FlatModel<'a>,
    setter: &'a [usize],
    layout: &'a Layout,
    /// One slot per bond variable (`2b` effort, `2b + 1` flow). A junction passes its common
    /// variable on to every bond, so most slots only point at another one.
    slots: Vec<Slot>,
    /// The terms of every expression built, one after the other (a slot holds its range): no
    /// allocation per expression, and at 10⁶ elements the expressions of neighbouring bonds
    /// are neighbours in memory, where a heap block each scattered them.
    terms: Vec<Term>,
    /// Where an expression is built before it joins `terms` (reused).
    scratch: Vec<Term>,
    expanding: Vec<bool>,
    stack: Vec<(Var, bool)>,
    deps: Vec<Var>,
}

#[derive(Debug, Clone, Copy)]
enum Slot {
    Empty,
    /// `terms[start..start + len]`.
    Own {
        start: usize,
        len: usize,
    },
    Same(Var),
}

/// A bond variable's expression, as held by the builder.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Expr<'e>(&'e [Term]);

impl<'e> Expr<'e> {
    /// `s ·` the expression.
    pub fn scaled(self, s: Scale) -> LinComb {
        expr::scaled(self.0, s)
    }
    /// Its terms, in normal form.
    pub fn terms(self) -> &'e [Term] {
        self.0
    }
    /// A copy of the expression.
    pub fn to_lincomb(self) -> LinComb {
        LinComb { terms: self.0.to_vec() }
    }
}

impl<'a> Equations<'a> {
    pub fn new(m: &'a FlatModel<'a>, setter: &'a [usize], layout: &'a Layout) -> Self {
        let nb = m.bonds.len();
        Self {
            m,
            setter,
            layout,
            slots: vec![Slot::Empty; 2 * nb],
            // about one term per bond variable in sparse networks
            terms: Vec::with_capacity(2 * nb),
            scratch: Vec::new(),
            expanding: vec![false; 2 * nb],
            stack: Vec::new(),
            deps: Vec::new(),
        }
    }

    fn producer(&self, v: Var) -> usize {
        match v {
            Var::E(b) => self.setter[b],
            Var::F(b) => self.m.other(b, self.setter[b]),
        }
    }

    fn get(&self, mut v: Var) -> Option<&[Term]> {
        loop {
            match self.slots[Self::slot(v)] {
                Slot::Own { start, len } => return Some(&self.terms[start..start + len]),
                Slot::Same(w) => v = w,
                Slot::Empty => return None,
            }
        }
    }

    /// The expression of `v`, computing what it depends on first.
    pub fn expr(&mut self, v: Var) -> Result<Expr<'_>> {
        if self.get(v).is_none() {
            self.compute(v)?;
        }
        Ok(Expr(self.get(v).expect("computed")))
    }

    /// A copy of the expression of `v`, owned by the caller.
    pub fn owned(&mut self, v: Var) -> Result<LinComb> {
        Ok(self.expr(v)?.to_lincomb())
    }

    fn slot(v: Var) -> usize {
        match v {
            Var::E(b) => 2 * b,
            Var::F(b) => 2 * b + 1,
        }
    }

    /// Depth-first evaluation with an explicit stack; `expanding` marks the variables whose
    /// dependencies are being computed, so meeting one again is a zero-order loop.
    fn compute(&mut self, v: Var) -> Result<()> {
        let mut stack = std::mem::take(&mut self.stack);
        let mut deps = std::mem::take(&mut self.deps);
        stack.clear();
        stack.push((v, false));
        let r = self.compute_with(&mut stack, &mut deps);
        self.stack = stack;
        self.deps = deps;
        r
    }

    fn compute_with(&mut self, stack: &mut Vec<(Var, bool)>, deps: &mut Vec<Var>) -> Result<()> {
        while let Some(&(cur, expanded)) = stack.last() {
            if self.get(cur).is_some() {
                stack.pop();
                continue;
            }
            if expanded {
                let val = match self.shared(cur) {
                    Some(w) => Slot::Same(w),
                    None => {
                        let mut out = std::mem::take(&mut self.scratch);
                        out.clear();
                        self.build(cur, &mut out);
                        let (start, len) = (self.terms.len(), out.len());
                        self.terms.append(&mut out);
                        self.scratch = out;
                        Slot::Own { start, len }
                    }
                };
                self.slots[Self::slot(cur)] = val;
                self.expanding[Self::slot(cur)] = false;
                stack.pop();
                continue;
            }
            stack.last_mut().expect("nonempty").1 = true;
            self.expanding[Self::slot(cur)] = true;
            deps.clear();
            self.deps(cur, deps);
            for &d in deps.iter() {
                if self.get(d).is_some() {
                    continue;
                }
                if self.expanding[Self::slot(d)] {
                    let start = stack.iter().position(|&(x, _)| x == d).unwrap_or(0);
                    let mut names: Vec<String> =
                        stack[start..].iter().map(|&(x, _)| self.m.names[self.producer(x)].to_string()).collect();
                    names.dedup();
                    return Err(PhsError::JunctionLoop { elements: names });
                }
                stack.push((d, false));
            }
        }
        Ok(())
    }

    fn sigma(&self, b: usize, n: usize) -> f64 {
        self.m.sigma(b, n)
    }

    /// Which variables the producer of `v` reads, appended to `out`.
    fn deps(&self, v: Var, out: &mut Vec<Var>) {
        let n = self.producer(v);
        let node = &self.m.nodes[n];
        let others = |s: usize| self.m.bonds_of(n).iter().map(|i| i.bond()).filter(move |&b| b != s);
        match (&node.kind, v) {
            (FlatKind::Junction(JunctionKind::Zero), Var::E(_)) => out.push(Var::E(self.strong(n))),
            (FlatKind::Junction(JunctionKind::Zero), Var::F(s)) => out.extend(others(s).map(Var::F)),
            (FlatKind::Junction(JunctionKind::One), Var::F(_)) => out.push(Var::F(self.strong(n))),
            (FlatKind::Junction(JunctionKind::One), Var::E(s)) => out.extend(others(s).map(Var::E)),
            (FlatKind::Transformer(_), Var::E(b)) => out.push(Var::E(self.other_bond(n, b))),
            (FlatKind::Transformer(_), Var::F(b)) => out.push(Var::F(self.other_bond(n, b))),
            (FlatKind::Gyrator(_), Var::E(b)) => out.push(Var::F(self.other_bond(n, b))),
            (FlatKind::Gyrator(_), Var::F(b)) => out.push(Var::E(self.other_bond(n, b))),
            _ => {}
        }
    }

    fn other_bond(&self, n: usize, b: usize) -> usize {
        let (b0, b1) = (self.m.nth_bond(n, 0), self.m.nth_bond(n, 1));
        if b0 == b { b1 } else { b0 }
    }

    /// The strong bond of a junction: where it receives the common variable.
    fn strong(&self, n: usize) -> usize {
        let node = &self.m.nodes[n];
        let one = matches!(node.kind, FlatKind::Junction(JunctionKind::One));
        self.m
            .bonds_of(n)
            .iter()
            .map(|i| i.bond())
            .find(|&b| (self.setter[b] == n) == one)
            .expect("causality leaves exactly one strong bond per junction")
    }

    fn ratio(&self, n: usize, inverse: bool) -> Scale {
        let k = if inverse { -1 } else { 1 };
        match &self.m.nodes[n].kind {
            FlatKind::Transformer(Ratio::Constant(r)) | FlatKind::Gyrator(Ratio::Constant(r)) => {
                Scale::constant(if inverse { 1.0 / r } else { *r })
            }
            _ => match self.layout.signal_in(n) {
                Some(atom) => Scale { c: 1.0, atom: Some((atom as u32, k)) },
                None => unreachable!("modulated two-ports have a ratio atom (checked by the layout)"),
            },
        }
    }

    /// For the variables that are a copy of another (a junction's common variable), the
    /// shared expression.
    fn shared(&self, v: Var) -> Option<Var> {
        let n = self.producer(v);
        match (&self.m.nodes[n].kind, v) {
            (FlatKind::Junction(JunctionKind::Zero), Var::E(_)) => Some(Var::E(self.strong(n))),
            (FlatKind::Junction(JunctionKind::One), Var::F(_)) => Some(Var::F(self.strong(n))),
            _ => None,
        }
    }

    fn dep(&self, v: Var) -> &[Term] {
        self.get(v).expect("dependencies are computed first")
    }

    /// Writes the expression of `v` into `out` (empty), its dependencies being computed.
    fn build(&self, v: Var, out: &mut Vec<Term>) {
        let n = self.producer(v);
        let node = &self.m.nodes[n];
        let l = self.layout;
        let term = |var: Known, coef: f64| Term { var, coef, factors: Factors::default() };
        // `out = s · dep(x)`
        let scaled = |out: &mut Vec<Term>, x: Var, s: Scale| {
            expr::push_scaled(out, self.dep(x), s);
            expr::finish_scaled(out, s);
        };
        match (&node.kind, v) {
            (FlatKind::Storage(kind, _), _) => {
                let z = Known::Z(l.state_start(n) as u32);
                match (kind, v) {
                    (StorageKind::C, Var::E(_)) => out.push(term(z, 1.0)),
                    (StorageKind::I, Var::F(b)) => out.push(term(z, self.sigma(b, n))),
                    _ => unreachable!("integral causality"),
                }
            }
            (FlatKind::Resistor(_), Var::E(_)) => out.push(term(Known::Zeta(l.zeta(n) as u32), 1.0)),
            (FlatKind::Resistor(_), Var::F(b)) => out.push(term(Known::Zeta(l.zeta(n) as u32), self.sigma(b, n))),
            (FlatKind::Source(_) | FlatKind::External(_), Var::E(_)) => {
                out.push(term(Known::U(l.input(n) as u32), 1.0))
            }
            (FlatKind::Source(_) | FlatKind::External(_), Var::F(b)) => {
                out.push(term(Known::U(l.input(n) as u32), -self.sigma(b, n)))
            }
            (FlatKind::Junction(JunctionKind::Zero), Var::E(_)) => {
                out.extend_from_slice(self.dep(Var::E(self.strong(n))))
            }
            (FlatKind::Junction(JunctionKind::One), Var::F(_)) => {
                out.extend_from_slice(self.dep(Var::F(self.strong(n))))
            }
            (FlatKind::Junction(j), Var::F(s) | Var::E(s)) => {
                let ss = self.sigma(s, n);
                for b in self.m.bonds_of(n).iter().map(|i| i.bond()).filter(|&b| b != s) {
                    let x = match j {
                        JunctionKind::Zero => self.dep(Var::F(b)),
                        JunctionKind::One => self.dep(Var::E(b)),
                    };
                    expr::push_scaled(out, x, Scale::constant(-ss * self.sigma(b, n)));
                }
                expr::normalize(out);
            }
            (FlatKind::Transformer(_), _) => {
                let (b1, b2) = (self.m.nth_bond(n, 0), self.m.nth_bond(n, 1));
                let (s1, s2) = (self.sigma(b1, n), self.sigma(b2, n));
                let sets_e1 = self.setter[b1] == n;
                match v {
                    // e1 = n e2 ; e2 = e1 / n
                    Var::E(b) if b == b1 => scaled(out, Var::E(b2), self.ratio(n, false)),
                    Var::E(_) => scaled(out, Var::E(b1), self.ratio(n, true)),
                    // f2 = −σ2 n σ1 f1 ; f1 = −σ1 σ2 f2 / n
                    Var::F(b) if b == b2 && sets_e1 => {
                        let mut r = self.ratio(n, false);
                        r.c *= -s1 * s2;
                        scaled(out, Var::F(b1), r)
                    }
                    Var::F(_) => {
                        let mut r = self.ratio(n, true);
                        r.c *= -s1 * s2;
                        scaled(out, Var::F(b2), r)
                    }
                }
            }
            (FlatKind::Gyrator(_), _) => {
                let (b1, b2) = (self.m.nth_bond(n, 0), self.m.nth_bond(n, 1));
                let (s1, s2) = (self.sigma(b1, n), self.sigma(b2, n));
                let mut r = self.ratio(n, matches!(v, Var::F(_)));
                match v {
                    // e1 = −r σ2 f2 ; e2 = r σ1 f1
                    Var::E(b) if b == b1 => {
                        r.c *= -s2;
                        scaled(out, Var::F(b2), r)
                    }
                    Var::E(_) => {
                        r.c *= s1;
                        scaled(out, Var::F(b1), r)
                    }
                    // f2 = −σ2 e1 / r ; f1 = σ1 e2 / r
                    Var::F(b) if b == b2 => {
                        r.c *= -s2;
                        scaled(out, Var::E(b1), r)
                    }
                    Var::F(_) => {
                        r.c *= s1;
                        scaled(out, Var::E(b2), r)
                    }
                }
            }
            (FlatKind::Direct(d), _) => {
                // y_j = Σ_k G_kj z_k on port j; flow on an effort port carries σ
                let b = match v {
                    Var::E(b) | Var::F(b) => b,
                };
                let port = self.m.bonds_of(n).iter().find(|i| i.bond() == b).map(|i| i.port()).expect("bond of node");
                let mut y = LinComb::default();
                for (i, jcol, coef) in l.direct_entries(n, DirectMatrix::G) {
                    if jcol == port {
                        add_coef(&mut y, Known::Z((l.state_start(n) + i) as u32), coef);
                    }
                }
                y.normalize();
                match d.ports()[port].input {
                    Variable::Effort => out.extend(y.scaled(Scale::constant(self.sigma(b, n))).terms),
                    Variable::Flow => out.extend(y.terms),
                }
            }
            (FlatKind::Block(_), _) => unreachable!("blocks have no bonds"),
        }
    }
}

/// `lc += coef · var`.
pub(crate) fn add_coef(lc: &mut LinComb, var: Known, coef: Coef) {
    let (c, factors): (f64, Factors) = match coef {
        Coef::Const(c) => (c, Factors::default()),
        Coef::Atom(a) => (1.0, vec![(a as u32, 1)].into()),
    };
    lc.add_scaled_factors(&LinComb::known(var), c, &factors);
}
