//! Constraints: holonomic equations `g(x) = 0` on a direct PHS's states, and the multipliers of
//! storages in derivative causality. Together they make the compiled system a
//! port-Hamiltonian DAE.
//!
//! # The form, and why
//!
//! phs keeps every storage's state and adds one unknown per constraint equation, a Lagrange
//! multiplier `λ`, instead of a descriptor matrix `E` (the design notes, `DESIGN.md`, discuss the
//! choice). The two kinds differ in where `λ` enters:
//!
//! * **holonomic** (`g(x) = 0` on the states of a direct PHS or a field: a rigid rod's
//!   `x² + y² − L²`): `λ` adds `∇̄g(x, x')ᵀ λ` to the co-energy the step evaluates the structure
//!   at, as if the energy were `H + λᵀ g`. With `∇̄g` a *discrete derivative*,
//!   `g(x') − g(x) = ∇̄g·(x' − x)`, the multiplier's work over a step is
//!   `λᵀ (g(x') − g(x)) = 0` when both nodes satisfy the constraint, so the balance
//!   `ΔH + D − S` stays exact. The step enforces `g(x') = 0` at the new node.
//! * **multiplier inputs** (a storage in derivative causality: a capacitor in parallel with
//!   another, a mass rigidly joined to another): the compiler splits the storage's bond with a
//!   junction and an input `λ` (a flow for a capacitor, an effort for a mass), and the
//!   constraint is that the input's conjugate output vanishes, `y_λ = 0`. Evaluated at the
//!   step's discrete gradient, the input's supply `λ y_λ` is zero, so again the balance holds.
//!
//! Either way `λ` is a value over the step (at its midpoint), not at the nodes.

use std::fmt;
use std::sync::Arc;

use crate::laws::Hamiltonian;
use crate::name::Name;

/// A holonomic constraint `g(x) = 0` over the states of a direct PHS: a name, the function `g`
/// (any scalar function of those states with its gradient and Hessian: the
/// [`Hamiltonian`] trait's evaluation methods, which an expression of the states provides) and
/// a readable formula.
#[derive(Clone)]
pub struct Constraint {
    /// The constraint's name (`rod`), unique within its element.
    pub name: String,
    /// `g`, of the element's dimension.
    pub function: Arc<dyn Hamiltonian>,
    /// `g` as the user wrote it, for `phs check` and messages.
    pub formula: String,
}

impl fmt::Debug for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Constraint({} : {} = 0)", self.name, self.formula)
    }
}

impl Constraint {
    /// A constraint `function = 0` called `name`.
    pub fn new(name: &str, function: Arc<dyn Hamiltonian>, formula: &str) -> Self {
        Self { name: name.to_owned(), function, formula: formula.to_owned() }
    }
}

/// What kind of constraint an equation of the compiled system is.
#[derive(Debug, Clone, PartialEq)]
pub enum ConstraintKind {
    /// `g(x) = 0` on the states `states` of a direct PHS or field.
    Holonomic {
        /// The constrained states (the element's own, in the compiled system's numbering).
        states: std::ops::Range<usize>,
        /// The constraint's function.
        #[doc(hidden)]
        function: FunctionRef,
    },
    /// A storage in derivative causality: the input `input` (a multiplier), whose conjugate
    /// output must vanish.
    Multiplier {
        /// The multiplier's input (an index of [`Phs::inputs`](crate::Phs::inputs)).
        input: usize,
        /// The storage that was in derivative causality.
        storage: Name,
        /// The element whose causality forced it there.
        forced_by: Name,
        /// Solved out of the equations ([`ConstraintMode::Eliminate`](crate::ConstraintMode)):
        /// the system is an ODE that keeps the constraint; the multiplier stays 0 and is no
        /// unknown of the step.
        eliminated: bool,
    },
}

/// A shared function compared by address (so that [`ConstraintKind`] can derive `PartialEq`).
#[derive(Clone)]
pub struct FunctionRef(pub Arc<dyn Hamiltonian>);

impl fmt::Debug for FunctionRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

impl PartialEq for FunctionRef {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// One constraint equation of a compiled system.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemConstraint {
    /// Its name: `element.constraint` for a holonomic one (`pend.rod`), `storage.constraint`
    /// for a multiplier (`C2.constraint`).
    pub name: Name,
    /// The element it belongs to (the direct PHS, or the storage in derivative causality).
    pub element: Name,
    /// The equation, readable (`x^2 + y^2 - L^2 = 0`, `e(C1) = e(C2)`).
    pub equation: String,
    /// Holonomic or a multiplier input.
    pub kind: ConstraintKind,
}

impl SystemConstraint {
    /// Whether the step solves for this constraint's multiplier (not one solved out of the
    /// equations).
    pub fn is_solved_by_step(&self) -> bool {
        !matches!(self.kind, ConstraintKind::Multiplier { eliminated: true, .. })
    }

    /// `g(x)` of a holonomic constraint at the system's state `x`; `None` for a multiplier.
    pub fn value(&self, x: &[f64]) -> Option<f64> {
        match &self.kind {
            ConstraintKind::Holonomic { states, function } => Some(function.0.energy(&x[states.clone()])),
            ConstraintKind::Multiplier { .. } => None,
        }
    }
}

/// The relative size of `g(x)` (to `|∇g(x)|·max(1, |x|)`) up to which a state satisfies a
/// holonomic constraint: well above the round-off of writing a consistent start by hand
/// (`x = L sin θ`), far below any physical violation.
pub const CONSISTENCY_TOLERANCE: f64 = 1e-10;

/// The scale `|g(x)|` is measured against: `|∇g(x)|₂ · max(1, |x|∞)`.
pub(crate) fn constraint_scale(gradient: &[f64], x: &[f64]) -> f64 {
    let g2 = gradient.iter().map(|v| v * v).sum::<f64>().sqrt();
    g2 * x.iter().fold(1.0f64, |m, v| m.max(v.abs()))
}

/// Checks `element`'s holonomic constraints at its local state `x` (named `states`): each holds
/// to [`CONSISTENCY_TOLERANCE`], and their gradients are independent (a zero gradient, or two
/// constraints that say the same thing, leave a multiplier undetermined).
pub(crate) fn check_at(element: &str, states: &[String], constraints: &[Constraint], x: &[f64]) -> crate::Result<()> {
    use crate::error::PhsError;
    let n = x.len();
    let named = || states.iter().zip(x).map(|(s, v)| format!("{s} = {v}")).collect::<Vec<_>>().join(", ");
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(constraints.len());
    for c in constraints {
        let f = &c.function;
        if f.dim() != n {
            return Err(PhsError::DimensionMismatch {
                what: format!("'{element}': constraint '{}'", c.name),
                expected: n,
                found: f.dim(),
            });
        }
        let value = f.energy(x);
        let mut grad = vec![0.0; n];
        f.gradient(x, &mut grad);
        let scale = constraint_scale(&grad, x);
        if !value.is_finite() || value.abs() > CONSISTENCY_TOLERANCE * scale.max(f64::MIN_POSITIVE) {
            return Err(PhsError::InconsistentStart {
                element: element.to_owned(),
                constraint: c.name.clone(),
                equation: format!("{} = 0", c.formula),
                detail: format!("g = {value:.3e} at {}; start from a state that satisfies it", named()),
            });
        }
        rows.push(grad);
    }
    // Gram–Schmidt on the gradients: a row that nothing is left of is dependent
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for (k, row) in rows.iter().enumerate() {
        let norm0 = row.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut r = row.clone();
        for b in &basis {
            let d: f64 = r.iter().zip(b).map(|(a, c)| a * c).sum();
            for (ri, bi) in r.iter_mut().zip(b) {
                *ri -= d * bi;
            }
        }
        let left = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm0 > 0.0 && left > 1e-10 * norm0) {
            let c = &constraints[k];
            let (names, detail) = if norm0 > 0.0 && norm0.is_finite() {
                let others: Vec<String> = constraints[..k].iter().map(|c| format!("'{}'", c.name)).collect();
                (
                    format!("{}, '{}'", others.join(", "), c.name),
                    format!("the gradient of '{}' is a combination of the others' at {}", c.name, named()),
                )
            } else {
                (format!("'{}'", c.name), format!("∇g = {row:?} at {}", named()))
            };
            return Err(PhsError::SingularConstraint { element: element.to_owned(), constraints: names, detail });
        }
        basis.push(r.iter().map(|v| v / left).collect());
    }
    Ok(())
}

/// A constraint equation of a compiled system at a state: its index and how far the state is
/// from satisfying it ([`Phs::constraint_status`](crate::Phs::constraint_status)).
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintStatus {
    /// The DAE index of the equation: 1 when the multiplier appears in it (a multiplier input
    /// through a resistance), 2 when it appears in its first derivative (a multiplier input
    /// across storages; a holonomic constraint whose multiplier moves its own states), 3 when
    /// only in the second (a position constraint of a mechanism: the multiplier is a force).
    pub index: u8,
    /// `|g(x)|` (or `|y|`) relative to its scale; 0 for an index-1 equation, which the
    /// multiplier satisfies.
    pub residual: f64,
    /// The equation's value: `g(x)`, or the output `y` with the multiplier at 0.
    pub value: f64,
    /// For an index-3 equation: its derivative along the motion `∇g·ẋ`, relative to
    /// `|∇g|·|ẋ|` (a velocity that leaves the constraint); 0 otherwise.
    pub drift: f64,
    /// The derivative `∇g·ẋ` itself (0 unless index 3).
    pub drift_value: f64,
}

impl crate::Phs {
    /// Each constraint's index and residual at `(t, x)` with the blocks' state `bs` (evaluates
    /// the system twice per constraint, with the multipliers at 0 and one at 1).
    pub fn constraint_status(&self, t: f64, x: &[f64], bs: &[f64]) -> crate::Result<Vec<ConstraintStatus>> {
        let n = self.n_states();
        let mut ws = self.workspace();
        let mut f0 = vec![0.0; n];
        let mut f1 = vec![0.0; n];
        self.update(t, x, bs, &mut ws)?;
        let z0: Vec<f64> = ws.co_energy().to_vec();
        self.flow_inplace(Some(&z0), &mut ws, &mut f0)?;
        self.outputs_inplace(&mut ws);
        let y0 = ws.outputs().to_vec();
        let z_scale = z0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut out = Vec::with_capacity(self.constraints.len());
        for con in &self.constraints {
            out.push(match &con.kind {
                ConstraintKind::Holonomic { states, function } => {
                    let g = &function.0;
                    let xs = &x[states.clone()];
                    let mut grad = vec![0.0; states.len()];
                    g.gradient(xs, &mut grad);
                    let value = g.energy(xs);
                    let scale = constraint_scale(&grad, xs).max(f64::MIN_POSITIVE);
                    // the multiplier's effect on the constraint's rate: ∇g·(F(z + ∇g) − F(z))
                    let mut z1 = z0.clone();
                    for (k, gk) in grad.iter().enumerate() {
                        z1[states.start + k] += gk;
                    }
                    self.flow_inplace(Some(&z1), &mut ws, &mut f1)?;
                    let dot = |f: &[f64]| grad.iter().zip(&f[states.clone()]).map(|(a, b)| a * b).sum::<f64>();
                    let (rate, moved) = (dot(&f0), dot(&f1) - dot(&f0));
                    let g2 = grad.iter().map(|v| v * v).sum::<f64>();
                    let index3 = moved.abs() <= 1e-12 * g2.max(f64::MIN_POSITIVE);
                    let fmax = f0[states.clone()].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let drift = if index3 { rate.abs() / (g2.sqrt() * fmax).max(f64::MIN_POSITIVE) } else { 0.0 };
                    ConstraintStatus {
                        index: if index3 { 3 } else { 2 },
                        residual: value.abs() / scale,
                        value,
                        drift: if rate == 0.0 { 0.0 } else { drift },
                        drift_value: if index3 { rate } else { 0.0 },
                    }
                }
                ConstraintKind::Multiplier { input, .. } => {
                    ws.set_external(*input, 1.0);
                    self.update(t, x, bs, &mut ws)?;
                    self.flow_inplace(Some(&z0), &mut ws, &mut f1)?;
                    self.outputs_inplace(&mut ws);
                    let moved = ws.outputs()[*input] - y0[*input];
                    ws.set_external(*input, 0.0);
                    let value = y0[*input];
                    let index1 = moved.abs() > 1e-12;
                    ConstraintStatus {
                        index: if index1 { 1 } else { 2 },
                        residual: if index1 || value == 0.0 {
                            0.0
                        } else {
                            value.abs() / z_scale.max(f64::MIN_POSITIVE)
                        },
                        value,
                        drift: 0.0,
                        drift_value: 0.0,
                    }
                }
            });
        }
        Ok(out)
    }
}

/// Moves `x` onto `{g = 0}` for the functions `gs` by Gauss–Newton with the minimum-norm step
/// `Δ = −Cᵀ (C Cᵀ)⁻¹ g`; false when it does not get there (within 200 iterations, to the
/// consistency tolerance). The bounded-below probe of an energy under constraints asks its
/// question on the constraint set: a pendulum's `m g y` falls without bound along `y` but not
/// on the rod's circle.
pub(crate) fn project(gs: &[&dyn Hamiltonian], x: &mut [f64]) -> bool {
    let (n, m) = (x.len(), gs.len());
    let mut c = vec![0.0; m * n];
    let mut g = vec![0.0; m];
    let mut lu = crate::linalg::DenseLu::new(m);
    for _ in 0..200 {
        let mut done = true;
        for (k, f) in gs.iter().enumerate() {
            g[k] = f.energy(x);
            f.gradient(x, &mut c[k * n..(k + 1) * n]);
            let scale = constraint_scale(&c[k * n..(k + 1) * n], x);
            if !g[k].is_finite() || !scale.is_finite() {
                return false;
            }
            done &= g[k].abs() <= CONSISTENCY_TOLERANCE * scale.max(f64::MIN_POSITIVE);
        }
        if done {
            return true;
        }
        let a = lu.matrix_mut();
        for i in 0..m {
            for j in 0..m {
                a[i + j * m] = (0..n).map(|l| c[i * n + l] * c[j * n + l]).sum();
            }
        }
        if !lu.factor() {
            return false;
        }
        lu.solve(&mut g);
        for l in 0..n {
            x[l] -= (0..m).map(|k| c[k * n + l] * g[k]).sum::<f64>();
        }
    }
    false
}
