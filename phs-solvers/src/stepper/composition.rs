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

use phs_core::Phs;

use super::{StepFailure, Stepper};

/// The sub-step fractions `γ₁, γ₂, γ₁` with `γ₁ = 1/(2 − 2^⅓)` (they sum to one).
fn sub_steps() -> [f64; 3] {
    let g1 = 1.0 / (2.0 - 2f64.cbrt());
    [g1, 1.0 - 2.0 * g1, g1]
}

impl Stepper {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step_composed(
        &mut self,
        sys: &Phs,
        t: f64,
        h: f64,
        x: &[f64],
        h_x: &[f64],
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let [g1, g2, g3] = sub_steps();
        let mut xa = std::mem::take(&mut self.comp_a);
        let mut xb = std::mem::take(&mut self.comp_b);
        let result = (|| {
            let (i1, r1) = self.dg_sub_step(sys, t, h, g1, x, Some(h_x), bs, &mut xa)?;
            // the backward sub-step, with the other matrix when a linear model keeps both
            // factored (other models refresh theirs at every sub-step anyway)
            let swap = self.newton_alt.is_some();
            if swap {
                self.swap_newton();
            }
            let middle = self.dg_sub_step(sys, t + g1 * h, h, g2, &xa, None, bs, &mut xb);
            if swap {
                self.swap_newton();
            }
            let (i2, r2) = middle?;
            let (i3, r3) = self.dg_sub_step(sys, t + (g1 + g2) * h, h, g3, &xb, None, bs, out)?;
            Ok((i1 + i2 + i3, r1.max(r2).max(r3)))
        })();
        self.comp_a = xa;
        self.comp_b = xb;
        result
    }

    fn swap_newton(&mut self) {
        std::mem::swap(&mut self.newton, &mut self.newton_alt);
        std::mem::swap(&mut self.factored_h, &mut self.factored_alt_h);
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
