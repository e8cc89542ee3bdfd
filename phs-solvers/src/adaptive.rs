//! The diffsol bridge: adaptive, error-controlled integration (BDF, ESDIRK34, TR-BDF2) of a
//! compiled system, for comparison with the structure-preserving schemes and for stiff models.
//!
//! These methods control the local error, not the energy balance: use them as a reference
//! solution, and the discrete gradient for energy audits. The right-hand side is
//! `ẋ = F(∇H(x))` from the compiled system and the Jacobian `∂ẋ/∂x = A ∇²H` is exact for the
//! junction structure and resistive laws (signals are treated as frozen in the Jacobian, as in
//! the implicit integrators). Signal blocks are evaluated continuously with their initial
//! discrete state (no commits). The code is monomorphised once here (dense nalgebra back-end),
//! so callers compile fast.

use std::cell::RefCell;

use diffsol::{MatrixCommon, NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod};
use phs_core::{FlowJacobian, Phs, Workspace};

use crate::error::SolverError;

/// Which adaptive method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AdaptiveMethod {
    /// Variable-order BDF (like MATLAB's ode15s).
    #[default]
    Bdf,
    /// Singly diagonally implicit Runge–Kutta of order 4 (3 embedded).
    Esdirk34,
    /// TR-BDF2 (order 2).
    TrBdf2,
}

/// Options of [`simulate_adaptive`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOptions {
    /// Method.
    pub method: AdaptiveMethod,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Step limit.
    pub max_steps: usize,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self { method: AdaptiveMethod::Bdf, rtol: 1e-8, atol: 1e-10, max_steps: 1_000_000 }
    }
}

/// The states at the requested times.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveResult {
    /// The requested output times.
    pub times: Vec<f64>,
    /// The state at each output time.
    pub states: Vec<Vec<f64>>,
    /// Steps the method took.
    pub steps: usize,
}

struct Model<'a> {
    sys: &'a Phs,
    ws: Workspace,
    jac: FlowJacobian,
    a: Vec<f64>,
    hess: Vec<f64>,
    x: Vec<f64>,
    f: Vec<f64>,
    hv: Vec<f64>,
    block_state: Vec<f64>,
    error: Option<phs_core::PhsError>,
}

impl Model<'_> {
    fn rhs(&mut self, t: f64) {
        let (x, mut f) = (std::mem::take(&mut self.x), std::mem::take(&mut self.f));
        if let Err(e) = self.sys.rhs(t, &x, &self.block_state, &mut self.ws, &mut f) {
            self.error.get_or_insert(e);
            f.fill(f64::NAN);
        }
        self.x = x;
        self.f = f;
    }

    /// `(A ∇²H) v` at the current `x`.
    fn jac_mul(&mut self, t: f64, v: &[f64]) -> &[f64] {
        self.rhs(t);
        self.jac.fill(&self.ws, &mut self.a);
        self.sys.hessian_blocks_inplace(&self.x, &mut self.hess);
        // ∇²H v, block by block
        let mut off = 0;
        for b in self.sys.energy_blocks() {
            for i in 0..b.len {
                let mut s = 0.0;
                for k in 0..b.len {
                    s += self.hess[off + i + k * b.len] * v[b.start + k];
                }
                self.hv[b.start + i] = s;
            }
            off += b.len * b.len;
        }
        for i in 0..self.x.len() {
            self.f[i] = self.jac.row(i).map(|(e, c)| self.a[e] * self.hv[c]).sum();
        }
        &self.f
    }
}

/// Integrates `sys` from `x0` at `t_eval[0]` and returns the states at `t_eval` (increasing).
pub fn simulate_adaptive(
    sys: &Phs,
    x0: &[f64],
    t_eval: &[f64],
    opts: AdaptiveOptions,
) -> Result<AdaptiveResult, SolverError> {
    let n = sys.n_states();
    let invalid = |option: &str, value: String, reason: &str| SolverError::InvalidOption {
        option: option.into(),
        value,
        reason: reason.into(),
    };
    if x0.len() != n {
        return Err(invalid("initial state length", x0.len().to_string(), &format!("the system has {n} states")));
    }
    if t_eval.is_empty() || t_eval.windows(2).any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater)) {
        return Err(invalid("t_eval", format!("{} times", t_eval.len()), "must be non-empty and strictly increasing"));
    }
    let t0 = t_eval.first().copied().unwrap_or(0.0);
    crate::consistency::check_start_of(sys, "the adaptive method", false, t0, x0)?;
    let hess_len = sys.energy_blocks().iter().map(|b| b.len * b.len).sum();
    let jac = sys.flow_jacobian();
    let model = RefCell::new(Model {
        sys,
        ws: sys.workspace(),
        a: vec![0.0; jac.nnz()],
        jac,
        hess: vec![0.0; hess_len],
        x: vec![0.0; n],
        f: vec![0.0; n],
        hv: vec![0.0; n],
        block_state: sys.initial_block_state(),
        error: None,
    });
    let fail = |e: diffsol::error::DiffsolError| SolverError::InvalidOption {
        option: "adaptive integration".into(),
        value: format!("{:?}", opts.method),
        reason: e.to_string(),
    };
    let x0v = x0.to_vec();
    let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .t0(t_eval[0])
        .rtol(opts.rtol)
        .atol([opts.atol])
        .rhs_implicit(
            |x, _p, t, y| {
                let mut m = model.borrow_mut();
                m.x.copy_from_slice(&x[..n]);
                m.rhs(t);
                y[..n].copy_from_slice(&m.f);
            },
            |x, _p, t, v, y| {
                let mut m = model.borrow_mut();
                m.x.copy_from_slice(&x[..n]);
                let out = m.jac_mul(t, &v[..n]);
                y[..n].copy_from_slice(out);
            },
        )
        .init(move |_p, _t, y| y[..n].copy_from_slice(&x0v), n)
        .build()
        .map_err(fail)?;
    problem.ode_options.max_number_timesteps = opts.max_steps;
    let (ys, steps) = match opts.method {
        AdaptiveMethod::Bdf => {
            let mut s = problem.bdf::<NalgebraLU<f64>>().map_err(fail)?;
            let (ys, _) = s.solve_dense(t_eval).map_err(fail)?;
            (ys, s.get_statistics().number_of_steps)
        }
        AdaptiveMethod::Esdirk34 => {
            let mut s = problem.esdirk34::<NalgebraLU<f64>>().map_err(fail)?;
            let (ys, _) = s.solve_dense(t_eval).map_err(fail)?;
            (ys, s.get_statistics().number_of_steps)
        }
        AdaptiveMethod::TrBdf2 => {
            let mut s = problem.tr_bdf2::<NalgebraLU<f64>>().map_err(fail)?;
            let (ys, _) = s.solve_dense(t_eval).map_err(fail)?;
            (ys, s.get_statistics().number_of_steps)
        }
    };
    if let Some(e) = model.borrow_mut().error.take() {
        return Err(SolverError::Model { time: f64::NAN, step: 0, source: e });
    }
    let ys = ys.inner();
    let states = (0..t_eval.len()).map(|j| (0..n).map(|i| ys[(i, j)]).collect()).collect();
    Ok(AdaptiveResult { times: t_eval.to_vec(), states, steps })
}
