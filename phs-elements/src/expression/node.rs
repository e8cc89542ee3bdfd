//! The operations an expression compiles to, and the one-argument functions with their first
//! and second derivatives.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Abs,
    Tanh,
    Sinh,
    Cosh,
    Atan,
    Sign,
}

/// `sign(a)`: −1, 0 or 1 (0 for NaN as well: a sign is never NaN).
fn sign(a: f64) -> f64 {
    if a > 0.0 {
        1.0
    } else if a < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Func {
    /// g(a) alone: the value [`eval`](Self::eval) gives, without computing the derivatives
    /// (a plain evaluation calls one `cos` where `eval` calls `sincos`).
    pub(super) fn value(self, a: f64) -> f64 {
        match self {
            Func::Sin => a.sin(),
            Func::Cos => a.cos(),
            Func::Tan => a.tan(),
            Func::Exp => a.exp(),
            Func::Ln => a.ln(),
            Func::Sqrt => a.sqrt(),
            Func::Abs => a.abs(),
            Func::Tanh => a.tanh(),
            Func::Sinh => a.sinh(),
            Func::Cosh => a.cosh(),
            Func::Atan => a.atan(),
            Func::Sign => sign(a),
        }
    }

    /// g(a), g'(a), g''(a)
    pub(super) fn eval(self, a: f64) -> (f64, f64, f64) {
        match self {
            Func::Sin => (a.sin(), a.cos(), -a.sin()),
            Func::Cos => (a.cos(), -a.sin(), -a.cos()),
            Func::Tan => {
                let t = a.tan();
                let s = 1.0 + t * t;
                (t, s, 2.0 * t * s)
            }
            Func::Exp => (a.exp(), a.exp(), a.exp()),
            Func::Ln => (a.ln(), 1.0 / a, -1.0 / (a * a)),
            Func::Sqrt => {
                let r = a.sqrt();
                (r, 0.5 / r, -0.25 / (r * a))
            }
            Func::Abs => (a.abs(), sign(a), 0.0),
            Func::Tanh => {
                let t = a.tanh();
                let s = 1.0 - t * t;
                (t, s, -2.0 * t * s)
            }
            Func::Sinh => (a.sinh(), a.cosh(), a.sinh()),
            Func::Cosh => (a.cosh(), a.sinh(), a.cosh()),
            Func::Atan => {
                let d = 1.0 / (1.0 + a * a);
                (a.atan(), d, -2.0 * a * d * d)
            }
            Func::Sign => (sign(a), 0.0, 0.0),
        }
    }
}

/// A comparison; its value is 1 (true) or 0 (false), IEEE rules for NaN (every comparison with
/// NaN is false except `!=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Cmp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

impl Cmp {
    pub(super) fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
            Cmp::Eq => a == b,
            Cmp::Ne => a != b,
        }
    }
}

/// What a function name stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Callee {
    Unary(Func),
    If,
    Min,
    Max,
    Clamp,
    Atan2,
    Pow,
}

/// Every function name, with its meaning.
pub(super) const FUNCTIONS: [(&str, Callee); 19] = [
    ("sin", Callee::Unary(Func::Sin)),
    ("cos", Callee::Unary(Func::Cos)),
    ("tan", Callee::Unary(Func::Tan)),
    ("exp", Callee::Unary(Func::Exp)),
    ("ln", Callee::Unary(Func::Ln)),
    ("log", Callee::Unary(Func::Ln)),
    ("sqrt", Callee::Unary(Func::Sqrt)),
    ("abs", Callee::Unary(Func::Abs)),
    ("tanh", Callee::Unary(Func::Tanh)),
    ("sinh", Callee::Unary(Func::Sinh)),
    ("cosh", Callee::Unary(Func::Cosh)),
    ("atan", Callee::Unary(Func::Atan)),
    ("sign", Callee::Unary(Func::Sign)),
    ("if", Callee::If),
    ("min", Callee::Min),
    ("max", Callee::Max),
    ("clamp", Callee::Clamp),
    ("atan2", Callee::Atan2),
    ("pow", Callee::Pow),
];

/// A condition is true when it is neither 0 nor NaN.
pub(super) fn truth(x: f64) -> bool {
    x != 0.0 && !x.is_nan()
}

/// 1 or 0.
pub(super) fn bool_value(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// `max(a, b)` takes `a` when `a >= b` (so at equality the first argument) or when `b` is NaN;
/// the value is that of `f64::max`.
pub(super) fn max_takes_first(a: f64, b: f64) -> bool {
    a >= b || b.is_nan()
}

/// `min(a, b)` takes `a` when `a <= b` (at equality the first argument) or when `b` is NaN.
pub(super) fn min_takes_first(a: f64, b: f64) -> bool {
    a <= b || b.is_nan()
}

/// One operation; operands are indices of earlier nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Node {
    Const(f64),
    Var(usize),
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    Div(usize, usize),
    Neg(usize),
    PowInt(usize, i32),
    PowConst(usize, f64),
    Pow(usize, usize),
    Call(Func, usize),
    /// `atan2(y, x)`
    Atan2(usize, usize),
    Cmp(Cmp, usize, usize),
    And(usize, usize),
    Or(usize, usize),
    Not(usize),
    /// `if(condition, then, else)`
    If(usize, usize, usize),
    Min(usize, usize),
    Max(usize, usize),
}

impl Node {
    /// The operands (at most three) and how many there are.
    pub(super) fn operands(self) -> ([usize; 3], usize) {
        match self {
            Node::Const(_) | Node::Var(_) => ([0; 3], 0),
            Node::Neg(a) | Node::PowInt(a, _) | Node::PowConst(a, _) | Node::Call(_, a) | Node::Not(a) => {
                ([a, 0, 0], 1)
            }
            Node::Add(a, b)
            | Node::Sub(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Atan2(a, b)
            | Node::Cmp(_, a, b)
            | Node::And(a, b)
            | Node::Or(a, b)
            | Node::Min(a, b)
            | Node::Max(a, b) => ([a, b, 0], 2),
            Node::If(c, a, b) => ([c, a, b], 3),
        }
    }

    /// The same operation on renumbered operands.
    pub(super) fn remap(self, m: &[usize]) -> Node {
        match self {
            Node::Const(_) | Node::Var(_) => self,
            Node::Add(a, b) => Node::Add(m[a], m[b]),
            Node::Sub(a, b) => Node::Sub(m[a], m[b]),
            Node::Mul(a, b) => Node::Mul(m[a], m[b]),
            Node::Div(a, b) => Node::Div(m[a], m[b]),
            Node::Pow(a, b) => Node::Pow(m[a], m[b]),
            Node::Neg(a) => Node::Neg(m[a]),
            Node::PowInt(a, k) => Node::PowInt(m[a], k),
            Node::PowConst(a, c) => Node::PowConst(m[a], c),
            Node::Call(f, a) => Node::Call(f, m[a]),
            Node::Atan2(a, b) => Node::Atan2(m[a], m[b]),
            Node::Cmp(c, a, b) => Node::Cmp(c, m[a], m[b]),
            Node::And(a, b) => Node::And(m[a], m[b]),
            Node::Or(a, b) => Node::Or(m[a], m[b]),
            Node::Not(a) => Node::Not(m[a]),
            Node::If(c, a, b) => Node::If(m[c], m[a], m[b]),
            Node::Min(a, b) => Node::Min(m[a], m[b]),
            Node::Max(a, b) => Node::Max(m[a], m[b]),
        }
    }
}

/// The operations `root` needs, in evaluation order, each computed once: a repeated operation
/// on the same operands (`theta1 - theta2` under both a `cos` and a `sin`, a variable read
/// three times) is merged into its first occurrence, and what constant folding left unused is
/// dropped. Every operation is a pure function of its operands, so the values are those of the
/// unmerged expression, bit for bit.
pub(super) fn merge_and_prune(all: &[Node], root: usize) -> Vec<Node> {
    // merge: each node's operands renumbered to their first equal node
    let mut first: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut canon = vec![0; all.len()];
    let mut merged: Vec<Node> = Vec::with_capacity(all.len());
    for (i, n) in all.iter().enumerate().take(root + 1) {
        let n = n.remap(&canon);
        // `Debug` spells a constant exactly (shortest round-trip form), so equal keys are equal
        // operations
        canon[i] = *first.entry(format!("{n:?}")).or_insert_with(|| {
            merged.push(n);
            merged.len() - 1
        });
    }
    let root = canon[root];
    // prune: keep only what the root needs
    let mut used = vec![false; merged.len()];
    used[root] = true;
    for i in (0..=root).rev() {
        if used[i] {
            let (ops, k) = merged[i].operands();
            for &c in &ops[..k] {
                used[c] = true;
            }
        }
    }
    let mut map = vec![usize::MAX; merged.len()];
    let mut nodes = Vec::new();
    for (i, n) in merged.iter().enumerate().take(root + 1) {
        if used[i] {
            map[i] = nodes.len();
            nodes.push(n.remap(&map));
        }
    }
    nodes
}
