//! The one Newton loop of the implicit methods.
//!
//! A method supplies its residual, the residual vector and how to refresh its Newton matrix
//! ([`Stages`]); the loop iterates `u ← u − λ M⁻¹ r(u)` until the residual is below the
//! tolerance, refreshing the matrix on the first iteration (unless the caller has one) and
//! whenever convergence slows, halving `λ` (at most seven times, to 1/128) while a full step raises the
//! residual when the method asks for it (kinked laws). A residual that an exact Newton step no
//! longer reduces is at the round-off floor of the solve; within [`ROUND_OFF_MARGIN`] times the
//! tolerance the loop stops there instead of failing (a long linear chain can sit at 1e-12).
//! Exact means the matrix leaves nothing out (see `NewtonMatrix::exact_when_refreshed`): with a
//! resistive loop left open in it, a step that does not halve the residual is slow convergence,
//! and stopping there left a 2e-10 relative balance error (a property test found it).

use phs_core::PhsError;

use super::{StepFailure, Stepper};

/// How far above the tolerance a stagnating residual may stop (the Newton loop's round-off rule):
/// round-off in an ill-conditioned solve (a long chain) can keep the residual at a few 1e-12.
/// Generated code (`phs generate`) stops by the same rule.
pub const ROUND_OFF_MARGIN: f64 = 1e3;

/// One implicit method's step, as the Newton loop sees it.
pub(super) trait Stages {
    /// A residual above `SLOW ·` the last one refreshes the matrix.
    const SLOW: f64;
    /// Halve a step that raises the residual.
    const LINE_SEARCH: bool;
    /// The residual at `u` (what the method keeps of it in its buffers); returns its relative
    /// norm.
    fn residual(&self, st: &mut Stepper, u: &[f64]) -> Result<f64, PhsError>;
    /// The residual vector of the last [`residual`](Self::residual), which was at `u` (a
    /// method may form it here rather than in every residual: most converge without it).
    fn residual_vec<'s>(&self, st: &'s mut Stepper, u: &[f64]) -> &'s [f64];
    /// Refreshes and factors the Newton matrix at `u`, whose residual was the last evaluation.
    fn refresh(&self, st: &mut Stepper, u: &[f64]) -> Result<(), StepFailure>;
}

/// Where a Newton solve starts.
pub(super) struct Start {
    /// Stop below this relative residual.
    pub tol: f64,
    /// Iterations already spent (a linear predictor counts one).
    pub iterations: usize,
    /// The matrix is current: the first iteration need not refresh it.
    pub fresh: bool,
    /// The matrix may be refreshed at all (false: a linear model factored for this step).
    pub may_refresh: bool,
    /// The residual at the starting point, when the caller has evaluated it (the method's
    /// buffers then hold that evaluation).
    pub residual: Option<f64>,
}

impl Stepper {
    /// Newton on `m`'s residual from `u` (updated in place), with `trial` and `dir` as scratch
    /// of the same length (an accepted trial is swapped into `u`, not copied). Returns the
    /// iterations and the last residual.
    pub(super) fn newton<M: Stages>(
        &mut self,
        m: &M,
        u: &mut Vec<f64>,
        trial: &mut Vec<f64>,
        dir: &mut [f64],
        start: Start,
    ) -> Result<(usize, f64), StepFailure> {
        let Start { tol, mut iterations, mut fresh, may_refresh, residual } = start;
        let mut norm = match residual {
            Some(norm) => norm,
            None => m.residual(self, u)?,
        };
        let mut prev = f64::INFINITY;
        while norm > tol {
            if iterations >= self.max_iter || !norm.is_finite() {
                return Err(StepFailure::Newton { residual: norm, iterations });
            }
            // the matrix is the exact Jacobian: a linear model's, or just refreshed, and in
            // either case leaving nothing out (a resistive loop, a signal reading the state);
            // with an approximate one, a step that fails to halve the residual is slow
            // convergence, not the round-off floor
            let nm = self.newton.as_ref().expect("implicit method");
            let mut exact = !may_refresh && nm.exact_as_factored;
            if may_refresh && (!fresh || norm > M::SLOW * prev) {
                m.refresh(self, u)?;
                fresh = true;
                exact = self.newton.as_ref().expect("implicit method").exact_when_refreshed;
            }
            dir.copy_from_slice(m.residual_vec(self, u));
            self.newton.as_mut().expect("implicit method").solve(dir);
            let mut lambda = 1.0;
            let norm_t = loop {
                for ((t, &a), &d) in trial.iter_mut().zip(u.iter()).zip(dir.iter()) {
                    *t = a - lambda * d;
                }
                let nt = m.residual(self, trial)?;
                if !M::LINE_SEARCH || nt < norm || lambda < 1.0 / 64.0 {
                    break nt;
                }
                lambda *= 0.5;
            };
            std::mem::swap(u, trial);
            iterations += 1;
            if exact && norm_t > 0.5 * norm && norm_t <= ROUND_OFF_MARGIN * tol {
                // an exact Newton step that no longer halves the residual has reached its
                // round-off floor (the conditioning of the matrix): stop there
                return Ok((iterations, norm_t.min(norm)));
            }
            prev = norm;
            norm = norm_t;
        }
        Ok((iterations, norm))
    }
}
