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
//!   superlinearly; while `lo` is still 0 (ψ unknown there) the trial is `hi/10`, so that a σ*
//!   near 0 is reached in a few trials and "only σ = 0 is admissible" is decided below
//!   [`SIGMA_RESOLUTION`];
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

use phs_core::{BlockSelection, Phs, SwitchSlot};

use super::{StepAt, StepFailure, Stepper, Stored};

/// A margin within this of zero (relative, as the block scales it) decides σ. Admissible is
/// `≥ 0` strictly: a tolerance below zero, taken step after step, would let a floor drift.
pub(crate) const MARGIN_TOLERANCE: f64 = 1e-12;
/// A bracket this short decides σ (`lo` is taken).
pub(crate) const SIGMA_RESOLUTION: f64 = 1e-10;
/// Trials per switch and sweep, at most.
pub(crate) const MAX_TRIALS: usize = 60;
/// Gauss–Seidel sweeps over the switches, at most.
const MAX_SWEEPS: usize = 4;

/// The switches' scratch: their slots, the block state of a trial (σ written in), margins.
#[derive(Default)]
pub(crate) struct SwitchScratch {
    slots: Vec<SwitchSlot>,
    /// The block state a trial runs with: the step's, with each σ in its slot.
    bs: Vec<f64>,
    margins: Vec<f64>,
    /// The σ of the last trial run, per switch (to know whether the accepted one must be rerun).
    last: Vec<f64>,
}

impl SwitchScratch {
    pub fn new(sys: &Phs) -> Self {
        let slots = sys.switch_slots();
        let n = slots.len();
        Self { slots, bs: vec![0.0; sys.block_state_len()], margins: vec![0.0; n], last: vec![f64::NAN; n] }
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The switches and the σ each took in the last step, to write into the block state.
    pub fn accepted(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.slots.iter().map(|s| (s.slot, self.bs[s.slot]))
    }
}

/// One end of a search's bracket.
#[derive(Clone, Copy)]
struct End {
    sigma: f64,
    /// ψ = m/σ (None at σ = 0, where it is not known).
    psi: Option<f64>,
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
        let result = self.solve_switches(at, stored, out, &mut sw);
        self.switches = sw;
        result
    }

    fn solve_switches(
        &mut self,
        at: StepAt<'_>,
        stored: Stored<'_>,
        out: &mut [f64],
        sw: &mut SwitchScratch,
    ) -> Result<(usize, f64), StepFailure> {
        let first = self.trial(at, stored, out, sw);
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
                report = self.search(k, at, stored, out, sw)?;
            }
            if !changed || sw.margins.iter().all(|&m| m >= 0.0) {
                break;
            }
        }
        Ok(report)
    }

    /// One trial with the σ in `sw.bs`: the step, then the margins at its end (a failed solve
    /// leaves the margins at −∞, inadmissible).
    fn trial(
        &mut self,
        at: StepAt<'_>,
        stored: Stored<'_>,
        out: &mut [f64],
        sw: &mut SwitchScratch,
    ) -> Result<(usize, f64), StepFailure> {
        for (k, s) in sw.slots.iter().enumerate() {
            sw.last[k] = sw.bs[s.slot];
        }
        let step = StepAt { bs: &sw.bs, ..at };
        let r = self.step_fixed(step, stored, out);
        if r.is_err() {
            sw.margins.fill(f64::NEG_INFINITY);
            return r;
        }
        let which = if self.held { BlockSelection::Continuous(&self.periods) } else { BlockSelection::All };
        at.sys.switch_margins(at.t + at.h, out, &sw.bs, which, &mut self.ws, &mut sw.margins)?;
        r
    }

    /// The largest admissible σ of switch `k` (the others fixed), its step in `out`.
    fn search(
        &mut self,
        k: usize,
        at: StepAt<'_>,
        stored: Stored<'_>,
        out: &mut [f64],
        sw: &mut SwitchScratch,
    ) -> Result<(usize, f64), StepFailure> {
        let slot = sw.slots[k].slot;
        let hi_sigma = sw.bs[slot];
        let mut hi = End { sigma: hi_sigma, psi: finite(sw.margins[k] / hi_sigma) };
        let mut lo = End { sigma: 0.0, psi: None };
        let mut lo_margin = f64::NAN;
        let mut same_end = 0i32;
        let mut last = None;
        for _ in 0..MAX_TRIALS {
            if hi.sigma - lo.sigma <= SIGMA_RESOLUTION || lo_margin.abs() <= MARGIN_TOLERANCE {
                break;
            }
            let sigma = match (lo.psi, hi.psi) {
                (Some(pl), Some(ph)) if pl > ph => {
                    let s = lo.sigma + pl * (hi.sigma - lo.sigma) / (pl - ph);
                    s.clamp(lo.sigma + 0.01 * (hi.sigma - lo.sigma), hi.sigma - 0.01 * (hi.sigma - lo.sigma))
                }
                (None, _) => hi.sigma * 0.1,
                _ => 0.5 * (lo.sigma + hi.sigma),
            };
            sw.bs[slot] = sigma;
            self.stats.switch_trials += 1;
            let r = self.trial(at, stored, out, sw);
            let m = sw.margins[k];
            let end = End { sigma, psi: finite(m / sigma) };
            if r.is_ok() && m >= 0.0 {
                lo = end;
                lo_margin = m;
                last = Some(r?);
                same_end = if same_end > 0 { same_end + 1 } else { 1 };
            } else {
                if let Err(e @ (StepFailure::Model(_) | StepFailure::DampingAmplified { .. })) = r {
                    return Err(e);
                }
                hi = end;
                same_end = if same_end < 0 { same_end - 1 } else { -1 };
            }
            // Illinois: the end that stayed put twice counts for half
            if same_end >= 2 {
                hi.psi = hi.psi.map(|p| 0.5 * p);
            } else if same_end <= -2 {
                lo.psi = lo.psi.map(|p| 0.5 * p);
            }
        }
        // the step at `lo` (rerun when the last trial was another σ, or none was admissible yet)
        if sw.last[k] != lo.sigma || last.is_none() || sw.margins[k] < 0.0 {
            sw.bs[slot] = lo.sigma;
            self.stats.switch_trials += 1;
            return self.trial(at, stored, out, sw);
        }
        sw.bs[slot] = lo.sigma;
        last.ok_or(StepFailure::Singular)
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}
