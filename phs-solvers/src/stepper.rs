//! One step of each integrator, with the energy bookkeeping of the step.
//!
//! Implicit methods solve their stage equations by Newton with the matrix `I − h (C ⊗ A H)`
//! (see [`crate::newton`]), refreshed when convergence slows, factored once for the whole run
//! on linear time-invariant models, and safeguarded by a backtracking line search on the
//! residual (for kinked laws). After convergence the discrete-gradient and midpoint steps
//! recompute the increment from the converged discrete gradient, `x' = x + h F(∇̄H)`, so that
//! the power balance holds to round-off rather than to the Newton tolerance.

use phs_core::{BlockSelection, Phs, PhsError, Workspace};

use crate::gradient::{GradientScratch, discrete_gradient};
use crate::method::{GradientKind, Method};
use crate::newton::NewtonMatrix;

/// Why a step failed (the simulation adds time, step and the partial trace).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum StepFailure {
    Newton { residual: f64, iterations: usize },
    Singular,
    Model(PhsError),
}

impl From<PhsError> for StepFailure {
    fn from(e: PhsError) -> Self {
        StepFailure::Model(e)
    }
}

/// Butcher tableau.
#[derive(Debug, Clone)]
struct Tableau {
    s: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl Tableau {
    fn for_method(m: Method) -> Self {
        let r3 = 3f64.sqrt();
        let r15 = 15f64.sqrt();
        match m {
            Method::Gauss2 => Tableau {
                s: 2,
                a: vec![0.25, 0.25 - r3 / 6.0, 0.25 + r3 / 6.0, 0.25],
                b: vec![0.5, 0.5],
                c: vec![0.5 - r3 / 6.0, 0.5 + r3 / 6.0],
            },
            Method::Gauss3 => Tableau {
                s: 3,
                a: vec![
                    5.0 / 36.0,
                    2.0 / 9.0 - r15 / 15.0,
                    5.0 / 36.0 - r15 / 30.0,
                    5.0 / 36.0 + r15 / 24.0,
                    2.0 / 9.0,
                    5.0 / 36.0 - r15 / 24.0,
                    5.0 / 36.0 + r15 / 30.0,
                    2.0 / 9.0 + r15 / 15.0,
                    5.0 / 36.0,
                ],
                b: vec![5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0],
                c: vec![0.5 - r15 / 10.0, 0.5, 0.5 + r15 / 10.0],
            },
            Method::Rk4 => Tableau {
                s: 4,
                a: vec![],
                b: vec![1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
                c: vec![0.0, 0.5, 0.5, 1.0],
            },
            Method::Euler => Tableau { s: 1, a: vec![], b: vec![1.0], c: vec![0.0] },
            Method::DiscreteGradient | Method::Midpoint => Tableau { s: 1, a: vec![0.5], b: vec![1.0], c: vec![0.5] },
        }
    }
}

/// Energy bookkeeping of one step: energies over the step, per element.
#[derive(Debug, Clone)]
pub(crate) struct StepLedger {
    pub dissipated: Vec<f64>,
    pub supplied: Vec<f64>,
    pub routed: Vec<f64>,
    pub routed_net: Vec<f64>,
    pub boundary: Vec<f64>,
    pub u: Vec<f64>,
    pub y: Vec<f64>,
    pd: Vec<f64>,
    pm: Vec<f64>,
    pb: Vec<f64>,
}

impl StepLedger {
    fn new(sys: &Phs) -> Self {
        let nd = sys.dissipator_names().len();
        let ni = sys.n_inputs();
        let nm = sys.modulated_elements().len();
        let nb = sys.subsystem_ports().len();
        Self {
            dissipated: vec![0.0; nd],
            supplied: vec![0.0; ni],
            routed: vec![0.0; nm],
            routed_net: vec![0.0; nm],
            boundary: vec![0.0; nb],
            u: vec![0.0; ni],
            y: vec![0.0; ni],
            pd: vec![0.0; nd],
            pm: vec![0.0; 2 * nm],
            pb: vec![0.0; nb],
        }
    }

    fn clear(&mut self) {
        for v in [&mut self.dissipated, &mut self.supplied, &mut self.routed, &mut self.routed_net, &mut self.boundary]
        {
            v.fill(0.0);
        }
        self.u.fill(0.0);
        self.y.fill(0.0);
    }

    /// Adds the powers of the evaluation in `ws`, times `h·b` (energy), and `b`·(u, y).
    fn add(&mut self, sys: &Phs, ws: &mut Workspace, h: f64, b: f64) {
        let w = h * b;
        sys.dissipation_inplace(ws, &mut self.pd);
        for (d, p) in self.dissipated.iter_mut().zip(&self.pd) {
            *d += w * p;
        }
        sys.outputs_inplace(ws);
        for j in 0..self.u.len() {
            let (u, y) = (ws.inputs()[j], ws.outputs()[j]);
            self.supplied[j] += w * u * y;
            self.u[j] += b * u;
            self.y[j] += b * y;
        }
        sys.modulated_powers_inplace(ws, &mut self.pm);
        for k in 0..self.routed.len() {
            self.routed[k] += w * self.pm[2 * k];
            self.routed_net[k] += w * (self.pm[2 * k] + self.pm[2 * k + 1]);
        }
        sys.boundary_powers_inplace(ws, &mut self.pb);
        for (e, p) in self.boundary.iter_mut().zip(&self.pb) {
            *e += w * p;
        }
    }

    pub fn total_dissipated(&self) -> f64 {
        self.dissipated.iter().sum()
    }

    pub fn total_supplied(&self) -> f64 {
        self.supplied.iter().sum()
    }
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Statistics {
    /// Steps taken.
    pub steps: usize,
    /// Model evaluations.
    pub evaluations: usize,
    /// Newton iterations, summed over steps.
    pub newton_iterations: usize,
    /// Newton-matrix factorizations.
    pub factorizations: usize,
}

pub(crate) struct Stepper {
    pub method: Method,
    kind: GradientKind,
    tol: f64,
    max_iter: usize,
    pub ws: Workspace,
    newton: Option<NewtonMatrix>,
    lti: bool,
    /// `B = ∂ẋ/∂u` of a linear system as (row, column, value).
    input_flow: Vec<(usize, usize, f64)>,
    factored_h: f64,
    grad: GradientScratch,
    tab: Tableau,
    x1: Vec<f64>,
    xbar: Vec<f64>,
    z: Vec<f64>,
    f: Vec<f64>,
    r: Vec<f64>,
    d: Vec<f64>,
    xt: Vec<f64>,
    /// finite-difference point and flow of the signal coupling (empty without one)
    fd_x: Vec<f64>,
    fd_f: Vec<f64>,
    zs: Vec<f64>,
    fs: Vec<f64>,
    rs: Vec<f64>,
    ds: Vec<f64>,
    pub ledger: StepLedger,
    /// True when some block is sampled: the evaluations of a step then evaluate only the
    /// continuous blocks (period 0 in `periods`) and the others keep their held outputs.
    held: bool,
    /// Each block's sample period in steps ([`BlockClock::periods`](crate::BlockClock::periods)).
    periods: Vec<usize>,
    pub stats: Statistics,
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, &x| amax(m, x))
}

/// `max(m, |v|)` that keeps a NaN (in `m` or `v`), cheaper in hot loops than `f64::max`.
#[inline]
fn amax(m: f64, v: f64) -> f64 {
    let a = v.abs();
    if a > m || a.is_nan() { a } else { m }
}

impl Stepper {
    /// `periods`: each block's sample period in steps ([`BlockClock::periods`](crate::BlockClock::periods));
    /// with any sampled block, a step evaluates only the continuous ones.
    pub fn new(sys: &Phs, method: Method, kind: GradientKind, tol: f64, max_iter: usize, periods: Vec<usize>) -> Self {
        let n = sys.n_states();
        let tab = Tableau::for_method(method);
        let s = tab.s;
        let held = periods.iter().any(|&p| p > 0);
        let which = if held { BlockSelection::Continuous(&periods) } else { BlockSelection::All };
        let newton = method.is_implicit().then(|| NewtonMatrix::new(sys, s, &tab.a, which));
        // a residual cannot be resolved below the round-off of the longest sum forming it (a
        // junction gathering 10⁶ bonds): ask for no less than 4ε per term
        let floor = 4.0 * f64::EPSILON * newton.as_ref().map_or(0, |m| m.longest_sum) as f64;
        let coupled = newton.as_ref().is_some_and(|m| !m.coupling.states.is_empty());
        Self {
            method,
            kind,
            tol: tol.max(floor),
            max_iter,
            ws: sys.workspace(),
            newton,
            lti: sys.is_linear(),
            input_flow: if sys.is_linear() && method.is_implicit() {
                sys.input_flow_matrix().map(|b| b.triplets()).unwrap_or_default()
            } else {
                Vec::new()
            },
            factored_h: f64::NAN,
            grad: GradientScratch::new(sys),
            x1: vec![0.0; n],
            xbar: vec![0.0; n],
            z: vec![0.0; n],
            f: vec![0.0; n],
            r: vec![0.0; n],
            d: vec![0.0; n],
            xt: vec![0.0; n],
            fd_x: vec![0.0; if coupled { n } else { 0 }],
            fd_f: vec![0.0; if coupled { n } else { 0 }],
            zs: vec![0.0; s * n],
            fs: vec![0.0; s * n],
            rs: vec![0.0; s * n],
            ds: vec![0.0; s * n],
            tab,
            ledger: StepLedger::new(sys),
            held,
            periods,
            stats: Statistics::default(),
        }
    }

    /// The first half of an evaluation at `(t, x)`: `∇H(x)`, signals, inputs, structure
    /// (only the continuous blocks when some are sampled).
    fn update(&mut self, sys: &Phs, t: f64, x: &[f64], bs: &[f64]) -> Result<(), PhsError> {
        if self.held {
            sys.update_selected(t, x, bs, BlockSelection::Continuous(&self.periods), &mut self.ws)
        } else {
            sys.update(t, x, bs, &mut self.ws)
        }
    }

    fn eval(
        &mut self,
        sys: &Phs,
        t: f64,
        x: &[f64],
        z: Option<&[f64]>,
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(), PhsError> {
        self.stats.evaluations += 1;
        self.update(sys, t, x, bs)?;
        sys.flow_inplace(z, &mut self.ws, out)
    }

    /// Advances `x` by `h` from `t` into `out`; returns Newton iterations and final residual.
    pub fn step(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        self.ledger.clear();
        self.stats.steps += 1;
        match self.method {
            Method::DiscreteGradient | Method::Midpoint => self.step_dg(sys, t, h, x, bs, out),
            Method::Gauss2 | Method::Gauss3 => self.step_gauss(sys, t, h, x, bs, out),
            Method::Rk4 | Method::Euler => self.step_explicit(sys, t, h, x, bs, out).map(|_| (0, 0.0)),
        }
    }

    /// Refreshes the Newton matrix from the evaluation in `ws` and the Hessian at `at`, and
    /// factors it for the step `h`.
    fn refactor(&mut self, sys: &Phs, at: &[f64], h: f64) -> Result<(), StepFailure> {
        let nm = self.newton.as_mut().expect("implicit method");
        if !nm.refresh(sys, &self.ws, at, h) {
            return Err(StepFailure::Singular);
        }
        self.stats.factorizations += 1;
        self.factored_h = h;

        Ok(())
    }

    /// Residual of the one-stage equation at the candidate `x1`; fills `f`, `r`. Returns
    /// `max |r| / max(|x|, |x1|)`.
    fn residual_dg(&mut self, sys: &Phs, t: f64, h: f64, x: &[f64], cand: &[f64], bs: &[f64]) -> Result<f64, PhsError> {
        let mut scale = 0.0f64;
        for ((xb, &a), &c) in self.xbar.iter_mut().zip(x).zip(cand) {
            *xb = 0.5 * (a + c);
            scale = amax(amax(scale, a), c);
        }
        // with H = ½ Σ kᵢ xᵢ² the discrete gradient is ∇H(x̄), which the update computes
        let exact_at_midpoint = sys.quadratic_diagonal().is_some();
        if !exact_at_midpoint {
            let midpoint = self.method == Method::Midpoint;
            discrete_gradient(sys, self.kind, midpoint, x, cand, &mut self.z, &mut self.grad);
        }
        let (xbar, z) = (std::mem::take(&mut self.xbar), std::mem::take(&mut self.z));
        let mut f = std::mem::take(&mut self.f);
        let res = self.eval(sys, t + 0.5 * h, &xbar, (!exact_at_midpoint).then_some(&z[..]), bs, &mut f);
        self.xbar = xbar;
        self.z = z;
        self.f = f;
        res?;
        let mut norm = 0.0f64;
        for (((r, &c), &a), &f) in self.r.iter_mut().zip(cand).zip(x).zip(&self.f) {
            *r = c - a - h * f;
            norm = amax(norm, *r);
        }
        Ok(norm / if scale > 0.0 { scale } else { 1.0 })
    }

    /// The step of a linear system with its matrix factored for `h`: one solve gives the
    /// midpoint, `(I − h/2 A∇²H) x̄ = x + h/2 B u`, with `u` (and any signal) evaluated at
    /// `(t + h/2, x)`; `x1 = 2x̄ − x`. Exact (to round-off) when nothing depends on `x`
    /// nonlinearly; the residual check that follows decides, and Newton goes on if not.
    fn predict_linear(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        bs: &[f64],
        x1: &mut [f64],
    ) -> Result<(), PhsError> {
        if !sys.update_inputs(t + 0.5 * h, &mut self.ws) {
            self.update(sys, t + 0.5 * h, x, bs)?;
        }
        x1.copy_from_slice(x);
        let u = self.ws.inputs();
        for &(i, j, b) in &self.input_flow {
            x1[i] += 0.5 * h * b * u[j];
        }
        self.newton.as_mut().expect("implicit method").solve(x1);
        for (c, &a) in x1.iter_mut().zip(x) {
            *c = 2.0 * *c - a;
        }
        Ok(())
    }

    fn step_dg(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let n = x.len();
        let mut x1 = std::mem::take(&mut self.x1);
        let mut xt = std::mem::take(&mut self.xt);
        let predicted = self.lti && self.factored_h == h;
        let result = (|| {
            if predicted {
                self.predict_linear(sys, t, h, x, bs, &mut x1)?;
            } else {
                x1.copy_from_slice(x);
            }
            let mut norm = self.residual_dg(sys, t, h, x, &x1, bs)?;
            // the finite-difference coupling makes Newton's rate about 1e-8 instead of
            // quadratic, so one iteration can stop just under the tolerance; the step's balance
            // error is of the order of the last residual times the increment, so a coupled step
            // goes on to a hundredth of it (in practice: one more iteration, round-off balance)
            let tol = if self.newton.as_ref().is_some_and(|m| !m.coupling.states.is_empty()) {
                0.01 * self.tol
            } else {
                self.tol
            };
            // a nonlinear step refreshes the matrix at its first iteration, so that Newton
            // converges quadratically and its last residual is far below the tolerance (the
            // balance error of the step is of the order of that residual times the increment;
            // keeping the last step's matrix saves factorizations but leaves it near the
            // tolerance, measured 2e-12 relative at a contact)
            let (mut iters, mut prev, mut fresh) = (usize::from(predicted), f64::INFINITY, false);
            while norm > tol {
                if iters >= self.max_iter || !norm.is_finite() {
                    return Err(StepFailure::Newton { residual: norm, iterations: iters });
                }
                let reuse = self.lti && self.factored_h == h;
                if !reuse && (!fresh || norm > 0.25 * prev) {
                    self.refresh_one_stage(sys, t, h, x, &x1, bs)?;
                    fresh = true;
                }
                self.d.copy_from_slice(&self.r);
                self.newton.as_mut().expect("implicit method").solve(&mut self.d);
                let mut lambda = 1.0;
                let norm_t = loop {
                    for i in 0..n {
                        xt[i] = x1[i] - lambda * self.d[i];
                    }
                    let nt = self.residual_dg(sys, t, h, x, &xt, bs)?;
                    if nt < norm || lambda < 1.0 / 64.0 {
                        break nt;
                    }
                    lambda *= 0.5;
                };
                x1.copy_from_slice(&xt);
                prev = norm;
                norm = norm_t;
                iters += 1;
            }
            Ok((iters, norm))
        })();
        self.x1 = x1;
        self.xt = xt;
        let (iters, norm) = result?;
        self.stats.newton_iterations += iters;
        // recompute the increment from the converged discrete gradient
        for i in 0..n {
            out[i] = x[i] + h * self.f[i];
        }
        self.ledger.add(sys, &mut self.ws, h, 1.0);
        Ok((iters, norm))
    }

    /// Refreshes and factors the one-stage Newton matrix at the iterate `x1`, whose residual
    /// was the last evaluation: `A∇²H` (with the quotient's exact slope for the discrete
    /// gradient, see [`NewtonMatrix::prepare_dg`]) plus the signal coupling by finite
    /// differences.
    fn refresh_one_stage(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        x1: &[f64],
        bs: &[f64],
    ) -> Result<(), StepFailure> {
        let nm = self.newton.as_mut().expect("implicit method");
        if self.method == Method::DiscreteGradient {
            nm.prepare_dg(sys, &self.ws, x, x1, h);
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

    /// Evaluates stage `i` at `Xᵢ = x + Zᵢ` (time `t + cᵢ h`) into `self.f`.
    fn eval_stage(&mut self, sys: &Phs, t: f64, h: f64, x: &[f64], i: usize, bs: &[f64]) -> Result<(), PhsError> {
        let n = x.len();
        let mut xs = std::mem::take(&mut self.xt);
        let mut f = std::mem::take(&mut self.f);
        for k in 0..n {
            xs[k] = x[k] + self.zs[i * n + k];
        }
        let r = self.eval(sys, t + self.tab.c[i] * h, &xs, None, bs, &mut f);
        self.xt = xs;
        self.f = f;
        r
    }

    /// Stage residuals `Rᵢ = Zᵢ − h Σⱼ aᵢⱼ Fⱼ` at the stage increments in `zs`.
    fn residual_gauss(&mut self, sys: &Phs, t: f64, h: f64, x: &[f64], bs: &[f64]) -> Result<f64, PhsError> {
        let n = x.len();
        let s = self.tab.s;
        for i in 0..s {
            self.eval_stage(sys, t, h, x, i, bs)?;
            self.fs[i * n..(i + 1) * n].copy_from_slice(&self.f);
        }
        let mut scale = max_abs(x);
        for i in 0..s {
            for k in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += self.tab.a[i * s + j] * self.fs[j * n + k];
                }
                self.rs[i * n + k] = self.zs[i * n + k] - h * acc;
                scale = scale.max((x[k] + self.zs[i * n + k]).abs());
            }
        }
        Ok(max_abs(&self.rs) / if scale > 0.0 { scale } else { 1.0 })
    }

    fn step_gauss(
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
            let r = self.eval(sys, t, x, None, bs, &mut f);
            self.f = f;
            r?;
            self.refactor(sys, x, h)?;
        }
        let mut norm = self.residual_gauss(sys, t, h, x, bs)?;
        let (mut iters, mut prev) = (0usize, f64::INFINITY);
        while norm > self.tol {
            if iters >= self.max_iter || !norm.is_finite() {
                return Err(StepFailure::Newton { residual: norm, iterations: iters });
            }
            if !self.lti && norm > 0.5 * prev {
                // slow: refresh at the current last stage point
                let mut at = std::mem::take(&mut self.xbar);
                for k in 0..n {
                    at[k] = x[k] + self.zs[(s - 1) * n + k];
                }
                let r = self.refactor(sys, &at, h);
                self.xbar = at;
                r?;
            }
            self.ds.copy_from_slice(&self.rs);
            self.newton.as_mut().expect("implicit method").solve(&mut self.ds);
            for (z, d) in self.zs.iter_mut().zip(&self.ds) {
                *z -= d;
            }
            prev = norm;
            norm = self.residual_gauss(sys, t, h, x, bs)?;
            iters += 1;
        }
        self.stats.newton_iterations += iters;
        // the update and the quadrature ledger from the converged stages
        out.copy_from_slice(x);
        for i in 0..s {
            self.eval_stage(sys, t, h, x, i, bs)?;
            let b = self.tab.b[i];
            for k in 0..n {
                out[k] += h * b * self.f[k];
            }
            self.ledger.add(sys, &mut self.ws, h, b);
        }
        Ok((iters, norm))
    }

    fn step_explicit(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(), StepFailure> {
        let n = x.len();
        let s = self.tab.s;
        out.copy_from_slice(x);
        let mut xs = std::mem::take(&mut self.xt);
        let mut f = std::mem::take(&mut self.f);
        let result = (|| {
            xs.copy_from_slice(x);
            for i in 0..s {
                if i > 0 {
                    // RK4: stage i uses c_i h times the previous stage's derivative
                    for k in 0..n {
                        xs[k] = x[k] + self.tab.c[i] * h * f[k];
                    }
                }
                self.eval(sys, t + self.tab.c[i] * h, &xs, None, bs, &mut f)?;
                let b = self.tab.b[i];
                for k in 0..n {
                    out[k] += h * b * f[k];
                }
                self.ledger.add(sys, &mut self.ws, h, b);
            }
            Ok(())
        })();
        self.xt = xs;
        self.f = f;
        result
    }
}
