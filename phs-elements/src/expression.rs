//! Constitutive laws written as expressions, with exact derivatives.
//!
//! `H = "0.5*k*q^2 + 0.25*a*q^4"` becomes a [`StorageLaw`] whose gradient and Hessian come from
//! forward-mode automatic differentiation of second order (no finite differences, no
//! derivative written by hand); `e = "c*f*abs(f)"` becomes a [`ResistiveLaw`].
//!
//! Grammar: numbers (`2`, `0.5`, `1e-3`), the law's variable, parameters (bound to numbers
//! when the expression is parsed), `+ - * / ^` (`^` binds tighter than unary minus and is
//! right-associative: `-q^2 = -(q^2)`, `2^3^2 = 2^9`), parentheses, the constant `pi`, and
//! the functions `sin cos tan exp ln log sqrt abs tanh sinh cosh atan sign`.
//! Errors name the column and show the expression with a caret under the culprit.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use phs_core::{Element, ElementKind, IntoElement, ResistiveLaw, Resistor, Storage, StorageKind, StorageLaw};

/// Longest expression (operations after constant folding) that evaluates on the stack.
pub const MAX_OPERATIONS: usize = 256;

/// Longest expression text (bytes) that is parsed at all: an expression has at most
/// [`MAX_OPERATIONS`] operations, and a file's 64 MiB string is not worth copying into characters.
pub const MAX_SOURCE_LEN: usize = 64 * 1024;

/// A parse or binding error with its position. Any text gives a `Result`, never a panic; the
/// column counts characters (not bytes), so `"q−1"` (a Unicode minus) is "unexpected '−'" at
/// column 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExprError {
    /// What is wrong.
    pub message: String,
    /// 1-based column (in characters) in the expression.
    pub column: usize,
    /// The expression.
    pub source: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{} at column {}", self.message, self.column)?;
        writeln!(f, "  {}", self.source)?;
        // the caret under the culprit's character: tabs in the expression are repeated so that
        // it stays aligned
        let pad: String = self
            .source
            .chars()
            .take(self.column.saturating_sub(1))
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        write!(f, "  {pad}^")
    }
}

impl std::error::Error for ExprError {}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Func {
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

const FUNCS: [(&str, Func); 13] = [
    ("sin", Func::Sin),
    ("cos", Func::Cos),
    ("tan", Func::Tan),
    ("exp", Func::Exp),
    ("ln", Func::Ln),
    ("log", Func::Ln),
    ("sqrt", Func::Sqrt),
    ("abs", Func::Abs),
    ("tanh", Func::Tanh),
    ("sinh", Func::Sinh),
    ("cosh", Func::Cosh),
    ("atan", Func::Atan),
    ("sign", Func::Sign),
];

impl Func {
    /// g(a), g'(a), g''(a)
    fn eval(self, a: f64) -> (f64, f64, f64) {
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
            Func::Abs => (
                a.abs(),
                if a > 0.0 {
                    1.0
                } else if a < 0.0 {
                    -1.0
                } else {
                    0.0
                },
                0.0,
            ),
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
            Func::Sign => (
                if a > 0.0 {
                    1.0
                } else if a < 0.0 {
                    -1.0
                } else {
                    0.0
                },
                0.0,
                0.0,
            ),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Node {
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
}

/// A value with its first and second derivative with respect to the law's variable.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Dual2 {
    v: f64,
    d: f64,
    dd: f64,
}

impl Dual2 {
    fn mul(a: Dual2, b: Dual2) -> Dual2 {
        Dual2 { v: a.v * b.v, d: a.d * b.v + a.v * b.d, dd: a.dd * b.v + 2.0 * a.d * b.d + a.v * b.dd }
    }
    fn chain(a: Dual2, (g, g1, g2): (f64, f64, f64)) -> Dual2 {
        Dual2 { v: g, d: g1 * a.d, dd: g2 * a.d * a.d + g1 * a.dd }
    }
}

/// A parsed expression in one variable, parameters bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Expression {
    nodes: Vec<Node>,
    source: String,
    variables: Vec<String>,
}

impl Expression {
    /// Parses `source` as a function of `variable` with the named `params` bound.
    pub fn parse(source: &str, variable: &str, params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Self::parse_multi(source, &[variable], params)
    }

    /// Parses `source` as a function of several `variables` (evaluate with
    /// [`eval_values`](Self::eval_values)).
    pub fn parse_multi(source: &str, variables: &[&str], params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        if source.len() > MAX_SOURCE_LEN {
            return Err(ExprError {
                message: format!("expression too long ({} bytes; at most {MAX_SOURCE_LEN})", source.len()),
                column: 1,
                source: source.chars().take(80).collect(),
            });
        }
        let chars: Vec<char> = source.chars().collect();
        let mut p = Parser { chars: &chars, pos: 0, nodes: Vec::new(), variables, params, source, depth: 0 };
        let root = p.expr()?;
        p.skip_ws();
        if p.pos < chars.len() {
            return Err(p.error(&unexpected(chars[p.pos]), p.pos));
        }
        // keep only what the root needs, in evaluation order (constant folding left dead nodes)
        let mut used = vec![false; p.nodes.len()];
        used[root] = true;
        for i in (0..=root).rev() {
            if used[i] {
                for c in children(p.nodes[i]) {
                    used[c] = true;
                }
            }
        }
        let mut map = vec![usize::MAX; p.nodes.len()];
        let mut nodes = Vec::new();
        for (i, n) in p.nodes.iter().enumerate() {
            if used[i] {
                map[i] = nodes.len();
                nodes.push(remap(*n, &map));
            }
        }
        if nodes.len() > MAX_OPERATIONS {
            return Err(ExprError {
                message: format!("expression too long ({} operations; at most {MAX_OPERATIONS})", nodes.len()),
                column: 1,
                source: source.to_owned(),
            });
        }
        Ok(Self { nodes, source: source.to_owned(), variables: variables.iter().map(|v| (*v).to_owned()).collect() })
    }

    /// The text it was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The variables, in the order [`eval_values`](Self::eval_values) takes them.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }

    /// The value at `values` (one per variable), without derivatives and without allocating.
    /// A variable without a value (`values` too short) reads as NaN.
    pub fn eval_values(&self, values: &[f64]) -> f64 {
        let mut buf = [0.0f64; MAX_OPERATIONS];
        for (i, n) in self.nodes.iter().enumerate() {
            buf[i] = match *n {
                Node::Const(c) => c,
                Node::Var(k) => values.get(k).copied().unwrap_or(f64::NAN),
                Node::Add(a, b) => buf[a] + buf[b],
                Node::Sub(a, b) => buf[a] - buf[b],
                Node::Neg(a) => -buf[a],
                Node::Mul(a, b) => buf[a] * buf[b],
                Node::Div(a, b) => buf[a] / buf[b],
                Node::PowInt(a, k) => buf[a].powi(k),
                Node::PowConst(a, c) => buf[a].powf(c),
                Node::Pow(a, b) => buf[a].powf(buf[b]),
                Node::Call(f, a) => f.eval(buf[a]).0,
            };
        }
        buf[self.nodes.len() - 1]
    }

    /// `(value, d/dx, d²/dx²)` at `x` (one-variable expressions), without allocating.
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let mut buf = [Dual2::default(); MAX_OPERATIONS];
        for (i, n) in self.nodes.iter().enumerate() {
            buf[i] = match *n {
                Node::Const(c) => Dual2 { v: c, d: 0.0, dd: 0.0 },
                Node::Var(_) => Dual2 { v: x, d: 1.0, dd: 0.0 },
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
            };
        }
        let r = buf[self.nodes.len() - 1];
        (r.v, r.d, r.dd)
    }
}

fn children(n: Node) -> Vec<usize> {
    match n {
        Node::Const(_) | Node::Var(_) => vec![],
        Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) => vec![a, b],
        Node::Neg(a) | Node::PowInt(a, _) | Node::PowConst(a, _) | Node::Call(_, a) => vec![a],
    }
}

fn remap(n: Node, m: &[usize]) -> Node {
    match n {
        Node::Const(_) | Node::Var(_) => n,
        Node::Add(a, b) => Node::Add(m[a], m[b]),
        Node::Sub(a, b) => Node::Sub(m[a], m[b]),
        Node::Mul(a, b) => Node::Mul(m[a], m[b]),
        Node::Div(a, b) => Node::Div(m[a], m[b]),
        Node::Pow(a, b) => Node::Pow(m[a], m[b]),
        Node::Neg(a) => Node::Neg(m[a]),
        Node::PowInt(a, k) => Node::PowInt(m[a], k),
        Node::PowConst(a, c) => Node::PowConst(m[a], c),
        Node::Call(f, a) => Node::Call(f, m[a]),
    }
}

/// The ASCII operator a typographic character stands for (`−` for `-`, `·` for `*`, …).
pub fn ascii_lookalike(c: char) -> Option<char> {
    Some(match c {
        '\u{2212}' | '\u{2013}' | '\u{2014}' | '\u{2010}' | '\u{2011}' | '\u{FE63}' | '\u{FF0D}' => '-',
        '\u{00B7}' | '\u{22C5}' | '\u{00D7}' | '\u{2219}' | '\u{2217}' | '\u{FF0A}' => '*',
        '\u{00F7}' | '\u{2215}' | '\u{2044}' | '\u{FF0F}' => '/',
        '\u{FF0B}' | '\u{FE62}' => '+',
        '\u{FF08}' => '(',
        '\u{FF09}' => ')',
        _ => return None,
    })
}

/// "unexpected 'c'", with the ASCII operator a typographic character stands for.
fn unexpected(c: char) -> String {
    match ascii_lookalike(c) {
        Some(a) => format!("unexpected '{c}' (U+{:04X}); write '{a}'", u32::from(c)),
        None if !c.is_ascii() => format!("unexpected '{c}' (U+{:04X})", u32::from(c)),
        None => format!("unexpected '{c}'"),
    }
}

struct Parser<'a> {
    chars: &'a [char],
    pos: usize,
    nodes: Vec<Node>,
    variables: &'a [&'a str],
    params: &'a BTreeMap<String, f64>,
    source: &'a str,
    depth: usize,
}

/// Nesting depth (parentheses, unary signs) beyond which parsing stops with an error instead
/// of exhausting the stack.
const MAX_DEPTH: usize = 200;

impl Parser<'_> {
    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.error(&format!("expression nested too deeply (more than {MAX_DEPTH} levels)"), self.pos));
        }
        Ok(())
    }

    fn error(&self, message: &str, at: usize) -> ExprError {
        ExprError { message: message.to_owned(), column: at + 1, source: self.source.to_owned() }
    }

    fn skip_ws(&mut self) {
        while self.pos < self.chars.len() && self.chars[self.pos].is_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_ws();
        self.chars.get(self.pos).copied()
    }

    fn konst(&self, i: usize) -> Option<f64> {
        match self.nodes[i] {
            Node::Const(c) => Some(c),
            _ => None,
        }
    }

    fn push(&mut self, n: Node) -> usize {
        // constant folding
        let folded = match n {
            Node::Add(a, b) => self.konst(a).zip(self.konst(b)).map(|(x, y)| x + y),
            Node::Sub(a, b) => self.konst(a).zip(self.konst(b)).map(|(x, y)| x - y),
            Node::Mul(a, b) => self.konst(a).zip(self.konst(b)).map(|(x, y)| x * y),
            Node::Div(a, b) => self.konst(a).zip(self.konst(b)).map(|(x, y)| x / y),
            Node::Neg(a) => self.konst(a).map(|x| -x),
            Node::PowInt(a, k) => self.konst(a).map(|x| x.powi(k)),
            Node::PowConst(a, c) => self.konst(a).map(|x| x.powf(c)),
            Node::Call(f, a) => self.konst(a).map(|x| f.eval(x).0),
            _ => None,
        };
        self.nodes.push(folded.map_or(n, Node::Const));
        self.nodes.len() - 1
    }

    fn expr(&mut self) -> Result<usize, ExprError> {
        let mut lhs = self.term()?;
        while let Some(c @ ('+' | '-')) = self.peek() {
            self.pos += 1;
            let rhs = self.term()?;
            lhs = self.push(if c == '+' { Node::Add(lhs, rhs) } else { Node::Sub(lhs, rhs) });
        }
        Ok(lhs)
    }

    fn term(&mut self) -> Result<usize, ExprError> {
        let mut lhs = self.unary()?;
        while let Some(c @ ('*' | '/')) = self.peek() {
            self.pos += 1;
            let rhs = self.unary()?;
            lhs = self.push(if c == '*' { Node::Mul(lhs, rhs) } else { Node::Div(lhs, rhs) });
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<usize, ExprError> {
        self.enter()?;
        let r = self.unary_inner();
        self.depth -= 1;
        r
    }

    fn unary_inner(&mut self) -> Result<usize, ExprError> {
        match self.peek() {
            Some('-') => {
                self.pos += 1;
                let a = self.unary()?;
                Ok(self.push(Node::Neg(a)))
            }
            Some('+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<usize, ExprError> {
        let base = self.atom()?;
        if self.peek() == Some('^') {
            self.pos += 1;
            let exp = self.unary()?;
            return Ok(match self.konst(exp) {
                Some(c) if c.fract() == 0.0 && c.abs() <= 64.0 => self.push(Node::PowInt(base, c as i32)),
                Some(c) => self.push(Node::PowConst(base, c)),
                None => self.push(Node::Pow(base, exp)),
            });
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<usize, ExprError> {
        let start = {
            self.skip_ws();
            self.pos
        };
        match self.peek() {
            None => Err(self.error("unexpected end of expression", start)),
            Some('(') => {
                self.pos += 1;
                let e = self.expr()?;
                if self.peek() != Some(')') {
                    return Err(self.error("expected ')'", self.pos));
                }
                self.pos += 1;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == '.' => {
                let mut end = self.pos;
                while end < self.chars.len() {
                    let ch = self.chars[end];
                    let exp_sign =
                        (ch == '-' || ch == '+') && end > self.pos && matches!(self.chars[end - 1], 'e' | 'E');
                    if ch.is_ascii_digit() || ch == '.' || ch == 'e' || ch == 'E' || exp_sign {
                        end += 1;
                    } else {
                        break;
                    }
                }
                let text: String = self.chars[self.pos..end].iter().collect();
                let v: f64 = text.parse().map_err(|_| self.error(&format!("'{text}' is not a number"), start))?;
                self.pos = end;
                Ok(self.push(Node::Const(v)))
            }
            Some(c) if c.is_alphabetic() || c == '_' => {
                let mut end = self.pos;
                while end < self.chars.len() && (self.chars[end].is_alphanumeric() || self.chars[end] == '_') {
                    end += 1;
                }
                let name: String = self.chars[self.pos..end].iter().collect();
                self.pos = end;
                if self.peek() == Some('(') {
                    let Some(&(_, f)) = FUNCS.iter().find(|(n, _)| *n == name) else {
                        let known: Vec<&str> = FUNCS.iter().map(|(n, _)| *n).collect();
                        return Err(
                            self.error(&format!("unknown function '{name}' (known: {})", known.join(", ")), start)
                        );
                    };
                    self.pos += 1;
                    let arg = self.expr()?;
                    if self.peek() != Some(')') {
                        return Err(self.error(&format!("expected ')' closing {name}("), self.pos));
                    }
                    self.pos += 1;
                    return Ok(self.push(Node::Call(f, arg)));
                }
                if let Some(k) = self.variables.iter().position(|v| *v == name) {
                    Ok(self.push(Node::Var(k)))
                } else if let Some(&v) = self.params.get(&name) {
                    Ok(self.push(Node::Const(v)))
                } else if name == "pi" {
                    Ok(self.push(Node::Const(std::f64::consts::PI)))
                } else {
                    // (at most 20 names: a model may have thousands of parameters)
                    let names = self.variables.iter().copied().chain(self.params.keys().map(String::as_str));
                    let known: Vec<&str> = names.clone().take(20).collect();
                    let more = names.count().saturating_sub(known.len());
                    let more = if more > 0 { format!(", … ({more} more)") } else { String::new() };
                    Err(self.error(&format!("unknown variable '{name}' (known: {}{more})", known.join(", ")), start))
                }
            }
            Some(c) => Err(self.error(&unexpected(c), start)),
        }
    }
}

/// A storage element with `H` given as an expression of its state.
#[derive(Debug, Clone)]
pub struct ExprStorage {
    kind: StorageKind,
    state: String,
    initial: f64,
    h: Expression,
}

impl ExprStorage {
    /// A C-type (`StorageKind::C`, effort `H'(x)`) or I-type storage with energy `h` in the
    /// state `state` (`"q"`, `"p"`, …), parameters bound from `params`.
    pub fn new(kind: StorageKind, state: &str, h: &str, params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Ok(Self { kind, state: state.to_owned(), initial: 0.0, h: Expression::parse(h, state, params)? })
    }
    /// Sets the initial state.
    pub fn with_initial(mut self, x0: f64) -> Self {
        self.initial = x0;
        self
    }
}

impl StorageLaw for ExprStorage {
    fn energy(&self, x: f64) -> f64 {
        self.h.eval(x).0
    }
    fn gradient(&self, x: f64) -> f64 {
        self.h.eval(x).1
    }
    fn hessian(&self, x: f64) -> f64 {
        self.h.eval(x).2
    }
    fn validate(&self) -> Result<(), phs_core::ParameterViolation> {
        let (h, g, hh) = self.h.eval(self.initial);
        if h.is_finite() && g.is_finite() && hh.is_finite() {
            Ok(())
        } else {
            Err(phs_core::ParameterViolation::new(
                &format!("H = {}", self.h.source()),
                h,
                &format!(
                    "must be finite (with its derivatives) at the initial state {} = {}",
                    self.state, self.initial
                ),
            ))
        }
    }
    fn describe(&self) -> String {
        self.h.source().to_owned()
    }
}

impl IntoElement for ExprStorage {
    fn into_element(self) -> Element {
        let (kind, state, initial) = (self.kind, self.state.clone(), self.initial);
        Element::new(ElementKind::Storage(Storage { kind, law: Arc::new(self), state, initial }), "expression_storage")
    }
}

/// A resistive element with `e = φ(f)` given as an expression of the flow `f`.
#[derive(Debug, Clone)]
pub struct ExprResistor {
    e: Expression,
}

impl ExprResistor {
    /// From an expression of `f`, parameters bound from `params`.
    pub fn new(e: &str, params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Ok(Self { e: Expression::parse(e, "f", params)? })
    }
}

impl ResistiveLaw for ExprResistor {
    fn effort(&self, flow: f64, _m: &[f64]) -> (f64, f64) {
        let (v, d, _) = self.e.eval(flow);
        (v, d)
    }
    fn describe(&self) -> String {
        format!("e = {}", self.e.source())
    }
}

impl IntoElement for ExprResistor {
    fn into_element(self) -> Element {
        Element::new(ElementKind::Resistor(Resistor { law: Arc::new(self) }), "expression_resistor")
    }
}

/// A signal block whose outputs are expressions of its inputs and of the time `t`:
/// a control law written as text (e.g. `F = "k*(x_d - x) - b*v"`).
#[derive(Debug, Clone)]
pub struct ExprBlock {
    inputs: Vec<String>,
    outputs: Vec<(String, Expression)>,
}

impl ExprBlock {
    /// Inputs by name, outputs as (name, expression of the inputs, `t` and `params`).
    pub fn new(inputs: &[&str], outputs: &[(&str, &str)], params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        let mut vars: Vec<&str> = inputs.to_vec();
        vars.push("t");
        let outputs = outputs
            .iter()
            .map(|(n, e)| Ok(((*n).to_owned(), Expression::parse_multi(e, &vars, params)?)))
            .collect::<Result<_, ExprError>>()?;
        Ok(Self { inputs: inputs.iter().map(|s| (*s).to_owned()).collect(), outputs })
    }
}

impl phs_core::SignalBlock for ExprBlock {
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn outputs(&self) -> Vec<String> {
        self.outputs.iter().map(|(n, _)| n.clone()).collect()
    }
    fn evaluate(&self, ctx: &phs_core::SignalContext<'_>, out: &mut [f64]) -> Result<(), phs_core::SignalError> {
        let mut vals = [0.0f64; 64];
        let n = ctx.inputs.len();
        if n >= vals.len() {
            return Err(phs_core::SignalError::new(format!(
                "an expression block takes at most {} inputs",
                vals.len() - 1
            )));
        }
        vals[..n].copy_from_slice(ctx.inputs);
        vals[n] = ctx.time;
        for (o, (_, e)) in out.iter_mut().zip(&self.outputs) {
            *o = e.eval_values(&vals[..=n]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BTreeMap<String, f64> {
        [("k".to_owned(), 3.0), ("a".to_owned(), 0.5)].into_iter().collect()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn derivatives_of_a_hardening_spring() {
        let e = Expression::parse("0.5*k*q^2 + 0.25*a*q^4", "q", &params()).unwrap();
        let q = 0.7f64;
        let (h, g, hh) = e.eval(q);
        assert!(close(h, 1.5 * q * q + 0.125 * q.powi(4)));
        assert!(close(g, 3.0 * q + 0.5 * q.powi(3)));
        assert!(close(hh, 3.0 + 1.5 * q * q));
    }

    #[test]
    fn derivatives_match_finite_differences_for_every_function() {
        let p = BTreeMap::new();
        for src in [
            "sin(x)*cos(2*x)",
            "tan(x/3)",
            "exp(-x^2)",
            "ln(2+x)",
            "log(3+x)",
            "sqrt(2+x)",
            "abs(x-5)",
            "tanh(x)",
            "sinh(x)/cosh(x)",
            "atan(x)",
            "x^2.5",
            "(1+x)^x",
            "2^3^x",
            "-x^2 + 1/(1+x)",
            "pi*x",
            "sign(x)*x^2",
        ] {
            let e = Expression::parse(src, "x", &p).unwrap();
            for &x in &[0.3, 1.1] {
                let (_, d, dd) = e.eval(x);
                let h = 1e-5;
                let fd1 = (e.eval(x + h).0 - e.eval(x - h).0) / (2.0 * h);
                let fd2 = (e.eval(x + h).0 - 2.0 * e.eval(x).0 + e.eval(x - h).0) / (h * h);
                assert!((d - fd1).abs() < 1e-6 * d.abs().max(1.0), "{src} at {x}: d {d} vs {fd1}");
                assert!((dd - fd2).abs() < 1e-3 * dd.abs().max(1.0), "{src} at {x}: dd {dd} vs {fd2}");
            }
        }
    }

    #[test]
    fn precedence_and_folding() {
        let p = BTreeMap::new();
        assert_eq!(Expression::parse("-2^2", "x", &p).unwrap().eval(0.0).0, -4.0);
        assert_eq!(Expression::parse("2^3^2", "x", &p).unwrap().eval(0.0).0, 512.0);
        assert_eq!(Expression::parse("1 - 2 - 3", "x", &p).unwrap().eval(0.0).0, -4.0);
        assert_eq!(Expression::parse("8 / 2 / 2", "x", &p).unwrap().eval(0.0).0, 2.0);
        assert_eq!(Expression::parse("1e-3 * 2E+3", "x", &p).unwrap().eval(0.0).0, 2.0);
        // constants fold away: a long constant prefix leaves one node
        let e = Expression::parse("(1+2)*(3+4)*x", "x", &p).unwrap();
        assert_eq!(e.nodes.len(), 3);
        // x^2 at 0 has derivatives 0 and 2 (no 0^-1 trouble)
        assert_eq!(Expression::parse("x^2", "x", &p).unwrap().eval(0.0), (0.0, 0.0, 2.0));
    }

    #[test]
    fn errors_point_at_the_culprit() {
        let e = Expression::parse("0.5*k*q^2 + b*q", "q", &params()).unwrap_err();
        assert_eq!(e.column, 13);
        assert!(e.message.contains("unknown variable 'b'") && e.message.contains("known: q, a, k"), "{e}");
        assert_eq!(
            e.to_string(),
            "unknown variable 'b' (known: q, a, k) at column 13\n  0.5*k*q^2 + b*q\n              ^"
        );
        let e = Expression::parse("sin(q", "q", &params()).unwrap_err();
        assert!(e.message.contains("expected ')'") && e.column == 6, "{e}");
        let e = Expression::parse("q +", "q", &params()).unwrap_err();
        assert!(e.message.contains("end of expression"), "{e}");
        let e = Expression::parse("foo(q)", "q", &params()).unwrap_err();
        assert!(e.message.contains("unknown function 'foo'") && e.column == 1, "{e}");
        let e = Expression::parse("q $ 2", "q", &params()).unwrap_err();
        assert!(e.message.contains("unexpected '$'") && e.column == 3, "{e}");
        let e = Expression::parse("1.2.3", "q", &params()).unwrap_err();
        assert!(e.message.contains("not a number"), "{e}");
    }

    #[test]
    fn unicode_is_an_error_at_its_character_column() {
        let p = params();
        for (src, column, culprit) in [
            ("0.5*k*q−1", 8, "unexpected '−'"),
            ("θ^2", 1, "unknown variable 'θ'"),
            ("2·q", 2, "unexpected '·'"),
            ("q + θ·2", 5, "unknown variable 'θ'"),
            ("sin(q)−", 7, "unexpected '−'"),
            ("q\u{0301}", 2, "unexpected '\u{0301}'"),
            ("٣", 1, "unexpected '٣'"),
        ] {
            let e = Expression::parse(src, "q", &p).unwrap_err();
            assert_eq!(e.column, column, "{src}: {e}");
            assert!(e.message.contains(culprit), "{src}: {e}");
        }
        let e = Expression::parse("0.5*k*q−1", "q", &p).unwrap_err();
        assert_eq!(e.message, "unexpected '−' (U+2212); write '-'");
        let e = Expression::parse("2·q", "q", &p).unwrap_err();
        assert_eq!(e.message, "unexpected '·' (U+00B7); write '*'");
        // after multi-byte characters the column still counts characters
        let e = Expression::parse("θθ*2 + 1·", "θθ", &p).unwrap_err();
        assert_eq!((e.column, e.message.as_str()), (9, "unexpected '·' (U+00B7); write '*'"));
        // tabs before the culprit are repeated in the caret line
        let e = Expression::parse("q\t+\t$", "q", &p).unwrap_err();
        assert_eq!(e.to_string().lines().last(), Some("   \t \t^"));
    }

    #[test]
    fn a_huge_expression_is_refused_before_it_is_parsed() {
        let e = Expression::parse(&"q+".repeat(MAX_SOURCE_LEN), "q", &params()).unwrap_err();
        assert!(e.message.contains("too long") && e.column == 1 && e.source.len() == 80, "{e}");
    }

    #[test]
    fn a_short_value_list_reads_nan_instead_of_panicking() {
        let e = Expression::parse_multi("x + y", &["x", "y"], &BTreeMap::new()).unwrap();
        assert_eq!(e.eval_values(&[1.0, 2.0]), 3.0);
        assert!(e.eval_values(&[1.0]).is_nan());
    }

    #[test]
    fn parser_never_panics_on_unicode_garbage() {
        let alphabet: Vec<char> = "q+-*/^() .e1_sin$θ−·é\u{0301}\t٣😀\r\n".chars().collect();
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..5000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let len = (state % 10) as usize;
            let s: String = (0..len).map(|i| alphabet[((state >> (i * 5)) % alphabet.len() as u64) as usize]).collect();
            match Expression::parse(&s, "q", &params()) {
                Ok(e) => {
                    let _ = e.eval(0.5);
                }
                Err(e) => {
                    assert!(e.column >= 1 && e.column <= s.chars().count() + 1, "{s:?}: {e}");
                    let _ = e.to_string();
                }
            }
        }
    }

    #[test]
    fn expression_blocks_evaluate_their_outputs() {
        use phs_core::{SignalBlock, SignalContext};
        let b = ExprBlock::new(&["x", "v"], &[("F", "k*(1 - x) - a*v"), ("t2", "2*t")], &params()).unwrap();
        assert_eq!(b.outputs(), ["F", "t2"]);
        let mut out = [0.0; 2];
        b.evaluate(&SignalContext { time: 0.5, inputs: &[0.2, 0.4], state: &[] }, &mut out).unwrap();
        assert_eq!(out, [3.0 * 0.8 - 0.5 * 0.4, 1.0]);
        let e = ExprBlock::new(&["x"], &[("F", "x + y")], &params()).unwrap_err();
        assert!(e.message.contains("unknown variable 'y'") && e.message.contains("known: x, t, a, k"), "{e}");
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let deep = format!("{}q{}", "(".repeat(10_000), ")".repeat(10_000));
        let e = Expression::parse(&deep, "q", &params()).unwrap_err();
        assert!(e.message.contains("nested too deeply"), "{e}");
        let e = Expression::parse(&"-".repeat(10_000), "q", &params()).unwrap_err();
        assert!(e.message.contains("nested too deeply"), "{e}");
    }

    #[test]
    fn parser_never_panics_on_garbage() {
        let alphabet: Vec<char> = "q+-*/^() .e1_sinxk,$".chars().collect();
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..5000 {
            let len = (state % 12) as usize;
            let s: String = (0..len)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    alphabet[(state % alphabet.len() as u64) as usize]
                })
                .collect();
            if let Ok(e) = Expression::parse(&s, "q", &params()) {
                let _ = e.eval(0.5);
            }
            state = state.wrapping_add(0x632B_E59B_D9B4_E019);
        }
    }
}
