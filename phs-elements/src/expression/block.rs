//! [`ExprBlock`]: a signal block whose locals and outputs are expressions, evaluated in order.

use std::collections::BTreeMap;

use phs_core::{SignalBlock, SignalContext, SignalError};

use super::eval::{apply, with_buffer};
use super::node::Node;
use super::parse::{KEYWORDS, Scope};
use super::{ExprError, Expression, MAX_OPERATIONS};

/// Most values one block holds: inputs, `t`, locals and outputs together (they live in a
/// buffer on the stack while the block evaluates).
pub const MAX_BLOCK_VALUES: usize = 256;

// a block's values go through `eval::with_buffer`, which holds up to MAX_OPERATIONS
const _: () = assert!(MAX_BLOCK_VALUES <= super::MAX_OPERATIONS);

/// A signal block whose outputs are expressions of its inputs, of the time `t`, of the
/// parameters and of the definitions before them: a control law written as text.
///
/// Definitions are evaluated in the order given: first the *locals* (intermediate values that
/// are not outputs), then the *outputs*. Each may use the inputs, `t`, the parameters and every
/// definition before it; a reference to itself or to a later definition is an error that names
/// both. So the energy-tank law of Tadele et al. (2014), eqs. (7)–(11), is one block:
///
/// ```
/// use std::collections::BTreeMap;
/// use phs_core::{SignalBlock, SignalContext};
/// use phs_elements::ExprBlock;
/// let params: BTreeMap<String, f64> =
///     [("m", 1.0), ("k_co", 100.0), ("b_o", 20.0), ("E_max", 6.0), ("P_cmax", 4.0)]
///         .into_iter().map(|(k, v)| (k.to_owned(), v)).collect();
/// let block = ExprBlock::with_locals(
///     &["x", "v", "x_d"],
///     &[("x_e", "x_d - x"), ("kin2", "m*v^2")],
///     &[
///         ("k_c", "clamp(if(k_co*x_e^2 > 2*E_max - kin2, (2*E_max - kin2)/x_e^2, k_co), 0, k_co)"),
///         ("b", "if((k_c*x_e - b_o*v)*v > P_cmax, (k_c*x_e*v - P_cmax)/v^2, b_o)"),
///         ("F_c", "k_c*x_e - b*v"),
///         ("E_tot", "0.5*k_c*x_e^2 + 0.5*kin2"),
///         ("P_c", "F_c*v"),
///     ],
///     &params,
/// )?;
/// assert_eq!(block.outputs(), ["k_c", "b", "F_c", "E_tot", "P_c"]);
/// let mut out = [0.0; 5];
/// block.evaluate(&SignalContext { time: 0.0, inputs: &[0.0, 0.0, 1.0], state: &[] }, &mut out).unwrap();
/// assert_eq!(out[0], 12.0); // k_c = 2 E_max / x_e²: the energy limit binds
/// assert_eq!(out[3], 6.0); // E_tot = E_max
/// # Ok::<(), phs_elements::ExprError>(())
/// ```
///
/// Evaluation allocates nothing: values go through a buffer of at most [`MAX_BLOCK_VALUES`]
/// on the stack, outputs into the caller's buffer.
#[derive(Debug, Clone)]
pub struct ExprBlock {
    inputs: Vec<String>,
    outputs: Vec<String>,
    /// Locals then outputs, the `i`-th over the inputs, `t` and the `i` definitions before it.
    definitions: Vec<Expression>,
    locals: usize,
    local_names: Vec<String>,
    /// The definitions as one program, when it fits one buffer (see [`Fused`]).
    fused: Option<Fused>,
}

/// Every definition of a block in one node list over one buffer: the inputs in its first
/// slots, `t` after them, then each definition's operations, a variable read from the slot it
/// names (an input, `t`, or an earlier definition's result) instead of copied. The same
/// operations on the same values as evaluating the definitions one by one, without a buffer
/// and a call for each: a controller's law of eight definitions spent more in those than in its
/// arithmetic.
#[derive(Debug, Clone)]
struct Fused {
    /// The operations, none of them a variable; node `j` fills slot `inputs + 1 + j`.
    nodes: Vec<Node>,
    /// Each definition's slot, in order (an input's or `t`'s for a definition that is one).
    results: Vec<usize>,
}

impl Fused {
    /// `None` when the inputs, `t` and the operations together exceed one buffer.
    fn of(inputs: usize, definitions: &[Expression]) -> Option<Fused> {
        let first = inputs + 1;
        let total: usize = definitions.iter().map(|d| d.nodes.len()).sum();
        if first + total > MAX_OPERATIONS {
            return None;
        }
        let (mut nodes, mut results) = (Vec::with_capacity(total), Vec::with_capacity(definitions.len()));
        for d in definitions {
            // each operation's slot; a variable is no operation of its own, its readers read
            // the slot it names (the inputs, `t` and the definitions before this one)
            let mut slots = Vec::with_capacity(d.nodes.len());
            for &n in &d.nodes {
                slots.push(match n {
                    Node::Var(k) if k < first => k,
                    Node::Var(k) => results[k - first],
                    n => {
                        nodes.push(n.remap(&slots));
                        first + nodes.len() - 1
                    }
                });
            }
            results.push(*slots.last().expect("an expression has an operation"));
        }
        Some(Fused { nodes, results })
    }
}

fn name_error(name: &str, message: String) -> ExprError {
    ExprError { message, column: 1, source: name.to_owned(), definition: Some(name.to_owned()) }
}

impl ExprBlock {
    /// Inputs by name, outputs as (name, expression) in evaluation order: each output may use
    /// the inputs, `t`, the `params` and the outputs before it.
    pub fn new(inputs: &[&str], outputs: &[(&str, &str)], params: &BTreeMap<String, f64>) -> Result<Self, ExprError> {
        Self::with_locals(inputs, &[], outputs, params)
    }

    /// Inputs by name, then local definitions and outputs as (name, expression), evaluated in
    /// that order (locals first). A local is like an output that is not one of the block's
    /// outputs. Errors carry the name of the definition in [`ExprError::definition`].
    pub fn with_locals(
        inputs: &[&str],
        locals: &[(&str, &str)],
        outputs: &[(&str, &str)],
        params: &BTreeMap<String, f64>,
    ) -> Result<Self, ExprError> {
        let defs: Vec<(&str, &str)> = locals.iter().chain(outputs).copied().collect();
        let total = inputs.len() + 1 + defs.len();
        if total > MAX_BLOCK_VALUES {
            let first = defs.first().map_or("t", |d| d.0);
            return Err(name_error(
                first,
                format!(
                    "an expression block holds at most {MAX_BLOCK_VALUES} values (inputs, t, locals, outputs); this \
                     one has {total}"
                ),
            ));
        }
        // names: every one distinct, none reserved, none a parameter (it would shadow it for the
        // definitions after it only)
        let mut seen: Vec<&str> = Vec::with_capacity(total);
        for (i, &name) in inputs.iter().chain(defs.iter().map(|(n, _)| n)).enumerate() {
            let what = if i < inputs.len() {
                "input"
            } else if i < inputs.len() + locals.len() {
                "local"
            } else {
                "output"
            };
            let reserved = name == "t" || name == "pi" || KEYWORDS.contains(&name);
            let identifier = name.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
                && name.chars().all(|c| c.is_alphanumeric() || c == '_');
            let problem = if reserved {
                Some(format!("{what} '{name}' has a reserved name (t, pi, and, or, not)"))
            } else if !identifier {
                Some(format!("{what} '{name}' is not a name (letters, digits and '_', not starting with a digit)"))
            } else if seen.contains(&name) {
                Some(format!("'{name}' is defined twice (inputs, locals and outputs need distinct names)"))
            } else if params.contains_key(name) {
                Some(format!("{what} '{name}' has the name of a parameter: rename one of them"))
            } else {
                None
            };
            if let Some(p) = problem {
                return Err(name_error(name, p));
            }
            seen.push(name);
        }
        let mut vars: Vec<&str> = inputs.to_vec();
        vars.push("t");
        let names: Vec<&str> = defs.iter().map(|d| d.0).collect();
        let mut definitions = Vec::with_capacity(defs.len());
        for (i, &(name, text)) in defs.iter().enumerate() {
            let scope = Scope { variables: &vars, params, this: Some(name), later: &names[i + 1..] };
            let e = Expression::parse_in(text, &scope).map_err(|mut e| {
                e.definition = Some(name.to_owned());
                e
            })?;
            definitions.push(e);
            vars.push(name);
        }
        Ok(Self {
            inputs: inputs.iter().map(|s| (*s).to_owned()).collect(),
            outputs: outputs.iter().map(|(n, _)| (*n).to_owned()).collect(),
            fused: Fused::of(inputs.len(), &definitions),
            definitions,
            locals: locals.len(),
            local_names: locals.iter().map(|(n, _)| (*n).to_owned()).collect(),
        })
    }

    /// The local definitions' names, in evaluation order.
    pub fn locals(&self) -> &[String] {
        &self.local_names
    }
}

impl SignalBlock for ExprBlock {
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn outputs(&self) -> Vec<String> {
        self.outputs.clone()
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        let n = self.inputs.len();
        if ctx.inputs.len() != n {
            return Err(SignalError::new(format!(
                "an expression block with {n} inputs was given {} values",
                ctx.inputs.len()
            )));
        }
        if let Some(f) = &self.fused {
            with_buffer(n + 1 + f.nodes.len(), |buf: &mut [f64]| {
                buf[..n].copy_from_slice(ctx.inputs);
                buf[n] = ctx.time;
                for (j, node) in f.nodes.iter().enumerate() {
                    let v = apply(*node, |k| buf[k], |k| buf[k]);
                    buf[n + 1 + j] = v;
                }
                for (o, &r) in out.iter_mut().zip(&f.results[self.locals..]) {
                    *o = buf[r];
                }
            });
            return Ok(());
        }
        // a buffer sized to the block (at most MAX_BLOCK_VALUES, checked when it was built)
        with_buffer(n + 1 + self.definitions.len(), |vals: &mut [f64]| {
            vals[..n].copy_from_slice(ctx.inputs);
            vals[n] = ctx.time;
            let mut k = n + 1;
            for e in &self.definitions {
                vals[k] = e.eval_values(&vals[..k]);
                k += 1;
            }
            let first = n + 1 + self.locals;
            for (o, v) in out.iter_mut().zip(&vals[first..k]) {
                *o = *v;
            }
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use phs_core::{SignalBlock, SignalContext};

    use super::ExprBlock;

    /// The fused program gives the bits of the definitions evaluated one by one, over inputs
    /// that take every branch of the energy-tank law (both limits, the clamp, a zero velocity,
    /// NaN and infinities), with a definition that is a variable alone (`alias`).
    #[test]
    fn the_fused_program_is_the_definitions_one_by_one() {
        let params: BTreeMap<String, f64> =
            [("m", 1.0), ("k_co", 100.0), ("b_o", 20.0), ("E_max", 6.0), ("P_cmax", 4.0)]
                .into_iter()
                .map(|(k, v)| (k.to_owned(), v))
                .collect();
        let block = ExprBlock::with_locals(
            &["x", "v", "x_d"],
            &[("x_e", "x_d - x"), ("alias", "v"), ("kin2", "m*alias*v"), ("e_room", "2*E_max - kin2")],
            &[
                ("k_c", "clamp(if(k_co*x_e*x_e > e_room, e_room/(x_e*x_e), k_co), 0, k_co)"),
                ("b", "if((k_c*x_e - b_o*v)*v > P_cmax, (k_c*x_e*v - P_cmax)/(v*v), b_o)"),
                ("F_c", "k_c*x_e - b*v"),
                ("P_c", "F_c*v"),
                ("E_tot", "0.5*k_c*x_e*x_e + 0.5*kin2 + sin(t)*0"),
            ],
            &params,
        )
        .expect("a valid block");
        assert!(block.fused.is_some());
        let mut alone = block.clone();
        alone.fused = None;
        let values = [0.0, -0.0, 0.3, -1.0, 1.0, 2.5, 1e-9, -4.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for &x in &values {
            for &v in &values {
                for &x_d in &values {
                    let ctx = SignalContext { time: x + v, inputs: &[x, v, x_d], state: &[] };
                    let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
                    block.evaluate(&ctx, &mut a).expect("evaluates");
                    alone.evaluate(&ctx, &mut b).expect("evaluates");
                    for k in 0..5 {
                        assert_eq!(a[k].to_bits(), b[k].to_bits(), "output {k} at x = {x}, v = {v}, x_d = {x_d}");
                    }
                }
            }
        }
    }
}
