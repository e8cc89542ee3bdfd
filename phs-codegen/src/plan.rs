//! What a generated step computes, read off a compiled system: its checks (what generated code
//! supports), the linear maps of `ẋ = A z + B u`, `y = C z` and of each dissipator's input
//! `w = W z` with its law `ζ = c w`, each storage's law, and the step matrix's elimination.

use phs_core::{EnergyLaw, InputDrive, LawSource, Phs};

use crate::lu::Elimination;
use crate::{CodegenError, MAX_STATES, Options};

/// A storage of the generated step.
#[derive(Debug, Clone)]
pub(crate) struct Storage {
    pub name: String,
    pub state: usize,
    pub law: Law,
}

/// Its law: `H = k x²/2`, or the law of [`Plan::laws`] at this index.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Law {
    Quadratic(f64),
    Source(usize),
}

/// A dissipator: `w = Σ W_j z_j`, `ζ = c w`, dissipating `c w²`.
#[derive(Debug, Clone)]
pub(crate) struct Dissipator {
    pub name: String,
    pub w: Vec<(usize, f64)>,
    pub c: f64,
}

/// Everything [`crate::emit`] writes out.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    pub n: usize,
    /// The step (s).
    pub dt: f64,
    pub state_names: Vec<String>,
    pub initial: Vec<f64>,
    pub input_names: Vec<String>,
    /// Each input's source as a Rust expression of `t`, when every input is a time function
    /// with one (the model's sources: [`phs_core::TimeFunction::source`]).
    pub input_sources: Option<Vec<String>>,
    /// The rows of `A` (`ẋ = A z + B u`) and of `B`.
    pub a: Vec<Vec<(usize, f64)>>,
    pub b: Vec<Vec<(usize, f64)>>,
    /// The rows of `C` (`y = C z`), one per input.
    pub c: Vec<Vec<(usize, f64)>>,
    pub storages: Vec<Storage>,
    /// The distinct laws with a Rust form.
    pub laws: Vec<LawSource>,
    pub dissipators: Vec<Dissipator>,
    /// Newton's matrix `I − h A diag(s)` on its pattern.
    pub lu: Elimination,
    /// A linear model's step matrix `I − (h/2) A K` factored, by slot: the step is one solve.
    pub factor: Option<Vec<f64>>,
}

impl Plan {
    pub fn new(sys: &Phs, opts: &Options) -> Result<Self, CodegenError> {
        if !(opts.dt.is_finite() && opts.dt > 0.0) {
            return Err(CodegenError::whole(format!("dt = {:?}: must be finite and > 0", opts.dt)));
        }
        if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
            return Err(CodegenError::whole(format!("tolerance = {:?}: must be finite and > 0", opts.tolerance)));
        }
        if opts.max_iterations == 0 {
            return Err(CodegenError::whole("max_iterations = 0: Newton needs at least one iteration"));
        }
        let n = sys.n_states();
        if n == 0 {
            return Err(CodegenError::whole("the system has no state: there is no step to generate"));
        }
        if n > MAX_STATES {
            return Err(CodegenError::whole(format!(
                "{n} states: generated code takes at most {MAX_STATES} (a larger model is stepped by the library)"
            )));
        }
        if let Some(c) = sys.constraints().first() {
            return Err(CodegenError::at(
                c.element.as_str(),
                format!("the constraint '{}' makes the system a DAE, which generated code does not step yet", c.name),
            ));
        }
        let mut laws: Vec<LawSource> = Vec::new();
        let mut storages = Vec::new();
        for b in sys.energy_blocks() {
            let name = b.element.to_string();
            let law = match (&b.law, b.quadratic) {
                (_, Some(k)) => Law::Quadratic(k),
                (EnergyLaw::Vector(_), None) if b.len == 1 => {
                    return Err(CodegenError::at(
                        &name,
                        "a field of one state: written as a `storage` (H an expression of its state) it is generated",
                    ));
                }
                (EnergyLaw::Vector(_), None) => {
                    return Err(CodegenError::at(
                        &name,
                        format!(
                            "an energy of {} states (a field, an arm): generated code takes one-state storages",
                            b.len
                        ),
                    ));
                }
                (EnergyLaw::Scalar(l), None) => {
                    let Some(src) = l.source() else {
                        return Err(CodegenError::at(
                            &name,
                            format!(
                                "its law ({}) has no Rust form for generated code (an expression or a closure)",
                                l.describe()
                            ),
                        ));
                    };
                    let k = laws.iter().position(|s| *s == src).unwrap_or_else(|| {
                        laws.push(src);
                        laws.len() - 1
                    });
                    Law::Source(k)
                }
            };
            storages.push(Storage { name, state: b.start, law });
        }
        // a probe only records a trace column (an effort or a flow), which generated code has
        // none of; whatever reads it (a modulated source, a law) is refused on its own
        if let Some(b) = sys.block_names().find(|b| phs_core::probe_column(b).is_none()) {
            // a block named `element:quantity` computes a quantity of that element (a
            // modulated two-port's ratio)
            return Err(match b.split_once(':') {
                Some((element, quantity)) => CodegenError::at(
                    element,
                    format!(
                        "its {quantity} is computed by a signal block (a modulated two-port): generated code has a \
                         constant structure"
                    ),
                ),
                None => {
                    CodegenError::at(b, "signal blocks are not generated yet (a controller's law, a gate, a sampler)")
                }
            });
        }
        if !sys.has_constant_structure() {
            let who = sys.two_port_elements().first().cloned().unwrap_or_default();
            return Err(CodegenError::at(
                &who,
                "the structure depends on the state or a signal (a modulated two-port): generated code has a constant one",
            ));
        }
        if sys.dissipator_names().len() != sys.resistive_ports().len() {
            let who = sys.dissipator_names()[sys.resistive_ports().len()].clone();
            return Err(CodegenError::at(&who, "a PHS written with its own R: not generated yet"));
        }
        for r in sys.resistive_ports() {
            if !r.law.is_linear() || r.law.modulation_inputs() > 0 {
                return Err(CodegenError::at(
                    r.element.as_str(),
                    format!(
                        "a nonlinear or modulated dissipator ({}): generated code takes linear ones",
                        r.law.describe()
                    ),
                ));
            }
        }
        for i in sys.inputs() {
            if matches!(i.drive, InputDrive::Signal(_) | InputDrive::Multiplier) {
                return Err(CodegenError::at(
                    i.element.as_str(),
                    "an input driven by a signal or a multiplier: generated code takes inputs from the caller",
                ));
            }
        }
        let failed = |e: phs_core::PhsError| CodegenError::whole(format!("the system could not be evaluated: {e}"));
        let mats = sys.matrices_at_initial().map_err(failed)?;
        if mats.feedthrough.nnz() > 0 {
            let (j, _, _) = mats.feedthrough.triplets()[0];
            return Err(CodegenError::at(
                sys.inputs()[j].element.as_str(),
                "a dissipator straight across this input (its output feeds through): not generated yet",
            ));
        }
        let rows = |m: &phs_core::SparseMatrix| -> Vec<Vec<(usize, f64)>> {
            (0..m.nrows()).map(|i| m.row(i).filter(|(_, v)| *v != 0.0).collect()).collect()
        };
        let a = rows(&mats.state_matrix());
        let b = rows(&mats.input);
        let c = rows(&mats.output);
        let dissipators = dissipators(sys).map_err(failed)?;
        let lu = Elimination::new(n, a.iter().enumerate().flat_map(|(i, r)| r.iter().map(move |&(j, _)| (i, j))));
        let mut plan = Plan {
            n,
            dt: opts.dt,
            state_names: sys.state_names(),
            initial: sys.initial_state(),
            input_names: sys.inputs().iter().map(|i| i.name.to_string()).collect(),
            input_sources: sys
                .inputs()
                .iter()
                .map(|i| match &i.drive {
                    InputDrive::Time(f) => f.source(),
                    _ => None,
                })
                .collect(),
            a,
            b,
            c,
            storages,
            laws,
            dissipators,
            lu,
            factor: None,
        };
        if plan.storages.iter().all(|s| matches!(s.law, Law::Quadratic(_))) {
            plan.factor = Some(plan.linear_factor(opts.dt)?);
        }
        Ok(plan)
    }

    /// The slope of each state's co-energy in `x'` for a linear model (`k/2`), by state.
    fn half_stiffness(&self) -> Vec<f64> {
        let mut k = vec![0.0; self.n];
        for s in &self.storages {
            if let Law::Quadratic(q) = s.law {
                k[s.state] = 0.5 * q;
            }
        }
        k
    }

    /// `I − (h/2) A K` factored on the elimination's pattern.
    fn linear_factor(&self, h: f64) -> Result<Vec<f64>, CodegenError> {
        let k = self.half_stiffness();
        let mut m = vec![0.0; self.lu.len()];
        for i in 0..self.n {
            m[self.lu.slot(i, i).expect("the diagonal is in the pattern")] += 1.0;
            for &(j, v) in &self.a[i] {
                m[self.lu.slot(i, j).expect("A is in the pattern")] -= h * v * k[j];
            }
        }
        self.lu.factor(&mut m, 1e-12).map_err(|k| {
            CodegenError::whole(format!(
                "the step matrix needs pivoting at state '{}' (generated code factors without): step with the library",
                self.state_names[k]
            ))
        })?;
        Ok(m)
    }
}

/// Each dissipator's `w = W z` and `c` (`ζ = c w`), probed: `w` and `ζ` are linear in the
/// co-energy `z` for linear dissipators and a constant structure, and (with no resistor across
/// an input) independent of the inputs.
fn dissipators(sys: &Phs) -> Result<Vec<Dissipator>, phs_core::PhsError> {
    let n = sys.n_states();
    let mut ws = sys.workspace();
    sys.update(0.0, &sys.initial_state(), &sys.initial_block_state(), &mut ws)?;
    let mut xdot = vec![0.0; n];
    let mut z = vec![0.0; n];
    sys.flow_inplace(Some(&z), &mut ws, &mut xdot)?;
    let (w0, zeta0) = (ws.resistor_inputs().to_vec(), ws.resistor_outputs().to_vec());
    let nr = w0.len();
    let mut w = vec![Vec::new(); nr];
    // the largest change of each one's input, and its output's change with it
    let mut c = vec![(0.0f64, 0.0f64); nr];
    for j in 0..n {
        z[j] = 1.0;
        sys.flow_inplace(Some(&z), &mut ws, &mut xdot)?;
        z[j] = 0.0;
        for k in 0..nr {
            let dw = ws.resistor_inputs()[k] - w0[k];
            if dw != 0.0 {
                w[k].push((j, dw));
                if dw.abs() > c[k].0.abs() {
                    c[k] = (dw, ws.resistor_outputs()[k] - zeta0[k]);
                }
            }
        }
    }
    Ok(sys
        .resistive_ports()
        .iter()
        .zip(w)
        .zip(c)
        .map(|((r, w), (dw, dz))| Dissipator {
            name: r.element.to_string(),
            w,
            c: if dw == 0.0 { 0.0 } else { dz / dw },
        })
        .collect())
}
