//! Gauss–Legendre collocation (2 and 3 stages, orders 4 and 6): the stage increments
//! `Zᵢ = h Σⱼ aᵢⱼ F(x + Zⱼ)` by simplified Newton (`∇²H` and the flow Jacobian at the start of
//! the step, refreshed at the last stage point when convergence slows), then
//! `x' = x + h Σ bᵢ F(x + Zᵢ)` with the ledger by the same quadrature.

use phs_core::{Phs, PhsError};

use super::driver::{Stages, Start};
use super::{CoEnergy, SMALLEST_SCALE, StepAt, StepFailure, Stepper, max_abs};

/// Gauss–Legendre's own scratch (each `s × n`: the stage increments `Zᵢ`, their trial values,
/// the stage rates `Fᵢ`, the residuals, the Newton direction; each `n`: a stage point, the
/// point the matrix is refreshed at, a stage's rate), allocated only for it.
#[derive(Debug, Default)]
pub(super) struct GaussScratch {
    pub zs: Vec<f64>,
    pub zt: Vec<f64>,
    pub fs: Vec<f64>,
    pub rs: Vec<f64>,
    pub ds: Vec<f64>,
    pub xs: Vec<f64>,
    pub at: Vec<f64>,
    pub f: Vec<f64>,
}

impl GaussScratch {
    /// For `s` stages of `n` states.
    pub(super) fn new(s: usize, n: usize) -> Self {
        let (sn, v) = (s * n, || vec![0.0; n]);
        Self {
            zs: vec![0.0; sn],
            zt: vec![0.0; sn],
            fs: vec![0.0; sn],
            rs: vec![0.0; sn],
            ds: vec![0.0; sn],
            xs: v(),
            at: v(),
            f: v(),
        }
    }
}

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
        &st.gauss.rs
    }
    fn refresh(&self, st: &mut Stepper, u: &[f64]) -> Result<(), StepFailure> {
        // at the current last stage point
        let StepAt { sys, h, x, .. } = self.0;
        let n = x.len();
        let s = st.tab.s;
        let mut at = std::mem::take(&mut st.gauss.at);
        for k in 0..n {
            at[k] = x[k] + u[(s - 1) * n + k];
        }
        let r = st.refactor(sys, &at, h);
        st.gauss.at = at;
        r
    }
}

impl Stepper {
    /// Evaluates the stage at `x + zᵢ` and time `tᵢ` into `self.gauss.f`.
    fn eval_stage(&mut self, sys: &Phs, ti: f64, x: &[f64], zi: &[f64], bs: &[f64]) -> Result<(), PhsError> {
        let mut xs = std::mem::take(&mut self.gauss.xs);
        let mut f = std::mem::take(&mut self.gauss.f);
        for ((p, &a), &z) in xs.iter_mut().zip(x).zip(zi) {
            *p = a + z;
        }
        let r = self.eval(sys, ti, &xs, CoEnergy::Gradient, bs, &mut f);
        self.gauss.xs = xs;
        self.gauss.f = f;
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
            self.gauss.fs[i * n..(i + 1) * n].copy_from_slice(&self.gauss.f);
        }
        let mut scale = max_abs(x);
        for i in 0..s {
            for k in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += self.tab.a(i, j) * self.gauss.fs[j * n + k];
                }
                self.gauss.rs[i * n + k] = zs[i * n + k] - h * acc;
                let a = (x[k] + zs[i * n + k]).abs();
                // keeps a NaN (a comparison with NaN is false)
                scale = if a > scale || a.is_nan() { a } else { scale };
            }
        }
        Ok(max_abs(&self.gauss.rs) / scale.max(SMALLEST_SCALE))
    }

    pub(super) fn step_gauss(&mut self, at: StepAt<'_>, out: &mut [f64]) -> Result<(usize, f64), StepFailure> {
        let StepAt { sys, t, h, x, bs } = at;
        let n = x.len();
        let s = self.tab.s;
        self.gauss.zs.fill(0.0);
        let reuse = self.lti && self.factored_h == h;
        if !reuse {
            // simplified Newton: A and ∇²H at the start of the step
            let mut f = std::mem::take(&mut self.gauss.f);
            let r = self.eval(sys, t, x, CoEnergy::Gradient, bs, &mut f);
            self.gauss.f = f;
            r?;
            self.refactor(sys, x, h)?;
        }
        let mut zs = std::mem::take(&mut self.gauss.zs);
        let mut zt = std::mem::take(&mut self.gauss.zt);
        let mut ds = std::mem::take(&mut self.gauss.ds);
        let start = Start { tol: self.tol, iterations: 0, fresh: true, may_refresh: !self.lti, residual: None };
        let result = self.newton(&Collocation(StepAt { sys, t, h, x, bs }), &mut zs, &mut zt, &mut ds, start);
        self.gauss.zs = zs;
        self.gauss.zt = zt;
        self.gauss.ds = ds;
        let (iters, norm) = result?;
        self.stats.newton_iterations += iters;
        // the update and the quadrature ledger from the converged stages
        out.copy_from_slice(x);
        let zs = std::mem::take(&mut self.gauss.zs);
        let result = (|| {
            for i in 0..s {
                self.eval_stage(sys, t + self.tab.c[i] * h, x, &zs[i * n..(i + 1) * n], bs)?;
                let b = self.tab.b[i];
                for k in 0..n {
                    out[k] += h * b * self.gauss.f[k];
                }
                self.ledger.add(sys, &mut self.ws, h, b);
            }
            Ok::<(), PhsError>(())
        })();
        self.gauss.zs = zs;
        result?;
        Ok((iters, norm))
    }
}
