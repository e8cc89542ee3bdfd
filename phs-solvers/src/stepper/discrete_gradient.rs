//! The discrete gradient and the implicit midpoint rule: one stage, `x' = x + h F(∇̄H(x, x'))`
//! with `F` at the midpoint (`∇̄H` the discrete gradient, or `∇H(x̄)` for the midpoint rule).
//!
//! A linear model, factored for the step, solves for the midpoint in one go
//! ([`Stepper::predict_linear`]); otherwise Newton ([`super::driver`]) with, in its matrix, the
//! exact slope of the quotient for one-state storages (vector blocks keep the midpoint Hessian)
//! and the signal coupling by finite differences. After convergence the increment is
//! recomputed from the converged discrete gradient, so the balance holds to round-off.

use phs_core::{Phs, PhsError};

use super::driver::{Stages, Start, StepAt};
use super::{SMALLEST_SCALE, StepFailure, Stepper, max_abs_of};
use crate::gradient::discrete_gradient;
use crate::method::Method;

/// One discrete-gradient (or midpoint) step from `x` at `t`, as the Newton loop sees it, with
/// the blocks' energies `H_b(x)`.
struct OneStage<'a> {
    at: StepAt<'a>,
    h_x: &'a [f64],
}

impl Stages for OneStage<'_> {
    const SLOW: f64 = 0.25;
    const LINE_SEARCH: bool = true;
    fn residual(&self, st: &mut Stepper, u: &[f64]) -> Result<f64, PhsError> {
        st.residual_dg(self.at, self.h_x, u)
    }
    fn residual_vec<'s>(&self, st: &'s Stepper) -> &'s [f64] {
        &st.r
    }
    fn refresh(&self, st: &mut Stepper, u: &[f64]) -> Result<(), StepFailure> {
        st.refresh_one_stage(self.at, self.h_x, u)
    }
}

impl Stepper {
    /// Residual of the one-stage equation at the candidate `x1`; fills `f`, `r`. Returns
    /// `max |r| / max(|x|, |x1|)`.
    pub(super) fn residual_dg(&mut self, at: StepAt<'_>, h_x: &[f64], cand: &[f64]) -> Result<f64, PhsError> {
        let StepAt { sys, t, h, x, bs } = at;
        let n = x.len();
        let (xbar, cand) = (&mut self.xbar[..n], &cand[..n]);
        let scale = max_abs_of(n, |i| {
            let (a, c) = (x[i], cand[i]);
            xbar[i] = 0.5 * (a + c);
            // the larger of |a| and |c|, keeping a NaN of the candidate (`x` is finite)
            if a.abs() > c.abs() { a } else { c }
        });
        // with H = ½ Σ kᵢ xᵢ² the discrete gradient is ∇H(x̄), which the update computes
        let exact_at_midpoint = sys.quadratic_diagonal().is_some();
        if !exact_at_midpoint {
            let midpoint = self.method == Method::Midpoint;
            discrete_gradient(sys, self.kind, midpoint, x, cand, h_x, &mut self.z, &mut self.grad);
        }
        let (xbar, z) = (std::mem::take(&mut self.xbar), std::mem::take(&mut self.z));
        let mut f = std::mem::take(&mut self.f);
        let res = self.eval(sys, t + 0.5 * h, &xbar, (!exact_at_midpoint).then_some(&z[..]), bs, &mut f);
        self.xbar = xbar;
        self.z = z;
        self.f = f;
        res?;
        let (r, f) = (&mut self.r[..n], &self.f[..n]);
        let norm = max_abs_of(n, |i| {
            r[i] = cand[i] - x[i] - h * f[i];
            r[i]
        });
        Ok(norm / scale.max(SMALLEST_SCALE))
    }

    /// The step of a linear system with its matrix factored for `h`: one solve gives the
    /// midpoint, `(I − h/2 A∇²H) x̄ = x + h/2 B u`, with `u` (and any signal) evaluated at
    /// `(t + h/2, x)`; `x1 = 2x̄ − x`. Exact (to round-off) when no signal reads the state and no
    /// resistive loop couples the dampers (the input matrix leaves loops open); otherwise a
    /// prediction, and the residual check that follows decides whether Newton goes on.
    /// `rhs` is scratch for the right-hand side when there are inputs.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn predict_linear(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        bs: &[f64],
        x1: &mut [f64],
        rhs: &mut [f64],
    ) -> Result<(), PhsError> {
        if !sys.update_inputs(t + 0.5 * h, &mut self.ws) {
            self.update(sys, t + 0.5 * h, x, bs)?;
        }
        let newton = self.newton.as_mut().expect("implicit method");
        let reflect = |i: usize, xbar: f64| 2.0 * xbar - x[i];
        if self.input_flow.is_empty() {
            // x̄ straight from x, and x' = 2x̄ − x written as the solve produces x̄
            newton.solve_mapped(x, x1, reflect);
            return Ok(());
        }
        rhs.copy_from_slice(x);
        let u = self.ws.inputs();
        for &(i, j, b) in &self.input_flow {
            rhs[i] += 0.5 * h * b * u[j];
        }
        newton.solve_mapped(rhs, x1, reflect);
        Ok(())
    }

    /// A discrete-gradient (or midpoint) step of `γ·step` from `(t, x)`, booked into the step's
    /// ledger as the fraction `γ` of a step `step` (a whole step: `γ = 1`). `h_x`: the blocks'
    /// energies at `x` when the caller has them (otherwise computed here).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn dg_sub_step(
        &mut self,
        sys: &Phs,
        t: f64,
        step: f64,
        gamma: f64,
        x: &[f64],
        h_x: Option<&[f64]>,
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let h = gamma * step;
        let mut sub = std::mem::take(&mut self.grad.h_sub);
        let h_x = match h_x {
            Some(h_x) => h_x,
            None => {
                // empty when `H` is quadratic and diagonal: the gradient then reads no energies
                if !sub.is_empty() {
                    sys.block_energies_inplace(x, &mut sub);
                }
                &sub[..]
            }
        };
        let mut x1 = std::mem::take(&mut self.x1);
        let mut xt = std::mem::take(&mut self.xt);
        let mut d = std::mem::take(&mut self.d);
        let predicted = self.lti && self.factored_h == h;
        // the finite-difference coupling makes Newton's rate about 1e-8 instead of quadratic,
        // so one iteration can stop just under the tolerance; the step's balance error is of
        // the order of the last residual times the increment, so a coupled step goes on to a
        // hundredth of it (in practice: one more iteration, round-off balance)
        let coupled = self.newton.as_ref().is_some_and(|m| !m.coupling.states.is_empty());
        // a nonlinear step refreshes the matrix at its first iteration, so that Newton
        // converges quadratically and its last residual is far below the tolerance (keeping
        // the last step's matrix saves factorizations but leaves the residual near the
        // tolerance: measured 2e-12 relative balance error at a contact)
        let start = Start {
            tol: if coupled { 0.01 * self.tol } else { self.tol },
            iterations: usize::from(predicted),
            fresh: false,
            may_refresh: !predicted,
        };
        let initial = if predicted {
            self.predict_linear(sys, t, h, x, bs, &mut x1, &mut xt)
        } else {
            x1.copy_from_slice(x);
            Ok(())
        };
        let stage = OneStage { at: StepAt { sys, t, h, x, bs }, h_x };
        let result =
            initial.map_err(StepFailure::from).and_then(|()| self.newton(&stage, &mut x1, &mut xt, &mut d, start));
        self.x1 = x1;
        self.xt = xt;
        self.d = d;
        self.grad.h_sub = sub;
        let (iters, norm) = result?;
        self.stats.newton_iterations += iters;
        // recompute the increment from the converged discrete gradient
        for ((o, &a), &f) in out.iter_mut().zip(x).zip(&self.f) {
            *o = a + h * f;
        }
        self.ledger.add(sys, &mut self.ws, step, gamma);
        Ok((iters, norm))
    }

    /// Refreshes and factors the one-stage Newton matrix at the iterate `x1`, whose residual
    /// was the last evaluation: `A∇²H` (with the quotient's exact slope for the discrete
    /// gradient, see [`NewtonMatrix::prepare_dg`]) plus the signal coupling by finite
    /// differences.
    pub(super) fn refresh_one_stage(&mut self, at: StepAt<'_>, h_x: &[f64], x1: &[f64]) -> Result<(), StepFailure> {
        let StepAt { sys, t, h, x, bs } = at;
        let nm = self.newton.as_mut().expect("implicit method");
        if self.method != Method::Midpoint {
            nm.prepare_dg(sys, &self.ws, x, x1, h, h_x, &self.grad.h_cand);
        } else {
            nm.prepare(sys, &self.ws, &self.xbar, h);
        }
        if !nm.coupling.states.is_empty() {
            self.coupling_columns(sys, t, h, x1, bs)?;
        }
        if !self.newton.as_mut().expect("implicit method").factor() {
            return Err(StepFailure::Singular);
        }
        self.stats.factorizations += 1;
        self.factored_h = h;
        Ok(())
    }

    /// The columns of `∂f/∂x'` that go through the signals (and state-dependent matrices),
    /// by forward differences: the signals are re-evaluated at `x̄ + δ/2 eⱼ` (`x̄` moves by
    /// half of `x'`), the co-energy `z` of the last evaluation is held, so the difference is
    /// exactly what `A∇²H` leaves out. One evaluation per coupled state.
    fn coupling_columns(&mut self, sys: &Phs, t: f64, h: f64, x1: &[f64], bs: &[f64]) -> Result<(), PhsError> {
        let mut z = std::mem::take(&mut self.z);
        let mut xp = std::mem::take(&mut self.fd_x);
        let mut fp = std::mem::take(&mut self.fd_f);
        z.copy_from_slice(self.ws.co_energy());
        xp.copy_from_slice(&self.xbar);
        let n_coupled = self.newton.as_ref().map_or(0, |m| m.coupling.states.len());
        let result = (|| {
            for c in 0..n_coupled {
                let j = self.newton.as_ref().expect("implicit method").coupling.states[c];
                let delta = f64::EPSILON.sqrt() * x1[j].abs().max(1.0);
                xp[j] = self.xbar[j] + 0.5 * delta;
                self.stats.evaluations += 1;
                self.update(sys, t + 0.5 * h, &xp, bs)?;
                sys.flow_inplace(Some(&z), &mut self.ws, &mut fp)?;
                xp[j] = self.xbar[j];
                let (f, fp) = (&self.f, &fp);
                self.newton.as_mut().expect("implicit method").set_coupling_column(c, |i| -h * (fp[i] - f[i]) / delta);
            }
            Ok(())
        })();
        self.z = z;
        self.fd_x = xp;
        self.fd_f = fp;
        result
    }
}
