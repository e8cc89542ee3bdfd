//! The nonlinear pendulum's exact period, and a period read off a trace: what the Cartesian
//! pendulum's tests and the book's table compare.

/// The complete elliptic integral of the first kind `K(m)` (parameter `m = k²`), by the
/// arithmetic–geometric mean: `K = π / (2 AGM(1, √(1 − m)))`.
pub fn elliptic_k(m: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    for _ in 0..40 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// The period of a pendulum of length `l` in gravity `g` released at rest from `theta0` (rad,
/// from the downward vertical): `4 √(l/g) K(sin²(θ₀/2))`.
pub fn pendulum_period(l: f64, g: f64, theta0: f64) -> f64 {
    4.0 * (l / g).sqrt() * elliptic_k((0.5 * theta0).sin().powi(2))
}

/// The mean spacing of the times where `x` falls through zero, each found on the cubic Hermite
/// interpolant of the nodes with the rates `v` (its error, O(dt⁴), is far below a second-order
/// method's); `None` with fewer than two crossings.
pub fn crossing_period(t: &[f64], x: &[f64], v: &[f64]) -> Option<f64> {
    let mut crossings = Vec::new();
    for i in 0..t.len().saturating_sub(1) {
        if x[i] > 0.0 && x[i + 1] <= 0.0 {
            let h = t[i + 1] - t[i];
            let p = |s: f64| {
                (2.0 * s.powi(3) - 3.0 * s * s + 1.0) * x[i]
                    + (s.powi(3) - 2.0 * s * s + s) * h * v[i]
                    + (-2.0 * s.powi(3) + 3.0 * s * s) * x[i + 1]
                    + (s.powi(3) - s * s) * h * v[i + 1]
            };
            let (mut a, mut b) = (0.0, 1.0);
            for _ in 0..60 {
                let c = 0.5 * (a + b);
                if p(a) * p(c) <= 0.0 { b = c } else { a = c }
            }
            crossings.push(t[i] + a * h);
        }
    }
    match (crossings.first(), crossings.last()) {
        (Some(a), Some(b)) if crossings.len() >= 2 => Some((b - a) / (crossings.len() - 1) as f64),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_small_swing_period_is_two_pi_root_l_over_g_and_k_is_the_tabulated_value() {
        assert!((elliptic_k(0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // K(1/2) = 1.854074677301372 (Abramowitz and Stegun, table 17.1)
        assert!((elliptic_k(0.5) - 1.854_074_677_301_372).abs() < 1e-14);
        let small = pendulum_period(1.0, 9.81, 1e-6);
        assert!((small - 2.0 * std::f64::consts::PI * (1.0f64 / 9.81).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_sine_crosses_zero_once_a_period() {
        let t: Vec<f64> = (0..2001).map(|k| k as f64 * 1e-2).collect();
        let x: Vec<f64> = t.iter().map(|s| (2.0 * s + 0.3).cos()).collect();
        let v: Vec<f64> = t.iter().map(|s| -2.0 * (2.0 * s + 0.3).sin()).collect();
        let p = crossing_period(&t, &x, &v).unwrap();
        assert!((p - std::f64::consts::PI).abs() < 1e-8, "{p}");
    }
}
