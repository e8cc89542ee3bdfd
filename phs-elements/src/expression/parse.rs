//! The recursive-descent parser, one function per precedence level, with constant folding as
//! nodes are pushed. Positions are character indices (errors report them 1-based).

use std::collections::BTreeMap;

use super::eval::apply;
use super::node::{Callee, Cmp, FUNCTIONS, Node, truth};
use super::{ExprError, ascii_lookalike};

/// Nesting depth (parentheses, unary signs, `not`) beyond which parsing stops with an error
/// instead of exhausting the stack.
const MAX_DEPTH: usize = 200;

/// Words that are operators, never names.
pub(super) const KEYWORDS: [&str; 3] = ["and", "or", "not"];

/// The names an expression may use.
pub(super) struct Scope<'a> {
    /// Variables, in the order of the evaluation's values.
    pub variables: &'a [&'a str],
    /// Parameters, bound to their numbers.
    pub params: &'a BTreeMap<String, f64>,
    /// In a block: the definition being parsed (a reference to it is an error naming it).
    pub this: Option<&'a str>,
    /// In a block: the definitions after this one (a reference to one is an error naming it).
    pub later: &'a [&'a str],
}

pub(super) struct Parser<'a> {
    chars: &'a [char],
    pos: usize,
    pub nodes: Vec<Node>,
    scope: &'a Scope<'a>,
    source: &'a str,
    depth: usize,
}

/// "unexpected 'c'", with the ASCII operator a typographic character stands for.
pub(super) fn unexpected(c: char) -> String {
    match ascii_lookalike(c) {
        Some(a) => format!("unexpected '{c}' (U+{:04X}); write '{a}'", u32::from(c)),
        None if !c.is_ascii() => format!("unexpected '{c}' (U+{:04X})", u32::from(c)),
        None => format!("unexpected '{c}'"),
    }
}

fn is_name_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Every name an expression in `s` may read: its variables, then the parameters.
fn known_names<'s>(s: &'s Scope<'s>) -> impl Iterator<Item = &'s str> + Clone {
    s.variables.iter().copied().chain(s.params.keys().map(String::as_str))
}

/// The known name nearest to `word` by edit distance, if it is near enough to be a likely typo.
fn did_you_mean<'n>(word: &str, names: impl IntoIterator<Item = &'n str>) -> Option<&'n str> {
    let n = word.chars().count();
    let limit = if n <= 3 { 1 } else { 2 };
    names
        .into_iter()
        .map(|c| (strsim::levenshtein(word, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

impl<'a> Parser<'a> {
    pub(super) fn new(chars: &'a [char], scope: &'a Scope<'a>, source: &'a str) -> Self {
        Parser { chars, pos: 0, nodes: Vec::new(), scope, source, depth: 0 }
    }

    /// The whole text as one expression; the index of its root node.
    pub(super) fn parse(&mut self) -> Result<usize, ExprError> {
        let root = self.expr()?;
        self.skip_ws();
        if self.pos < self.chars.len() {
            let msg = match self.chars[self.pos] {
                ')' => "unexpected ')': no '(' to close".to_owned(),
                ',' => "unexpected ',': arguments are separated by commas only inside f(…)".to_owned(),
                c if is_name_start(c) || c.is_ascii_digit() => {
                    format!("{}: expected an operator or the end of the expression", self.describe(self.pos))
                }
                c => unexpected(c),
            };
            return Err(self.error(&msg, self.pos));
        }
        Ok(root)
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.error(&format!("expression nested too deeply (more than {MAX_DEPTH} levels)"), self.pos));
        }
        Ok(())
    }

    fn error(&self, message: &str, at: usize) -> ExprError {
        ExprError { message: message.to_owned(), column: at + 1, source: self.source.to_owned(), definition: None }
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

    fn peek2(&mut self) -> Option<char> {
        self.skip_ws();
        self.chars.get(self.pos + 1).copied()
    }

    /// The name starting at the next non-blank character, without consuming it.
    fn peek_word(&mut self) -> Option<String> {
        self.skip_ws();
        let mut end = self.pos;
        if end >= self.chars.len() || !is_name_start(self.chars[end]) {
            return None;
        }
        while end < self.chars.len() && is_name_char(self.chars[end]) {
            end += 1;
        }
        Some(self.chars[self.pos..end].iter().collect())
    }

    /// "unexpected '…'" for the token at `at`: a whole name or number, or one character.
    fn describe(&self, at: usize) -> String {
        let Some(&c) = self.chars.get(at) else {
            return "unexpected end of expression".to_owned();
        };
        let word = |f: fn(char) -> bool| -> String {
            let end = (at..self.chars.len()).find(|&i| !f(self.chars[i])).unwrap_or(self.chars.len());
            self.chars[at..end].iter().collect()
        };
        if is_name_start(c) {
            format!("unexpected '{}'", word(is_name_char))
        } else if c.is_ascii_digit() {
            format!("unexpected '{}'", word(|c| c.is_ascii_digit() || c == '.'))
        } else {
            unexpected(c)
        }
    }

    fn konst(&self, i: usize) -> Option<f64> {
        match self.nodes[i] {
            Node::Const(c) => Some(c),
            _ => None,
        }
    }

    /// Pushes `n`, folding it when its operands are constants (an `if` with a constant
    /// condition is its branch). Returns the index of the result.
    fn push(&mut self, n: Node) -> usize {
        if let Node::If(c, a, b) = n
            && let Some(c) = self.konst(c)
        {
            return if truth(c) { a } else { b };
        }
        let (ops, k) = n.operands();
        let foldable = !matches!(n, Node::Var(_) | Node::Const(_)) && ops[..k].iter().all(|&i| self.konst(i).is_some());
        let n = if foldable { Node::Const(apply(n, |i| self.konst(i).unwrap_or(f64::NAN), |_| f64::NAN)) } else { n };
        self.nodes.push(n);
        self.nodes.len() - 1
    }

    // or := and ('or' and)*
    fn expr(&mut self) -> Result<usize, ExprError> {
        let mut lhs = self.and()?;
        while self.peek_word().as_deref() == Some("or") {
            self.pos += 2;
            let rhs = self.and()?;
            lhs = self.push(Node::Or(lhs, rhs));
        }
        Ok(lhs)
    }

    // and := not ('and' not)*
    fn and(&mut self) -> Result<usize, ExprError> {
        let mut lhs = self.not()?;
        while self.peek_word().as_deref() == Some("and") {
            self.pos += 3;
            let rhs = self.not()?;
            lhs = self.push(Node::And(lhs, rhs));
        }
        Ok(lhs)
    }

    // not := 'not' not | comparison
    fn not(&mut self) -> Result<usize, ExprError> {
        if self.peek_word().as_deref() == Some("not") {
            self.pos += 3;
            self.enter()?;
            let a = self.not();
            self.depth -= 1;
            let a = a?;
            return Ok(self.push(Node::Not(a)));
        }
        self.comparison()
    }

    /// The comparison operator at the cursor and its length, without consuming it.
    fn peek_cmp(&mut self) -> Option<(Cmp, usize)> {
        let two = (self.peek()?, self.peek2());
        Some(match two {
            ('<', Some('=')) => (Cmp::Le, 2),
            ('>', Some('=')) => (Cmp::Ge, 2),
            ('=', Some('=')) => (Cmp::Eq, 2),
            ('!', Some('=')) => (Cmp::Ne, 2),
            ('<', _) => (Cmp::Lt, 1),
            ('>', _) => (Cmp::Gt, 1),
            _ => return None,
        })
    }

    // comparison := sum (op sum)?   (non-associative)
    fn comparison(&mut self) -> Result<usize, ExprError> {
        let lhs = self.sum()?;
        self.misspelt_operator()?;
        let Some((op, len)) = self.peek_cmp() else {
            return Ok(lhs);
        };
        let first: String = self.chars[self.pos..self.pos + len].iter().collect();
        self.pos += len;
        let rhs = self.sum()?;
        if let Some((_, len2)) = self.peek_cmp() {
            let second: String = self.chars[self.pos..self.pos + len2].iter().collect();
            return Err(self.error(
                &format!("unexpected '{second}': comparisons do not chain; write 'a {first} b and b {second} c'"),
                self.pos,
            ));
        }
        Ok(self.push(Node::Cmp(op, lhs, rhs)))
    }

    /// `=`, `!`, `&&`, `||` after an operand: the operator meant.
    fn misspelt_operator(&mut self) -> Result<(), ExprError> {
        let msg = match (self.peek(), self.peek2()) {
            (Some('='), n) if n != Some('=') => "unexpected '=': write '==' to compare",
            (Some('!'), n) if n != Some('=') => "unexpected '!': write 'not' to negate or '!=' to compare",
            (Some('&'), _) => "unexpected '&': write 'and'",
            (Some('|'), _) => "unexpected '|': write 'or'",
            _ => return Ok(()),
        };
        Err(self.error(msg, self.pos))
    }

    // sum := term (('+' | '-') term)*
    fn sum(&mut self) -> Result<usize, ExprError> {
        let mut lhs = self.term()?;
        while let Some(c @ ('+' | '-')) = self.peek() {
            self.pos += 1;
            let rhs = self.term()?;
            lhs = self.push(if c == '+' { Node::Add(lhs, rhs) } else { Node::Sub(lhs, rhs) });
        }
        Ok(lhs)
    }

    // term := unary (('*' | '/') unary)*
    fn term(&mut self) -> Result<usize, ExprError> {
        let mut lhs = self.unary()?;
        while let Some(c @ ('*' | '/')) = self.peek() {
            self.pos += 1;
            let rhs = self.unary()?;
            lhs = self.push(if c == '*' { Node::Mul(lhs, rhs) } else { Node::Div(lhs, rhs) });
        }
        Ok(lhs)
    }

    // unary := ('-' | '+') unary | power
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

    // power := atom ('^' unary)?   (right-associative through unary)
    fn power(&mut self) -> Result<usize, ExprError> {
        let base = self.atom()?;
        if self.peek() == Some('^') {
            self.pos += 1;
            let exp = self.unary()?;
            return Ok(self.power_node(base, exp));
        }
        Ok(base)
    }

    fn power_node(&mut self, base: usize, exp: usize) -> usize {
        match self.konst(exp) {
            Some(c) if c.fract() == 0.0 && c.abs() <= 64.0 => self.push(Node::PowInt(base, c as i32)),
            Some(c) => self.push(Node::PowConst(base, c)),
            None => self.push(Node::Pow(base, exp)),
        }
    }

    fn atom(&mut self) -> Result<usize, ExprError> {
        self.skip_ws();
        let start = self.pos;
        match self.peek() {
            None => Err(self.error("unexpected end of expression", start)),
            Some('(') => {
                self.pos += 1;
                let e = self.expr()?;
                match self.peek() {
                    Some(')') => {
                        self.pos += 1;
                        Ok(e)
                    }
                    None => Err(self.error("expected ')'", self.pos)),
                    Some(_) => Err(self.error(&format!("{}: expected ')'", self.describe(self.pos)), self.pos)),
                }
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
            Some(c) if is_name_start(c) => {
                let name = self.peek_word().unwrap_or_default();
                match name.as_str() {
                    "and" | "or" => {
                        return Err(
                            self.error(&format!("unexpected '{name}': it needs a left and a right operand"), start)
                        );
                    }
                    "not" => {
                        return Err(self.error(
                            "unexpected 'not': it binds looser than arithmetic and comparisons; write (not …)",
                            start,
                        ));
                    }
                    _ => {}
                }
                self.pos += name.chars().count();
                if self.peek() == Some('(') {
                    return self.call(&name, start);
                }
                self.name(&name, start)
            }
            Some(c @ ('<' | '>')) => {
                Err(self.error(&format!("unexpected '{c}': comparisons need a left and a right operand"), start))
            }
            Some('=' | '!') if self.peek2() == Some('=') => {
                let op: String = self.chars[start..start + 2].iter().collect();
                Err(self.error(&format!("unexpected '{op}': comparisons need a left and a right operand"), start))
            }
            Some('!') => Err(self.error("unexpected '!': write 'not' to negate", start)),
            Some(')') => Err(self.error("unexpected ')': expected an operand", start)),
            Some(',') => Err(self.error("unexpected ',': expected an operand", start)),
            Some(c) => Err(self.error(&unexpected(c), start)),
        }
    }

    /// A variable, parameter or `pi`.
    fn name(&mut self, name: &str, start: usize) -> Result<usize, ExprError> {
        let s = self.scope;
        if let Some(k) = s.variables.iter().position(|v| *v == name) {
            return Ok(self.push(Node::Var(k)));
        }
        if let Some(&v) = s.params.get(name) {
            return Ok(self.push(Node::Const(v)));
        }
        if name == "pi" {
            return Ok(self.push(Node::Const(std::f64::consts::PI)));
        }
        if s.this == Some(name) {
            return Err(self.error(&format!("'{name}' refers to itself"), start));
        }
        if s.later.contains(&name) {
            let this = s.this.map_or(String::new(), |t| format!(" before '{t}'"));
            return Err(self.error(
                &format!(
                    "'{name}' is defined later: definitions are evaluated in order (locals, then outputs, each as \
                     written); move '{name}'{this}"
                ),
                start,
            ));
        }
        if FUNCTIONS.iter().any(|(f, _)| *f == name) {
            return Err(self.error(&format!("'{name}' is a function: write {name}(…)"), start));
        }
        // (at most 20 names: a model may have thousands of parameters)
        let names = known_names(s);
        let known: Vec<&str> = names.clone().take(20).collect();
        let more = names.count().saturating_sub(known.len());
        let more = if more > 0 { format!(", … ({more} more)") } else { String::new() };
        // a likely typo first, among every known name (the list shows only 20); not for a name of
        // one or two letters, to which every other short name is near
        let near = if name.chars().count() >= 3 { did_you_mean(name, known_names(s)) } else { None };
        let hint = near.map_or(String::new(), |n| format!("; did you mean '{n}'?"));
        Err(self.error(&format!("unknown variable '{name}'{hint} (known: {}{more})", known.join(", ")), start))
    }

    fn arity(&self, name: &str, start: usize, want: usize, got: usize) -> Result<(), ExprError> {
        if got == want {
            return Ok(());
        }
        let s = if want == 1 { "" } else { "s" };
        Err(self.error(&format!("{name} takes {want} argument{s}, got {got}"), start))
    }

    /// `name(args)`, the cursor on the `(`.
    fn call(&mut self, name: &str, start: usize) -> Result<usize, ExprError> {
        let Some(&(_, callee)) = FUNCTIONS.iter().find(|(n, _)| *n == name) else {
            let names = FUNCTIONS.iter().map(|(n, _)| *n);
            let msg = match did_you_mean(name, names.clone()) {
                Some(m) => format!("unknown function '{name}' (did you mean '{m}'?)"),
                None => format!("unknown function '{name}' (known: {})", names.collect::<Vec<_>>().join(", ")),
            };
            return Err(self.error(&msg, start));
        };
        self.pos += 1;
        let mut args: Vec<usize> = Vec::new();
        if self.peek() == Some(')') {
            self.pos += 1;
        } else {
            loop {
                args.push(self.expr()?);
                match self.peek() {
                    Some(',') => self.pos += 1,
                    Some(')') => {
                        self.pos += 1;
                        break;
                    }
                    None => return Err(self.error(&format!("expected ')' closing {name}("), self.pos)),
                    Some(_) => {
                        return Err(self.error(
                            &format!("{}: expected ',' or ')' in {name}(…)", self.describe(self.pos)),
                            self.pos,
                        ));
                    }
                }
            }
        }
        Ok(match callee {
            Callee::Unary(f) => {
                self.arity(name, start, 1, args.len())?;
                self.push(Node::Call(f, args[0]))
            }
            Callee::If => {
                self.arity(name, start, 3, args.len())?;
                self.push(Node::If(args[0], args[1], args[2]))
            }
            Callee::Min | Callee::Max => {
                if args.len() < 2 {
                    return Err(self.error(&format!("{name} takes at least 2 arguments, got {}", args.len()), start));
                }
                let mut acc = args[0];
                for &b in &args[1..] {
                    acc = self.push(if callee == Callee::Min { Node::Min(acc, b) } else { Node::Max(acc, b) });
                }
                acc
            }
            Callee::Clamp => {
                self.arity(name, start, 3, args.len())?;
                let lower = self.push(Node::Max(args[0], args[1]));
                self.push(Node::Min(lower, args[2]))
            }
            Callee::Atan2 => {
                self.arity(name, start, 2, args.len())?;
                self.push(Node::Atan2(args[0], args[1]))
            }
            Callee::Pow => {
                self.arity(name, start, 2, args.len())?;
                self.power_node(args[0], args[1])
            }
        })
    }
}
