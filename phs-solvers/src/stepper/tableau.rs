//! Butcher tableaux of the Runge–Kutta family: Gauss–Legendre collocation (2 and 3 stages),
//! the explicit RK4 and Euler (strictly lower-triangular `A`), and the one stage
//! (`A = [½]`) that the discrete gradient and the midpoint rule solve for.

use crate::method::Method;

/// `s` stages: `A` (`s × s`, row-major), weights `b`, nodes `c`.
#[derive(Debug, Clone)]
pub(crate) struct Tableau {
    pub s: usize,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
}

impl Tableau {
    pub fn for_method(m: Method) -> Self {
        let r3 = 3f64.sqrt();
        let r15 = 15f64.sqrt();
        match m {
            Method::Gauss2 => Tableau {
                s: 2,
                a: vec![0.25, 0.25 - r3 / 6.0, 0.25 + r3 / 6.0, 0.25],
                b: vec![0.5, 0.5],
                c: vec![0.5 - r3 / 6.0, 0.5 + r3 / 6.0],
            },
            Method::Gauss3 => Tableau {
                s: 3,
                a: vec![
                    5.0 / 36.0,
                    2.0 / 9.0 - r15 / 15.0,
                    5.0 / 36.0 - r15 / 30.0,
                    5.0 / 36.0 + r15 / 24.0,
                    2.0 / 9.0,
                    5.0 / 36.0 - r15 / 24.0,
                    5.0 / 36.0 + r15 / 30.0,
                    2.0 / 9.0 + r15 / 15.0,
                    5.0 / 36.0,
                ],
                b: vec![5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0],
                c: vec![0.5 - r15 / 10.0, 0.5, 0.5 + r15 / 10.0],
            },
            Method::Rk4 => Tableau {
                s: 4,
                #[rustfmt::skip]
                a: vec![
                    0.0, 0.0, 0.0, 0.0,
                    0.5, 0.0, 0.0, 0.0,
                    0.0, 0.5, 0.0, 0.0,
                    0.0, 0.0, 1.0, 0.0,
                ],
                b: vec![1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
                c: vec![0.0, 0.5, 0.5, 1.0],
            },
            Method::Euler => Tableau { s: 1, a: vec![0.0], b: vec![1.0], c: vec![0.0] },
            // the composition's sub-steps are discrete-gradient steps
            Method::DiscreteGradient | Method::DiscreteGradient4 | Method::Midpoint => {
                Tableau { s: 1, a: vec![0.5], b: vec![1.0], c: vec![0.5] }
            }
        }
    }

    /// `aᵢⱼ`.
    pub fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.s + j]
    }

    /// True when `A` is strictly lower triangular (each stage from the earlier ones).
    pub fn is_explicit(&self) -> bool {
        (0..self.s).all(|i| (i..self.s).all(|j| self.a(i, j) == 0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::Tableau;
    use crate::method::Method;

    #[test]
    fn tableaux_are_consistent() {
        for m in Method::ALL {
            let t = Tableau::for_method(m);
            assert_eq!(t.a.len(), t.s * t.s, "{m}");
            // Σ bᵢ = 1 and cᵢ = Σⱼ aᵢⱼ (row sums), for every method
            assert!((t.b.iter().sum::<f64>() - 1.0).abs() < 1e-15, "{m}");
            for i in 0..t.s {
                let row: f64 = (0..t.s).map(|j| t.a(i, j)).sum();
                assert!((row - t.c[i]).abs() < 1e-15, "{m}: row {i}");
            }
            assert_eq!(t.is_explicit(), matches!(m, Method::Rk4 | Method::Euler), "{m}");
        }
    }
}
