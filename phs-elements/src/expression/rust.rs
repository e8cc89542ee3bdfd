//! An expression of one variable as Rust source (`phs generate`): its value and its first and
//! second derivatives by the same forward-mode rules as [`super::eval::dual`], one `let` per
//! node, so that generated code computes what the library computes, operation for operation.
//! The value, the gradient and the Hessian are three copies of one block that return one of
//! the three: the compiler drops what a copy does not return.

use phs_core::{LawSource, rust_literal as lit};

use super::node::{Cmp, Func, Node};

/// `(g, g', g'')` of `f` at the Rust expression `a`, as [`Func::eval`] computes them.
fn func(f: Func, a: &str) -> String {
    let sign = format!("(if {a} > 0.0 {{ 1.0 }} else if {a} < 0.0 {{ -1.0 }} else {{ 0.0 }})");
    match f {
        Func::Sin => format!("({a}.sin(), {a}.cos(), -{a}.sin())"),
        Func::Cos => format!("({a}.cos(), -{a}.sin(), -{a}.cos())"),
        Func::Tan => format!("{{ let t = {a}.tan(); let s = 1.0 + t * t; (t, s, 2.0 * t * s) }}"),
        Func::Exp => format!("({a}.exp(), {a}.exp(), {a}.exp())"),
        Func::Ln => format!("({a}.ln(), 1.0 / {a}, -1.0 / ({a} * {a}))"),
        Func::Sqrt => format!("{{ let r = {a}.sqrt(); (r, 0.5 / r, -0.25 / (r * {a})) }}"),
        Func::Abs => format!("({a}.abs(), {sign}, 0.0)"),
        Func::Tanh => format!("{{ let t = {a}.tanh(); let s = 1.0 - t * t; (t, s, -2.0 * t * s) }}"),
        Func::Sinh => format!("({a}.sinh(), {a}.cosh(), {a}.sinh())"),
        Func::Cosh => format!("({a}.cosh(), {a}.sinh(), {a}.cosh())"),
        Func::Atan => format!("{{ let d = 1.0 / (1.0 + {a} * {a}); ({a}.atan(), d, -2.0 * {a} * d * d) }}"),
        Func::Sign => format!("({sign}, 0.0, 0.0)"),
    }
}

fn cmp(c: Cmp) -> &'static str {
    match c {
        Cmp::Lt => "<",
        Cmp::Le => "<=",
        Cmp::Gt => ">",
        Cmp::Ge => ">=",
        Cmp::Eq => "==",
        Cmp::Ne => "!=",
    }
}

/// `x != 0 && !x.is_nan()`, as [`super::node::truth`].
fn truth(v: &str) -> String {
    format!("({v} != 0.0 && !{v}.is_nan())")
}

/// The chain rule `(g, g' ȧ, g'' ȧ² + g' ä)` of `(g, g1, g2)` over node `a`.
fn chain(a: usize, g: &str) -> String {
    format!("{{ let (g, g1, g2) = {g}; (g, g1 * d{a}, g2 * d{a} * d{a} + g1 * e{a}) }}")
}

/// The product rule over two `(v, d, e)` named by their prefixes' nodes.
fn product(a: (&str, &str, &str), b: (&str, &str, &str)) -> String {
    let ((av, ad, ae), (bv, bd, be)) = (a, b);
    format!("({av} * {bv}, {ad} * {bv} + {av} * {bd}, {ae} * {bv} + 2.0 * {ad} * {bd} + {av} * {be})")
}

/// One node's `(v, d, e)`.
fn node(n: Node) -> Option<String> {
    let t = |k: usize| (format!("v{k}"), format!("d{k}"), format!("e{k}"));
    let constant = |v: String| format!("({v}, 0.0, 0.0)");
    Some(match n {
        Node::Const(c) => constant(lit(c)),
        Node::Var(0) => "(x, 1.0, 0.0)".into(),
        // a law of one variable reads no other
        Node::Var(_) => return None,
        Node::Add(a, b) => format!("(v{a} + v{b}, d{a} + d{b}, e{a} + e{b})"),
        Node::Sub(a, b) => format!("(v{a} - v{b}, d{a} - d{b}, e{a} - e{b})"),
        Node::Neg(a) => format!("(-v{a}, -d{a}, -e{a})"),
        Node::Mul(a, b) => {
            let (a, b) = (t(a), t(b));
            product((&a.0, &a.1, &a.2), (&b.0, &b.1, &b.2))
        }
        Node::Div(a, b) => {
            let a = t(a);
            format!(
                "{{ let bv = v{b}; let (iv, id, ie) = (1.0 / bv, -d{b} / (bv * bv), (2.0 * d{b} * d{b} - bv * e{b}) / (bv * bv * bv)); {} }}",
                product((&a.0, &a.1, &a.2), ("iv", "id", "ie"))
            )
        }
        Node::PowInt(a, k) => {
            let kf = lit(f64::from(k));
            let g1 = if k == 0 { "0.0".into() } else { format!("{kf} * v{a}.powi({})", k - 1) };
            let g2 =
                if k == 0 || k == 1 { "0.0".into() } else { format!("{kf} * ({kf} - 1.0) * v{a}.powi({})", k - 2) };
            chain(a, &format!("(v{a}.powi({k}), {g1}, {g2})"))
        }
        Node::PowConst(a, c) => {
            let c = lit(c);
            chain(a, &format!("(v{a}.powf({c}), {c} * v{a}.powf({c} - 1.0), {c} * ({c} - 1.0) * v{a}.powf({c} - 2.0))"))
        }
        Node::Pow(a, b) => {
            // a^b = exp(b ln a)
            let ln = chain(a, &func(Func::Ln, &format!("v{a}")));
            let bt = t(b);
            format!(
                "{{ let (lv, ld, le) = {ln}; let (pv, pd, pe) = {}; let (g, g1, g2) = {}; (g, g1 * pd, g2 * pd * pd + g1 * pe) }}",
                product((&bt.0, &bt.1, &bt.2), ("lv", "ld", "le")),
                func(Func::Exp, "pv")
            )
        }
        Node::Call(f, a) => chain(a, &func(f, &format!("v{a}"))),
        Node::Atan2(y, x) => format!(
            "{{ let r = v{x} * v{x} + v{y} * v{y}; let u = v{x} * d{y} - v{y} * d{x}; let du = v{x} * e{y} - v{y} * e{x}; \
             let dr = 2.0 * (v{x} * d{x} + v{y} * d{y}); (v{y}.atan2(v{x}), u / r, (du * r - u * dr) / (r * r)) }}"
        ),
        Node::Cmp(c, a, b) => constant(format!("(if v{a} {} v{b} {{ 1.0 }} else {{ 0.0 }})", cmp(c))),
        Node::And(a, b) => constant(format!(
            "(if {} && {} {{ 1.0 }} else {{ 0.0 }})",
            truth(&format!("v{a}")),
            truth(&format!("v{b}"))
        )),
        Node::Or(a, b) => constant(format!(
            "(if {} || {} {{ 1.0 }} else {{ 0.0 }})",
            truth(&format!("v{a}")),
            truth(&format!("v{b}"))
        )),
        Node::Not(a) => constant(format!("(if {} {{ 0.0 }} else {{ 1.0 }})", truth(&format!("v{a}")))),
        Node::If(c, a, b) => {
            format!("if {} {{ (v{a}, d{a}, e{a}) }} else {{ (v{b}, d{b}, e{b}) }}", truth(&format!("v{c}")))
        }
        // `min` takes the first at equality or when the second is NaN, as the library's
        Node::Min(a, b) => {
            format!("if v{a} <= v{b} || v{b}.is_nan() {{ (v{a}, d{a}, e{a}) }} else {{ (v{b}, d{b}, e{b}) }}")
        }
        Node::Max(a, b) => {
            format!("if v{a} >= v{b} || v{b}.is_nan() {{ (v{a}, d{a}, e{a}) }} else {{ (v{b}, d{b}, e{b}) }}")
        }
    })
}

/// The block computing every node of `nodes` and returning the last one's `which` (`v`, `d`
/// or `e`).
fn block(nodes: &[Node], which: char) -> Option<String> {
    let mut out = String::from("{\n");
    for (i, n) in nodes.iter().enumerate() {
        out.push_str(&format!("        let (v{i}, d{i}, e{i}): (f64, f64, f64) = {};\n", node(*n)?));
    }
    out.push_str(&format!("        {which}{}\n    }}", nodes.len() - 1));
    Some(out)
}

/// The law `H(x)` of `nodes` (one variable) as Rust source, or `None` when it reads more
/// than one variable.
pub(super) fn law_source(nodes: &[Node]) -> Option<LawSource> {
    Some(LawSource { energy: block(nodes, 'v')?, gradient: block(nodes, 'd')?, hessian: block(nodes, 'e')? })
}

/// Whether `nodes` (one variable) is `c·x` by its form: each node is a constant, or linear
/// and homogeneous in `x` (see [`super::Expression::is_homogeneous_linear`]).
pub(super) fn homogeneous_linear(nodes: &[Node]) -> bool {
    #[derive(Clone, Copy, PartialEq)]
    enum Kind {
        Constant(f64),
        Linear,
        Other,
    }
    use Kind::{Constant, Linear, Other};
    let mut kinds: Vec<Kind> = Vec::with_capacity(nodes.len());
    for n in nodes {
        let k = |i: usize| kinds[i];
        let kind = match *n {
            Node::Const(c) => Constant(c),
            Node::Var(0) => Linear,
            Node::Add(a, b) | Node::Sub(a, b) => match (k(a), k(b)) {
                (Linear, Linear) => Linear,
                (Linear, Constant(c)) | (Constant(c), Linear) if c == 0.0 => Linear,
                (Constant(_), Constant(_)) => Constant(f64::NAN),
                _ => Other,
            },
            Node::Neg(a) => k(a),
            Node::Mul(a, b) => match (k(a), k(b)) {
                (Linear, Constant(_)) | (Constant(_), Linear) => Linear,
                (Constant(_), Constant(_)) => Constant(f64::NAN),
                _ => Other,
            },
            Node::Div(a, b) => match (k(a), k(b)) {
                (Linear, Constant(_)) => Linear,
                (Constant(_), Constant(_)) => Constant(f64::NAN),
                _ => Other,
            },
            _ => Other,
        };
        kinds.push(kind);
    }
    kinds.last() == Some(&Linear)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::super::Expression;

    #[test]
    fn linear_by_its_form_is_c_times_the_variable() {
        let p = BTreeMap::from([("r".to_owned(), 4.0)]);
        for e in ["0.1*f", "f/10", "2*f - f/4", "-f", "r*f", "f*r/2 + 0*f", "(f + f)/r"] {
            assert!(Expression::parse(e, "f", &p).unwrap().is_homogeneous_linear(), "{e}");
        }
        for e in ["0.1*f + 1", "f^2", "sin(f)", "0.1", "f*f", "1/f", "abs(f)", "if(f > 0, f, 2*f)"] {
            assert!(!Expression::parse(e, "f", &p).unwrap().is_homogeneous_linear(), "{e}");
        }
    }
}
