//! The integrators, the discrete gradients and the signal modes, and their names.
//!
//! These names are the one definition the `phs` command, model files (`[simulation]`, a
//! block's `mode`) and the examples parse with: [`FromStr`] accepts exactly the names in
//! [`Method::NAMES`], [`GradientKind::NAMES`] and [`SignalMode::NAMES`](crate::SignalMode::NAMES), [`fmt::Display`]
//! writes them back, and an unknown name is an error that lists them (callers add a "did you
//! mean" from the same list).

use std::fmt;
use std::str::FromStr;

use crate::error::SolverError;

/// An integration method.
///
/// | name | method | order | energy balance |
/// |---|---|---|---|
/// | `discrete-gradient` | discrete gradient (default) | 2 | exact for any `H` |
/// | `discrete-gradient4` | three discrete-gradient sub-steps (Yoshida's triple jump) | 4 | exact for any `H` |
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
    /// The symmetric composition of three discrete-gradient steps `γ₁h, γ₂h, γ₁h` (Yoshida's
    /// triple jump, `γ₁ = 1/(2 − 2^⅓)`, `γ₂ = 1 − 2γ₁ < 0`): fourth order, the per-step balance
    /// exact like the discrete gradient's (the sum of three exact balances). The middle
    /// sub-step runs backwards in time, where dampers return energy: the step's dissipation is
    /// fourth-order accurate and non-negative except by round-off-sized amounts where it
    /// vanishes, and the method is for oscillatory, mildly damped problems. Keep `h λ < 1` for
    /// every damping rate `λ` (`b/m` for a mass on a damper, `1/(RC)` for a capacitor on a
    /// resistor): a decaying mode with `h λ` between 1.13 and 1.20 is amplified by the backward
    /// sub-step, and the simulation stops with
    /// [`SolverError::DampingAmplified`](crate::SolverError::DampingAmplified) after ten steps in
    /// a row whose dampers returned energy.
    DiscreteGradient4,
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
    pub const ALL: [Method; 7] = [
        Method::DiscreteGradient,
        Method::DiscreteGradient4,
        Method::Midpoint,
        Method::Gauss2,
        Method::Gauss3,
        Method::Rk4,
        Method::Euler,
    ];

    /// The names [`FromStr`] accepts, in the order of [`Method::ALL`].
    pub const NAMES: [&'static str; 7] =
        ["discrete-gradient", "discrete-gradient4", "midpoint", "gauss2", "gauss3", "rk4", "euler"];

    /// The name used by the CLI, model files and examples (one of [`Method::NAMES`]).
    pub fn name(self) -> &'static str {
        let i = match self {
            Method::DiscreteGradient => 0,
            Method::DiscreteGradient4 => 1,
            Method::Midpoint => 2,
            Method::Gauss2 => 3,
            Method::Gauss3 => 4,
            Method::Rk4 => 5,
            Method::Euler => 6,
        };
        Self::NAMES[i]
    }

    /// The classical order of accuracy on smooth problems.
    pub fn order(self) -> u32 {
        match self {
            Method::DiscreteGradient | Method::Midpoint => 2,
            Method::DiscreteGradient4 | Method::Gauss2 | Method::Rk4 => 4,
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
            Method::DiscreteGradient | Method::DiscreteGradient4 => true,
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
    /// One of [`Method::NAMES`]; anything else is [`SolverError::UnknownIntegrator`], whose
    /// message lists them.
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

impl GradientKind {
    /// Every kind, in the order of [`GradientKind::NAMES`].
    pub const ALL: [GradientKind; 2] = [GradientKind::Auto, GradientKind::Gonzalez];

    /// The names [`FromStr`] accepts.
    pub const NAMES: [&'static str; 2] = ["auto", "gonzalez"];

    /// Its name (one of [`GradientKind::NAMES`]).
    pub fn name(self) -> &'static str {
        match self {
            GradientKind::Auto => Self::NAMES[0],
            GradientKind::Gonzalez => Self::NAMES[1],
        }
    }
}

impl fmt::Display for GradientKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for GradientKind {
    type Err = SolverError;
    /// One of [`GradientKind::NAMES`]; anything else is [`SolverError::UnknownGradient`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        GradientKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| SolverError::UnknownGradient { name: s.to_owned() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SignalMode;

    /// Every name parses to the value that prints it, and nothing else parses.
    #[test]
    fn names_round_trip() {
        for m in Method::ALL {
            assert_eq!(m.to_string().parse::<Method>(), Ok(m));
        }
        assert_eq!(Method::ALL.map(Method::name), Method::NAMES);
        for k in GradientKind::ALL {
            assert_eq!(k.to_string().parse::<GradientKind>(), Ok(k));
        }
        assert_eq!(GradientKind::ALL.map(GradientKind::name), GradientKind::NAMES);
        for n in SignalMode::NAMES {
            assert_eq!(n.parse::<SignalMode>().map(SignalMode::name), Ok(n));
        }
        assert_eq!("sampled".parse::<SignalMode>().map(SignalMode::rate), Ok(Some(SignalMode::DEFAULT_RATE)));
        for bad in ["", "Euler", "rk45", "discrete_gradient", "sample"] {
            assert!(bad.parse::<Method>().is_err() && bad.parse::<SignalMode>().is_err());
        }
    }

    /// The errors list the accepted names.
    #[test]
    fn errors_list_the_names() {
        let e = "rk45".parse::<Method>().unwrap_err().to_string();
        assert!(Method::NAMES.iter().all(|n| e.contains(n)), "{e}");
        let e = "fast".parse::<SignalMode>().unwrap_err().to_string();
        assert!(e.contains("'fast'") && e.contains("continuous, sampled"), "{e}");
        let e = "exact".parse::<GradientKind>().unwrap_err().to_string();
        assert!(e.contains("'exact'") && e.contains("auto, gonzalez"), "{e}");
    }
}
