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
    if !crate::linalg::semidefinite_in_place(a, n) {
        return Err(PhsError::NotPositiveSemidefinite {
            element: element.into(),
            eigenvalue: min_eigenvalue(n, pattern, vals),
            at: String::new(),
        });
    }
    Ok(())
}

fn min_eigenvalue(n: usize, pattern: &[(usize, usize)], vals: &[f64]) -> f64 {
    let mut r = vec![0.0; n * n];
    for (&(i, j), &v) in pattern.iter().zip(vals) {
        r[i + j * n] += v;
    }
    crate::linalg::min_eigenvalue(&r, n)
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
