//! Gauss–Legendre collocation (2 and 3 stages, orders 4 and 6): the stage increments
//! `Zᵢ = h Σⱼ aᵢⱼ F(x + Zⱼ)` by simplified Newton (`∇²H` and the flow Jacobian at the start of
//! the step, refreshed at the last stage point when convergence slows), then
//! `x' = x + h Σ bᵢ F(x + Zᵢ)` with the ledger by the same quadrature.

use phs_core::{Phs, PhsError};

use super::driver::{Stages, Start, StepAt};
use super::{CoEnergy, SMALLEST_SCALE, StepFailure, Stepper, max_abs};

/// One collocation step from `x` at `t`, as the Newton loop sees it (unknowns: the stage
/// increments, `s × n`).
struct Collocation<'a>(StepAt<'a>);

impl Stages for Collocation<'_> {
    const SLOW: f64 = 0.5;
    const LINE_SEARCH: bool = false;
    fn residual(&self, st: &mut Stepper, u: &[f64]) -> Result<f64, PhsError> {
        let StepAt { sys, t, h, x, bs } = self.0;
        st.residual_gauss(sys, t, h, x, u, bs)
    }
    fn residual_vec<'s>(&self, st: &'s mut Stepper, _u: &[f64]) -> &'s [f64] {
        &st.rs
    }
    fn refresh(&self, st: &mut Stepper, u: &[f64]) -> Result<(), StepFailure> {
        // at the current last stage point
        let StepAt { sys, h, x, .. } = self.0;
        let n = x.len();
        let s = st.tab.s;
        let mut at = std::mem::take(&mut st.xbar);
        for k in 0..n {
            at[k] = x[k] + u[(s - 1) * n + k];
        }
        let r = st.refactor(sys, &at, h);
        st.xbar = at;
        r
    }
}

impl Stepper {
    /// Evaluates the stage at `x + zᵢ` and time `tᵢ` into `self.f`.
    fn eval_stage(&mut self, sys: &Phs, ti: f64, x: &[f64], zi: &[f64], bs: &[f64]) -> Result<(), PhsError> {
        let mut xs = std::mem::take(&mut self.xt);
        let mut f = std::mem::take(&mut self.f);
        for ((p, &a), &z) in xs.iter_mut().zip(x).zip(zi) {
            *p = a + z;
        }
        let r = self.eval(sys, ti, &xs, CoEnergy::Gradient, bs, &mut f);
        self.xt = xs;
        self.f = f;
        r
    }

    /// Stage residuals `Rᵢ = Zᵢ − h Σⱼ aᵢⱼ Fⱼ` at the stage increments `zs`, into `rs`.
    fn residual_gauss(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        zs: &[f64],
        bs: &[f64],
    ) -> Result<f64, PhsError> {
        let n = x.len();
        let s = self.tab.s;
        for i in 0..s {
            self.eval_stage(sys, t + self.tab.c[i] * h, x, &zs[i * n..(i + 1) * n], bs)?;
            self.fs[i * n..(i + 1) * n].copy_from_slice(&self.f);
        }
        let mut scale = max_abs(x);
        for i in 0..s {
            for k in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += self.tab.a(i, j) * self.fs[j * n + k];
                }
                self.rs[i * n + k] = zs[i * n + k] - h * acc;
                let a = (x[k] + zs[i * n + k]).abs();
                // keeps a NaN (a comparison with NaN is false)
                scale = if a > scale || a.is_nan() { a } else { scale };
            }
        }
        Ok(max_abs(&self.rs) / scale.max(SMALLEST_SCALE))
    }

    pub(super) fn step_gauss(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let n = x.len();
        let s = self.tab.s;
        self.zs.fill(0.0);
        let reuse = self.lti && self.factored_h == h;
        if !reuse {
            // simplified Newton: A and ∇²H at the start of the step
            let mut f = std::mem::take(&mut self.f);
            let r = self.eval(sys, t, x, CoEnergy::Gradient, bs, &mut f);
            self.f = f;
            r?;
            self.refactor(sys, x, h)?;
        }
        let mut zs = std::mem::take(&mut self.zs);
        let mut zt = std::mem::take(&mut self.zt);
        let mut ds = std::mem::take(&mut self.ds);
        let start = Start { tol: self.tol, iterations: 0, fresh: true, may_refresh: !self.lti, residual: None };
        let result = self.newton(&Collocation(StepAt { sys, t, h, x, bs }), &mut zs, &mut zt, &mut ds, start);
        self.zs = zs;
        self.zt = zt;
        self.ds = ds;
        let (iters, norm) = result?;
        self.stats.newton_iterations += iters;
        // the update and the quadrature ledger from the converged stages
        out.copy_from_slice(x);
        let zs = std::mem::take(&mut self.zs);
        let result = (|| {
            for i in 0..s {
                self.eval_stage(sys, t + self.tab.c[i] * h, x, &zs[i * n..(i + 1) * n], bs)?;
                let b = self.tab.b[i];
                for k in 0..n {
                    out[k] += h * b * self.f[k];
                }
                self.ledger.add(sys, &mut self.ws, h, b);
            }
            Ok::<(), PhsError>(())
        })();
        self.zs = zs;
        result?;
        Ok((iters, norm))
    }
}
