//! Is every storage's energy bounded below?
//!
//! Passivity is a statement about a storage function that is bounded below: `H(x(t)) −
//! H(x(0)) ≤ ∫ supply` says nothing when `H` can fall without bound (`H = −k q²`, `H = k q`,
//! a direct PHS with an indefinite `Q`), because such a system can deliver unlimited energy
//! while its ledger balances. [`Phs::unbounded_storages`] finds those storages:
//!
//! * a quadratic one-state law `H = k x²/2` is bounded below iff `k ≥ 0`;
//! * a quadratic block `H = xᵀQx/2` iff `Q ⪰ 0`, tested by a Cholesky factorization of
//!   `Q + δI` with `δ` a round-off multiple of `‖Q‖`;
//! * any other law is probed along each coordinate ray, `x = ±10ᵏ eᵢ` for `k = 0 … 8`: it is
//!   reported when `H` keeps falling over the last decades without the fall slowing down
//!   (`H = −q²`, `H = q`, `H = −log q` are reported; `H = −q/(1 + |q|)`, bounded by −1, is
//!   not). The probe is a heuristic for laws given as code or expressions; it errs towards
//!   silence, and the report names the witness point.

use super::{EnergyBlock, EnergyLaw, Phs};

/// A storage whose energy is not bounded below, with a witness.
#[derive(Debug, Clone, PartialEq)]
pub struct UnboundedEnergy {
    /// The storage element.
    pub element: String,
    /// Why, with a witness point (`H = −1e16 J at spring.q = 1e8`).
    pub reason: String,
}

const DECADES: i32 = 8;

impl Phs {
    /// The storages whose energy is not bounded below (see the module docs of `bounds`).
    pub fn unbounded_storages(&self) -> Vec<UnboundedEnergy> {
        self.energy_blocks().iter().filter_map(|b| unbounded(self, b)).collect()
    }
}

fn unbounded(sys: &Phs, b: &EnergyBlock) -> Option<UnboundedEnergy> {
    let found = |reason: String| Some(UnboundedEnergy { element: b.element.to_string(), reason });
    if let Some(k) = b.quadratic {
        return (k < 0.0).then(|| format!("H = {k}·x²/2 with a negative coefficient")).and_then(found);
    }
    match &b.law {
        EnergyLaw::Vector(h) => {
            if let Some(q) = h.quadratic() {
                return (!positive_semidefinite(&q, b.len))
                    .then(|| "H = xᵀQx/2 with Q not positive semi-definite".to_owned())
                    .and_then(found);
            }
            let mut x = vec![0.0; b.len];
            for i in 0..b.len {
                let name = &sys.states()[b.start + i].name;
                if let Some(r) = falls_without_bound(|s| {
                    x.fill(0.0);
                    x[i] = s;
                    h.energy(&x)
                }) {
                    return found(format!("H = {:e} J at {name} = {:e}", r.1, r.0));
                }
            }
            None
        }
        EnergyLaw::Scalar(l) => {
            let name = &sys.states()[b.start].name;
            falls_without_bound(|s| l.energy(s)).and_then(|r| found(format!("H = {:e} J at {name} = {:e}", r.1, r.0)))
        }
    }
}

/// Probes `h` along both rays from 0; returns the witness `(x, H(x))` of an unbounded fall.
fn falls_without_bound(mut h: impl FnMut(f64) -> f64) -> Option<(f64, f64)> {
    for sign in [1.0, -1.0] {
        let v: Vec<f64> = (0..=DECADES).map(|k| h(sign * 10f64.powi(k))).collect();
        let n = v.len();
        let (a, b, c, d) = (v[n - 4], v[n - 3], v[n - 2], v[n - 1]);
        if ![a, b, c, d].iter().all(|x| x.is_finite()) {
            // a law that overflows or is undefined far out says nothing either way
            continue;
        }
        let (d1, d2, d3) = (a - b, b - c, c - d);
        // falling over the last three decades, and not slowing down geometrically
        if d1 > 0.0 && d2 > 0.0 && d3 > 0.0 && d3 >= 0.5 * d2 && d < v[0] {
            return Some((sign * 10f64.powi(DECADES), d));
        }
    }
    None
}

/// `Q ⪰ 0` (column-major `n × n`, symmetric): Cholesky of `Q + δI` succeeds.
fn positive_semidefinite(q: &[f64], n: usize) -> bool {
    let norm = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if norm == 0.0 {
        return true;
    }
    let delta = 1e-12 * norm * n as f64;
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let mut d = q[j + j * n] + delta - (0..j).map(|k| l[j + k * n] * l[j + k * n]).sum::<f64>();
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        d = d.sqrt();
        l[j + j * n] = d;
        for i in j + 1..n {
            let s = q[i + j * n] - (0..j).map(|k| l[i + k * n] * l[j + k * n]).sum::<f64>();
            l[i + j * n] = s / d;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_find_unbounded_laws_and_spare_bounded_ones() {
        assert!(falls_without_bound(|q| -q * q).is_some());
        assert!(falls_without_bound(|q| q).is_some());
        assert!(falls_without_bound(|q| -q.ln()).is_some());
        assert!(falls_without_bound(|q| 0.5 * q * q).is_none());
        assert!(falls_without_bound(|q| q.powi(4) - q * q).is_none());
        assert!(falls_without_bound(|q| -q / (1.0 + q.abs())).is_none());
        assert!(falls_without_bound(|q| -(-q * q).exp()).is_none());
        assert!(falls_without_bound(|q| q.cosh().ln()).is_none());
    }

    #[test]
    fn psd_test() {
        assert!(positive_semidefinite(&[2.0, 0.0, 0.0, 1.0], 2));
        assert!(positive_semidefinite(&[1.0, 1.0, 1.0, 1.0], 2)); // singular, still ⪰ 0
        assert!(!positive_semidefinite(&[1.0, 2.0, 2.0, 1.0], 2)); // eigenvalues 3, −1
        assert!(!positive_semidefinite(&[1.0, 0.0, 0.0, -1e-3], 2));
        assert!(positive_semidefinite(&[0.0; 4], 2));
    }
}
