//! Explicit Runge–Kutta from its tableau (RK4, Euler): the references that keep no balance
//! (RK4 drifts, Euler creates energy), with the ledger by the same quadrature as the update.

use phs_core::PhsError;

use super::{CoEnergy, StepAt, StepFailure, Stepper};

/// Explicit Runge–Kutta's own scratch: a stage point and the stage rates (`s × n`).
#[derive(Debug, Default)]
pub(super) struct ExplicitScratch {
    pub xs: Vec<f64>,
    pub ks: Vec<f64>,
}

impl ExplicitScratch {
    /// For `s` stages of `n` states.
    pub(super) fn new(s: usize, n: usize) -> Self {
        Self { xs: vec![0.0; n], ks: vec![0.0; s * n] }
    }
}

impl Stepper {
    /// `Kᵢ = F(t + cᵢh, x + h Σ_{j<i} aᵢⱼ Kⱼ)`, `x' = x + h Σ bᵢ Kᵢ`; the stage rates are kept in
    /// `fs`.
    pub(super) fn step_explicit(&mut self, at: StepAt<'_>, out: &mut [f64]) -> Result<(), StepFailure> {
        let StepAt { sys, t, h, x, bs } = at;
        let n = x.len();
        let s = self.tab.s;
        debug_assert!(self.tab.is_explicit());
        out.copy_from_slice(x);
        let mut xs = std::mem::take(&mut self.explicit.xs);
        let mut ks = std::mem::take(&mut self.explicit.ks);
        let result = (|| {
            for i in 0..s {
                xs.copy_from_slice(x);
                for j in 0..i {
                    let a = self.tab.a(i, j);
                    if a != 0.0 {
                        for k in 0..n {
                            xs[k] += h * a * ks[j * n + k];
                        }
                    }
                }
                let ki = &mut ks[i * n..(i + 1) * n];
                self.eval(sys, t + self.tab.c[i] * h, &xs, CoEnergy::Gradient, bs, ki)?;
                let b = self.tab.b[i];
                for k in 0..n {
                    out[k] += h * b * ki[k];
                }
                self.ledger.add(sys, &mut self.ws, h, b);
            }
            Ok::<(), PhsError>(())
        })();
        self.explicit.xs = xs;
        self.explicit.ks = ks;
        Ok(result?)
    }
}
