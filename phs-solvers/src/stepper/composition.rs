//! The fourth-order discrete gradient: Yoshida's triple jump of three discrete-gradient steps.
//!
//! The discrete-gradient step `Φ_h` is symmetric (`Φ_{−h} ∘ Φ_h = id`: the midpoint of the
//! step, `x̄` and `t + h/2`, is the same read forwards and backwards), so the composition
//! `Φ_{γ₁h} ∘ Φ_{γ₂h} ∘ Φ_{γ₁h}` with `2γ₁ + γ₂ = 1` and `2γ₁³ + γ₂³ = 0` is of order four
//! (Yoshida 1990; Hairer, Lubich & Wanner, *Geometric Numerical Integration*, II.4). Each
//! sub-step keeps its own balance `ΔH + D − S = 0` to round-off, so their sum does: the ledger
//! books the three sub-steps' energies into the one step.
//!
//! The middle sub-step has `γ₂ = −2^⅓ γ₁ ≈ −1.70`: it runs backwards in time. Its dampers return
//! energy (its dissipation is negative) and the two forward sub-steps dissipate more, so that the
//! step's dissipation approximates `∫ ∇Hᵀ R ∇H dt ≥ 0` to fourth order. On a decaying mode
//! `ẋ = −λx` a sub-step `τ` multiplies by `(1 − λτ/2)/(1 + λτ/2)`; the backward one has a pole
//! at `h λ = 2/1.70 ≈ 1.17`, and for `h λ` between 1.13 and 1.20 the whole step amplifies
//! (below, and well above, it damps). The simulation stops such a run with
//! [`SolverError::DampingAmplified`](crate::SolverError::DampingAmplified) after ten steps in a
//! row whose dampers returned energy.
//!
//! A linear model keeps one Newton matrix factored for `γ₁h` and another for `γ₂h`.

use super::{StepAt, StepFailure, Stepper, Stored};
use crate::newton::NewtonMatrix;

/// Consecutive steps whose dissipators return energy (beyond 1e-10 of the energy stored or
/// supplied) that stop a run with [`StepFailure::DampingAmplified`]: an amplified mode returns
/// energy at every step, growing, while the transient of a dissipation starting from zero lasts
/// a step or two.
const AMPLIFIED_STEPS: usize = 10;

/// The composition's own scratch: the states after its first and second sub-steps, and, on a
/// linear model, the Newton matrix of its backward sub-step (swapped with the stepper's around
/// it) with the step it is factored for; the count of steps in a row whose dampers returned
/// energy.
#[derive(Debug, Default)]
pub(super) struct CompositionScratch {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub newton: Option<NewtonMatrix>,
    pub factored_h: f64,
    pub returning_steps: usize,
}

impl CompositionScratch {
    /// For `n` states; `newton`: the backward sub-step's matrix when the model is linear.
    pub(super) fn new(n: usize, newton: Option<NewtonMatrix>) -> Self {
        Self { a: vec![0.0; n], b: vec![0.0; n], newton, factored_h: f64::NAN, returning_steps: 0 }
    }
}

/// The sub-step fractions `γ₁, γ₂, γ₁` with `γ₁ = 1/(2 − 2^⅓)` (they sum to one).
fn sub_steps() -> [f64; 3] {
    let g1 = 1.0 / (2.0 - 2f64.cbrt());
    [g1, 1.0 - 2.0 * g1, g1]
}

impl Stepper {
    /// The triple jump from `at`, `stored` the energy at `at.x` (see the module docs on an
    /// amplified damped mode).
    pub(super) fn step_composed(
        &mut self,
        at: StepAt<'_>,
        stored: Stored<'_>,
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let StepAt { t, h, .. } = at;
        let [g1, g2, g3] = sub_steps();
        let mut xa = std::mem::take(&mut self.comp.a);
        let mut xb = std::mem::take(&mut self.comp.b);
        let result = (|| -> Result<(usize, f64), StepFailure> {
            let (i1, r1) = self.dg_sub_step(at, g1, Some(stored.blocks), &mut xa)?;
            // the backward sub-step, with the other matrix when a linear model keeps both
            // factored (other models refresh theirs at every sub-step anyway)
            let swap = self.comp.newton.is_some();
            if swap {
                self.swap_newton();
            }
            let middle = self.dg_sub_step(StepAt { t: t + g1 * h, x: &xa, ..at }, g2, None, &mut xb);
            if swap {
                self.swap_newton();
            }
            let (i2, r2) = middle?;
            let (i3, r3) = self.dg_sub_step(StepAt { t: t + (g1 + g2) * h, x: &xb, ..at }, g3, None, out)?;
            Ok((i1 + i2 + i3, r1.max(r2).max(r3)))
        })();
        self.comp.a = xa;
        self.comp.b = xb;
        let step = result?;
        self.watch_damping(stored.total)?;
        Ok(step)
    }

    /// Stops a run whose dissipators returned energy for [`AMPLIFIED_STEPS`] steps in a row.
    /// Dissipation is exactly non-negative for the other implicit methods; this one's backward
    /// sub-step returns damper energy, which the forward ones outweigh unless it amplifies a
    /// damped mode: then every step creates energy, more at each. A few steps may show a
    /// negative remainder where a dissipation starts from zero (the fourth-order error of its
    /// quadrature is then as large as the dissipation itself: 8e-11 J against 3e-8 J supplied
    /// at the first step of a driven circuit at rest, two steps of a joint starting to move
    /// against friction: the most in any test); a run of [`AMPLIFIED_STEPS`] is the
    /// instability.
    fn watch_damping(&mut self, stored: f64) -> Result<(), StepFailure> {
        let d = self.ledger.total_dissipated();
        let scale = stored.abs().max(self.ledger.total_supplied().abs());
        if d < -1e-10 * scale && d < -f64::MIN_POSITIVE {
            self.comp.returning_steps += 1;
            if self.comp.returning_steps >= AMPLIFIED_STEPS {
                return Err(StepFailure::DampingAmplified { energy: -d, stored });
            }
        } else {
            self.comp.returning_steps = 0;
        }
        Ok(())
    }

    fn swap_newton(&mut self) {
        std::mem::swap(&mut self.newton, &mut self.comp.newton);
        std::mem::swap(&mut self.factored_h, &mut self.comp.factored_h);
    }
}

#[cfg(test)]
mod tests {
    use super::sub_steps;

    /// The step's factor on `ẋ = −λx`: below one except for `h λ` in (1.13, 1.20).
    #[test]
    fn the_backward_sub_step_amplifies_only_near_its_pole() {
        let midpoint = |z: f64| (1.0 - 0.5 * z) / (1.0 + 0.5 * z);
        let step = |z: f64| sub_steps().iter().map(|&g| midpoint(g * z)).product::<f64>().abs();
        for k in 1..=100_000 {
            let z = k as f64 * 1e-3;
            let grows = step(z) > 1.0;
            assert_eq!(grows, (1.135..1.201).contains(&z), "h λ = {z}: factor {}", step(z));
        }
        // and fourth order where it is accurate: e^{-z} to O(z⁵)
        assert!((step(0.1) - (-0.1f64).exp()).abs() < 1e-6);
    }

    #[test]
    fn triple_jump_conditions() {
        let g = sub_steps();
        // consistency and the third-order condition that lifts a symmetric method to order four
        assert!((g.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(g.iter().map(|c| c.powi(3)).sum::<f64>().abs() < 1e-14);
        assert!(g[1] < 0.0 && g[0] == g[2]);
    }
}
