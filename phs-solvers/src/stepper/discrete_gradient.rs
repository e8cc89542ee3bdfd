//! The discrete gradient and the implicit midpoint rule: one stage, `x' = x + h F(∇̄H(x, x'))`
//! with `F` at the midpoint (`∇̄H` the discrete gradient, or `∇H(x̄)` for the midpoint rule).
//!
//! A linear model, factored for the step, solves for the midpoint in one go
//! ([`Stepper::predict_linear`]); otherwise Newton ([`super::driver`]) with, in its matrix, the
//! exact slope of the quotient for one-state storages and of Gonzalez's discrete gradient for
//! vector blocks ([`crate::gradient::gonzalez_slope`]), and the signal coupling by finite
//! differences. The step's result is the increment of the
//! converged discrete gradient, `x + h F`, formed in the last residual's pass (not the last
//! iterate), so the balance holds to round-off.

use std::cell::RefCell;

use phs_core::{Phs, PhsError};

use super::driver::{Stages, Start};
use super::{CoEnergy, SMALLEST_SCALE, StepAt, StepFailure, Stepper, max_abs2_of};
use crate::gradient::{GradientScratch, Segment, discrete_gradient};
use crate::method::{GradientKind, Method};

/// The one-stage methods' own scratch (the discrete gradient, the midpoint rule, and the
/// sub-steps of their composition), allocated only for them: the iterate `x'`, the midpoint
/// `x̄`, the co-energy (discrete gradient) `z`, the rate `f`, the residual `r`, the Newton
/// direction `d`, the trial iterate `xt`, the finite-difference point and flow of the signal
/// coupling (empty without one), and the discrete gradient's own scratch.
#[derive(Debug, Default)]
pub(super) struct OneStageScratch {
    pub kind: GradientKind,
    pub grad: GradientScratch,
    pub x1: Vec<f64>,
    pub xbar: Vec<f64>,
    pub z: Vec<f64>,
    pub f: Vec<f64>,
    pub r: Vec<f64>,
    pub d: Vec<f64>,
    pub xt: Vec<f64>,
    pub fd_x: Vec<f64>,
    pub fd_f: Vec<f64>,
    /// `(x' − x)/h` of the last converged sub-step (empty until one converged), from which a
    /// coupled step's Newton starts (a field's, or one whose signals read the state): see
    /// [`Stepper::dg_sub_step`]
    pub rate: Vec<f64>,
}

impl OneStageScratch {
    /// For `sys`, with the discrete gradient `kind`; `coupled`: some signal reads the state
    /// (the Newton matrix then takes finite-difference columns).
    pub(super) fn new(sys: &Phs, kind: GradientKind, coupled: bool) -> Self {
        let n = sys.n_states();
        let v = || vec![0.0; n];
        Self {
            kind,
            grad: GradientScratch::new(sys),
            x1: v(),
            xbar: v(),
            z: v(),
            f: v(),
            r: v(),
            d: v(),
            xt: v(),
            fd_x: vec![0.0; if coupled { n } else { 0 }],
            fd_f: vec![0.0; if coupled { n } else { 0 }],
            rate: Vec::with_capacity(n),
        }
    }
}

/// The midpoint `(x + x1)/2`, formed one way wherever the step forms it: the linear prediction
/// writes the midpoint that the residual would, bit for bit.
#[inline(always)]
fn midpoint(x: f64, x1: f64) -> f64 {
    0.5 * (x + x1)
}

/// One entry of the residual `x1 − x − h f` for `hf = h f`, formed one way for its norm and for
/// the vector Newton solves with.
#[inline(always)]
fn residual_entry(x1: f64, x: f64, hf: f64) -> f64 {
    x1 - x - hf
}

/// One discrete-gradient (or midpoint) step from `x` at `t`, as the Newton loop sees it, with
/// the blocks' energies `H_b(x)`.
struct OneStage<'a> {
    at: StepAt<'a>,
    h_x: &'a [f64],
    /// `x + h F` at the last residual's candidate, written in the residual's pass: the step's
    /// result once Newton has converged (its last residual is at the accepted iterate).
    out: RefCell<&'a mut [f64]>,
}

impl Stages for OneStage<'_> {
    const SLOW: f64 = 0.25;
    const LINE_SEARCH: bool = true;
    fn residual(&self, st: &mut Stepper, u: &[f64]) -> Result<f64, PhsError> {
        st.residual_dg(self.at, self.h_x, u, &mut self.out.borrow_mut())
    }
    fn residual_vec<'s>(&self, st: &'s mut Stepper, u: &[f64]) -> &'s [f64] {
        // from the last residual's flow, at `u`, exactly as that residual's norm was formed
        let StepAt { h, x, .. } = self.at;
        let n = x.len();
        let (r, f, u) = (&mut st.one.r[..n], &st.one.f[..n], &u[..n]);
        for i in 0..n {
            r[i] = residual_entry(u[i], x[i], h * f[i]);
        }
        &st.one.r
    }
    fn refresh(&self, st: &mut Stepper, u: &[f64]) -> Result<(), StepFailure> {
        st.refresh_one_stage(self.at, self.h_x, u)
    }
}

impl Stepper {
    /// Residual of the one-stage equation at the candidate `x1`; fills `f` and
    /// `out = x + h f`. Returns `max |r| / max(|x|, |x1|)`.
    pub(super) fn residual_dg(
        &mut self,
        at: StepAt<'_>,
        h_x: &[f64],
        cand: &[f64],
        out: &mut [f64],
    ) -> Result<f64, PhsError> {
        let StepAt { sys, x, .. } = at;
        let n = x.len();
        let (xbar, cand) = (&mut self.one.xbar[..n], &cand[..n]);
        if let Some(k) = sys.quadratic_diagonal() {
            // with H = ½ Σ kᵢ xᵢ² the discrete gradient is ∇H(x̄) = k x̄, formed with x̄
            let z = &mut self.ws.co_energy_mut()[..n];
            for i in 0..n {
                let m = midpoint(x[i], cand[i]);
                xbar[i] = m;
                z[i] = k[i] * m;
            }
            return self.finish_residual(at, cand, CoEnergy::InWorkspace, out);
        }
        for i in 0..n {
            xbar[i] = midpoint(x[i], cand[i]);
        }
        let midpoint = self.method == Method::Midpoint;
        let mut z = std::mem::take(&mut self.one.z);
        discrete_gradient(sys, self.one.kind, midpoint, Segment { x, x1: cand, h_x }, &mut z, &mut self.one.grad);
        let res = self.finish_residual(at, cand, CoEnergy::Given(&z), out);
        self.one.z = z;
        res
    }

    /// The residual's evaluation at the midpoint `x̄` (in `xbar`) for the co-energy `z`, and its
    /// pass: `out = x + h f` and the norm of `r = x1 − x − h f`, relative to `max(|x|, |x1|)`.
    fn finish_residual(
        &mut self,
        at: StepAt<'_>,
        cand: &[f64],
        z: CoEnergy<'_>,
        out: &mut [f64],
    ) -> Result<f64, PhsError> {
        let StepAt { sys, t, h, x, bs } = at;
        let n = x.len();
        let xbar = std::mem::take(&mut self.one.xbar);
        let mut f = std::mem::take(&mut self.one.f);
        let res = self.eval(sys, t + 0.5 * h, &xbar, z, bs, &mut f);
        self.one.xbar = xbar;
        self.one.f = f;
        res?;
        // the residual vector itself only when Newton goes on (`residual_vec`)
        let (f, cand, out) = (&self.one.f[..n], &cand[..n], &mut out[..n]);
        let (norm, scale) = max_abs2_of(n, |i| {
            let (a, c, hf) = (x[i], cand[i], h * f[i]);
            out[i] = a + hf;
            // and the larger of |x| and |x1|
            (residual_entry(c, a, hf), if a.abs() > c.abs() { a } else { c })
        });
        Ok(norm / scale.max(SMALLEST_SCALE))
    }

    /// The step of a linear system with its matrix factored for `h`: one solve gives the
    /// midpoint, `(I − h/2 A∇²H) x̄ = x + h/2 B u`, with `u` (and any signal) evaluated at
    /// `(t + h/2, x)`; `x1 = 2x̄ − x`. Exact (to round-off) when no signal reads the state and no
    /// resistive loop couples the dampers (the input matrix leaves loops open); otherwise a
    /// prediction, and the residual check that follows decides whether Newton goes on.
    /// `rhs` is scratch for the right-hand side when there are inputs.
    ///
    /// With `H = ½ Σ kᵢ xᵢ²` the solve's last pass also writes what the residual's first pass
    /// would, from `x` and `x1` exactly as it would: the midpoint `(x + x1)/2` into `xbar` and
    /// its co-energy `k x̄` into the workspace; then it returns the co-energy the residual takes:
    /// [`CoEnergy::Updated`] when the inputs set for the solve are all an update at `x̄` would
    /// set, [`CoEnergy::InWorkspace`] otherwise. `None`: the residual starts from scratch.
    pub(super) fn predict_linear(
        &mut self,
        at: StepAt<'_>,
        x1: &mut [f64],
        rhs: &mut [f64],
    ) -> Result<Option<CoEnergy<'static>>, PhsError> {
        let StepAt { sys, t, h, x, bs } = at;
        let inputs_only = sys.update_inputs(t + 0.5 * h, &mut self.ws);
        if !inputs_only {
            self.update(sys, t + 0.5 * h, x, bs)?;
        }
        // x̄ straight from x when there are no inputs
        let src: &[f64] = if self.input_flow.is_empty() {
            x
        } else {
            rhs.copy_from_slice(x);
            let u = self.ws.inputs();
            for &(i, j, b) in &self.input_flow {
                rhs[i] += 0.5 * h * b * u[j];
            }
            rhs
        };
        let newton = self.newton.as_mut().expect("implicit method");
        let Some(k) = sys.quadratic_diagonal() else {
            // x' = 2x̄ − x written as the solve produces x̄
            newton.solve_mapped(src, x1, |i, y| 2.0 * y - x[i]);
            return Ok(None);
        };
        let n = x.len();
        let (xbar, z) = (&mut self.one.xbar[..n], &mut self.ws.co_energy_mut()[..n]);
        newton.solve_mapped(src, x1, |i, y| {
            let a = x[i];
            let c = 2.0 * y - a;
            let mid = midpoint(a, c);
            xbar[i] = mid;
            z[i] = k[i] * mid;
            c
        });
        Ok(Some(if inputs_only { CoEnergy::Updated } else { CoEnergy::InWorkspace }))
    }

    /// A discrete-gradient (or midpoint) step of `γ·step` from `(t, x)` (`step` is `whole.h`),
    /// booked into the step's ledger as the fraction `γ` of that step (a whole step: `γ = 1`).
    /// `h_x`: the blocks' energies at `x` when the caller has them (otherwise computed here).
    pub(super) fn dg_sub_step(
        &mut self,
        whole: StepAt<'_>,
        gamma: f64,
        h_x: Option<&[f64]>,
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let StepAt { sys, t, h: step, x, bs } = whole;
        let h = gamma * step;
        let mut sub = std::mem::take(&mut self.one.grad.h_sub);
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
        let mut x1 = std::mem::take(&mut self.one.x1);
        let mut xt = std::mem::take(&mut self.one.xt);
        let mut d = std::mem::take(&mut self.one.d);
        let predicted = self.lti && self.factored_h == h;
        // the finite-difference coupling makes Newton's rate about 1e-8 instead of quadratic,
        // so one iteration can stop just under the tolerance; the step's balance error is of
        // the order of the last residual times the increment, so a coupled step goes on to a
        // hundredth of it (in practice: one more iteration, round-off balance)
        let coupled = self.newton.as_ref().is_some_and(|m| !m.coupling.states.is_empty());
        // so does a non-quadratic energy of several states (a field): when its Newton matrix
        // held the Hessian at the midpoint (its rate about 1e-3; now the exact slope of
        // Gonzalez's discrete gradient), at the tolerance itself the double pendulum drifted
        // 1.9e-10 of its energy over 10⁵ steps, at a hundredth of it 7.6e-13; and a
        // relative residual just under the tolerance is not round-off when a revolute angle
        // has wound up to a hundred radians: it is measured against the largest state
        let coupled = coupled || self.vector_energy;
        // a nonlinear step refreshes the matrix at its first iteration, so that Newton
        // converges quadratically and its last residual is far below the tolerance (keeping
        // the last step's matrix saves factorizations but leaves the residual near the
        // tolerance: measured 2e-12 relative balance error at a contact)
        let start = Start {
            tol: if coupled { 0.01 * self.tol } else { self.tol },
            iterations: usize::from(predicted),
            fresh: false,
            may_refresh: !predicted,
            residual: None,
        };
        let at = StepAt { sys, t, h, x, bs };
        let stage = OneStage { at, h_x, out: RefCell::new(out) };
        // the residual at the prediction, when the solve formed its midpoint
        let mut rate = std::mem::take(&mut self.one.rate);
        let mut first = || -> Result<Option<f64>, PhsError> {
            if !predicted {
                if rate.len() == x.len() {
                    // a coupled step's Newton (a field's, or one whose signals read the state)
                    // starts from the last sub-step's rate: x + h f is O(h²) from the solution
                    // where x is O(h), which saves most of an iteration at their slow rates:
                    // 3.05 → 2.19 a step on the double pendulum at 1 ms (then 2.00 with the exact
                    // slope of Gonzalez's discrete gradient), 1.78 → 1.37 on
                    // scenario A (tests/it/newton_iterations.rs pins both), 1.34 → 1.01 a tick
                    // of the energy-tank part at 1 kHz (`examples/step_profile.rs`, 3,000
                    // ticks). Not a plain nonlinear storage's: Newton is quadratic there, and
                    // from x its last iteration lands far below the tolerance, which keeps a
                    // conservative run's energy drift ten times smaller than one iteration
                    // from the rate stopping just under it (the book's 400 s run: 5.8e-12
                    // against 5.5e-11)
                    for ((x1, &x), &f) in x1.iter_mut().zip(x).zip(&rate) {
                        *x1 = x + h * f;
                    }
                } else {
                    x1.copy_from_slice(x);
                }
                return Ok(None);
            }
            let Some(z) = self.predict_linear(at, &mut x1, &mut xt)? else {
                return Ok(None);
            };
            let out = &mut stage.out.borrow_mut();
            self.finish_residual(at, &x1, z, out).map(Some)
        };
        let result = first()
            .map_err(StepFailure::from)
            .and_then(|residual| self.newton(&stage, &mut x1, &mut xt, &mut d, Start { residual, ..start }));
        if result.is_ok() && coupled && !predicted {
            rate.resize(x.len(), 0.0);
            for ((f, &x1), &x) in rate.iter_mut().zip(stage.out.borrow().iter()).zip(x) {
                *f = (x1 - x) / h;
            }
        }
        self.one.rate = rate;
        self.one.x1 = x1;
        self.one.xt = xt;
        self.one.d = d;
        self.one.grad.h_sub = sub;
        let (iters, norm) = result?;
        self.stats.newton_iterations += iters;
        // `out` holds x + h F(∇̄H) of the converged iterate: the increment recomputed from the
        // converged discrete gradient, so the balance holds to round-off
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
            nm.prepare_dg(sys, &self.ws, Segment { x, x1, h_x }, &self.one.grad, h);
        } else {
            nm.prepare(sys, &self.ws, &self.one.xbar, h);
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
        let mut z = std::mem::take(&mut self.one.z);
        let mut xp = std::mem::take(&mut self.one.fd_x);
        let mut fp = std::mem::take(&mut self.one.fd_f);
        z.copy_from_slice(self.ws.co_energy());
        xp.copy_from_slice(&self.one.xbar);
        let n_coupled = self.newton.as_ref().map_or(0, |m| m.coupling.states.len());
        let result = (|| {
            for c in 0..n_coupled {
                let j = self.newton.as_ref().expect("implicit method").coupling.states[c];
                let delta = f64::EPSILON.sqrt() * x1[j].abs().max(1.0);
                xp[j] = self.one.xbar[j] + 0.5 * delta;
                self.stats.evaluations += 1;
                self.update(sys, t + 0.5 * h, &xp, bs)?;
                sys.flow_inplace(Some(&z), &mut self.ws, &mut fp)?;
                xp[j] = self.one.xbar[j];
                let (f, fp) = (&self.one.f, &fp);
                self.newton.as_mut().expect("implicit method").set_coupling_column(c, |i| -h * (fp[i] - f[i]) / delta);
            }
            Ok(())
        })();
        self.one.z = z;
        self.one.fd_x = xp;
        self.one.fd_f = fp;
        result
    }
}
