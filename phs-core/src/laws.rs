//! Constitutive laws: the interfaces that the element library implements.
//!
//! * [`StorageLaw`]: a scalar energy store `H(x)` with `H'` and `H''` (one-port C or I element).
//! * [`Hamiltonian`]: a vector energy store `H(x)`, `∇H`, `∇²H` (a PHS written directly).
//! * [`ResistiveLaw`]: a dissipative one-port, `e = φ(f)` with `e·f ≥ 0`.
//! * [`TimeFunction`]: a source profile `u(t)`.
//!
//! All are object safe; the graph holds them as `Arc<dyn …>` so models can be cloned cheaply and
//! shared between threads.

use std::fmt::Debug;

/// A parameter check that failed: which parameter, its value, and the range it must lie in.
///
/// Laws return this from their `validate` method; the compiler attaches the element name and
/// turns it into [`crate::PhsError::NonPhysicalParameter`].
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterViolation {
    /// The parameter's name, with its unit (e.g. `"mass m [kg]"`).
    pub parameter: String,
    /// The rejected value.
    pub value: f64,
    /// What it must satisfy (e.g. `"must be > 0"`).
    pub requirement: String,
    /// The parameter's key where the element is described (the model-file field or the
    /// builder's field: `mass`, `stiffness`), when the element knows it ([`with_field`](Self::with_field)).
    pub field: Option<String>,
}

impl ParameterViolation {
    /// Checks `value > 0` (and not NaN).
    pub fn positive(parameter: &str, value: f64) -> Result<(), ParameterViolation> {
        if value > 0.0 && value.is_finite() {
            Ok(())
        } else {
            Err(Self::new(parameter, value, "must be finite and > 0"))
        }
    }
    /// Checks `value ≥ 0` (and not NaN).
    pub fn non_negative(parameter: &str, value: f64) -> Result<(), ParameterViolation> {
        if value >= 0.0 && value.is_finite() {
            Ok(())
        } else {
            Err(Self::new(parameter, value, "must be finite and >= 0"))
        }
    }
    /// Checks that `value` is finite (not NaN, not infinite).
    pub fn finite(parameter: &str, value: f64) -> Result<(), ParameterViolation> {
        if value.is_finite() { Ok(()) } else { Err(Self::new(parameter, value, "must be a finite number")) }
    }
    /// Checks `value != 0` and finite.
    pub fn nonzero(parameter: &str, value: f64) -> Result<(), ParameterViolation> {
        if value != 0.0 && value.is_finite() {
            Ok(())
        } else {
            Err(Self::new(parameter, value, "must be finite and nonzero"))
        }
    }
    /// A violation with a free-form requirement.
    pub fn new(parameter: &str, value: f64, requirement: &str) -> Self {
        Self { parameter: parameter.to_owned(), value, requirement: requirement.to_owned(), field: None }
    }
    /// The same violation, with the key of the field the parameter comes from (`mass`).
    pub fn with_field(mut self, field: &str) -> Self {
        self.field = Some(field.to_owned());
        self
    }
    /// The error of element `element` refusing this value
    /// ([`PhsError::NonPhysicalParameter`](crate::PhsError::NonPhysicalParameter)).
    pub fn into_error(self, element: &str) -> crate::PhsError {
        crate::PhsError::NonPhysicalParameter {
            element: element.to_owned(),
            parameter: self.parameter,
            value: self.value,
            requirement: self.requirement,
            field: self.field,
        }
    }
}

/// `k x²/2`, formed the one way that every quadratic energy is (the library's linear laws, the
/// compiled system's blocks, the simulation's ledger), so that a state gives the same number
/// wherever its energy is computed.
#[inline(always)]
pub fn quadratic_energy(k: f64, x: f64) -> f64 {
    0.5 * k * x * x
}

/// A scalar energy storage law `H(x)` of a one-port C or I element.
///
/// For a C element (spring, capacitor) `x` is the displacement / charge and the port effort is
/// `H'(x)`; for an I element (mass, inductor) `x` is the momentum / flux linkage and the port
/// flow is `H'(x)`.
pub trait StorageLaw: Send + Sync + Debug {
    /// The stored energy `H(x)` in J.
    fn energy(&self, x: f64) -> f64;
    /// `dH/dx`, the co-energy variable (effort of a C, flow of an I).
    fn gradient(&self, x: f64) -> f64;
    /// `d²H/dx²`, needed by implicit solvers.
    fn hessian(&self, x: f64) -> f64;
    /// `Some(k)` when `H = k x²/2` exactly; lets the solvers pick implicit midpoint.
    fn quadratic(&self) -> Option<f64> {
        None
    }
    /// Checks the parameters (mass > 0, stiffness ≥ 0, no NaN, ...).
    fn validate(&self) -> Result<(), ParameterViolation> {
        Ok(())
    }
    /// A readable formula for `H`, for `phs check` and the docs (e.g. `"q²/(2·0.01)"`).
    fn describe(&self) -> String {
        format!("{self:?}")
    }
    /// A copy of the law in a fresh allocation, or `None` (the default) to keep sharing this
    /// one. The compiler asks the non-quadratic laws for it in state order, so that the laws a
    /// step walks through sit next to each other in memory instead of wherever the graph's
    /// elements were allocated (each law is reached through a pointer, and on a chain of 10⁵
    /// hardening springs the first touch of each scattered law was a quarter of the step). A
    /// law that is `Clone` implements it as `Some(Arc::new(self.clone()))`.
    fn relocated(&self) -> Option<std::sync::Arc<dyn StorageLaw>> {
        None
    }
    /// The law as Rust source, for generated code (`phs generate`), or `None` (the default:
    /// a model with this storage is not generated).
    fn source(&self) -> Option<LawSource> {
        None
    }
}

/// A one-state storage law as Rust expressions of the `f64` variable `x`, each evaluating
/// to an `f64` with nothing but `f64` arithmetic and methods (`x.powi(3)`, `x.sin()`): what
/// generated code computes `H`, `H'` and `H''` with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LawSource {
    /// `H(x)`.
    pub energy: String,
    /// `H'(x)`.
    pub gradient: String,
    /// `H''(x)`.
    pub hessian: String,
}

/// A number as a Rust literal that reads back to the same `f64` (in parentheses when
/// negative, so that it can stand anywhere in an expression); for [`LawSource`]s.
pub fn rust_literal(v: f64) -> String {
    match v {
        _ if v.is_nan() => "f64::NAN".into(),
        f64::INFINITY => "f64::INFINITY".into(),
        f64::NEG_INFINITY => "f64::NEG_INFINITY".into(),
        // `{:?}` writes the shortest digits that read back to `v`, always with `.` or `e`
        _ if v.is_sign_negative() => format!("({v:?})"),
        _ => format!("{v:?}"),
    }
}

/// A vector energy storage `H(x)`, `x ∈ ℝⁿ` (used by PHS written directly).
pub trait Hamiltonian: Send + Sync + Debug {
    /// Number of states.
    fn dim(&self) -> usize;
    /// `H(x)`.
    fn energy(&self, x: &[f64]) -> f64;
    /// `H(x)` and the magnitude its round-off scales with: the sum of the magnitudes of the
    /// terms it adds (an arm's `|T| + |V|`, which stays large while `H = T + V` is near 0 and
    /// energy moves between them). The audit's tolerance is relative to it; `|H(x)|` by
    /// default.
    fn energy_and_scale(&self, x: &[f64]) -> (f64, f64) {
        let h = self.energy(x);
        (h, h.abs())
    }
    /// `∇H(x)` written into `out` (length `dim`).
    fn gradient(&self, x: &[f64], out: &mut [f64]);
    /// `∇²H(x)` written into `out`, column-major `dim × dim`.
    fn hessian(&self, x: &[f64], out: &mut [f64]);
    /// `Some(Q)` (column-major) when `H = xᵀQx/2` exactly.
    fn quadratic(&self) -> Option<Vec<f64>> {
        None
    }
    /// Checks the parameters.
    fn validate(&self) -> Result<(), ParameterViolation> {
        Ok(())
    }
    /// True when `H` does not depend on state `k` at all (an expression that does not name
    /// it): a cyclic coordinate, which `phs check` points out. `false` when unknown.
    fn independent_of(&self, _k: usize) -> bool {
        false
    }
    /// `Some(T)` when `H` is periodic in state `k` with period `T` (a revolute joint's angle,
    /// `2π`): the check that `H` is bounded below does not probe along it, where far-out
    /// samples of a periodic function say nothing. `None` when not (or unknown).
    fn period(&self, _k: usize) -> Option<f64> {
        None
    }
    /// The names of the parts `H` is the sum of (an arm's `kinetic` and `potential`), which
    /// the ledger books beside the whole at the start and the end; empty by default.
    fn parts(&self) -> Vec<String> {
        Vec::new()
    }
    /// The parts' energies at `x` into `out`, in the order of [`parts`](Self::parts).
    fn part_energies(&self, _x: &[f64], _out: &mut [f64]) {}
    /// What `phs check` prints about this energy beyond its formula, at the initial state
    /// `x0`: lines (an arm's joints, links and tip), and warnings, each line starting with
    /// `warning:`. Empty by default.
    fn report(&self, _x0: &[f64]) -> Vec<String> {
        Vec::new()
    }
    /// A readable formula for `H`, for `phs check` (`"xᵀQx/2"`, an expression's text).
    fn describe(&self) -> String {
        match self.quadratic() {
            Some(_) => "xᵀQx/2".to_owned(),
            None => format!("{self:?}"),
        }
    }
}

/// A dissipative one-port: `e = φ(f, m)` where `m` are modulation signals.
///
/// The law must satisfy `φ(f)·f ≥ 0` for every `f` (it takes power, never gives it); the compiler
/// samples it and rejects a law that fails ([`crate::PhsError::NotPassive`]).
pub trait ResistiveLaw: Send + Sync + Debug {
    /// Effort for a given flow and its derivative: `(φ(f), φ'(f))`.
    fn effort(&self, flow: f64, m: &[f64]) -> (f64, f64);
    /// Flow for a given effort and its derivative: `(φ⁻¹(e), (φ⁻¹)'(e))`, needed when the
    /// resistor ends up in conductance causality. The default inverts [`effort`](Self::effort)
    /// numerically with a bracketed Newton iteration (safe for the monotone laws of physics).
    fn flow(&self, effort: f64, m: &[f64]) -> (f64, f64) {
        invert_monotone(|f| self.effort(f, m), effort)
    }
    /// `Some(r)` when `e = r·f` with a constant `r` (linear resistance; no modulation).
    fn linear(&self) -> Option<f64> {
        None
    }
    /// True when `e = r·f` with a constant `r`, whether or not the law says which `r` through
    /// [`linear`](Self::linear) (an expression `0.1*f` is linear by its form, and its
    /// evaluation stays the expression's): what generated code (`phs generate`) may take as a
    /// constant slope.
    fn is_linear(&self) -> bool {
        self.linear().is_some()
    }
    /// Number of modulation inputs `m` (e.g. 1 for a damper whose damping is a signal).
    fn modulation_inputs(&self) -> usize {
        0
    }
    /// Names of the modulation inputs (default `m0`, `m1`, ...).
    fn modulation_name(&self, k: usize) -> String {
        format!("m{k}")
    }
    /// Checks the parameters (damping ≥ 0, no NaN, ...).
    fn validate(&self) -> Result<(), ParameterViolation> {
        Ok(())
    }
    /// A readable formula (e.g. `"e = 20·f"`).
    fn describe(&self) -> String {
        format!("{self:?}")
    }
}

/// Solves `φ(f) = e` for a monotone non-decreasing `φ` with `φ(0) = 0`: Newton steps kept
/// inside a bracket that is grown until it contains the root, bisection when Newton leaves it.
/// Returns `(f, df/de)`.
pub fn invert_monotone(phi: impl Fn(f64) -> (f64, f64), e: f64) -> (f64, f64) {
    if e == 0.0 {
        let (_, d) = phi(0.0);
        return (0.0, if d > 0.0 { 1.0 / d } else { f64::INFINITY });
    }
    let (mut lo, mut hi) = if e > 0.0 { (0.0, 1.0) } else { (-1.0, 0.0) };
    for _ in 0..200 {
        if e > 0.0 && phi(hi).0 < e {
            lo = hi;
            hi *= 2.0;
        } else if e < 0.0 && phi(lo).0 > e {
            hi = lo;
            lo *= 2.0;
        } else {
            break;
        }
    }
    let mut f = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (val, d) = phi(f);
        let r = val - e;
        if r.abs() <= 1e-15 * e.abs().max(1e-300) {
            break;
        }
        if r > 0.0 {
            hi = f;
        } else {
            lo = f;
        }
        let newton = if d > 0.0 { f - r / d } else { f64::NAN };
        f = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if hi - lo <= 4.0 * f64::EPSILON * f.abs() {
            break;
        }
    }
    let (_, d) = phi(f);
    (f, if d > 0.0 { 1.0 / d } else { f64::INFINITY })
}

/// A source profile `u(t)`.
pub trait TimeFunction: Send + Sync + Debug {
    /// The value at time `t` (s).
    fn value(&self, t: f64) -> f64;
    /// Checks the parameters (no NaN, duration > 0, sorted tables, ...).
    fn validate(&self) -> Result<(), ParameterViolation> {
        Ok(())
    }
    /// The function as a Rust expression of the `f64` variable `t`, computing what
    /// [`value`](Self::value) computes, for generated code (`phs generate`); `None` (the
    /// default) when it has none.
    fn source(&self) -> Option<String> {
        None
    }
}

/// A constant is a time function.
impl TimeFunction for f64 {
    fn value(&self, _t: f64) -> f64 {
        *self
    }
    fn source(&self) -> Option<String> {
        Some(rust_literal(*self))
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::finite("value", *self)
    }
}
