//! Multiport storages (fields): n states, one power port per state, one energy `H(x₁…xₙ)`.
//!
//! A field is the bond graph's C-, I- or IC-field: each port is of kind `c` (its state `q`
//! integrates the port's flow, its effort is `∂H/∂q`) or `i` (its state `p` integrates the
//! effort, its flow is `∂H/∂p`). Coupled coils are an I-field of two fluxes, `H = ½ φᵀ L⁻¹ φ`;
//! a pendulum on a cart is an IC-field of the cart's position, the angle and their momenta,
//! whose kinetic energy `½ pᵀ M(θ)⁻¹ p` couples every state; a 1-junction per coordinate joins
//! its `c` port (the coordinate) and its `i` port (the momentum), as for a mass and a spring.
//!
//! Compiled, a field is a PHS written directly with `J = R = 0` and `G = I`: each port drives
//! its own state (a `c` port takes its flow as input, an `i` port its effort) and returns the
//! conjugate `∂H/∂xₖ`. Its energy is one block of the ledger, and the discrete gradient treats
//! it as one: Gonzalez's symmetric discrete gradient of the whole `H`
//! (`phs-solvers/src/gradient.rs`), exact for the balance whatever the coupling.
//!
//! | field | meaning |
//! |---|---|
//! | `states` | the state names (trace columns `field.NAME`, bonds `field.NAME`) |
//! | `kinds` | `"c"` or `"i"` per state |
//! | `H` | the energy as an expression of the states and the parameters |
//! | `Q`, or `Q_inverse` | a linear field instead: `H = ½ xᵀ Q x`, or `H = ½ xᵀ Q⁻¹ x` (an inductance or compliance matrix, symmetric positive definite) |
//! | `initial` | the initial state (zeros) |

use std::sync::Arc;

use phs_core::{
    BondGraph, Constraint, DirectPhs, ElementId, Hamiltonian, QuadraticEnergy, Result, StorageKind, Variable,
};

use crate::expression::ExprHamiltonian;
use crate::registry::{Build, FieldError, FieldReader, NONE, TypeDecl, missing, opt, req};

/// A multiport storage: states, the kind of each one's port, and one energy.
#[derive(Debug, Clone)]
pub struct Field {
    states: Vec<String>,
    kinds: Vec<StorageKind>,
    energy: Arc<dyn Hamiltonian>,
    initial: Vec<f64>,
    constraints: Vec<Constraint>,
}

impl Field {
    /// A field of `states`, port `k` of kind `kinds[k]`, with energy `energy` (of dimension
    /// `states.len()`), starting at zero.
    pub fn new(states: &[&str], kinds: &[StorageKind], energy: impl Hamiltonian + 'static) -> Self {
        Self {
            states: states.iter().map(|s| (*s).to_owned()).collect(),
            kinds: kinds.to_vec(),
            energy: Arc::new(energy),
            initial: vec![0.0; states.len()],
            constraints: Vec::new(),
        }
    }

    /// Adds a holonomic constraint on the field's states (see [`phs_core::constraint`]).
    pub fn with_constraint(mut self, c: Constraint) -> Self {
        self.constraints.push(c);
        self
    }

    /// A linear field, `H = ½ xᵀ Q x` (`q` by rows).
    pub fn linear(states: &[&str], kinds: &[StorageKind], q: &[&[f64]]) -> Self {
        Self::new(states, kinds, QuadraticEnergy::from_rows(q))
    }

    /// Sets the initial state.
    pub fn with_initial(mut self, x0: &[f64]) -> Self {
        self.initial = x0.to_vec();
        self
    }

    /// The PHS it compiles to (`J = R = 0`, `G = I`, port `k` named after state `k`); `name`
    /// is used in messages. Checks the sizes and the energy at the initial state.
    pub fn build(&self, name: &str) -> Result<DirectPhs> {
        let n = self.states.len();
        if self.kinds.len() != n {
            return Err(phs_core::PhsError::DimensionMismatch {
                what: format!("'{name}': port kinds"),
                expected: n,
                found: self.kinds.len(),
            });
        }
        let names: Vec<&str> = self.states.iter().map(String::as_str).collect();
        let mut b = DirectPhs::builder_shared(&names, Arc::clone(&self.energy));
        let mut column = vec![0.0; n];
        for (k, (state, kind)) in self.states.iter().zip(&self.kinds).enumerate() {
            column.fill(0.0);
            column[k] = 1.0;
            let input = match kind {
                StorageKind::C => Variable::Flow,
                StorageKind::I => Variable::Effort,
            };
            b = b.port(state, input, &column);
        }
        for c in &self.constraints {
            b = b.constraint(c.clone());
        }
        b.initial(&self.initial).build(name)
    }

    /// Adds it to `g` as `name` (an element of library type `field`).
    pub fn add_to(&self, g: &mut BondGraph, name: &str) -> Result<ElementId> {
        let phs = self.build(name)?;
        g.add(name, phs_core::Element::new(phs_core::ElementKind::Direct(Arc::new(phs)), "field"))
    }
}

pub(crate) const TYPES: &[TypeDecl] = &[TypeDecl {
    name: "field",
    summary: "multiport storage (C/I/IC field): n states, a port each, one energy H(x₁…xₙ)",
    fields: &[
        req("states", "", "state names: states = [\"x\", \"p\"]; each is a port (`field.x`) and a column"),
        req(
            "kinds",
            "",
            "\"c\" (the state integrates the port's flow; effort ∂H/∂x) or \"i\" (integrates the effort; flow ∂H/∂x), per state",
        ),
        opt("H", "J", "", "the energy as an expression of the states and the parameters"),
        opt("Q", "", "", "a linear field instead: H = ½ xᵀ Q x (rows; symmetric)"),
        opt(
            "Q_inverse",
            "",
            "",
            "a linear field instead: H = ½ xᵀ Q⁻¹ x (e.g. an inductance matrix; symmetric positive definite)",
        ),
        opt("initial", "", "zeros", "the initial state, one number per state"),
        opt(
            "constraints",
            "",
            "none",
            "holonomic constraints g(x) = 0 on the states, by name: { rod = \"x^2 + y^2 - L^2\" } (a DAE: the initial state must satisfy them)",
        ),
    ],
    ports: &["*"],
    inputs: NONE,
    outputs: NONE,
    states: &["*"],
    example: "states = [\"phi1\", \"phi2\"]\nkinds = [\"i\", \"i\"]\nQ_inverse = [[1e-3, 1.5e-3], [1.5e-3, 4e-3]]",
    build: Build::Element(build_field),
}];

fn build_field(r: &dyn FieldReader, g: &mut BondGraph) -> std::result::Result<ElementId, FieldError> {
    let states = r.names("states")?;
    if states.is_empty() {
        return Err(missing("states"));
    }
    let n = states.len();
    for (k, s) in states.iter().enumerate() {
        if states[..k].contains(s) {
            return Err(FieldError::invalid("states", format!("the state '{s}' is named twice")));
        }
    }
    let kinds = r
        .names("kinds")?
        .iter()
        .map(|k| match k.as_str() {
            "c" | "C" => Ok(StorageKind::C),
            "i" | "I" => Ok(StorageKind::I),
            o => Err(FieldError::invalid("kinds", format!("a port's kind is \"c\" or \"i\", not '{o}'"))),
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    if kinds.len() != n {
        return Err(FieldError::invalid(
            "kinds",
            format!("kinds has {} entries for {n} states (one \"c\" or \"i\" per state)", kinds.len()),
        ));
    }
    let mut initial = r.numbers("initial")?;
    if initial.is_empty() {
        initial = vec![0.0; n];
    } else if initial.len() != n {
        return Err(FieldError::invalid("initial", format!("initial has {} numbers for {n} states", initial.len())));
    }
    let given: Vec<&str> = ["H", "Q", "Q_inverse"].into_iter().filter(|k| r.has(k)).collect();
    let names: Vec<&str> = states.iter().map(String::as_str).collect();
    let field = match given[..] {
        ["H"] => {
            let h = r.text("H")?.ok_or_else(|| missing("H"))?;
            let energy = ExprHamiltonian::new(&names, &h, r.parameters())
                .map_err(|error| FieldError::expression("H", None, &h, error))?;
            Field::new(&names, &kinds, energy.with_initial(&initial))
        }
        ["Q"] => Field::linear(&names, &kinds, &rows(&square(r, "Q", n)?)),
        ["Q_inverse"] => {
            let m = square(r, "Q_inverse", n)?;
            let q = spd_inverse(&m).map_err(|why| {
                FieldError::invalid(
                    "Q_inverse",
                    format!(
                        "Q_inverse must be symmetric positive definite (an inductance or compliance matrix): {why}"
                    ),
                )
            })?;
            Field::linear(&names, &kinds, &rows(&q))
        }
        [] => {
            return Err(FieldError::invalid("H", format!("'{}' needs its energy", r.name()))
                .with_help("H = \"…\" (an expression of the states), or a linear field's Q or Q_inverse"));
        }
        _ => {
            return Err(FieldError::invalid(
                given[1],
                format!("give one of H, Q and Q_inverse, not {}", given.join(" and ")),
            ));
        }
    };
    let mut field = field.with_initial(&initial);
    if r.has("constraints") {
        for d in r.definitions("constraints")? {
            let c = constraint(&names, &d.name, &d.text, r.parameters())
                .map_err(|error| FieldError::expression("constraints", Some(d.clone()), &d.text, error))?;
            field = field.with_constraint(c);
        }
    }
    Ok(field.add_to(g, r.name())?)
}

/// The holonomic constraint `name`: `formula = 0` over `states` (an expression of the states
/// and the parameters), for a field's or a directly written PHS's `constraints`.
pub fn constraint(
    states: &[&str],
    name: &str,
    formula: &str,
    params: &std::collections::BTreeMap<String, f64>,
) -> std::result::Result<Constraint, crate::expression::ExprError> {
    let g = ExprHamiltonian::new(states, formula, params)?;
    Ok(Constraint::new(name, Arc::new(g), formula))
}

fn rows(m: &[Vec<f64>]) -> Vec<&[f64]> {
    m.iter().map(Vec::as_slice).collect()
}

fn square(r: &dyn FieldReader, key: &str, n: usize) -> std::result::Result<Vec<Vec<f64>>, FieldError> {
    let m = r.matrix(key)?;
    if m.len() != n || m.iter().any(|row| row.len() != n) {
        return Err(FieldError::invalid(key, format!("{key} must be {n}×{n}, one row per state")));
    }
    Ok(m)
}

/// The inverse of a symmetric positive definite matrix (by rows), by Cholesky; why not, when
/// it is not symmetric, not positive definite or not finite.
fn spd_inverse(a: &[Vec<f64>]) -> std::result::Result<Vec<Vec<f64>>, String> {
    let n = a.len();
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if !scale.is_finite() {
        return Err("an entry is not finite".into());
    }
    if scale == 0.0 {
        return Err("it is zero".into());
    }
    for i in 0..n {
        for j in 0..i {
            if (a[i][j] - a[j][i]).abs() > 1e-12 * scale {
                return Err(format!(
                    "it is not symmetric: entry ({i}, {j}) is {} and ({j}, {i}) is {}",
                    a[i][j], a[j][i]
                ));
            }
        }
    }
    // A = L Lᵀ
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let d = a[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d.is_nan() || d <= 1e-14 * scale {
            let leading = if j == 0 {
                "its first diagonal entry".to_owned()
            } else {
                format!("its leading {}×{} block", j + 1, j + 1)
            };
            return Err(format!("{leading} is not positive definite (two coils need M² < L₁ L₂)"));
        }
        l[j][j] = d.sqrt();
        for i in j + 1..n {
            l[i][j] = (a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
    // A⁻¹ column by column: solve L y = e_c, then Lᵀ x = y
    let mut inv = vec![vec![0.0; n]; n];
    for c in 0..n {
        let mut y = vec![0.0; n];
        for i in 0..n {
            let e = if i == c { 1.0 } else { 0.0 };
            y[i] = (e - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
        }
        for i in (0..n).rev() {
            let v = (y[i] - (i + 1..n).map(|k| l[k][i] * inv[k][c]).sum::<f64>()) / l[i][i];
            inv[i][c] = v;
        }
    }
    // exactly symmetric, as QuadraticEnergy requires
    for i in 0..n {
        for j in 0..i {
            let m = 0.5 * (inv[i][j] + inv[j][i]);
            inv[i][j] = m;
            inv[j][i] = m;
        }
    }
    Ok(inv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use phs_core::Hamiltonian;
    use std::collections::BTreeMap;

    #[test]
    fn the_inverse_of_an_inductance_matrix() {
        let l = vec![vec![1e-3, 1.5e-3], vec![1.5e-3, 4e-3]];
        let q = spd_inverse(&l).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                let e: f64 = (0..2).map(|k| l[i][k] * q[k][j]).sum();
                assert!((e - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12, "{e}");
            }
        }
        assert!(spd_inverse(&[vec![1.0, 2.0], vec![2.0, 1.0]]).unwrap_err().contains("2×2 block"), "indefinite");
        assert!(spd_inverse(&[vec![1.0, 0.5], vec![0.0, 1.0]]).unwrap_err().contains("not symmetric"));
    }

    #[test]
    fn an_expression_energy_has_the_gradient_and_hessian_of_its_formula() {
        // the cart–pendulum's kinetic energy: ½ pᵀ M(θ)⁻¹ p with M = [[M+m, m l cos θ], [·, m l²]]
        let mut p = BTreeMap::new();
        p.insert("M".to_owned(), 1.0);
        p.insert("m".to_owned(), 0.5);
        p.insert("l".to_owned(), 0.6);
        let h = "(m*l^2*px^2 - 2*m*l*cos(th)*px*pt + (M+m)*pt^2) / (2*(M+m)*m*l^2 - 2*(m*l*cos(th))^2)";
        let e = ExprHamiltonian::new(&["th", "px", "pt"], h, &p).unwrap();
        let x = [0.7, 0.3, -0.2];
        let mut g = [0.0; 3];
        let mut hh = [0.0; 9];
        e.gradient(&x, &mut g);
        e.hessian(&x, &mut hh);
        let d = 1e-6;
        for i in 0..3 {
            let (mut a, mut b) = (x, x);
            a[i] += d;
            b[i] -= d;
            let fd = (e.energy(&a) - e.energy(&b)) / (2.0 * d);
            assert!((g[i] - fd).abs() < 1e-8, "∂{i}: {} vs {fd}", g[i]);
            let (mut ga, mut gb) = ([0.0; 3], [0.0; 3]);
            e.gradient(&a, &mut ga);
            e.gradient(&b, &mut gb);
            for j in 0..3 {
                let fd = (ga[j] - gb[j]) / (2.0 * d);
                assert!((hh[j + i * 3] - fd).abs() < 1e-7, "∂{i}∂{j}: {} vs {fd}", hh[j + i * 3]);
                assert_eq!(hh[j + i * 3], hh[i + j * 3], "symmetric");
            }
        }
    }
}
