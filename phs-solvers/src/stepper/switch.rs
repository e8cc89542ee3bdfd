//! Steps of a system with switches (see `phs_core::signal`, *Switches*): the largest admissible
//! σ ∈ [0, 1] of each switch, by trial steps with σ fixed.
//!
//! A step first tries every σ = 1. When a switch's margin at the trial's end is negative, its σ
//! is searched in `[0, 1]` with the others fixed (Gauss–Seidel over the switches, a few sweeps):
//!
//! * the bracket is `lo` admissible (σ = 0 is, by the block's promise) and `hi` not (σ = 1);
//! * the interpolant is `ψ(σ) = m(σ)/σ`, not the margin `m` itself: at a tank's floor `m(0) = 0`
//!   exactly (a closed gate moves no energy) and `m` is positive then negative, while `ψ` is the
//!   power per unit of σ and crosses zero once, where the plant is held. Illinois (regula falsi
//!   that halves the retained end's value after two moves of the same end) converges on it
//!   superlinearly. While `lo` is still 0 (ψ unknown there) the trial is σ = [`SIGMA_RESOLUTION`]:
//!   inadmissible, it decides "closed" (σ = 0) in one trial, the common case of a plant coasting
//!   away from an empty tank; admissible, it gives ψ near 0 for the interpolation;
//! * admissible is a margin `≥ 0`, strictly (a tolerance below zero, taken at every step, would
//!   let the floor drift);
//! * it stops when the margin at `lo` is within [`MARGIN_TOLERANCE`], or the bracket is shorter
//!   than [`SIGMA_RESOLUTION`], or after [`MAX_TRIALS`]; the step is then `lo`, admissible, so the
//!   floor is never crossed.
//!
//! Every trial is an ordinary step with σ fixed (the method's own Newton solve, warm from the
//! last trial), so the accepted step keeps its discrete energy balance exact; it is recomputed
//! at the chosen σ when the last trial was another. A trial whose Newton solve fails counts as
//! inadmissible (it shortens the bracket), except at σ = 0, whose failure is the step's.

use phs_core::{BlockSelection, Gradient, Phs, SwitchSlot};

use super::{StepAt, StepFailure, Stepper, Stored};

/// A margin within this of zero (relative, as the block scales it) decides σ. Admissible is
/// `≥ 0` strictly: a tolerance below zero, taken step after step, would let a floor drift.
pub(crate) const MARGIN_TOLERANCE: f64 = 1e-10;
/// A bracket this short decides σ (`lo` is taken).
pub(crate) const SIGMA_RESOLUTION: f64 = 1e-10;
/// Trials per switch and sweep, at most.
pub(crate) const MAX_TRIALS: usize = 60;
/// Gauss–Seidel sweeps over the switches, at most.
const MAX_SWEEPS: usize = 4;

/// What a step returns (Newton iterations and the last residual, or why it failed).
type StepResult = Result<(usize, f64), StepFailure>;

/// A step's start as the trials see it: where it starts and the energy there.
#[derive(Clone, Copy)]
pub(super) struct Attempt<'a> {
    at: StepAt<'a>,
    stored: Stored<'a>,
}

/// The switches' scratch: their slots, the block state of a trial (σ written in), margins.
#[derive(Default)]
pub(crate) struct SwitchScratch {
    slots: Vec<SwitchSlot>,
    /// The block state a trial runs with: the step's, with each σ in its slot.
    bs: Vec<f64>,
    margins: Vec<f64>,
    /// The σ of the last trial run, per switch (to know whether the accepted one must be rerun).
    last: Vec<f64>,
    /// The time of the evaluation at the end of the last trial, which the workspace holds
    /// (`None` while no trial of this step has evaluated it).
    evaluated_at: Option<f64>,
}

impl SwitchScratch {
    pub fn new(sys: &Phs) -> Self {
        let slots = sys.switch_slots();
        let n = slots.len();
        Self {
            slots,
            bs: vec![0.0; sys.block_state_len()],
            margins: vec![0.0; n],
            last: vec![f64::NAN; n],
            evaluated_at: None,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The switches and the σ each took in the last step, to write into the block state.
    pub fn accepted(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.slots.iter().map(|s| (s.slot, self.bs[s.slot]))
    }

    /// The time at which the last trial evaluated every selected block at its end (with the σ
    /// it ran), when it did: after a successful step that trial is the accepted one.
    pub fn evaluated_at(&self) -> Option<f64> {
        self.evaluated_at
    }
}

impl Stepper {
    /// A step of a system with switches (see the module docs).
    pub(super) fn step_switched(
        &mut self,
        at: StepAt<'_>,
        stored: Stored<'_>,
        out: &mut [f64],
    ) -> Result<(usize, f64), StepFailure> {
        let mut sw = std::mem::take(&mut self.switches);
        sw.bs.copy_from_slice(at.bs);
        for s in &sw.slots {
            sw.bs[s.slot] = 1.0;
        }
        let result = self.solve_switches(Attempt { at, stored }, out, &mut sw);
        self.switches = sw;
        result
    }

    fn solve_switches(&mut self, a: Attempt<'_>, out: &mut [f64], sw: &mut SwitchScratch) -> StepResult {
        let first = self.trial(a, out, sw);
        let mut report = match first {
            Ok(r) if sw.margins.iter().all(|&m| m >= 0.0) => return Ok(r),
            Ok(r) => r,
            // σ = 1 has no solution: the search below may find one
            Err(StepFailure::Newton { .. } | StepFailure::Singular) => (0, f64::NAN),
            Err(e) => return Err(e),
        };
        for _ in 0..MAX_SWEEPS {
            let mut changed = false;
            for k in 0..sw.slots.len() {
                if sw.margins[k] >= 0.0 {
                    continue;
                }
                changed = true;
                report = self.search(k, a, out, sw)?;
            }
            if !changed || sw.margins.iter().all(|&m| m >= 0.0) {
                break;
            }
        }
        Ok(report)
    }

    /// One trial with the σ in `sw.bs`: the step, then the margins at its end (a failed solve
    /// leaves the margins at −∞, inadmissible).
    fn trial(&mut self, a: Attempt<'_>, out: &mut [f64], sw: &mut SwitchScratch) -> StepResult {
        let Attempt { at, stored } = a;
        sw.evaluated_at = None;
        for (k, s) in sw.slots.iter().enumerate() {
            sw.last[k] = sw.bs[s.slot];
        }
        let step = StepAt { bs: &sw.bs, ..at };
        let r = self.step_fixed(step, stored, out);
        if r.is_err() {
            sw.margins.fill(f64::NEG_INFINITY);
            return r;
        }
        let (t, which) =
            (at.t + at.h, if self.held { BlockSelection::Continuous(&self.periods) } else { BlockSelection::All });
        at.sys.update_selected(t, out, &sw.bs, which, Gradient::Compute, &mut self.ws)?;
        sw.evaluated_at = Some(t);
        at.sys.switch_margins(t, out, &sw.bs, &mut self.ws, &mut sw.margins);
        r
    }

    /// The largest admissible σ of switch `k` (the others fixed), its step in `out`.
    fn search(&mut self, k: usize, a: Attempt<'_>, out: &mut [f64], sw: &mut SwitchScratch) -> StepResult {
        let at = a.at;
        let slot = sw.slots[k].slot;
        let (mut hi, hi_margin) = (sw.bs[slot], sw.margins[k]);
        // σ = 0: the fallback, and the margin's constant term
        sw.bs[slot] = 0.0;
        self.stats.switch_trials += 1;
        let closed = self.trial(a, out, sw)?;
        let c = sw.margins[k];
        if c < 0.0 {
            // the block's promise is broken: keep the closed step, the safest there is
            return Ok(closed);
        }
        let (mut lo, mut lo_margin, mut lo_report) = (0.0, c, closed);
        // the latest trials with σ > 0, for the slope line ψ(σ) = (m(σ) − c)/σ
        let mut line = Line::default();
        line.push(hi, hi_margin, c, false);
        // the σ of the step before (a held load changes it slowly) is the first guess
        let mut guess = Some(at.bs[slot]).filter(|&g| g > 0.0 && g < hi);
        for _ in 0..MAX_TRIALS {
            if hi - lo <= SIGMA_RESOLUTION || lo_margin <= MARGIN_TOLERANCE && lo > 0.0 {
                break;
            }
            let sigma = guess.take().unwrap_or_else(|| line.root(c, lo, hi));
            sw.bs[slot] = sigma;
            self.stats.switch_trials += 1;
            let r = self.trial(a, out, sw);
            let m = sw.margins[k];
            match r {
                Ok(report) if m >= 0.0 => {
                    (lo, lo_margin, lo_report) = (sigma, m, report);
                    line.push(sigma, m, c, true);
                }
                Ok(_) => {
                    hi = sigma;
                    line.push(sigma, m, c, false);
                }
                // no solution at this σ: the bracket shrinks, the model keeps its points
                Err(StepFailure::Newton { .. } | StepFailure::Singular) => hi = sigma,
                Err(e) => return Err(e),
            }
        }
        // the step at `lo` (rerun when the last trial was another σ)
        sw.bs[slot] = lo;
        if sw.last[k] != lo {
            self.stats.switch_trials += 1;
            return self.trial(a, out, sw);
        }
        Ok(lo_report)
    }
}

/// The margin's model in a search: `m(σ) = c + σ ψ(σ)` with `c = m(0)` and the slope `ψ`
/// linear through two trials (constant through one). Near a floor `m` is `c` plus a smooth
/// function of σ that vanishes at 0, so the model is exact for a margin quadratic in σ: for a
/// tank landing on its floor (`c > 0`, `m` linear) and for a load held at it (`c = 0`, `m` about
/// `aσ − bσ²`), where a secant on `m` would stall at its root σ = 0. The margin may have a kink
/// at its root (the block's look-ahead starts there), so the two admissible trials nearest the
/// root are preferred, one from each side otherwise.
#[derive(Default)]
struct Line {
    /// The latest admissible and inadmissible trials, `(σ, ψ)`, two of each.
    admissible: [Option<(f64, f64)>; 2],
    inadmissible: Option<(f64, f64)>,
}

impl Line {
    fn push(&mut self, sigma: f64, m: f64, c: f64, admissible: bool) {
        if sigma <= 0.0 || !m.is_finite() {
            return;
        }
        let point = Some((sigma, (m - c) / sigma));
        if admissible {
            self.admissible = [point, self.admissible[0]];
        } else {
            self.inadmissible = point;
        }
    }

    /// The slope line `ψ = p + qσ` through the points preferred (see the type's docs).
    fn slope(&self) -> Option<(f64, f64)> {
        let (a, b) = match (self.admissible, self.inadmissible) {
            ([Some(a), Some(b)], _) if a.0 != b.0 => (a, b),
            ([Some(a), _], Some(b)) if a.0 != b.0 => (a, b),
            ([Some(a), _], _) | ([None, _], Some(a)) => return Some((a.1, 0.0)),
            _ => return None,
        };
        let q = (a.1 - b.1) / (a.0 - b.0);
        Some((a.1 - q * a.0, q))
    }

    /// The next trial in `(lo, hi)`: the model's largest root there, else a point just above
    /// `lo` (the model says nothing larger is admissible: that is checked at once, so that
    /// "closed" is decided in a trial or two), else the midpoint.
    fn root(&self, c: f64, lo: f64, hi: f64) -> f64 {
        let width = hi - lo;
        let Some((p, q)) = self.slope() else { return lo + 0.5 * width };
        // c + p σ + q σ² = 0
        let roots = if q.abs() <= f64::EPSILON * p.abs() {
            [-c / p, f64::NAN]
        } else {
            let d = p * p - 4.0 * q * c;
            if d < 0.0 {
                [f64::NAN; 2]
            } else {
                let r = d.sqrt();
                // the stable pair of formulas
                let w = -0.5 * (p + p.signum() * r);
                [w / q, c / w]
            }
        };
        let inside = roots.iter().copied().filter(|r| r.is_finite() && *r > lo && *r < hi).fold(f64::NAN, f64::max);
        if inside.is_finite() {
            // never the bracket's very ends: each trial must shrink it
            return inside.clamp(lo + 1e-3 * width, hi - 1e-3 * width);
        }
        let below = roots.iter().copied().filter(|r| r.is_finite()).all(|r| r <= lo);
        if below && !roots.iter().all(|r| r.is_nan()) {
            return lo + (1e-6 * width).max(0.5 * SIGMA_RESOLUTION);
        }
        lo + 0.5 * width
    }
}
