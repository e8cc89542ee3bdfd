//! A simulation driven from outside between its steps: a controller running on a robot
//! (`phs::runtime`) sets the system's open inputs and signal inputs, samples its blocks at the
//! current time before it steps (so that it can hand out a command at once), and reads its
//! outputs and its energy budget, none of which allocates.
//!
//! The order of one tick of such a run, at `t_k`:
//!
//! 1. [`set_input`](Simulation::set_input) the flows measured over the last period, then
//!    [`step`](Simulation::step) over it (its sampled blocks held from `t_{k−1}`);
//! 2. [`set_signal_input`](Simulation::set_signal_input) the signals measured now, then
//!    [`sample`](Simulation::sample): the blocks due at `t_k` evaluated at `(t_k, x_k)` and
//!    committed, exactly as the next step would have done at its start (which then does not
//!    sample again);
//! 3. [`evaluate_now`](Simulation::evaluate_now): the outputs at `(t_k, x_k)` with the blocks
//!    just sampled, the command held over the coming period.

use phs_core::{BlockSelection, Gradient, Workspace};

use super::Simulation;
use crate::error::SolverError;
use crate::output::Sink;

impl<S: Sink> Simulation<'_, S> {
    /// Sets the open input `input` (in the order of [`Phs::inputs`](phs_core::Phs::inputs))
    /// to `value` from the next step on: a zero-order hold until set again. Inputs the model
    /// drives itself (sources, multipliers) are not affected: their values are computed.
    pub fn set_input(&mut self, input: usize, value: f64) {
        if input < self.sys.inputs().len() {
            self.stepper.ws.set_external(input, value);
            self.sampled_fresh = false;
        }
    }

    /// Sets the system's signal input `k` (in the order of
    /// [`Phs::signal_inputs`](phs_core::Phs::signal_inputs)) from now on, held until set again.
    pub fn set_signal_input(&mut self, k: usize, value: f64) {
        self.stepper.ws.set_signal_input(k, value);
        self.sampled_fresh = false;
    }

    /// Samples the blocks due at the current step's start now, at `(t, x)`: evaluates them
    /// (with the continuous blocks) and commits them. The next [`step`](Simulation::step) then
    /// does not sample them again. Does nothing when no block is due or they were sampled.
    pub fn sample(&mut self) -> Result<(), SolverError> {
        let k = self.k;
        if !self.clock.is_sample_step(k) || self.sampled_k == k {
            return Ok(());
        }
        let (sys, t, ws) = (&*self.sys, self.t, &mut self.stepper.ws);
        sys.update_selected(t, &self.x, &self.block_state, self.clock.sampling(k), Gradient::Compute, ws)
            .map_err(|source| SolverError::Model { time: t, step: k, source })?;
        // the update evaluated every due block at (t, x): their commits need no evaluation
        sys.commit_evaluated(t, &self.x, &mut self.block_state, self.clock.due(k), ws);
        self.sampled_k = k;
        self.sampled_fresh = true;
        Ok(())
    }

    /// Evaluates the system at `(t, x)` now: the continuous blocks (the sampled ones keep the
    /// outputs of their last sample), the co-energy and the outputs `y`, which
    /// [`workspace`](Self::workspace) then holds with the signals. Right after a
    /// [`sample`](Self::sample) with the inputs unchanged, the workspace holds that evaluation
    /// already: only the outputs are formed.
    pub fn evaluate_now(&mut self) -> Result<(), SolverError> {
        let (sys, t, ws) = (&*self.sys, self.t, &mut self.stepper.ws);
        if self.sampled_fresh {
            sys.outputs_inplace(ws);
            return Ok(());
        }
        let periods = self.clock.periods();
        let which =
            if periods.iter().any(|&p| p > 0) { BlockSelection::Continuous(periods) } else { BlockSelection::All };
        sys.update_selected(t, &self.x, &self.block_state, which, Gradient::Compute, ws)
            .map_err(|source| SolverError::Model { time: t, step: self.k, source })?;
        sys.outputs_inplace(ws);
        Ok(())
    }

    /// The workspace of the last evaluation: its [`outputs`](Workspace::outputs) and
    /// [`signals`](Workspace::signals) after [`evaluate_now`](Self::evaluate_now).
    pub fn workspace(&self) -> &Workspace {
        &self.stepper.ws
    }

    /// The energy stored now (J), as the ledger books it.
    pub fn stored_energy(&self) -> f64 {
        self.booking.h_now
    }

    /// The energy stored now in the energy block `b` (in the order of
    /// [`Phs::energy_blocks`](phs_core::Phs::energy_blocks)); NaN past the last.
    pub fn block_energy(&self, b: usize) -> f64 {
        self.sys.energy_blocks().get(b).map_or(f64::NAN, |blk| blk.energy(&self.x))
    }

    /// The energy dissipated since the start (J).
    pub fn dissipated(&self) -> f64 {
        self.booking.cum_dissipated
    }

    /// The energy supplied through the inputs since the start (J, + into the system).
    pub fn supplied(&self) -> f64 {
        self.booking.cum_supplied
    }

    /// The balance residual `ΔH + D − S` of the last step (J; 0 before the first).
    pub fn last_residual(&self) -> f64 {
        self.booking.last_residual
    }

    /// The work so far: steps, evaluations, Newton iterations, factorizations.
    pub fn statistics(&self) -> &crate::Statistics {
        &self.stepper.stats
    }

    /// The discrete port pair of the last step, `(ū, ȳ)`, one entry per input: `h ū ȳ` is
    /// the energy each input supplied over it.
    pub fn last_port_pair(&self) -> (&[f64], &[f64]) {
        (&self.stepper.ledger.u, &self.stepper.ledger.y)
    }
}
