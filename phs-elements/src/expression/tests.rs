//! Unit tests of the language: parsing, precedence, derivatives, errors, blocks.

use std::collections::BTreeMap;

use super::*;

fn params() -> BTreeMap<String, f64> {
    [("k".to_owned(), 3.0), ("a".to_owned(), 0.5)].into_iter().collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// The derivatives `eval` returns against central differences at `x`.
fn derivatives_match_differences(e: &Expression, src: &str, x: f64) {
    let (_, d, dd) = e.eval(x);
    let h = 1e-5;
    let fd1 = (e.eval(x + h).0 - e.eval(x - h).0) / (2.0 * h);
    let fd2 = (e.eval(x + h).0 - 2.0 * e.eval(x).0 + e.eval(x - h).0) / (h * h);
    assert!((d - fd1).abs() < 1e-6 * d.abs().max(1.0), "{src} at {x}: d {d} vs {fd1}");
    assert!((dd - fd2).abs() < 1e-3 * dd.abs().max(1.0), "{src} at {x}: dd {dd} vs {fd2}");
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
            derivatives_match_differences(&e, src, x);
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
    assert_eq!(e.to_string(), "unknown variable 'b' (known: q, a, k) at column 13\n  0.5*k*q^2 + b*q\n              ^");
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

fn value(src: &str) -> f64 {
    Expression::parse(src, "x", &BTreeMap::new()).unwrap_or_else(|e| panic!("{src}: {e}")).eval(0.0).0
}

fn err(src: &str) -> ExprError {
    Expression::parse_multi(src, &["x", "y", "c"], &BTreeMap::new()).unwrap_err()
}

#[test]
fn precedence_of_logic_and_comparisons() {
    // or < and < not < comparisons < + - < * / < unary minus < ^
    assert_eq!(value("1 or 0 and 0"), 1.0); // 1 or (0 and 0)
    assert_eq!(value("(1 or 0) and 0"), 0.0);
    assert_eq!(value("not 1 < 0"), 1.0); // not (1 < 0)
    assert_eq!(value("not 0 and 0"), 0.0); // (not 0) and 0
    assert_eq!(value("not not 2"), 1.0);
    assert_eq!(value("1 + 2 < 4"), 1.0); // (1 + 2) < 4
    assert_eq!(value("2 * 3 == 6"), 1.0);
    assert_eq!(value("-2^2 == -4"), 1.0);
    assert_eq!(value("1 < 2 and 3 >= 3 and 4 <= 4 and 5 > 4 and 1 != 2"), 1.0);
    assert_eq!(value("1 == 2 or 3 != 3"), 0.0);
    // comparisons are 1/0 numbers
    assert_eq!(value("(1 < 2) + (2 < 3) + (3 < 2)"), 2.0);
    // a condition is true when neither 0 nor NaN
    assert_eq!(value("if(0/0, 1, 2)"), 2.0);
    assert_eq!(value("if(-3, 1, 2)"), 1.0);
    assert_eq!(value("not (0/0)"), 1.0);
    assert_eq!(value("0/0 == 0/0"), 0.0);
    assert_eq!(value("0/0 != 0/0"), 1.0);
}

#[test]
fn functions_of_several_arguments() {
    assert_eq!(value("min(3, 1, 2)"), 1.0);
    assert_eq!(value("max(3, 1, 5)"), 5.0);
    assert_eq!(value("clamp(5, 0, 2)"), 2.0);
    assert_eq!(value("clamp(-5, 0, 2)"), 0.0);
    assert_eq!(value("clamp(1.5, 0, 2)"), 1.5);
    assert_eq!(value("clamp(0/0, 0, 2)"), 0.0);
    assert_eq!(value("max(0/0, 1)"), 1.0);
    assert_eq!(value("max(1, 0/0)"), 1.0);
    assert_eq!(value("pow(2, 10)"), 1024.0);
    assert_eq!(value("atan2(1, -1)"), 0.75 * std::f64::consts::PI);
    assert_eq!(value("if(1 > 2, 10, 20)"), 20.0);
    // the branch not taken may be infinite or NaN
    assert_eq!(value("if(x == 0, 1, 1/x)"), 1.0);
    let e = Expression::parse_multi("if(x > y, x - y, 0)", &["x", "y"], &BTreeMap::new()).unwrap();
    assert_eq!((e.eval_values(&[3.0, 1.0]), e.eval_values(&[1.0, 3.0])), (2.0, 0.0));
    // a constant condition folds to its branch
    assert_eq!(Expression::parse("if(2 > 1, x, x^2 + 1)", "x", &BTreeMap::new()).unwrap().nodes.len(), 1);
}

#[test]
fn derivatives_through_piecewise_functions_match_finite_differences() {
    let p = BTreeMap::new();
    for src in [
        "if(x > 0.5, x^3, 2*x^2 - x)",
        "min(x^2, 1 + x)",
        "max(sin(3*x), x^2)",
        "clamp(x^3, 0.1, 0.8)",
        "clamp(2*x, -1, 1)*exp(x)",
        "if(x < 0.2 or x > 1, exp(x), cos(x)) + (x > 0.7)",
        "if(not x >= 0.4 and x > -1, x^4, 3*x)",
        "atan2(x^2, 1 - x)",
        "atan2(sin(x), x^2 + 1)",
        "pow(1 + x, x)",
        "max(x, 0.4, x^2)",
    ] {
        let e = Expression::parse(src, "x", &p).unwrap();
        // points away from every kink of these laws
        for &x in &[-0.7, 0.13, 0.3, 0.62, 0.93, 1.3] {
            derivatives_match_differences(&e, src, x);
        }
    }
}

#[test]
fn at_a_kink_the_documented_branch_is_differentiated() {
    let d = |src: &str, x: f64| Expression::parse(src, "x", &BTreeMap::new()).unwrap().eval(x).1;
    assert_eq!(d("if(x > 0, 2*x, 3*x)", 0.0), 3.0); // x > 0 fails at 0: the else branch
    assert_eq!(d("if(x >= 0, 2*x, 3*x)", 0.0), 2.0);
    assert_eq!(d("max(x, 0)", 0.0), 1.0); // equality: the first argument
    assert_eq!(d("max(0, x)", 0.0), 0.0);
    assert_eq!(d("min(2*x, x)", 0.0), 2.0);
    assert_eq!(d("clamp(x, 0, 1)", 0.0), 1.0); // at a bound: the inside
    assert_eq!(d("clamp(x, 0, 1)", 1.0), 1.0);
    assert_eq!(d("clamp(x, 0, 1)", 1.5), 0.0);
    assert_eq!(d("abs(x)", 0.0), 0.0);
    assert_eq!(d("x*(x > 1)", 2.0), 1.0); // comparisons have zero derivative
    // the Hessian of the branch taken
    let e = Expression::parse("if(x < 1, 0.5*x^2, x - 0.5)", "x", &BTreeMap::new()).unwrap();
    assert_eq!(e.eval(0.5), (0.125, 0.5, 1.0));
    assert_eq!(e.eval(2.0), (1.5, 1.0, 0.0));
}

#[test]
fn errors_name_the_unexpected_token_and_its_column() {
    for (src, column, message) in [
        ("x + > 1", 5, "unexpected '>': comparisons need a left and a right operand"),
        ("(x >= )", 7, "unexpected ')': expected an operand"),
        ("== y", 1, "unexpected '==': comparisons need a left and a right operand"),
        ("x < y < c", 7, "unexpected '<': comparisons do not chain; write 'a < b and b < c'"),
        ("x == y != c", 8, "unexpected '!=': comparisons do not chain; write 'a == b and b != c'"),
        ("maxx(x, y)", 1, "unknown function 'maxx' (did you mean 'max'?)"),
        ("2*iff(c, x, y)", 3, "unknown function 'iff' (did you mean 'if'?)"),
        ("if(c, x)", 1, "if takes 3 arguments, got 2"),
        ("clamp(x, y)", 1, "clamp takes 3 arguments, got 2"),
        ("sin(x, y)", 1, "sin takes 1 argument, got 2"),
        ("atan2(x)", 1, "atan2 takes 2 arguments, got 1"),
        ("x + max(y)", 5, "max takes at least 2 arguments, got 1"),
        ("min()", 1, "min takes at least 2 arguments, got 0"),
        ("max(x y)", 7, "unexpected 'y': expected ',' or ')' in max(…)"),
        ("x = 1", 3, "unexpected '=': write '==' to compare"),
        ("x ! y", 3, "unexpected '!': write 'not' to negate or '!=' to compare"),
        ("!x", 1, "unexpected '!': write 'not' to negate"),
        ("x && y", 3, "unexpected '&': write 'and'"),
        ("x || y", 3, "unexpected '|': write 'or'"),
        ("and x", 1, "unexpected 'and': it needs a left and a right operand"),
        ("x or", 5, "unexpected end of expression"),
        ("1 + not x", 5, "unexpected 'not': it binds looser than arithmetic and comparisons; write (not …)"),
        ("x y", 3, "unexpected 'y': expected an operator or the end of the expression"),
        ("(x + 1) )", 9, "unexpected ')': no '(' to close"),
        ("x, y", 2, "unexpected ',': arguments are separated by commas only inside f(…)"),
        ("max + 1", 1, "'max' is a function: write max(…)"),
        ("(x + 1 y", 8, "unexpected 'y': expected ')'"),
        ("θ < 1 + * 2", 9, "unexpected '*'"),
    ] {
        let e = if src.starts_with('θ') {
            Expression::parse_multi(src, &["θ"], &BTreeMap::new()).unwrap_err()
        } else {
            err(src)
        };
        assert_eq!((e.message.as_str(), e.column), (message, column), "{src}");
    }
    // the display shows the caret under the culprit
    assert_eq!(
        err("x + > 1").to_string(),
        "unexpected '>': comparisons need a left and a right operand at column 5\n  x + > 1\n      ^"
    );
}

fn tank_params() -> BTreeMap<String, f64> {
    [("m", 1.3), ("k_co", 100.0), ("b_o", 20.0), ("E_max", 6.0), ("P_cmax", 4.0)]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect()
}

#[test]
fn later_outputs_use_earlier_ones_and_locals() {
    use phs_core::{SignalBlock, SignalContext};
    let b = ExprBlock::with_locals(
        &["x", "v"],
        &[("x_e", "1 - x"), ("twice", "2*x_e")],
        &[("F", "k_co*twice - b_o*v"), ("P", "F*v"), ("t2", "t*P")],
        &tank_params(),
    )
    .unwrap();
    assert_eq!(b.outputs(), ["F", "P", "t2"]);
    assert_eq!(b.locals(), ["x_e", "twice"]);
    let mut out = [0.0; 3];
    b.evaluate(&SignalContext { time: 0.5, inputs: &[0.25, 0.5], state: &[] }, &mut out).unwrap();
    let f = 100.0 * 1.5 - 20.0 * 0.5;
    assert_eq!(out, [f, f * 0.5, 0.5 * f * 0.5]);
    // a wrong number of inputs is an error, not a panic
    assert!(b.evaluate(&SignalContext { time: 0.0, inputs: &[1.0], state: &[] }, &mut out).is_err());
}

#[test]
fn a_definition_may_not_use_itself_or_a_later_one() {
    let p = tank_params();
    let e = ExprBlock::new(&["x"], &[("F", "2*P"), ("P", "x")], &p).unwrap_err();
    assert_eq!(e.definition.as_deref(), Some("F"));
    assert_eq!(e.column, 3);
    assert!(e.message.starts_with("'P' is defined later") && e.message.contains("move 'P' before 'F'"), "{e}");
    let e = ExprBlock::new(&["x"], &[("F", "x + F")], &p).unwrap_err();
    assert_eq!((e.message.as_str(), e.column, e.definition.as_deref()), ("'F' refers to itself", 5, Some("F")));
    // a local cannot use an output: outputs come after the locals
    let e = ExprBlock::with_locals(&["x"], &[("a", "F")], &[("F", "x")], &p).unwrap_err();
    assert!(e.message.contains("'F' is defined later") && e.definition.as_deref() == Some("a"), "{e}");
    assert!(e.to_string().starts_with("in 'a': 'F' is defined later"), "{e}");
    // names
    for (inputs, locals, outputs, message) in [
        (&["x"][..], &[("x", "1")][..], &[("F", "x")][..], "'x' is defined twice"),
        (&["x"], &[], &[("F", "x"), ("F", "2")], "'F' is defined twice"),
        (&["x"], &[("t", "1")], &[("F", "x")], "local 't' has a reserved name"),
        (&["and"], &[], &[("F", "1")], "input 'and' has a reserved name"),
        (&["x"], &[("k_co", "1")], &[("F", "x")], "local 'k_co' has the name of a parameter"),
        (&["x"], &[("x e", "1")], &[("F", "x")], "local 'x e' is not a name"),
    ] {
        let e = ExprBlock::with_locals(inputs, locals, outputs, &p).unwrap_err();
        assert!(e.message.starts_with(message), "{message}: {e}");
    }
}

/// The paper's law (7)–(11) as one block, against the hand-written [`TankLaw`].
#[test]
fn the_energy_tank_law_is_one_block() {
    use crate::controllers::{LAW_OUTPUTS, TankLaw, TankParams};
    use crate::profile::Profile;
    use phs_core::{SignalBlock, SignalContext};
    let p = tank_params();
    let block = ExprBlock::with_locals(
        &["x", "v", "x_d"],
        &[("x_e", "x_d - x"), ("kin2", "m*v*v")],
        &[
            ("k_c", "clamp(if(k_co*x_e*x_e > 2*E_max - kin2, (2*E_max - kin2)/(x_e*x_e), k_co), 0, k_co)"),
            ("b", "if((k_c*x_e - b_o*v)*v > P_cmax, (k_c*x_e*v - P_cmax)/(v*v), b_o)"),
            ("F_c", "k_c*x_e - b*v"),
            ("E_tot", "0.5*k_c*x_e*x_e + 0.5*kin2"),
            ("P_c", "F_c*v"),
        ],
        &p,
    )
    .unwrap();
    let index = |n: &str| LAW_OUTPUTS.iter().position(|o| *o == n).unwrap();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut uniform = |lo: f64, hi: f64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut energy_limited, mut power_limited) = (0, 0);
    for _ in 0..2000 {
        let (x, v, xd) = (uniform(-0.6, 0.9), uniform(-3.0, 3.0), uniform(-0.6, 0.9));
        let law = TankLaw {
            params: TankParams { plant_inertia: 1.3, reference: Profile::constant(xd), ..TankParams::default() },
        };
        let mut want = [0.0; LAW_OUTPUTS.len()];
        law.law(0.0, x, v, &mut want);
        let mut got = [0.0; 5];
        block.evaluate(&SignalContext { time: 0.0, inputs: &[x, v, xd], state: &[] }, &mut got).unwrap();
        for (g, name) in got.iter().zip(["k_c", "b", "F_c", "E_tot", "P_c"]) {
            let w = want[index(name)];
            assert!((g - w).abs() <= 1e-12 * w.abs().max(1.0), "{name} at x={x}, v={v}, x_d={xd}: {g} vs {w}");
        }
        energy_limited += want[index("energy_limited")] as usize;
        power_limited += want[index("power_limited")] as usize;
    }
    // both limits were exercised
    assert!(energy_limited > 200 && energy_limited < 1800 && power_limited > 50, "{energy_limited} {power_limited}");
}

/// The tape (one recorded evaluation, arithmetic passes over it) gives the gradient and the
/// Hessian that full directional evaluations give, through every kind of operation.
#[test]
fn the_tape_derivatives_are_those_of_full_evaluations() {
    let sources = [
        "(m*l^2*px^2 - 2*m*l*cos(th)*px*pt + (M+m)*pt^2) / (2*(M+m)*m*l^2 - 2*(m*l*cos(th))^2)",
        "sin(th)*exp(px) + ln(2 + pt^2)*sqrt(3 + th^2) - atan2(px, 1 + pt^2)",
        "(1.5 + px^2)^(0.5 + th^2) + tanh(pt)*cosh(th) + abs(px - 2)^1.5",
        "if(th > 0.2, th^3, -th) + min(px, pt)*max(px, 2*pt) + atan(px*pt)/(1 + th^2)",
        // a sin and a cos of one operand share a sincos on the kept tape
        "sin(th - px)*cos(th - px)*pt^2 + cos(pt)^2*sin(pt) + sin(px)",
    ];
    let mut p = BTreeMap::new();
    for (k, v) in [("M", 1.0), ("m", 0.5), ("l", 0.6)] {
        p.insert(k.to_owned(), v);
    }
    for src in sources {
        let e = Expression::parse_multi(src, &["th", "px", "pt"], &p).unwrap();
        for x in [[0.7, 0.3, -0.2], [-0.4, 1.1, 0.9], [0.25, -0.6, 0.05]] {
            let mut g = [0.0; 3];
            let mut h = [0.0; 9];
            let v = e.eval_gradient(&x, &mut g);
            e.eval_hessian(&x, &mut h);
            assert_eq!(v, e.eval_values(&x), "{src}: the value");
            // the kept buffers (recorded once for the gradient and the Hessian at one point,
            // directional passes skipping the nodes a direction does not reach) give the same
            // numbers bit for bit, also back at a point after another one
            let mut s = e.scratch();
            for y in [x, [x[0] + 0.1, x[1], x[2]], x] {
                let (mut gs, mut hs, mut gy, mut hy) = ([0.0; 3], [0.0; 9], [0.0; 3], [0.0; 9]);
                let vs = e.eval_gradient_in(&mut s, &y, &mut gs);
                e.eval_hessian_in(&mut s, &y, &mut hs);
                assert_eq!(vs.to_bits(), e.eval_gradient(&y, &mut gy).to_bits(), "{src}");
                e.eval_hessian(&y, &mut hy);
                assert_eq!((gs, hs), (gy, hy), "{src} at {y:?}");
            }
            for a in 0..3 {
                let full = eval::dual_along(&e.nodes, &x, a, None);
                assert!((g[a] - full.d).abs() <= 1e-14 * full.d.abs().max(1.0), "{src} ∂{a}: {} vs {}", g[a], full.d);
                assert!((h[a + 3 * a] - full.dd).abs() <= 1e-13 * full.dd.abs().max(1.0), "{src} ∂{a}{a}");
                for b in a + 1..3 {
                    let mixed = eval::dual_along(&e.nodes, &x, a, Some(b)).dd;
                    let want = 0.5 * (mixed - full.dd - eval::dual_along(&e.nodes, &x, b, None).dd);
                    assert!(
                        (h[a + 3 * b] - want).abs() <= 1e-12 * want.abs().max(1.0),
                        "{src} ∂{a}{b}: {} vs {want}",
                        h[a + 3 * b]
                    );
                }
            }
        }
    }
}

#[test]
fn the_reverse_gradient_is_the_forward_one() {
    // every kind of operation, several variables (one unused), branches and powers
    let p = params();
    let sources = [
        "(m2*l2^2*p1^2 + (m1 + m2)*l1^2*p2^2 - 2*m2*l1*l2*cos(a - b)*p1*p2) / (2*m2*l1^2*(m1 + m2*sin(a - b)^2))",
        "a^b + atan2(a, b) * exp(-p1) + sqrt(b*b + 1) - ln(1 + a*a) / (2 + p2)",
        "if(a > b, a*b, -a/b) + max(a, p1) * min(b, p2) + clamp(a, -0.5, 0.5)^3 + tanh(p1*p2)",
        "abs(a - b)^2.5 + (a*b)^-2 + 3",
    ];
    let names = ["a", "b", "p1", "p2", "unused"];
    let mut p = p;
    for (k, v) in [("m1", 1.0), ("m2", 2.0), ("l1", 0.5), ("l2", 0.4)] {
        p.insert(k.to_owned(), v);
    }
    for src in sources {
        let e = Expression::parse_multi(src, &names, &p).unwrap_or_else(|err| panic!("{src}: {err:?}"));
        for x in [[0.3, 0.7, -0.2, 1.1, 5.0], [1.3, 0.2, 0.9, -0.4, -1.0], [-0.6, 1.9, 0.1, 0.0, 0.0]] {
            let mut reverse = [0.0; 5];
            let value = e.eval_gradient(&x, &mut reverse);
            if !value.is_finite() {
                assert!(reverse.iter().all(|g| g.is_nan()), "{src} at {x:?}: no energy, no gradient");
                continue;
            }
            let forward: Vec<f64> = tape::with_stack_tape(|tape| {
                tape.record(&e.nodes, &x);
                (0..names.len())
                    .map(|a| {
                        let mut out = [(0.0, 0.0); tape::LANES];
                        tape.along(&e.nodes, &[(a, None)], &mut out);
                        out[0].0
                    })
                    .collect()
            });
            for (r, f) in reverse.iter().zip(&forward) {
                let both_nan = r.is_nan() && f.is_nan();
                assert!(both_nan || (r - f).abs() <= 1e-13 * (1.0 + f.abs()), "{src} at {x:?}: {r} vs {f}");
            }
            assert_eq!(reverse[4], 0.0, "{src}: an unused variable");
        }
    }
}

/// A repeated operation is computed once: `a - b` under both the `cos` and the `sin`, and each
/// variable read twice.
#[test]
fn repeated_operations_are_merged() {
    let e = Expression::parse_multi("cos(a - b)*a + sin(a - b)*a", &["a", "b"], &BTreeMap::new()).unwrap();
    // a, b, a − b, cos, ·a, sin, ·a, + (twelve before merging)
    assert_eq!(e.nodes.len(), 8, "{:?}", e.nodes);
    let (a, b) = (0.7f64, -0.3f64);
    let want = (a - b).cos() * a + (a - b).sin() * a;
    assert_eq!(e.eval_values(&[a, b]).to_bits(), want.to_bits());
    // constants merge too, and folding still happens first
    let e = Expression::parse_multi("2*a + 2*b + 1*2", &["a", "b"], &BTreeMap::new()).unwrap();
    assert_eq!(e.nodes.len(), 7, "{:?}", e.nodes);
}

/// Variables that no operation combines have a zero mixed derivative without a pass along them
/// (and variables a direction does not reach are skipped in its pass).
#[test]
fn uncoupled_variables_have_zero_mixed_derivatives() {
    let e = Expression::parse_multi("a^3 + exp(b) + a*c", &["a", "b", "c"], &BTreeMap::new()).unwrap();
    let x = [0.5, 0.2, -1.5];
    let mut h = [f64::NAN; 9];
    e.eval_hessian_in(&mut e.scratch(), &x, &mut h);
    let want = [6.0 * x[0], 0.0, 1.0, 0.0, x[1].exp(), 0.0, 1.0, 0.0, 0.0];
    for (k, (got, w)) in h.iter().zip(&want).enumerate() {
        assert!((got - w).abs() <= 1e-15 * w.abs().max(1.0), "entry {k}: {got} vs {w}");
    }
}

/// A plain evaluation (one libm call) and a recording (value and derivatives) give each
/// function the same value, bit for bit, so a field's energy and its gradient's tape agree.
#[test]
fn a_function_has_one_value_with_or_without_its_derivatives() {
    use super::node::Func;
    let funcs = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Exp,
        Func::Ln,
        Func::Sqrt,
        Func::Abs,
        Func::Tanh,
        Func::Sinh,
        Func::Cosh,
        Func::Atan,
        Func::Sign,
    ];
    for f in funcs {
        for k in -2000..2000 {
            let a = f64::from(k) * 0.01237 + 1e-3;
            let (v, e) = (f.value(a), f.eval(a).0);
            assert!(v.to_bits() == e.to_bits() || (v.is_nan() && e.is_nan()), "{f:?}({a}): {v} vs {e}");
        }
    }
}
