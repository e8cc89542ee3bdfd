//! Sparse linear combinations with monomial coefficients, the algebra of the equation builder.
//!
//! Every bond variable of a causal bond graph is a linear combination of the *known* quantities
//! of one evaluation, the co-energies `z = ∇H(x)`, the resistor outputs `ζ` and the inputs `u`,
//! with coefficients that are monomials `c · Π aᵢ^kᵢ` in the *atoms*: modulation signals (MTF and
//! MGY ratios) and entries of directly written matrices. Keeping the coefficients symbolic lets
//! the compiled system re-evaluate `J(x, m)` without recompiling, and lets `phs check` print it.

/// A quantity known at evaluation time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) enum Known {
    /// Co-energy `zᵢ = ∂H/∂xᵢ`.
    Z(u32),
    /// Output of resistive port k.
    Zeta(u32),
    /// Input j.
    U(u32),
}

/// Product of atoms with integer exponents, sorted by atom. Almost every term has none (only
/// modulated elements bring atoms), so the list is boxed: an empty one is a null pointer, and
/// a term takes 24 bytes instead of 40 in the builder's arrays, which at 10⁶ elements hold
/// tens of millions of terms.
// a thin pointer on purpose: `Box<[_]>` would take two words in every term
#[allow(clippy::box_collection)]
#[derive(Clone, Default, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct Factors(Option<Box<Vec<(u32, i32)>>>);

impl Factors {
    fn from_vec(v: Vec<(u32, i32)>) -> Self {
        Self((!v.is_empty()).then(|| Box::new(v)))
    }
}

impl std::ops::Deref for Factors {
    type Target = [(u32, i32)];
    fn deref(&self) -> &[(u32, i32)] {
        self.0.as_deref().map_or(&[], Vec::as_slice)
    }
}

impl std::fmt::Debug for Factors {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl From<Vec<(u32, i32)>> for Factors {
    fn from(v: Vec<(u32, i32)>) -> Self {
        Self::from_vec(v)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Term {
    pub var: Known,
    pub coef: f64,
    pub factors: Factors,
}

/// Σ coef · Π atoms · var, terms sorted by (var, factors), merged, no zero coefficients.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct LinComb {
    pub terms: Vec<Term>,
}

/// A multiplier: a constant times an optional atom power.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scale {
    pub c: f64,
    pub atom: Option<(u32, i32)>,
}

impl Scale {
    pub fn constant(c: f64) -> Self {
        Self { c, atom: None }
    }
}

pub(crate) fn mul_factors(a: &Factors, atom: Option<(u32, i32)>) -> Factors {
    let Some((id, k)) = atom else { return a.clone() };
    let mut out = a.to_vec();
    {
        match out.binary_search_by_key(&id, |f| f.0) {
            Ok(pos) => {
                out[pos].1 += k;
                if out[pos].1 == 0 {
                    out.remove(pos);
                }
            }
            Err(pos) => out.insert(pos, (id, k)),
        }
    }
    Factors::from_vec(out)
}

pub(crate) fn mul_factor_lists(a: &Factors, b: &Factors) -> Factors {
    b.iter().fold(a.clone(), |acc, &f| mul_factors(&acc, Some(f)))
}

impl LinComb {
    pub fn known(var: Known) -> Self {
        Self::term(var, 1.0)
    }

    /// `c · var`.
    pub fn term(var: Known, c: f64) -> Self {
        Self { terms: vec![Term { var, coef: c, factors: Factors::default() }] }
    }

    pub fn scaled(&self, s: Scale) -> Self {
        scaled(&self.terms, s)
    }

    /// `self += (c · Π factors) · other`.
    pub fn add_scaled_factors(&mut self, other: &LinComb, c: f64, factors: &Factors) {
        for t in &other.terms {
            self.terms.push(Term { var: t.var, coef: t.coef * c, factors: mul_factor_lists(&t.factors, factors) });
        }
    }

    /// Sorts, merges equal (var, factors) terms and drops exact zeros, in place.
    pub fn normalize(&mut self) {
        normalize(&mut self.terms);
    }
}

/// `s · terms`, normalized: scaling keeps the order, and merges nothing unless an atom power
/// cancels.
pub(crate) fn scaled(terms: &[Term], s: Scale) -> LinComb {
    let mut out = LinComb { terms: Vec::with_capacity(terms.len()) };
    push_scaled(&mut out.terms, terms, s);
    finish_scaled(&mut out.terms, s);
    out
}

/// `out += s · terms` (then [`finish_scaled`] when `out` held nothing before, or [`normalize`]).
pub(crate) fn push_scaled(out: &mut Vec<Term>, terms: &[Term], s: Scale) {
    for t in terms {
        out.push(Term { var: t.var, coef: t.coef * s.c, factors: mul_factors(&t.factors, s.atom) });
    }
}

/// Puts `out = s · (a normalized sum)` back in normal form.
pub(crate) fn finish_scaled(out: &mut Vec<Term>, s: Scale) {
    finish_scaled_tail(out, 0, s);
}

/// [`finish_scaled`] for the terms of `out` from `start` on.
fn finish_scaled_tail(out: &mut Vec<Term>, start: usize, s: Scale) {
    if s.atom.is_some() {
        normalize_tail(out, start);
    } else {
        retain_nonzero_tail(out, start);
    }
}

/// Sorts, merges equal (var, factors) terms and drops exact zeros, in place.
pub(crate) fn normalize(terms: &mut Vec<Term>) {
    normalize_tail(terms, 0);
}

/// [`normalize`] for the terms of `v` from `start` on (the terms before stay as they are).
fn normalize_tail(v: &mut Vec<Term>, start: usize) {
    let terms = &mut v[start..];
    if terms.len() > 1 {
        // already in order (the common case: one part, or parts over increasing knowns): no sort
        let key = |a: &Term, b: &Term| a.var.cmp(&b.var).then_with(|| a.factors.cmp(&b.factors));
        if !terms.is_sorted_by(|a, b| key(a, b) != std::cmp::Ordering::Greater) {
            terms.sort_by(key);
        }
        let mut w = 0;
        for r in 1..terms.len() {
            if terms[r].var == terms[w].var && terms[r].factors == terms[w].factors {
                terms[w].coef += terms[r].coef;
            } else {
                w += 1;
                terms.swap(w, r);
            }
        }
        v.truncate(start + w + 1);
    }
    retain_nonzero_tail(v, start);
}

/// Drops the exact zeros among the terms of `v` from `start` on.
fn retain_nonzero_tail(v: &mut Vec<Term>, start: usize) {
    let mut w = start;
    for r in start..v.len() {
        if v[r].coef != 0.0 {
            v.swap(w, r);
            w += 1;
        }
    }
    v.truncate(w);
}

/// Rows of linear combinations, their terms one after the other in one array: the rows of a
/// compiled system (one per state, resistor and input) without an allocation each. A row is
/// set once (setting it again leaves its old terms unused).
#[derive(Debug, Clone, Default)]
pub(crate) struct Rows {
    terms: Vec<Term>,
    /// `terms[start..start + len]` of each row.
    rows: Vec<(usize, usize)>,
}

impl Rows {
    /// `n` empty rows.
    pub fn new(n: usize) -> Self {
        Self { terms: Vec::with_capacity(n), rows: vec![(0, 0); n] }
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn row(&self, i: usize) -> &[Term] {
        let (start, len) = self.rows[i];
        &self.terms[start..start + len]
    }

    /// Row `i` := `terms` (in normal form).
    pub fn set(&mut self, i: usize, terms: &[Term]) {
        let start = self.terms.len();
        self.terms.extend_from_slice(terms);
        self.rows[i] = (start, terms.len());
    }

    /// Row `i` := `s · terms` (`terms` in normal form).
    pub fn set_scaled(&mut self, i: usize, terms: &[Term], s: Scale) {
        let start = self.terms.len();
        push_scaled(&mut self.terms, terms, s);
        finish_scaled_tail(&mut self.terms, start, s);
        self.rows[i] = (start, self.terms.len() - start);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The builder's arrays hold tens of millions of terms at 10⁶ elements: a term stays three
    /// words, its atom list one pointer (null when empty).
    #[test]
    fn a_term_is_three_words() {
        assert_eq!(std::mem::size_of::<Term>(), 24);
        assert_eq!(std::mem::size_of::<Factors>(), 8);
    }

    /// Products of atoms keep their order, add exponents, and drop an atom whose exponent
    /// cancels; an empty product is the default.
    #[test]
    fn atom_products_merge_and_cancel() {
        let a = mul_factors(&Factors::default(), Some((3, 1)));
        let ab = mul_factors(&a, Some((1, 2)));
        assert_eq!(&*ab, &[(1, 2), (3, 1)]);
        assert_eq!(mul_factors(&ab, Some((3, -1))), Factors::from(vec![(1, 2)]));
        assert_eq!(mul_factor_lists(&ab, &Factors::from(vec![(1, -2), (3, -1)])), Factors::default());
        assert!(Factors::default() < a);
    }

    /// Normalizing sorts by known, merges equal terms and drops the zeros, also on the tail of
    /// a row array.
    #[test]
    fn rows_hold_normalized_scaled_terms() {
        let t = |k: u32, c: f64| Term { var: Known::Z(k), coef: c, factors: Factors::default() };
        let mut rows = Rows::new(2);
        rows.set(0, &[t(0, 1.0)]);
        rows.set_scaled(1, &[t(1, 2.0), t(2, 0.0)], Scale::constant(-1.5));
        assert_eq!(rows.row(0), &[t(0, 1.0)]);
        assert_eq!(rows.row(1), &[t(1, -3.0)]);
        let mut v = vec![t(2, 1.0), t(1, 1.0), t(2, -1.0), t(1, 0.5)];
        normalize(&mut v);
        assert_eq!(v, vec![t(1, 1.5)]);
    }
}
