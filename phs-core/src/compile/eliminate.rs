//! Solving a multiplier out of the equations, where that is exact ([`ConstraintMode::Eliminate`](super::ConstraintMode)).
//!
//! The multiplier `u_j` of a storage in derivative causality enters the rates as `b u_j` and
//! its constraint is `bᵀ z = 0` (its output). When every state that `b` touches is a linear
//! one-port storage (`zᵢ = kᵢ xᵢ`), `b` is constant, and no damper's input reads `u_j`, the
//! constraint's derivative `bᵀ K ẋ = 0` gives `u_j` in closed form:
//!
//! ```text
//! u_j = −bᵀ K (A z + B u)|_{u_j = 0} / (bᵀ K b)
//! ```
//!
//! which, substituted, leaves the rates `P (A z + B u)` with `P = I − b (Kb)ᵀ/(bᵀKb)`. The
//! structure is then written with the co-energy projected too, `z → Pᵀ z` (equal on the
//! constraint, where `bᵀz = 0`): `ẋ = P (J − R) Pᵀ z + P B u`, skew and ⪰ 0 parts kept, so the
//! compiled system is again a PHS, an ODE whose flow keeps `bᵀ K x` constant for any state:
//! from a consistent start the constraint holds at every step of every method, to round-off,
//! and the trajectories are the hand-merged model's (two capacitors in parallel
//! behave as one of capacitance `C₁ + C₂`; two rigidly joined masses as one of mass `m₁ + m₂`,
//! through a gear as one of `J₁ + n² J₂`). Each storage keeps its own state and energy, so the
//! ledger still books each by name.

use super::expr::{Known, LinComb, Rows, Term};
use crate::system::EnergyBlock;

/// Solves the multiplier inputs `js` out of `rows` (`[ẋ (n) | w (nr) | y (ni)]`) where that is
/// exact, one after the other; returns those it solved out. Which can be is decided on the rows
/// as compiled; the multipliers' own outputs (their constraints) are kept as compiled, so that
/// each reads as written and is checked at the start as the kept constraint would be.
///
/// Each comes with its value, `u_j = −(Kb)ᵀ ẋ|_{u_j = 0}/(bᵀKb)` in terms of the remaining
/// knowns: the measurements that read the multiplier (a probe of the current into a capacitor
/// in parallel) are given it by [`substitute`].
pub(super) fn eliminate_all(
    rows: &mut Rows,
    energy: &[EnergyBlock],
    n: usize,
    nr: usize,
    js: &[usize],
) -> Vec<(usize, LinComb)> {
    let eligible: Vec<usize> =
        js.iter().copied().filter(|&j| solve_out(rows, energy, n, nr, j, None).is_some()).collect();
    let outputs: Vec<usize> = js.iter().map(|&j| n + nr + j).collect();
    let mut out: Vec<(usize, LinComb)> = Vec::new();
    for j in eligible {
        if let Some(value) = solve_out(rows, energy, n, nr, j, Some(&outputs)) {
            // an earlier multiplier's value may read this one: substitute it there too
            for (_, v) in &mut out {
                substitute(v, j, &value);
            }
            out.push((j, value));
        }
    }
    out
}

/// `row` with the multiplier input `j` replaced by its `value`.
pub(super) fn substitute(row: &mut LinComb, j: usize, value: &LinComb) {
    let u = Known::U(j as u32);
    let mut c = Vec::new();
    row.terms.retain(|t| {
        if t.var == u {
            c.push((t.coef, t.factors.clone()));
            false
        } else {
            true
        }
    });
    for (coef, factors) in c {
        row.add_scaled_factors(value, coef, &factors);
    }
    row.normalize();
}

/// Solves the multiplier input `j` out of `rows`, if it can be: returns its value, or `None`
/// when it cannot be. With `keep = None` only checks (on the rows as compiled: its output must
/// be `bᵀ z`); with `Some(rows)` solves it out, leaving those rows (the multipliers' outputs)
/// as they are.
fn solve_out(
    rows: &mut Rows,
    energy: &[EnergyBlock],
    n: usize,
    nr: usize,
    j: usize,
    keep: Option<&[usize]>,
) -> Option<LinComb> {
    let u = Known::U(j as u32);
    let coefficient = |terms: &[Term]| -> Option<f64> {
        let mut c = 0.0;
        for t in terms.iter().filter(|t| t.var == u) {
            if !t.factors.is_empty() {
                return None;
            }
            c += t.coef;
        }
        Some(c)
    };
    let mut beta = Vec::with_capacity(rows.len());
    for r in 0..rows.len() {
        match coefficient(rows.row(r)) {
            Some(c) => beta.push(c),
            None => return None,
        }
    }
    if beta[n..n + nr].iter().any(|&c| c != 0.0) {
        return None;
    }
    // the constraint, the multiplier's output, must be bᵀ z (no resistor, no input in it)
    if keep.is_none() {
        let out = rows.row(n + nr + j);
        let mut from_b = vec![0.0; n];
        for t in out {
            match t.var {
                Known::Z(i) if t.factors.is_empty() => from_b[i as usize] += t.coef,
                _ => return None,
            }
        }
        if from_b.iter().zip(&beta[..n]).any(|(a, b)| a != b) {
            return None;
        }
    }
    // k of each state that b touches: linear one-port storages only
    let mut k = vec![None; n];
    for blk in energy {
        if blk.len == 1 {
            k[blk.start] = blk.quadratic;
        }
    }
    let mut d = 0.0;
    let mut kb = vec![0.0; n];
    for i in 0..n {
        if beta[i] == 0.0 {
            continue;
        }
        let ki = k[i]?;
        kb[i] = ki * beta[i];
        d += beta[i] * kb[i];
    }
    if !(d.abs() > 0.0 && d.is_finite()) {
        return None;
    }
    let Some(keep) = keep else { return Some(LinComb::default()) };
    let touched: Vec<usize> = (0..n).filter(|&i| beta[i] != 0.0).collect();
    // z → Pᵀz in every row but the multipliers' outputs (which stay the constraints):
    // c·zᵢ → c·zᵢ − c (Kb)ᵢ/d · Σₖ bₖ zₖ
    let project = |terms: &[Term]| -> LinComb {
        let mut row = LinComb::default();
        for t in terms.iter().filter(|t| t.var != u) {
            row.terms.push(t.clone());
            if let Known::Z(i) = t.var
                && kb[i as usize] != 0.0
            {
                let c = -t.coef * kb[i as usize] / d;
                for &k in &touched {
                    row.terms.push(Term { var: Known::Z(k as u32), coef: c * beta[k], factors: t.factors.clone() });
                }
            }
        }
        row.normalize();
        row
    };
    let kept = |r: usize| keep.contains(&r);
    let projected: Vec<LinComb> =
        (0..rows.len()).map(|r| if kept(r) { LinComb::default() } else { project(rows.row(r)) }).collect();
    // the rates: ẋ → P ẋ, rowᵢ − bᵢ/d Σₖ (Kb)ₖ rowₖ
    let mut mix = LinComb::default();
    for &k in &touched {
        mix.add_scaled_factors(&projected[k], kb[k] / d, &Default::default());
    }
    mix.normalize();
    for (r, mut row) in projected.into_iter().enumerate() {
        if kept(r) {
            continue;
        }
        if r < n && beta[r] != 0.0 {
            row.add_scaled_factors(&mix, -beta[r], &Default::default());
            row.normalize();
        }
        rows.set(r, &row.terms);
    }
    // u_j = −mix: what the rates' b u_j was
    Some(mix.scaled(super::expr::Scale::constant(-1.0)))
}
