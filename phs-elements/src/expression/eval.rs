//! The two interpreters: plain values (`f64`) for signal blocks, and values with first and
//! second derivatives ([`Dual2`]) for storage and dissipation laws. Both run over the node
//! array in order, in a buffer on the stack: no allocation.

use super::MAX_OPERATIONS;
use super::node::{Cmp, Func, Node, bool_value, max_takes_first, min_takes_first, truth};

/// The value of one operation, its operands read through `get` and variables through `var`
/// (shared by the interpreter and by constant folding).
pub(super) fn apply(n: Node, get: impl Fn(usize) -> f64, var: impl Fn(usize) -> f64) -> f64 {
    match n {
        Node::Const(c) => c,
        Node::Var(k) => var(k),
        Node::Add(a, b) => get(a) + get(b),
        Node::Sub(a, b) => get(a) - get(b),
        Node::Neg(a) => -get(a),
        Node::Mul(a, b) => get(a) * get(b),
        Node::Div(a, b) => get(a) / get(b),
        Node::PowInt(a, k) => get(a).powi(k),
        Node::PowConst(a, c) => get(a).powf(c),
        Node::Pow(a, b) => get(a).powf(get(b)),
        Node::Call(f, a) => f.value(get(a)),
        Node::Atan2(y, x) => get(y).atan2(get(x)),
        Node::Cmp(c, a, b) => bool_value(c.holds(get(a), get(b))),
        Node::And(a, b) => bool_value(truth(get(a)) && truth(get(b))),
        Node::Or(a, b) => bool_value(truth(get(a)) || truth(get(b))),
        Node::Not(a) => bool_value(!truth(get(a))),
        Node::If(c, a, b) => {
            if truth(get(c)) {
                get(a)
            } else {
                get(b)
            }
        }
        Node::Min(a, b) => {
            let (x, y) = (get(a), get(b));
            if min_takes_first(x, y) { x } else { y }
        }
        Node::Max(a, b) => {
            let (x, y) = (get(a), get(b));
            if max_takes_first(x, y) { x } else { y }
        }
    }
}

/// Runs `f` on a buffer of at least `len` (at most [`MAX_OPERATIONS`]) values on the stack,
/// sized to `len`: a buffer is set to zero before use, and a controller's expressions of a
/// dozen operations evaluated in a 2 KiB one spent most of their time clearing it.
pub(super) fn with_buffer<T: Copy + Default, R>(len: usize, f: impl FnOnce(&mut [T]) -> R) -> R {
    debug_assert!(len <= MAX_OPERATIONS);
    if len <= 16 {
        f(&mut [T::default(); 16])
    } else if len <= 64 {
        f(&mut [T::default(); 64])
    } else {
        f(&mut [T::default(); MAX_OPERATIONS])
    }
}

/// The value of `nodes` (the last one) at `values`; a missing value reads as NaN.
pub(super) fn values(nodes: &[Node], values: &[f64]) -> f64 {
    debug_assert!(!nodes.is_empty() && nodes.len() <= MAX_OPERATIONS);
    with_buffer(nodes.len(), |buf: &mut [f64]| {
        fill(nodes, values, buf);
        buf[nodes.len() - 1]
    })
}

/// Every node's value at `values` into `buf`, in order (a missing value reads as NaN).
#[inline]
fn fill(nodes: &[Node], values: &[f64], buf: &mut [f64]) {
    for (i, n) in nodes.iter().enumerate() {
        let v = apply(*n, |k| buf[k], |k| values.get(k).copied().unwrap_or(f64::NAN));
        buf[i] = v;
    }
}

/// The value of `nodes` at `values` (as [`values`]) and the sum of the magnitudes of the terms
/// its top level adds and subtracts (`|a| + |b| + |c|` for `a - b + c`): the scale an energy's
/// round-off goes with when its terms cancel.
pub(super) fn values_and_terms(nodes: &[Node], values: &[f64]) -> (f64, f64) {
    debug_assert!(!nodes.is_empty() && nodes.len() <= MAX_OPERATIONS);
    with_buffer(nodes.len(), |buf: &mut [f64]| {
        fill(nodes, values, buf);
        // the top level's terms, by a walk over its sums (an explicit stack: no recursion)
        let (mut scale, mut stack, mut top) = (0.0, [0usize; 32], 1);
        stack[0] = nodes.len() - 1;
        while top > 0 {
            top -= 1;
            let i = stack[top];
            match nodes[i] {
                Node::Add(a, b) | Node::Sub(a, b) if top + 2 <= stack.len() => {
                    stack[top] = a;
                    stack[top + 1] = b;
                    top += 2;
                }
                Node::Neg(a) => {
                    stack[top] = a;
                    top += 1;
                }
                _ => scale += buf[i].abs(),
            }
        }
        (buf[nodes.len() - 1], scale)
    })
}

/// A value with its first and second derivative with respect to the law's variable.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Dual2 {
    pub v: f64,
    pub d: f64,
    pub dd: f64,
}

impl Dual2 {
    fn constant(v: f64) -> Dual2 {
        Dual2 { v, d: 0.0, dd: 0.0 }
    }
    fn mul(a: Dual2, b: Dual2) -> Dual2 {
        Dual2 { v: a.v * b.v, d: a.d * b.v + a.v * b.d, dd: a.dd * b.v + 2.0 * a.d * b.d + a.v * b.dd }
    }
    fn chain(a: Dual2, (g, g1, g2): (f64, f64, f64)) -> Dual2 {
        Dual2 { v: g, d: g1 * a.d, dd: g2 * a.d * a.d + g1 * a.dd }
    }
}

/// Value and derivatives of `nodes` (the last one) in their one variable, at `x`.
pub(super) fn dual(nodes: &[Node], x: f64) -> Dual2 {
    directional(nodes, |_| Dual2 { v: x, d: 1.0, dd: 0.0 })
}

/// Value and derivatives of `nodes` at `x` (one value per variable) along the direction
/// `e_a + e_b` (`b = None`: along `e_a`), by full evaluations: the reference the tape is
/// tested against: `d` is `∂_a f (+ ∂_b f)`, `dd` the second derivative
/// along it, `∂_aa f (+ 2 ∂_ab f + ∂_bb f)`. A missing value reads as NaN.
#[cfg(test)]
pub(super) fn dual_along(nodes: &[Node], x: &[f64], a: usize, b: Option<usize>) -> Dual2 {
    directional(nodes, |k| Dual2 {
        v: x.get(k).copied().unwrap_or(f64::NAN),
        d: f64::from(u8::from(k == a)) + f64::from(u8::from(Some(k) == b)),
        dd: 0.0,
    })
}

fn directional(nodes: &[Node], var: impl Fn(usize) -> Dual2) -> Dual2 {
    debug_assert!(!nodes.is_empty() && nodes.len() <= MAX_OPERATIONS);
    with_buffer(nodes.len(), |buf: &mut [Dual2]| directional_in(nodes, var, buf))
}

fn directional_in(nodes: &[Node], var: impl Fn(usize) -> Dual2, buf: &mut [Dual2]) -> Dual2 {
    for (i, n) in nodes.iter().enumerate() {
        let r = match *n {
            Node::Const(c) => Dual2::constant(c),
            Node::Var(k) => var(k),
            Node::Add(a, b) => Dual2 { v: buf[a].v + buf[b].v, d: buf[a].d + buf[b].d, dd: buf[a].dd + buf[b].dd },
            Node::Sub(a, b) => Dual2 { v: buf[a].v - buf[b].v, d: buf[a].d - buf[b].d, dd: buf[a].dd - buf[b].dd },
            Node::Neg(a) => Dual2 { v: -buf[a].v, d: -buf[a].d, dd: -buf[a].dd },
            Node::Mul(a, b) => Dual2::mul(buf[a], buf[b]),
            Node::Div(a, b) => {
                let bv = buf[b].v;
                let inv = Dual2 {
                    v: 1.0 / bv,
                    d: -buf[b].d / (bv * bv),
                    dd: (2.0 * buf[b].d * buf[b].d - bv * buf[b].dd) / (bv * bv * bv),
                };
                Dual2::mul(buf[a], inv)
            }
            Node::PowInt(a, k) => {
                let av = buf[a].v;
                let kf = f64::from(k);
                let g1 = if k == 0 { 0.0 } else { kf * av.powi(k - 1) };
                let g2 = if k == 0 || k == 1 { 0.0 } else { kf * (kf - 1.0) * av.powi(k - 2) };
                Dual2::chain(buf[a], (av.powi(k), g1, g2))
            }
            Node::PowConst(a, c) => {
                let av = buf[a].v;
                Dual2::chain(buf[a], (av.powf(c), c * av.powf(c - 1.0), c * (c - 1.0) * av.powf(c - 2.0)))
            }
            Node::Pow(a, b) => {
                // a^b = exp(b ln a)
                let ln = Dual2::chain(buf[a], Func::Ln.eval(buf[a].v));
                let prod = Dual2::mul(buf[b], ln);
                Dual2::chain(prod, Func::Exp.eval(prod.v))
            }
            Node::Call(f, a) => Dual2::chain(buf[a], f.eval(buf[a].v)),
            Node::Atan2(y, x) => {
                // θ = atan2(y, x): θ' = (x y' − y x')/r, r = x² + y²
                let (y, x) = (buf[y], buf[x]);
                let r = x.v * x.v + y.v * y.v;
                let u = x.v * y.d - y.v * x.d;
                let du = x.v * y.dd - y.v * x.dd;
                let dr = 2.0 * (x.v * x.d + y.v * y.d);
                Dual2 { v: y.v.atan2(x.v), d: u / r, dd: (du * r - u * dr) / (r * r) }
            }
            // piecewise constant: zero derivatives
            Node::Cmp(c, a, b) => Dual2::constant(bool_value(Cmp::holds(c, buf[a].v, buf[b].v))),
            Node::And(a, b) => Dual2::constant(bool_value(truth(buf[a].v) && truth(buf[b].v))),
            Node::Or(a, b) => Dual2::constant(bool_value(truth(buf[a].v) || truth(buf[b].v))),
            Node::Not(a) => Dual2::constant(bool_value(!truth(buf[a].v))),
            // the branch taken, with its derivatives
            Node::If(c, a, b) => {
                if truth(buf[c].v) {
                    buf[a]
                } else {
                    buf[b]
                }
            }
            Node::Min(a, b) => {
                if min_takes_first(buf[a].v, buf[b].v) {
                    buf[a]
                } else {
                    buf[b]
                }
            }
            Node::Max(a, b) => {
                if max_takes_first(buf[a].v, buf[b].v) {
                    buf[a]
                } else {
                    buf[b]
                }
            }
        };
        buf[i] = r;
    }
    buf[nodes.len() - 1]
}
