//! When each signal block runs in one simulation: the per-block sample periods.
//!
//! A block's [`BlockTiming`] (its own, or set by `phs_elements::Timed` or a model file's
//! `mode`/`rate`) and the run's [`SignalMode`] give it a period in steps: 0 for a continuous
//! block (evaluated at every evaluation point), `k ≥ 1` for a block sampled every `k` steps
//! (at steps `0, k, 2k, …`, i.e. at `t_start + j·k·dt`). Blocks of the same period form a
//! rate group; groups of different periods coexist, and a step is a sample step of every
//! group whose period divides it. See [`phs_core::signal`'s docs](phs_core::SignalBlock) and
//! the [simulation loop](crate::Simulation) for the order of evaluations within a step.

use phs_core::{BlockSelection, BlockTiming, Phs};

use crate::error::SolverError;
use crate::options::{SignalMode, period_steps};

/// The sample period of every block of a system for one run ([`BlockClock::new`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockClock {
    periods: Vec<usize>,
    /// The distinct nonzero periods, ascending.
    groups: Vec<usize>,
}

impl BlockClock {
    /// Resolves every block's period: [`BlockTiming::Continuous`] → 0,
    /// [`BlockTiming::Sampled`] → `1/(rate·dt)` steps (an error naming the block unless that is
    /// a whole number ≥ 1), [`BlockTiming::Default`] → the run's `mode` (0, or the run's
    /// `samples_every`, already checked by [`SimulationOptions::schedule`](crate::SimulationOptions::schedule)).
    /// A block with a switch is continuous (0); its own sampling rate is an error naming it.
    /// A continuous block that passes a sampled block's output through
    /// ([`Phs::pass_through_sources`]) takes that block's period.
    pub fn new(sys: &Phs, dt: f64, mode: SignalMode) -> Result<Self, SolverError> {
        let default = match mode {
            SignalMode::Continuous => 0,
            SignalMode::Sampled { rate } => period_steps(rate, dt).map_err(|e| SolverError::InvalidOption {
                option: "rate".into(),
                value: format!("{rate:?}"),
                reason: e.reason,
            })?,
        };
        let switched: Vec<usize> = sys.switch_slots().iter().map(|s| s.block).collect();
        let mut periods = Vec::new();
        for (b, (name, timing)) in sys.block_names().zip(sys.block_timings()).enumerate() {
            periods.push(match timing {
                // the step solves for a switch's value: its block is evaluated at every point
                _ if switched.contains(&b) => match timing {
                    BlockTiming::Sampled { rate } => {
                        let reason = "a block with a switch is continuous (each step solves for its value)".into();
                        return Err(SolverError::InvalidBlockRate {
                            block: name.to_owned(),
                            rate,
                            reason,
                            fractional: false,
                        });
                    }
                    _ => 0,
                },
                BlockTiming::Default => default,
                BlockTiming::Continuous => 0,
                BlockTiming::Sampled { rate } => period_steps(rate, dt).map_err(|e| SolverError::InvalidBlockRate {
                    block: name.to_owned(),
                    rate,
                    reason: e.reason,
                    fractional: e.fractional,
                })?,
            });
        }
        // a block that copies a sampled block's output (a part's signal port) holds its value
        // between that block's samples as well: sampled with it, it is left out of every
        // evaluation between them, with the same values everywhere (chains resolve in turn)
        let sources = sys.pass_through_sources();
        let mut changed = true;
        while changed {
            changed = false;
            for (b, src) in sources.iter().enumerate() {
                if let Some(src) = *src
                    && periods[b] == 0
                    && periods[src] > 0
                {
                    periods[b] = periods[src];
                    changed = true;
                }
            }
        }
        let mut groups: Vec<usize> = periods.iter().copied().filter(|&p| p > 0).collect();
        groups.sort_unstable();
        groups.dedup();
        Ok(Self { periods, groups })
    }

    /// Each block's period in steps (0: continuous), in the order of [`Phs::block_names`].
    pub fn periods(&self) -> &[usize] {
        &self.periods
    }

    /// The distinct sample periods (steps), ascending; empty when every block is continuous.
    pub fn rate_groups(&self) -> &[usize] {
        &self.groups
    }

    /// True when some block is sampled.
    pub fn any_sampled(&self) -> bool {
        !self.groups.is_empty()
    }

    /// True when step `k` is a sample instant of some block.
    pub fn is_sample_step(&self, k: usize) -> bool {
        self.groups.iter().any(|&p| k.is_multiple_of(p))
    }

    /// The blocks evaluated at every evaluation point: every block when none is sampled.
    pub fn continuous(&self) -> BlockSelection<'_> {
        if self.any_sampled() { BlockSelection::Continuous(&self.periods) } else { BlockSelection::All }
    }

    /// The blocks evaluated at a sample step `k`: the continuous ones and those due.
    pub fn sampling(&self, k: usize) -> BlockSelection<'_> {
        BlockSelection::ContinuousAndDue { periods: &self.periods, step: k }
    }

    /// The blocks committed at a sample step `k`: those due.
    pub fn due(&self, k: usize) -> BlockSelection<'_> {
        BlockSelection::Due { periods: &self.periods, step: k }
    }
}
