//! A transformer with several ports on each side: `f_out = T(q) f_in`, `e_in = T(q)ᵀ e_out`,
//! `T(q)` an m × n matrix whose entries are numbers or expressions of the configuration (a
//! manipulator's Jacobian from joint velocities to tip velocities, `ẋ = J(q) q̇`).
//!
//! Power-conserving by construction: it is a part made of power-conserving elements only. Each
//! input port meets a 1-junction (its flow is shared, its effort is the sum `Σᵢ Tᵢⱼ eᵢ`), each
//! output port a 0-junction (its effort is shared, its flow the sum `Σⱼ Tᵢⱼ fⱼ`), and entry
//! `(i, j)` is one transformer between them: a `tf` for a constant, a configuration-modulated
//! `mtf` for an expression (its ratio a continuous block over the part's signal inputs, one
//! per name of `of`, evaluated at each step's midpoint). Zero entries add nothing.
//!
//! Causality: the inputs take their flows (bond joint junctions to them), the outputs take
//! their efforts (a force at the tip: a spring, a controller's effort, a source).

use std::collections::BTreeMap;

use phs_core::{BondGraph, Element, ElementId, JunctionKind, Measure, Variable};

use crate::registry::{Build, FieldError, FieldReader, TypeDecl, opt, req};
use crate::{ModulatedTransformer, Transformer, configuration_ratio};

/// The vector transformer's description: port names and the matrix, by rows (one per output).
#[derive(Debug, Clone)]
pub struct VectorTransformer {
    inputs: Vec<String>,
    outputs: Vec<String>,
    /// `ratio[i][j]`: output `i`, input `j`
    ratio: Vec<Vec<String>>,
    /// The names the expressions read (the part's signal inputs).
    of: Vec<String>,
}

impl VectorTransformer {
    /// `outputs.len() × inputs.len()` entries by rows, expressions of the names in `of`.
    pub fn new(inputs: &[&str], outputs: &[&str], ratio: &[&[&str]], of: &[&str]) -> Self {
        Self {
            inputs: inputs.iter().map(|s| (*s).to_owned()).collect(),
            outputs: outputs.iter().map(|s| (*s).to_owned()).collect(),
            ratio: ratio.iter().map(|r| r.iter().map(|s| (*s).to_owned()).collect()).collect(),
            of: of.iter().map(|s| (*s).to_owned()).collect(),
        }
    }

    /// The part's graph: ports (inputs, then outputs), signal inputs (`of`), the junctions and
    /// one transformer per nonzero entry.
    pub fn graph(&self, params: &BTreeMap<String, f64>) -> Result<BondGraph, FieldError> {
        let (n, m) = (self.inputs.len(), self.outputs.len());
        if n == 0 || m == 0 {
            return Err(FieldError::invalid("inputs", "a vector transformer needs inputs and outputs (port names)"));
        }
        if self.ratio.len() != m || self.ratio.iter().any(|r| r.len() != n) {
            return Err(FieldError::invalid(
                "ratio",
                format!("ratio must be {m}×{n}: one row per output ({}), one entry per input", self.outputs.join(", ")),
            ));
        }
        let names: Vec<&String> = self.inputs.iter().chain(&self.outputs).chain(&self.of).collect();
        if let Some(k) = (0..names.len()).find(|&k| names[..k].contains(&names[k])) {
            return Err(FieldError::invalid("outputs", format!("the name '{}' is used twice", names[k])));
        }
        let mut g = BondGraph::new();
        let mut joints = Vec::with_capacity(n);
        for name in &self.inputs {
            let port = g.add_port(name, Variable::Flow)?;
            let j = g.add(&format!("{name}_junction"), Element::junction(JunctionKind::One))?;
            g.bond(port, j)?;
            joints.push(j);
        }
        let mut sums = Vec::with_capacity(m);
        for name in &self.outputs {
            let port = g.add_port(name, Variable::Effort)?;
            let z = g.add(&format!("{name}_junction"), Element::junction(JunctionKind::Zero))?;
            g.bond(z, port)?;
            sums.push(z);
        }
        let mut sources: Vec<(&str, Measure)> = Vec::with_capacity(self.of.len());
        for name in &self.of {
            let s = g.add_signal_input(name, 0.0)?;
            sources.push((name.as_str(), Measure::output(s, "value")));
        }
        for (i, row) in self.ratio.iter().enumerate() {
            for (j, text) in row.iter().enumerate() {
                let tag = format!("{}_{}", self.outputs[i], self.inputs[j]);
                let expr = crate::Expression::parse_multi(text, &[], params).ok().map(|e| e.eval_values(&[]));
                let id: ElementId = match expr {
                    // a number, a parameter, an expression of the parameters
                    Some(0.0) => continue,
                    Some(c) if !c.is_finite() => {
                        return Err(FieldError::invalid("ratio", format!("the entry ({i}, {j}) of ratio is {c}")));
                    }
                    Some(c) => g.add(&tag, Transformer::new(c))?,
                    None => {
                        let id = g.add(&tag, ModulatedTransformer)?;
                        configuration_ratio(&mut g, id, &tag, text, &sources, params)?;
                        id
                    }
                };
                g.bond(joints[j], id.port(0))?;
                g.bond(id.port(1), sums[i])?;
            }
        }
        Ok(g)
    }
}

pub(crate) const TYPES: &[TypeDecl] = &[TypeDecl {
    name: "vector_mtf",
    summary: "transformer with several ports a side: f_out = T(q) f_in, e_in = T(q)ᵀ e_out (a Jacobian)",
    fields: &[
        req("inputs", "", "the input ports' names (flows in, e.g. joint velocities): inputs = [\"q1\", \"q2\"]"),
        req("outputs", "", "the output ports' names (e.g. tip velocities): outputs = [\"x\", \"y\"]"),
        req("ratio", "", "T by rows, one per output: numbers or expressions of `of`'s names"),
        opt("of", "", "", "what the expressions' names read: of = { q1 = \"arm.q1\" } (a state, or any link source)"),
    ],
    ports: &["*"],
    inputs: &["*"],
    outputs: crate::registry::NONE,
    states: crate::registry::NONE,
    example: "inputs = [\"a\", \"b\"]\noutputs = [\"x\"]\nratio = [[2.0, \"0.5\"]]",
    build: Build::Element(build_vector_mtf),
}];

fn build_vector_mtf(r: &dyn FieldReader, g: &mut BondGraph) -> Result<ElementId, FieldError> {
    let (inputs, outputs) = (r.names("inputs")?, r.names("outputs")?);
    let ratio = r.expression_matrix("ratio")?;
    let of: Vec<String> =
        if r.has("of") { r.definitions("of")?.into_iter().map(|d| d.name).collect() } else { Vec::new() };
    let v = VectorTransformer { inputs, outputs, ratio, of };
    let sub = v.graph(r.parameters())?;
    Ok(g.add_subsystem(r.name(), sub)?)
}
