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
//! * any other law is probed along each coordinate ray, from 0 and from the initial state:
//!   `x = c ± 10ᵏ eᵢ` for `k = −6 … 16`, and an energy of several states (up to 16) also along
//!   the diagonals `c ± 10ᵏ (eᵢ ± eⱼ)` of each pair, where a coupling (`−x y`) falls. It is reported when `H` is `−∞` at a probe (a singular
//!   well met: `log|q − 2|` from 1.9), or keeps falling over the last decades without the fall
//!   slowing down (`H = −q²`, `H = q`, `H = −log q` are reported; `H = −q/(1 + |q|)`, bounded by
//!   −1, is not; nor is `½ k (q − 10⁹)²`, whose minimum the decades up to 10¹⁶ pass). The probe
//!   is a heuristic for laws given as code or expressions, with 2 × 23 points per ray and
//!   start: it errs towards silence (a well it does not meet passes), and the report names the
//!   witness point.

use super::{EnergyBlock, EnergyLaw, Phs};

/// A storage whose energy is not bounded below, with a witness.
#[derive(Debug, Clone, PartialEq)]
pub struct UnboundedEnergy {
    /// The storage element.
    pub element: String,
    /// Why, with a witness point (`H = −1e16 J at spring.q = 1e8`).
    pub reason: String,
}

const DECADES: i32 = 16;

/// Up to how many states an energy is also probed along each pair's diagonals (the number of
/// pairs grows with the square).
pub const DIAGONAL_PROBE_STATES: usize = 16;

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
            // the block's own slice (`initial_state` copies every state: once per block made a
            // 10⁵-spring chain's set-up quadratic, 4 s, and 10⁶ springs minutes)
            let x0 = &sys.initial[b.start..b.start + b.len];
            let zero = vec![0.0; b.len];
            let mut x = vec![0.0; b.len];
            let names: Vec<&str> = (0..b.len).map(|i| sys.states()[b.start + i].name.as_str()).collect();
            // each state's ray, then (for up to 16 states) the diagonals of each pair, e_i ± e_j:
            // a coupling term such as −x·y is unbounded only along a diagonal
            let pairs = if b.len <= DIAGONAL_PROBE_STATES { b.len } else { 0 };
            let mut directions: Vec<(usize, Option<(usize, f64)>)> = (0..b.len).map(|i| (i, None)).collect();
            for i in 0..pairs {
                for j in i + 1..pairs {
                    directions.push((i, Some((j, 1.0))));
                    directions.push((i, Some((j, -1.0))));
                }
            }
            // a periodic coordinate (a revolute joint's angle) is bounded along its ray by
            // continuity over one period, and sampling it at 10¹⁶ reads noise: not probed
            let periodic = |k: usize| h.period(k).is_some();
            // under holonomic constraints on the block's states, each probe is moved onto the
            // constraint set first (a probe that cannot be says nothing)
            let gs: Vec<&dyn crate::laws::Hamiltonian> = sys
                .constraints()
                .iter()
                .filter_map(|c| match &c.kind {
                    crate::constraint::ConstraintKind::Holonomic { states, function } if states.start == b.start => {
                        Some(&*function.0)
                    }
                    _ => None,
                })
                .collect();
            directions.retain(|&(i, other)| !periodic(i) && other.is_none_or(|(j, _)| !periodic(j)));
            for (i, other) in directions {
                for centre in [&zero[..], x0] {
                    if let Some(r) = falls_without_bound(0.0, |s| {
                        x.copy_from_slice(centre);
                        x[i] += s;
                        if let Some((j, sign)) = other {
                            x[j] += sign * s;
                        }
                        if !gs.is_empty() && !crate::constraint::project(&gs, &mut x) {
                            return f64::NAN;
                        }
                        h.energy(&x)
                    }) {
                        let at: Vec<String> = match other {
                            None => vec![format!("{} = {:e}", names[i], centre[i] + r.0)],
                            Some((j, sign)) => vec![
                                format!("{} = {:e}", names[i], centre[i] + r.0),
                                format!("{} = {:e}", names[j], centre[j] + sign * r.0),
                            ],
                        };
                        return found(format!("H = {:e} J at {}", r.1, at.join(", ")));
                    }
                }
            }
            None
        }
        EnergyLaw::Scalar(l) => {
            let name = &sys.states()[b.start].name;
            let x0 = sys.initial[b.start];
            [0.0, x0]
                .into_iter()
                .find_map(|c| falls_without_bound(c, |s| l.energy(s)))
                .and_then(|r| found(format!("H = {:e} J at {name} = {:e}", r.1, r.0)))
        }
    }
}

/// The smallest and the largest decade of the probe (`10ᵏ` from the centre).
const FROM_DECADE: i32 = -6;

/// Probes `h` along both rays from `centre`; returns the witness `(x, H(x))` of an unbounded
/// fall, or of `H = −∞`.
fn falls_without_bound(centre: f64, mut h: impl FnMut(f64) -> f64) -> Option<(f64, f64)> {
    let h0 = h(centre);
    for sign in [1.0, -1.0] {
        let points: Vec<f64> = (FROM_DECADE..=DECADES).map(|k| centre + sign * 10f64.powi(k)).collect();
        let v: Vec<f64> = points.iter().map(|&x| h(x)).collect();
        if let Some(k) = v.iter().position(|e| *e == f64::NEG_INFINITY) {
            return Some((points[k], v[k]));
        }
        let n = v.len();
        let (a, b, c, d) = (v[n - 4], v[n - 3], v[n - 2], v[n - 1]);
        if ![a, b, c, d].iter().all(|x| x.is_finite()) {
            // a law that overflows or is undefined far out says nothing either way
            continue;
        }
        let (d1, d2, d3) = (a - b, b - c, c - d);
        // falling over the last three decades, and not slowing down geometrically
        if d1 > 0.0 && d2 > 0.0 && d3 > 0.0 && d3 >= 0.5 * d2 && (d < h0 || !h0.is_finite()) {
            return Some((points[n - 1], d));
        }
    }
    None
}

/// `Q ⪰ 0` (column-major `n × n`, symmetric): Cholesky of `Q + δI` succeeds.
fn positive_semidefinite(q: &[f64], n: usize) -> bool {
    crate::linalg::semidefinite_in_place(&mut q.to_vec(), n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_find_unbounded_laws_and_spare_bounded_ones() {
        let from_0 = |h: fn(f64) -> f64| falls_without_bound(0.0, h);
        assert!(from_0(|q| -q * q).is_some());
        assert!(from_0(|q| q).is_some());
        assert!(from_0(|q| -q.ln()).is_some());
        assert!(from_0(|q| 0.5 * q * q).is_none());
        assert!(from_0(|q| q.powi(4) - q * q).is_none());
        assert!(from_0(|q| -q / (1.0 + q.abs())).is_none());
        assert!(from_0(|q| -(-q * q).exp()).is_none());
        assert!(from_0(|q| q.cosh().ln()).is_none());
        // a shifted quadratic is never negative: the decades pass its minimum
        assert!(from_0(|q| 0.5 * (q - 1e9) * (q - 1e9)).is_none());
        // a singular well met from the initial state
        let well = |q: f64| 0.5 * q * q + (q - 2.0).abs().ln();
        assert!(falls_without_bound(1.9, well).is_some());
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
