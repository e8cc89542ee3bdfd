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
//!   the diagonals `c ± 10ᵏ (eᵢ ± eⱼ)` of each pair, where a coupling (`−x y`) falls, and the
//!   eigenvectors of `∇²H(c)` with a negative eigenvalue (`½x² + 11xy + 50y²` falls only along
//!   x ≈ −11y). It is reported when `H` is `−∞` at a probe (a singular
//!   well met: `log|q − 2|` from 1.9), or keeps falling over the last decades without the fall
//!   slowing down (`H = −q²`, `H = q`, `H = −log q` are reported; `H = −q/(1 + |q|)`, bounded by
//!   −1, is not; nor is `½ k (q − 10⁹)²`, whose minimum the decades up to 10¹⁶ pass). Between
//!   two probes a pole may hide (`1/q` from −0.5): the lowest probe's neighbours are searched by
//!   golden sections, and a best value that falls faster than a smooth minimum's would (or is
//!   `−∞`) is reported. The probe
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
            // each state's ray, then (for up to 16 states) the diagonals of each pair, e_i ± e_j
            // (a coupling term such as −x·y is unbounded only along a diagonal), and the
            // directions where ∇²H curves down at the centre (`½x² + 11xy + 50y²` falls only
            // along x ≈ −11y, which no ray or diagonal meets)
            let small = b.len <= DIAGONAL_PROBE_STATES;
            let mut directions: Vec<Direction> = (0..b.len).map(Direction::Axis).collect();
            if small {
                for i in 0..b.len {
                    for j in i + 1..b.len {
                        directions.extend([Direction::Diagonal(i, j, 1.0), Direction::Diagonal(i, j, -1.0)]);
                    }
                }
            }
            for centre in [&zero[..], x0] {
                let mut along = directions.clone();
                if small {
                    along.extend(curving_down(&**h, centre));
                }
                for (d, comps) in along.iter().map(|d| (d, d.components())) {
                    if comps.iter().any(|&(k, _)| periodic(k)) {
                        continue;
                    }
                    // how far the probe got from the centre: a constraint's projection may
                    // bring a far probe back (the rods of a pendulum), and then no decade
                    // says anything about far away; nor is a pole sought between projections
                    let at = |s: f64, x: &mut [f64]| {
                        x.copy_from_slice(centre);
                        for &(k, c) in &comps {
                            x[k] += s * c;
                        }
                        gs.is_empty() || crate::constraint::project(&gs, x)
                    };
                    let probe = |s: f64| {
                        if !at(s, &mut x) {
                            return (f64::NAN, 0.0);
                        }
                        let reach = x.iter().zip(centre).fold(0.0f64, |m, (a, c)| m.max((a - c).abs()));
                        (h.energy(&x), reach)
                    };
                    if let Some(r) = probe_rays(0.0, probe, gs.is_empty()) {
                        // the witness where the probe evaluated it: moved onto the constraints
                        let mut w = vec![0.0; b.len];
                        at(r.0, &mut w);
                        let shown: Vec<String> = (0..b.len)
                            .filter(|&k| w[k] != centre[k])
                            .map(|k| format!("{} = {:e}", names[k], w[k]))
                            .collect();
                        let why =
                            if matches!(d, Direction::Dense(_)) { ", along a direction where ∇²H < 0" } else { "" };
                        return found(format!("H = {:e} J at {}{why}", r.1, shown.join(", ")));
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

/// A direction the probe looks along, by its nonzero components.
#[derive(Debug, Clone)]
enum Direction {
    /// `e_i`.
    Axis(usize),
    /// `e_i ± e_j`.
    Diagonal(usize, usize, f64),
    /// A unit vector of the block (an eigenvector of `∇²H`).
    Dense(Vec<f64>),
}

impl Direction {
    fn components(&self) -> Vec<(usize, f64)> {
        match self {
            Direction::Axis(i) => vec![(*i, 1.0)],
            Direction::Diagonal(i, j, sign) => vec![(*i, 1.0), (*j, *sign)],
            Direction::Dense(d) => d.iter().copied().enumerate().filter(|(_, c)| *c != 0.0).collect(),
        }
    }
}

/// The eigenvectors of `∇²H(centre)` whose eigenvalue is negative (beyond round-off of the
/// largest): where `H` curves down.
fn curving_down(h: &dyn crate::laws::Hamiltonian, centre: &[f64]) -> Vec<Direction> {
    let n = centre.len();
    let mut hess = vec![0.0; n * n];
    h.hessian(centre, &mut hess);
    if !hess.iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    let (values, vectors) = symmetric_eigen(hess, n);
    let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (0..n)
        .filter(|&k| values[k] < -1e-9 * largest)
        .map(|k| {
            Direction::Dense(
                vectors[k * n..(k + 1) * n].iter().map(|&c| if c.abs() > 1e-12 { c } else { 0.0 }).collect(),
            )
        })
        .collect()
}

/// The smallest and the largest decade of the probe (`10ᵏ` from the centre).
const FROM_DECADE: i32 = -6;

/// Probes `h` along both rays from `centre`; returns the witness `(x, H(x))` of an unbounded
/// fall, or of `H = −∞`.
fn falls_without_bound(centre: f64, mut h: impl FnMut(f64) -> f64) -> Option<(f64, f64)> {
    probe_rays(centre, |x| (h(x), (x - centre).abs()), true)
}

/// [`falls_without_bound`] for a probe `h(x) = (H, reach)` that also says how far from the
/// centre the point it evaluated is: the decades' test needs the last four to reach ever
/// farther. `poles`: search between probes for a pole.
fn probe_rays(centre: f64, mut h: impl FnMut(f64) -> (f64, f64), poles: bool) -> Option<(f64, f64)> {
    let h0 = h(centre).0;
    for sign in [1.0, -1.0] {
        let points: Vec<f64> = (FROM_DECADE..=DECADES).map(|k| centre + sign * 10f64.powi(k)).collect();
        let (v, reach): (Vec<f64>, Vec<f64>) = points.iter().map(|&x| h(x)).unzip();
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
        // falling over the last three decades, and not slowing down geometrically; by more
        // than round-off of the values (a law projected onto a constraint from 10¹⁶ lands at
        // its minimum, give or take its last digits)
        let fall = FALL * (d.abs() + if h0.is_finite() { h0.abs() } else { 0.0 });
        let farther = (n - 4..n - 1).all(|k| reach[k + 1] >= 2.0 * reach[k]);
        if farther && d1 > fall && d2 > fall && d3 > fall && d3 >= 0.5 * d2 && (d < h0 || !h0.is_finite()) {
            return Some((points[n - 1], d));
        }
        // a pole between two probes (`1/q` from −0.5, `log|q|`): the lowest probe's
        // neighbours bracket it; within POLE_REACH of the centre (farther out the decades'
        // test holds, and a law evaluated there, or projected onto a constraint from there,
        // reads round-off)
        let lowest = (0..n).filter(|&k| v[k].is_finite()).min_by(|&i, &j| v[i].total_cmp(&v[j]));
        let near = |k: usize| k + 1 < n && 10f64.powi(FROM_DECADE + k as i32 + 1) <= POLE_REACH;
        if let Some(k) = lowest.filter(|&k| poles && (v[k] < h0 || h0.is_nan()) && near(k)) {
            let inner = if k == 0 { centre } else { points[k - 1] };
            if let Some(w) = falls_into_pole(inner, points[k + 1], &mut |x| h(x).0) {
                return Some(w);
            }
        }
    }
    None
}

/// A fall counts when it is more than this fraction of the values' magnitude.
const FALL: f64 = 1e-9;

/// How far from the centre a pole is searched for.
const POLE_REACH: f64 = 1e4;

/// Golden-section steps of the search for a pole.
const POLE_STEPS: usize = 90;

/// Searches `[a, b]` for the lowest `h` by golden sections; returns the witness `(x, H(x))`
/// when `H` is `−∞` there, or when the falls of the best value as the bracket shrinks do not
/// slow down: at a smooth minimum they shrink with the square of the bracket (by 0.38 a
/// section), towards a pole they grow (`1/q`) or stay (`log|q|`). Undefined values count as
/// high: they say nothing.
fn falls_into_pole(a: f64, b: f64, h: &mut impl FnMut(f64) -> f64) -> Option<(f64, f64)> {
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut at = |x: f64| {
        let e = h(x);
        if e.is_nan() { f64::INFINITY } else { e }
    };
    const G: f64 = 0.381_966_011_250_105_1;
    let (mut c, mut d) = (a + G * (b - a), b - G * (b - a));
    let (mut fc, mut fd) = (at(c), at(d));
    let mut best = Vec::with_capacity(POLE_STEPS);
    for _ in 0..POLE_STEPS {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = a + G * (b - a);
            fc = at(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = b - G * (b - a);
            fd = at(d);
        }
        let (x, e) = if fc < fd { (c, fc) } else { (d, fd) };
        if e == f64::NEG_INFINITY {
            return Some((x, e));
        }
        best.push((x, e));
        if c >= d || !(a < c && d < b) {
            // the bracket is down to round-off
            break;
        }
    }
    // the best value every five sections (the bracket shrinks tenfold), over the last four:
    // a section's best may be the last one's
    let n = best.len();
    if n < 16 {
        return None;
    }
    let e: Vec<f64> = [15, 10, 5, 0].iter().map(|k| best[n - 1 - k].1).collect();
    let (d1, d2, d3) = (e[0] - e[1], e[1] - e[2], e[2] - e[3]);
    let fall = FALL * (e[0].abs() + e[3].abs());
    (d1 > fall && d2 > fall && d3 > fall && d3 >= 0.5 * d2 && d2 >= 0.5 * d1).then_some(best[n - 1])
}

/// The eigenvalues and unit eigenvectors (column after column) of the symmetric `n × n`
/// matrix `a` (column-major), by cyclic Jacobi rotations: for the small Hessians the probe
/// looks along (at most [`DIAGONAL_PROBE_STATES`] states), without starting faer's thread pool.
fn symmetric_eigen(mut a: Vec<f64>, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i + n * i] = 1.0;
    }
    for _ in 0..64 {
        let total: f64 = a.iter().map(|x| x * x).sum();
        let off: f64 = (0..n).flat_map(|j| (0..j).map(move |i| (i, j))).map(|(i, j)| a[i + n * j].powi(2)).sum();
        if off <= 1e-30 * total {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p + n * q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q + n * q] - a[p + n * p]) / (2.0 * apq);
                let t = if theta == 0.0 { 1.0 } else { theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt()) };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (kp, kq) = (a[k + n * p], a[k + n * q]);
                    a[k + n * p] = c * kp - s * kq;
                    a[k + n * q] = s * kp + c * kq;
                }
                for k in 0..n {
                    let (pk, qk) = (a[p + n * k], a[q + n * k]);
                    a[p + n * k] = c * pk - s * qk;
                    a[q + n * k] = s * pk + c * qk;
                }
                for k in 0..n {
                    let (kp, kq) = (v[k + n * p], v[k + n * q]);
                    v[k + n * p] = c * kp - s * kq;
                    v[k + n * q] = s * kp + c * kq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i + n * i]).collect(), v)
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
        // poles between two probes: from either side, from the centre, a logarithmic one
        assert!(falls_without_bound(-0.5, |q| 1.0 / q).is_some());
        assert!(falls_without_bound(0.5, |q| 1.0 / q).is_some());
        assert!(from_0(|q| 1.0 / q).is_some());
        assert!(falls_without_bound(3.0, |q| (q - 0.3).abs().ln()).is_some());
        assert!(falls_without_bound(1.0, |q| -1.0 / (q - 7.0).powi(2)).is_some());
        // a smooth well away from the centre, a kink, a narrow bounded well: no pole
        assert!(falls_without_bound(-0.5, |q| 0.5 * (q - 0.3) * (q - 0.3)).is_none());
        assert!(falls_without_bound(-0.5, |q| (q - 0.3).abs()).is_none());
        assert!(falls_without_bound(-0.5, |q| -1.0 / (1.0 + 1e6 * (q - 0.3).powi(2)) + q * q).is_none());
        assert!(from_0(|q| (q - 0.3).abs().sqrt() - 10.0).is_none());
        // round-off far out is no fall: a bounded law that settles to its last digits there
        let settles = |q: f64| 20.0 - 10.0 / (1.0 + q.abs()) + 1e-14 * (q.abs().log10() * 7.0).sin();
        assert!(from_0(settles).is_none());
        let noisy_floor = |q: f64| if q.abs() > 1e10 { 4.5e-3 - 1e-17 * q.abs().log10() } else { 1.0 + q * q };
        assert!(from_0(noisy_floor).is_none());
    }

    #[test]
    fn jacobi_finds_the_direction_a_coupling_falls_along() {
        let (values, vectors) = symmetric_eigen(vec![1.0, 11.0, 11.0, 100.0], 2);
        let a = [[1.0, 11.0], [11.0, 100.0]];
        for k in 0..2 {
            let d = &vectors[2 * k..2 * k + 2];
            for i in 0..2 {
                let ad = a[i][0] * d[0] + a[i][1] * d[1];
                assert!((ad - values[k] * d[i]).abs() < 1e-12, "{values:?} {vectors:?}");
            }
        }
        let negative = values.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((negative - (101.0 - (99.0f64 * 99.0 + 484.0).sqrt()) / 2.0).abs() < 1e-12, "{values:?}");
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
