//! The tape: every node's value at a point and its local slopes, computed in one pass (every
//! transcendental call happens here), so that each derivative pass over it is arithmetic only:
//! the gradient of an energy of n states takes one reverse sweep, its Hessian n(n + 1)/2
//! directional passes, instead of as many full evaluations.
//!
//! Three things it knows about the expression make those passes cheaper: which variables each
//! node depends on (a directional pass skips the nodes its direction does not reach, and a pair
//! of variables no node combines has a zero mixed derivative without a pass), which `sin` and
//! `cos` share an operand (one `sincos` gives both), and the point it last recorded at (a
//! Newton step asks for the gradient and then the Hessian at one midpoint: recorded once).
//!
//! A directional pass follows [`LANES`] directions at once, matching each node once for all.
//! Each pass matches on the kind of operation: a uniform formula over stored partials (no
//! match, `d = f_a d_a + f_b d_b`, `dd` with five terms) was measured slower on the double
//! pendulum, 5.5 µs a step against 4.8, as every node then waits on a chain of four dependent
//! multiply-adds where an addition waits on one.

use super::MAX_OPERATIONS;
use super::eval::apply;
use super::node::{Func, Node, max_takes_first, min_takes_first, truth};

/// One recorded evaluation. It borrows its buffers (at least as long as the expression): on
/// the stack, or a [`Scratch`] kept across evaluations.
pub(super) struct Tape<'a> {
    v: &'a mut [f64],
    /// `g'(a)` of a one-argument operation (a power, a function) at its operand; `ln a` for `a^b`
    c1: &'a mut [f64],
    /// `g''(a)`
    c2: &'a mut [f64],
    /// The adjoints (`.0`) of the last reverse sweep
    buf: &'a mut [(f64, f64)],
    /// `(d, dd)` along each direction of the last directional pass
    lanes: &'a mut [(Lanes, Lanes)],
    /// The variables each node depends on, one bit each (empty: unknown)
    deps: &'a [u64],
    /// For each of the first 64 variables, the variables some node combines it with (the
    /// union of the `deps` that hold it; empty: unknown)
    together: &'a [u64],
    /// For a `sin` (`cos`) node, the earlier `cos` (`sin`) of the same operand, or
    /// [`NO_TWIN`] (empty: unknown)
    twins: &'a [u32],
}

/// No twin (see [`Tape::twins`]).
const NO_TWIN: u32 = u32::MAX;

/// Directions one directional pass follows at once.
pub(super) const LANES: usize = 4;

/// A value per direction.
type Lanes = [f64; LANES];

/// The buffers of a [`Tape`], allocated once for an expression, with what the tape knows about
/// the expression's structure.
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    v: Vec<f64>,
    c1: Vec<f64>,
    c2: Vec<f64>,
    buf: Vec<(f64, f64)>,
    lanes: Vec<(Lanes, Lanes)>,
    /// The point of the last recording, bit for bit (empty: none yet)
    at: Vec<f64>,
    /// The address of the nodes recorded there (a scratch handed another expression records)
    of: usize,
    deps: Vec<u64>,
    together: Vec<u64>,
    twins: Vec<u32>,
}

impl Scratch {
    pub(super) fn new(nodes: &[Node]) -> Self {
        let len = nodes.len();
        let deps = dependencies(nodes);
        Self {
            v: vec![0.0; len],
            c1: vec![0.0; len],
            c2: vec![0.0; len],
            buf: vec![(0.0, 0.0); len],
            lanes: vec![([0.0; LANES], [0.0; LANES]); len],
            at: Vec::new(),
            of: 0,
            together: together(&deps),
            deps,
            twins: twins(nodes),
        }
    }

    fn tape(&mut self) -> Tape<'_> {
        Tape {
            v: &mut self.v,
            c1: &mut self.c1,
            c2: &mut self.c2,
            buf: &mut self.buf,
            lanes: &mut self.lanes,
            deps: &self.deps,
            together: &self.together,
            twins: &self.twins,
        }
    }

    /// The tape of `nodes` recorded at `x`: recorded now unless it already holds them at `x`,
    /// bit for bit (the recording is a pure function of the point).
    pub(super) fn recorded(&mut self, nodes: &[Node], x: &[f64]) -> Tape<'_> {
        let of = nodes.as_ptr() as usize;
        let same =
            self.of == of && self.at.len() == x.len() && self.at.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            self.tape().record(nodes, x);
            self.at.clear();
            self.at.extend_from_slice(x);
            self.of = of;
        }
        self.tape()
    }
}

/// Runs `f` with a [`Tape`] on the stack (for expressions of at most [`MAX_OPERATIONS`]).
pub(super) fn with_stack_tape<R>(f: impl FnOnce(&mut Tape<'_>) -> R) -> R {
    let (mut v, mut c1, mut c2) = ([0.0; MAX_OPERATIONS], [0.0; MAX_OPERATIONS], [0.0; MAX_OPERATIONS]);
    let mut buf = [(0.0, 0.0); MAX_OPERATIONS];
    let mut lanes = [([0.0; LANES], [0.0; LANES]); MAX_OPERATIONS];
    f(&mut Tape {
        v: &mut v,
        c1: &mut c1,
        c2: &mut c2,
        buf: &mut buf,
        lanes: &mut lanes,
        deps: &[],
        together: &[],
        twins: &[],
    })
}

/// See [`Tape::twins`].
fn twins(nodes: &[Node]) -> Vec<u32> {
    let twin_of = |i: usize| -> Option<usize> {
        let (want, a) = match nodes[i] {
            Node::Call(Func::Sin, a) => (Func::Cos, a),
            Node::Call(Func::Cos, a) => (Func::Sin, a),
            _ => return None,
        };
        nodes[..i].iter().position(|&n| n == Node::Call(want, a))
    };
    (0..nodes.len()).map(|i| twin_of(i).and_then(|j| u32::try_from(j).ok()).unwrap_or(NO_TWIN)).collect()
}

fn bit(k: usize) -> u64 {
    1u64.checked_shl(u32::try_from(k).unwrap_or(u32::MAX)).unwrap_or(u64::MAX)
}

/// See [`Tape::together`]: one pass over the nodes, so that the Hessian's question for each
/// pair of variables is one bit test instead of a pass.
fn together(deps: &[u64]) -> Vec<u64> {
    let mut t = vec![0u64; 64];
    for &d in deps {
        for (a, slot) in t.iter_mut().enumerate() {
            if d & (1 << a) != 0 {
                *slot |= d;
            }
        }
    }
    t
}

/// One bit per variable a node depends on (variable `k` is bit `k`; beyond 63 every node
/// depends on all, which only means nothing is skipped).
fn dependencies(nodes: &[Node]) -> Vec<u64> {
    let mut deps: Vec<u64> = Vec::with_capacity(nodes.len());
    for n in nodes {
        let d = match *n {
            Node::Var(k) => bit(k),
            other => {
                let (ops, k) = other.operands();
                ops[..k].iter().fold(0, |acc, &o| acc | deps[o])
            }
        };
        deps.push(d);
    }
    deps
}

impl Tape<'_> {
    /// The value of the recorded expression.
    pub(super) fn value(&self, nodes: &[Node]) -> f64 {
        self.v[nodes.len() - 1]
    }

    /// Records `nodes` at `x` (a missing value reads as NaN); returns the value. The values
    /// are those of [`super::eval::values`], bit for bit.
    pub(super) fn record(&mut self, nodes: &[Node], x: &[f64]) -> f64 {
        debug_assert!(!nodes.is_empty() && nodes.len() <= self.v.len());
        for (i, n) in nodes.iter().enumerate() {
            let v = &*self.v;
            let (value, c1, c2) = match *n {
                Node::Call(f, a) => match self.twins.get(i).copied().filter(|&j| j != NO_TWIN) {
                    // from its twin's sincos: a cos takes (c, −s, −c) from its sin's (s, c), a
                    // sin takes (s, c, −s) from its cos's (c, −s)
                    Some(j) => {
                        let j = j as usize;
                        let (tv, tc) = (v[j], self.c1[j]);
                        if f == Func::Cos { (tc, -tv, -tc) } else { (-tc, tv, tc) }
                    }
                    None => f.eval(v[a]),
                },
                Node::PowInt(a, k) => {
                    let (av, kf) = (v[a], f64::from(k));
                    let g1 = if k == 0 { 0.0 } else { kf * av.powi(k - 1) };
                    let g2 = if k == 0 || k == 1 { 0.0 } else { kf * (kf - 1.0) * av.powi(k - 2) };
                    (av.powi(k), g1, g2)
                }
                Node::PowConst(a, c) => {
                    let av = v[a];
                    (av.powf(c), c * av.powf(c - 1.0), c * (c - 1.0) * av.powf(c - 2.0))
                }
                Node::Pow(a, b) => (v[a].powf(v[b]), v[a].ln(), 0.0),
                other => (apply(other, |k| v[k], |k| x.get(k).copied().unwrap_or(f64::NAN)), 0.0, 0.0),
            };
            (self.v[i], self.c1[i], self.c2[i]) = (value, c1, c2);
        }
        self.v[nodes.len() - 1]
    }

    /// The gradient of the recorded expression, by one reverse sweep over its operations (the
    /// adjoints in the tape's buffer): every variable's derivative at the cost of about two
    /// evaluations, where a pass per variable ([`along`](Self::along)) costs one each and its
    /// second derivatives too. `grad` has a slot per variable; it is overwritten.
    pub(super) fn gradient(&mut self, nodes: &[Node], grad: &mut [f64]) {
        let (v, c1) = (&*self.v, &*self.c1);
        let adj = &mut *self.buf;
        grad.fill(0.0);
        let Some(last) = nodes.len().checked_sub(1) else { return };
        for a in adj[..nodes.len()].iter_mut() {
            a.0 = 0.0;
        }
        adj[last].0 = 1.0;
        for i in (0..nodes.len()).rev() {
            let g = adj[i].0;
            if g == 0.0 {
                continue;
            }
            match nodes[i] {
                Node::Const(_) | Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(_) => {}
                Node::Var(k) => {
                    if let Some(slot) = grad.get_mut(k) {
                        *slot += g;
                    }
                }
                Node::Add(a, b) => {
                    adj[a].0 += g;
                    adj[b].0 += g;
                }
                Node::Sub(a, b) => {
                    adj[a].0 += g;
                    adj[b].0 -= g;
                }
                Node::Neg(a) => adj[a].0 -= g,
                Node::Mul(a, b) => {
                    adj[a].0 += g * v[b];
                    adj[b].0 += g * v[a];
                }
                Node::Div(a, b) => {
                    let vb = v[b];
                    adj[a].0 += g / vb;
                    adj[b].0 -= g * v[a] / (vb * vb);
                }
                Node::PowInt(a, _) | Node::PowConst(a, _) | Node::Call(_, a) => adj[a].0 += g * c1[i],
                Node::Pow(a, b) => {
                    // a^b = exp(b ln a): ∂/∂a = a^b b / a, ∂/∂b = a^b ln a
                    adj[a].0 += g * v[i] * v[b] / v[a];
                    adj[b].0 += g * v[i] * c1[i];
                }
                Node::Atan2(y, x) => {
                    let r = v[x] * v[x] + v[y] * v[y];
                    adj[y].0 += g * v[x] / r;
                    adj[x].0 -= g * v[y] / r;
                }
                Node::If(c, a, b) => {
                    if truth(v[c]) {
                        adj[a].0 += g;
                    } else {
                        adj[b].0 += g;
                    }
                }
                Node::Min(a, b) => {
                    if min_takes_first(v[a], v[b]) {
                        adj[a].0 += g;
                    } else {
                        adj[b].0 += g;
                    }
                }
                Node::Max(a, b) => {
                    if max_takes_first(v[a], v[b]) {
                        adj[a].0 += g;
                    } else {
                        adj[b].0 += g;
                    }
                }
            }
        }
    }

    /// Whether some node depends on both variables (when none does, `∂²f/∂a∂b` is zero);
    /// true when the tape does not know.
    pub(super) fn couples(&self, a: usize, b: usize) -> bool {
        if self.deps.is_empty() {
            return true;
        }
        match self.together.get(a) {
            Some(&t) if b < 64 => t & bit(b) != 0,
            // a variable past the 64th: the nodes asked one by one
            _ => {
                let want = bit(a) | bit(b);
                self.deps.iter().any(|&d| d & want == want)
            }
        }
    }

    /// The first and second derivatives of the recorded expression along up to [`LANES`]
    /// directions at once, `e_a` (`+ e_b`, when `b` is `Some`) each: `out[l] = (d, dd)` for
    /// direction `l`. One pass matches each node once for all of them, so a Hessian of n
    /// variables takes ⌈n(n + 1)/2 / LANES⌉ passes (three for four states, not ten).
    pub(super) fn along(&mut self, nodes: &[Node], dirs: &[(usize, Option<usize>)], out: &mut [(f64, f64)]) {
        const Z: Lanes = [0.0; LANES];
        let (v, c1, c2) = (&*self.v, &*self.c1, &*self.c2);
        let buf = &mut *self.lanes;
        let dirs = &dirs[..dirs.len().min(LANES)];
        let want = dirs.iter().fold(0, |acc, &(a, b)| acc | bit(a) | b.map_or(0, bit));
        let deps = self.deps;
        let lanes = |f: &dyn Fn(usize) -> f64| -> Lanes { std::array::from_fn(f) };
        for (i, n) in nodes.iter().enumerate() {
            if deps.get(i).is_some_and(|&d| d & want == 0) {
                // no direction reaches this node
                buf[i] = (Z, Z);
                continue;
            }
            let r = match *n {
                Node::Const(_) | Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(_) => (Z, Z),
                Node::Var(k) => {
                    let seed = |l: usize| {
                        dirs.get(l)
                            .map_or(0.0, |&(a, b)| f64::from(u8::from(k == a)) + f64::from(u8::from(Some(k) == b)))
                    };
                    (lanes(&seed), Z)
                }
                Node::Add(a, b) => {
                    let ((da, dda), (db, ddb)) = (&buf[a], &buf[b]);
                    (lanes(&|l| da[l] + db[l]), lanes(&|l| dda[l] + ddb[l]))
                }
                Node::Sub(a, b) => {
                    let ((da, dda), (db, ddb)) = (&buf[a], &buf[b]);
                    (lanes(&|l| da[l] - db[l]), lanes(&|l| dda[l] - ddb[l]))
                }
                Node::Neg(a) => {
                    let (da, dda) = &buf[a];
                    (lanes(&|l| -da[l]), lanes(&|l| -dda[l]))
                }
                Node::Mul(a, b) => {
                    let ((da, dda), (db, ddb), (va, vb)) = (&buf[a], &buf[b], (v[a], v[b]));
                    (lanes(&|l| da[l] * vb + va * db[l]), lanes(&|l| dda[l] * vb + 2.0 * da[l] * db[l] + va * ddb[l]))
                }
                Node::Div(a, b) => {
                    let ((da, dda), (db, ddb), (va, vb)) = (&buf[a], &buf[b], (v[a], v[b]));
                    let iv = 1.0 / vb;
                    let id = |l: usize| -db[l] / (vb * vb);
                    let idd = |l: usize| (2.0 * db[l] * db[l] - vb * ddb[l]) / (vb * vb * vb);
                    (lanes(&|l| da[l] * iv + va * id(l)), lanes(&|l| dda[l] * iv + 2.0 * da[l] * id(l) + va * idd(l)))
                }
                Node::PowInt(a, _) | Node::PowConst(a, _) | Node::Call(_, a) => {
                    let ((da, dda), (g1, g2)) = (&buf[a], (c1[i], c2[i]));
                    (lanes(&|l| g1 * da[l]), lanes(&|l| g2 * da[l] * da[l] + g1 * dda[l]))
                }
                Node::Pow(a, b) => {
                    // a^b = exp(b ln a)
                    let ((da, dda), (db, ddb), (va, vb, vi, ln)) = (&buf[a], &buf[b], (v[a], v[b], v[i], c1[i]));
                    let ld = |l: usize| da[l] / va;
                    let ldd = |l: usize| dda[l] / va - da[l] * da[l] / (va * va);
                    let wd = |l: usize| db[l] * ln + vb * ld(l);
                    let wdd = |l: usize| ddb[l] * ln + 2.0 * db[l] * ld(l) + vb * ldd(l);
                    (lanes(&|l| vi * wd(l)), lanes(&|l| vi * (wdd(l) + wd(l) * wd(l))))
                }
                Node::Atan2(y, x) => {
                    let ((yd, ydd), (xd, xdd), (yv, xv)) = (&buf[y], &buf[x], (v[y], v[x]));
                    let r = xv * xv + yv * yv;
                    let u = |l: usize| xv * yd[l] - yv * xd[l];
                    let du = |l: usize| xv * ydd[l] - yv * xdd[l];
                    let dr = |l: usize| 2.0 * (xv * xd[l] + yv * yd[l]);
                    (lanes(&|l| u(l) / r), lanes(&|l| (du(l) * r - u(l) * dr(l)) / (r * r)))
                }
                Node::If(c, a, b) => buf[if truth(v[c]) { a } else { b }],
                Node::Min(a, b) => buf[if min_takes_first(v[a], v[b]) { a } else { b }],
                Node::Max(a, b) => buf[if max_takes_first(v[a], v[b]) { a } else { b }],
            };
            buf[i] = r;
        }
        let (d, dd) = &buf[nodes.len() - 1];
        for (l, o) in out.iter_mut().enumerate().take(dirs.len()) {
            *o = (d[l], dd[l]);
        }
    }
}
