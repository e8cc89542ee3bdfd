//! The integrators and their names.

use std::fmt;
use std::str::FromStr;

use crate::error::SolverError;

/// An integration method.
///
/// | name | method | order | energy balance |
/// |---|---|---|---|
/// | `discrete-gradient` | discrete gradient (default) | 2 | exact for any `H` |
/// | `midpoint` | implicit midpoint | 2 | exact for quadratic `H` |
/// | `gauss2` | Gauss–Legendre collocation, 2 stages | 4 | quadrature balance exact; exact `ΔH` for quadratic `H` |
/// | `gauss3` | Gauss–Legendre collocation, 3 stages | 6 | as `gauss2` |
/// | `rk4` | classical explicit Runge–Kutta (reference) | 4 | none: drifts |
/// | `euler` | explicit Euler (reference) | 1 | none: creates energy |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// Discrete gradient with the choice of gradient given by [`GradientKind`].
    #[default]
    DiscreteGradient,
    /// Implicit midpoint rule.
    Midpoint,
    /// 2-stage Gauss–Legendre.
    Gauss2,
    /// 3-stage Gauss–Legendre.
    Gauss3,
    /// Classical RK4.
    Rk4,
    /// Explicit Euler.
    Euler,
}

impl Method {
    /// Every method, in the order of the table above.
    pub const ALL: [Method; 6] =
        [Method::DiscreteGradient, Method::Midpoint, Method::Gauss2, Method::Gauss3, Method::Rk4, Method::Euler];

    /// The name used by the CLI, model files and examples.
    pub fn name(self) -> &'static str {
        match self {
            Method::DiscreteGradient => "discrete-gradient",
            Method::Midpoint => "midpoint",
            Method::Gauss2 => "gauss2",
            Method::Gauss3 => "gauss3",
            Method::Rk4 => "rk4",
            Method::Euler => "euler",
        }
    }

    /// The classical order of accuracy on smooth problems.
    pub fn order(self) -> u32 {
        match self {
            Method::DiscreteGradient | Method::Midpoint => 2,
            Method::Gauss2 | Method::Rk4 => 4,
            Method::Gauss3 => 6,
            Method::Euler => 1,
        }
    }

    /// True for the implicit, structure-preserving methods.
    pub fn is_implicit(self) -> bool {
        !matches!(self, Method::Rk4 | Method::Euler)
    }

    /// True when the method keeps the per-step energy balance `ΔH + D − S = 0` exactly (to
    /// round-off) for a system whose energies are all quadratic (`quadratic = true`) or not.
    pub fn keeps_balance(self, quadratic: bool) -> bool {
        match self {
            Method::DiscreteGradient => true,
            Method::Midpoint | Method::Gauss2 | Method::Gauss3 => quadratic,
            Method::Rk4 | Method::Euler => false,
        }
    }
}

pub(crate) fn serialize_name<S: serde::Serializer>(m: &Method, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(m.name())
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = SolverError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| SolverError::UnknownIntegrator { name: s.to_owned() })
    }
}

/// Which discrete gradient `∇̄H(x, x')` the discrete-gradient method uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum GradientKind {
    /// Per storage element: `Q x̄` for quadratic energies (implicit midpoint), the exact
    /// quotient `(H(x') − H(x))/(x' − x)` for one-state storages, Gonzalez for the rest.
    #[default]
    Auto,
    /// Gonzalez's midpoint discrete gradient for every element (the quotient for one-state ones).
    Gonzalez,
}
