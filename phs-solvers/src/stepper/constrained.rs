//! The discrete-gradient and midpoint steps of a port-Hamiltonian DAE: the states' one-stage
//! equation and the constraint equations solved together for `(x', λ)`.
//!
//! ```text
//! x' − x − h F(e, λ_in) = 0,      e = ∇̄H(x, x') + Σ λ_c ∇̄g_c(x, x')     (holonomic c)
//! g_c(x') = 0                                                          (holonomic c)
//! y_c(e, λ_in) = 0                                                     (multiplier c)
//! ```
//!
//! `∇̄g_c` is Gonzalez's discrete derivative of `g_c` (`∇g(x̄)` corrected along `Δ` so that
//! `g(x') − g(x) = ∇̄g·Δ` exactly), so a holonomic multiplier's work over the step,
//! `λ (g(x') − g(x))`, vanishes with the constraint at both nodes; a multiplier input's supply
//! `λ y` vanishes with its output. The midpoint rule differs only in `∇̄H` (`∇H(x̄)` instead):
//! the constraints keep the discrete derivative, so their work vanishes there too.
//!
//! Newton runs on all `n + m` unknowns with a dense matrix of forward differences (one
//! evaluation per unknown at each refresh), so it includes the constraint block and the
//! multipliers' coupling exactly (to the differences' accuracy): the systems this serves are
//! mechanisms and small circuits. As in the ODE step, the new state is `x + h F` of the last
//! residual, at the accepted iterate.

use phs_core::{ConstraintKind, DenseLu, Phs, PhsError};

use super::{CoEnergy, SMALLEST_SCALE, StepAt, StepFailure, Stepper};
use crate::gradient::{Segment, discrete_gradient, gonzalez};
use crate::method::Method;

/// The constrained step's scratch (empty for a system without constraints).
#[derive(Debug, Default)]
pub(crate) struct ConstrainedScratch {
    /// `[x'; λ]`, the Newton iterate, its trial and direction.
    u: Vec<f64>,
    trial: Vec<f64>,
    dir: Vec<f64>,
    /// The residual vector at the last evaluated iterate, and at a difference's point.
    r: Vec<f64>,
    r_fd: Vec<f64>,
    /// The co-energy the structure is evaluated with (`∇̄H` plus the multipliers' part).
    e: Vec<f64>,
    /// A constraint's gradient at its midpoint (the longest constrained block).
    grad: Vec<f64>,
    /// The Newton matrix, `(n + m)²`.
    lu: DenseLu,
    /// The multipliers of the last accepted step (the next step starts from them).
    pub lambda: Vec<f64>,
    /// The constraints the step solves for (indices of [`Phs::constraints`]: not those solved
    /// out of the equations), in the order of `lambda`.
    pub active: Vec<usize>,
    /// The last accepted step's increment `x' − x`: the next step starts from it.
    last_increment: Vec<f64>,
    /// `lu` holds a factored matrix (of an earlier step, or this one's).
    factored: bool,
}

impl ConstrainedScratch {
    pub(super) fn new(sys: &Phs) -> Self {
        let active: Vec<usize> =
            (0..sys.constraints().len()).filter(|&c| sys.constraints()[c].is_solved_by_step()).collect();
        let (n, m) = (sys.n_states(), active.len());
        if m == 0 {
            return Self::default();
        }
        let longest = active
            .iter()
            .map(|&c| match &sys.constraints()[c].kind {
                ConstraintKind::Holonomic { states, .. } => states.len(),
                ConstraintKind::Multiplier { .. } => 0,
            })
            .max()
            .unwrap_or(0);
        let v = |k: usize| vec![0.0; k];
        Self {
            u: v(n + m),
            trial: v(n + m),
            dir: v(n + m),
            r: v(n + m),
            r_fd: v(n + m),
            e: v(n),
            grad: v(longest),
            lu: DenseLu::new(n + m),
            lambda: v(m),
            active,
            last_increment: v(n),
            factored: false,
        }
    }
}

impl Stepper {
    /// One discrete-gradient (or midpoint) step of a system with constraints.
    pub(super) fn constrained_step(
        &mut self,
        at: StepAt<'_>,
        h_x: &[f64],
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let StepAt { sys, h, x, .. } = at;
        let (n, m) = (x.len(), self.con.active.len());
        let mut u = std::mem::take(&mut self.con.u);
        let mut trial = std::mem::take(&mut self.con.trial);
        let mut dir = std::mem::take(&mut self.con.dir);
        // the start: the last step's increment again (zero at the first), its multipliers
        for i in 0..n {
            u[i] = x[i] + self.con.last_increment[i];
        }
        u[n..].copy_from_slice(&self.con.lambda);
        let result = (|| {
            let mut norm = self.constrained_residual(at, h_x, &u, out)?;
            // the balance error of a step is about its last residual times the multipliers'
            // and the increment's scale: go on to the round-off floor
            let tol = (4.0 * f64::EPSILON).max(1e-6 * self.tol);
            let mut iterations = 0;
            // the matrix of an earlier step is kept while Newton converges fast with it;
            // refreshed (by differences) when it does not, or there is none yet
            let mut fresh = false;
            let mut prev = f64::INFINITY;
            while norm > tol {
                if iterations >= self.max_iter || !norm.is_finite() {
                    return Err(StepFailure::Newton { residual: norm, iterations });
                }
                if !self.con.factored || norm > 0.25 * prev {
                    // (the differences leave `r` at `u`; the trial below evaluates again)
                    self.constrained_matrix(at, h_x, &mut u, out)?;
                    fresh = true;
                }
                dir.copy_from_slice(&self.con.r);
                self.con.lu.solve(&mut dir);
                let mut step = 1.0;
                let norm_t = loop {
                    for ((t, &a), &d) in trial.iter_mut().zip(u.iter()).zip(dir.iter()) {
                        *t = a - step * d;
                    }
                    let nt = self.constrained_residual(at, h_x, &trial, out)?;
                    if nt < norm || step < 1.0 / 64.0 {
                        break nt;
                    }
                    step *= 0.5;
                };
                std::mem::swap(&mut u, &mut trial);
                iterations += 1;
                // a step that no longer halves the residual is at the round-off floor: below
                // 64ε whatever the matrix, below the tolerance's margin with a fresh one
                let floor = if fresh { super::driver::ROUND_OFF_MARGIN * self.tol } else { 64.0 * f64::EPSILON };
                if norm_t > 0.5 * norm && norm_t <= floor {
                    norm = norm_t.min(norm);
                    break;
                }
                prev = norm;
                norm = norm_t;
            }
            Ok((iterations, norm))
        })();
        if result.is_ok() {
            for i in 0..n {
                self.con.last_increment[i] = out[i] - x[i];
            }
            self.con.lambda.copy_from_slice(&u[n..n + m]);
        }
        self.con.u = u;
        self.con.trial = trial;
        self.con.dir = dir;
        let (iterations, norm) = result?;
        self.stats.newton_iterations += iterations;
        self.ledger.add(sys, &mut self.ws, h, 1.0);
        Ok((iterations, norm))
    }

    /// The residual at `u = [x'; λ]` into `con.r` (raw: `x' − x − h f`, then each
    /// constraint's), `out = x + h f`; returns the largest relative entry (the states' to
    /// `max(|x|, |x'|)`, a holonomic constraint's to `|∇̄g|·max(1, |x'|)`, a multiplier's
    /// output to the co-energy's largest entry).
    fn constrained_residual(
        &mut self,
        at: StepAt<'_>,
        h_x: &[f64],
        u: &[f64],
        out: &mut [f64],
    ) -> Result<f64, PhsError> {
        let StepAt { sys, t, h, x, bs } = at;
        let n = x.len();
        let (x1, lambda) = u.split_at(n);
        for i in 0..n {
            self.one.xbar[i] = 0.5 * (x[i] + x1[i]);
        }
        let midpoint = self.method == Method::Midpoint;
        let mut e = std::mem::take(&mut self.con.e);
        discrete_gradient(sys, self.one.kind, midpoint, Segment { x, x1, h_x }, &mut e, &mut self.one.grad);
        let mut worst = 0.0f64;
        let mut multipliers = false;
        for (c, &k) in self.con.active.iter().enumerate() {
            match &sys.constraints()[k].kind {
                ConstraintKind::Holonomic { states, function } => {
                    let g = &function.0;
                    let (a, b) = (&x[states.clone()], &x1[states.clone()]);
                    let grad = &mut self.con.grad[..states.len()];
                    g.gradient(&self.one.xbar[states.clone()], grad);
                    let g1 = g.energy(b);
                    gonzalez(a, b, grad, || g1 - g.energy(a));
                    let mut norm2 = 0.0;
                    for (k, cb) in grad.iter().enumerate() {
                        norm2 += cb * cb;
                        e[states.start + k] += lambda[c] * cb;
                    }
                    let scale = a.iter().chain(b).fold(1.0f64, |m, v| m.max(v.abs()));
                    self.con.r[n + c] = g1;
                    worst = worst.max(g1.abs() / (norm2.sqrt() * scale).max(SMALLEST_SCALE));
                }
                ConstraintKind::Multiplier { input, .. } => {
                    self.ws.set_external(*input, lambda[c]);
                    multipliers = true;
                }
            }
        }
        let xbar = std::mem::take(&mut self.one.xbar);
        let mut f = std::mem::take(&mut self.one.f);
        let res = self.eval(sys, t + 0.5 * h, &xbar, CoEnergy::Given(&e), bs, &mut f);
        self.one.xbar = xbar;
        let e_scale = e.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(SMALLEST_SCALE);
        self.con.e = e;
        if let Err(err) = res {
            self.one.f = f;
            return Err(err);
        }
        if multipliers {
            sys.outputs_inplace(&mut self.ws);
            for (c, &k) in self.con.active.iter().enumerate() {
                if let ConstraintKind::Multiplier { input, .. } = sys.constraints()[k].kind {
                    let y = self.ws.outputs()[input];
                    self.con.r[n + c] = y;
                    worst = worst.max(y.abs() / e_scale);
                }
            }
        }
        let (mut rx, mut sx) = (0.0f64, 0.0f64);
        let mut finite = true;
        for i in 0..n {
            let hf = h * f[i];
            out[i] = x[i] + hf;
            let r = x1[i] - x[i] - hf;
            self.con.r[i] = r;
            finite &= r.is_finite();
            rx = rx.max(r.abs());
            sx = sx.max(x[i].abs()).max(x1[i].abs());
        }
        self.one.f = f;
        let norm = (rx / sx.max(SMALLEST_SCALE)).max(worst);
        Ok(if finite && self.con.r[n..].iter().all(|v| v.is_finite()) { norm } else { f64::NAN })
    }

    /// The Newton matrix `∂r/∂u` at `u` by forward differences, factored.
    fn constrained_matrix(
        &mut self,
        at: StepAt<'_>,
        h_x: &[f64],
        u: &mut [f64],
        out: &mut [f64],
    ) -> Result<(), StepFailure> {
        let nu = u.len();
        // the residual at `u` is kept in `r_fd` while the differences overwrite `r`
        self.con.r_fd.copy_from_slice(&self.con.r);
        for j in 0..nu {
            let keep = u[j];
            let delta = f64::EPSILON.sqrt() * keep.abs().max(1.0);
            u[j] = keep + delta;
            let r = self.constrained_residual(at, h_x, u, out);
            u[j] = keep;
            r?;
            let (r, base) = (&self.con.r, &self.con.r_fd);
            let col = &mut self.con.lu.matrix_mut()[j * nu..(j + 1) * nu];
            for i in 0..nu {
                col[i] = (r[i] - base[i]) / delta;
            }
        }
        std::mem::swap(&mut self.con.r, &mut self.con.r_fd);
        self.con.factored = self.con.lu.factor();
        if !self.con.factored {
            return Err(StepFailure::Singular);
        }
        self.stats.factorizations += 1;
        Ok(())
    }
}
