//! A state-dependent dissipation matrix of a direct PHS, checked wherever a run evaluates it:
//! symmetric and positive semi-definite, or the run stops with the state and the eigenvalue
//! (`R` is checked at sampled states when the element is built, which can miss a narrow
//! region; this is where a run meets it).

use super::{DirectSlot, Phs};
use crate::error::{PhsError, Result};

/// A state-dependent `R` of a direct PHS, checked where it is evaluated: symmetric and
/// positive semi-definite ([`semidefinite_in_place`], in the workspace's scratch: no allocation
/// unless it fails, when the most negative eigenvalue is computed for the message).
pub(super) fn check_dissipation(
    element: &str,
    n: usize,
    pattern: &[(usize, usize)],
    vals: &[f64],
    a: &mut Vec<f64>,
) -> Result<()> {
    if a.len() < n * n {
        a.resize(n * n, 0.0);
    }
    let a = &mut a[..n * n];
    a.fill(0.0);
    for (&(i, j), &v) in pattern.iter().zip(vals) {
        a[i + j * n] += v;
    }
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return Ok(());
    }
    for i in 0..n {
        for j in 0..i {
            let d = a[i + j * n] - a[j + i * n];
            if d.abs() > 1e-12 * scale {
                return Err(PhsError::NotSymmetric {
                    element: element.into(),
                    row: i,
                    col: j,
                    defect: d,
                    at: String::new(),
                });
            }
        }
    }
    if !semidefinite_in_place(a, n) {
        return Err(PhsError::NotPositiveSemidefinite {
            element: element.into(),
            eigenvalue: min_eigenvalue(n, pattern, vals),
            at: String::new(),
        });
    }
    Ok(())
}

/// `A ⪰ 0` for a symmetric `A` (column-major `n × n`): a Cholesky factorisation of `A + δI`,
/// `δ = 10⁻¹² · max|Aᵢⱼ| · n` (round-off of a semi-definite matrix), succeeds. In place: the
/// lower triangle becomes the factor. A zero matrix is semi-definite.
pub(super) fn semidefinite_in_place(a: &mut [f64], n: usize) -> bool {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return true;
    }
    let delta = 1e-12 * scale * n as f64;
    for j in 0..n {
        let mut d = a[j + j * n] + delta;
        for k in 0..j {
            d -= a[j + k * n] * a[j + k * n];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j + j * n] = d;
        for i in j + 1..n {
            let mut s = a[i + j * n];
            for k in 0..j {
                s -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = s / d;
        }
    }
    true
}

fn min_eigenvalue(n: usize, pattern: &[(usize, usize)], vals: &[f64]) -> f64 {
    let mut r = faer::Mat::<f64>::zeros(n, n);
    for (&(i, j), &v) in pattern.iter().zip(vals) {
        r[(i, j)] += v;
    }
    r.self_adjoint_eigenvalues(faer::Side::Lower)
        .map_or(f64::NAN, |ev| ev.iter().copied().fold(f64::INFINITY, f64::min))
}

/// The error with the state it was met at (`at q = 0.3, p = −1`).
pub(super) fn at_state(e: PhsError, sys: &Phs, d: &DirectSlot, x: &[f64]) -> PhsError {
    let at: Vec<String> = d.states.clone().map(|i| format!("{} = {:e}", sys.states[i].name, x[i])).collect();
    let at = format!(" at {}", at.join(", "));
    match e {
        PhsError::NotSymmetric { element, row, col, defect, .. } => {
            PhsError::NotSymmetric { element, row, col, defect, at }
        }
        PhsError::NotPositiveSemidefinite { element, eigenvalue, .. } => {
            PhsError::NotPositiveSemidefinite { element, eigenvalue, at }
        }
        other => other,
    }
}
