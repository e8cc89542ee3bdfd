//! The signal blocks' part of an evaluation: gathering a block's inputs, evaluating it (a
//! system's signal input read from the workspace, a part's signal port copied, any other block
//! called), and committing the blocks' discrete states once per accepted step or sample.

use super::eval::Workspace;
use super::{BlockSelection, BlockSource, InputDrive, Phs};
use crate::error::{PhsError, Result};
use crate::signal::SignalContext;

impl Phs {
    /// Gathers block `bi`'s inputs into `ws.block_in` (from `x`, the signals and the
    /// measurements of the last update).
    #[inline(always)]
    pub(super) fn gather_block_inputs(&self, bi: usize, x: &[f64], ws: &mut Workspace) {
        let b = &self.blocks[bi];
        for (k, src) in b.inputs.iter().enumerate() {
            ws.block_in[k] = match *src {
                BlockSource::State(i) => x[i],
                BlockSource::Signal(s) => ws.atoms[s],
                BlockSource::Measure(r) => self.meas.row_dot_atoms(r, &ws.atoms, &ws.v),
            };
        }
    }

    /// Evaluates block `bi` at `(t, x)` (its inputs gathered, its outputs checked, the inputs
    /// it drives set). Inlined into the evaluation's loop over the blocks: a controller's dozen
    /// blocks a dozen times a step made the calls cost more than the copies they do.
    #[inline(always)]
    pub(super) fn eval_block(
        &self,
        bi: usize,
        t: f64,
        x: &[f64],
        block_state: &[f64],
        ws: &mut Workspace,
    ) -> Result<()> {
        let b = &self.blocks[bi];
        if let Some(k) = b.external {
            // a signal input of the whole system: the value its caller set
            ws.atoms[b.outputs.start] = ws.signal_in[k];
            return Ok(());
        }
        let uoff = self.n_states() + self.resistors.len();
        self.gather_block_inputs(bi, x, ws);
        if b.pass_through {
            // a part's signal port: its input, copied (a controller's dozen evaluations a
            // step pass through half a dozen of them)
            let v = ws.block_in[0];
            ws.atoms[b.outputs.start] = v;
            if !v.is_finite() {
                return Err(self.non_finite_output(bi, b.outputs.start));
            }
        } else {
            self.eval_signal_block(bi, t, block_state, ws)?;
        }
        for &j in &b.drives {
            if let InputDrive::Signal(s) = self.inputs[j].drive {
                ws.v[uoff + j] = ws.atoms[s];
            }
        }
        Ok(())
    }

    /// Calls block `bi`'s [`evaluate`](crate::SignalBlock::evaluate) on the inputs gathered
    /// in the workspace, and checks its outputs.
    fn eval_signal_block(&self, bi: usize, t: f64, block_state: &[f64], ws: &mut Workspace) -> Result<()> {
        let b = &self.blocks[bi];
        let ctx =
            SignalContext { time: t, inputs: &ws.block_in[..b.inputs.len()], state: &block_state[b.state.clone()] };
        let (start, end) = (b.outputs.start, b.outputs.end);
        b.block
            .evaluate(&ctx, &mut ws.atoms[start..end])
            .map_err(|e| PhsError::SignalBlock { block: b.name.to_string(), message: e.message })?;
        if let Some(k) = ws.atoms[start..end].iter().position(|v| !v.is_finite()) {
            return Err(self.non_finite_output(bi, start + k));
        }
        Ok(())
    }

    /// The error for block `bi`'s output `signal` that came out NaN or infinite (out of line:
    /// the evaluation's loop keeps only the test).
    #[cold]
    #[inline(never)]
    fn non_finite_output(&self, bi: usize, signal: usize) -> PhsError {
        PhsError::NonFinite {
            element: self.blocks[bi].name.to_string(),
            what: format!("output '{}'", self.signal_names[signal]),
        }
    }

    /// Commits the blocks' discrete state once per accepted step or sample: each selected
    /// block, in dependency order, sees its inputs at `(t, x)` (with the outputs of the blocks
    /// before it computed from their state before the commit; unselected blocks keep their
    /// last outputs) and updates its state.
    pub fn commit_blocks(
        &self,
        t: f64,
        x: &[f64],
        block_state: &mut [f64],
        which: BlockSelection<'_>,
        ws: &mut Workspace,
    ) -> Result<()> {
        if !(0..self.blocks.len()).any(|b| which.includes(b)) {
            return Ok(());
        }
        let n = self.n_states();
        self.gradient_inplace(x, &mut ws.v[..n]);
        let uoff = n + self.resistors.len();
        for (j, inp) in self.inputs.iter().enumerate() {
            if let InputDrive::Time(f) = &inp.drive {
                ws.v[uoff + j] = f.value(t);
            }
        }
        self.fill_direct(x, ws, false)?;
        for &bi in &self.block_order {
            let b = &self.blocks[bi];
            if !which.includes(bi) {
                continue;
            }
            self.eval_block(bi, t, x, block_state, ws)?;
            b.block.commit(t, &ws.block_in[..b.inputs.len()], &mut block_state[b.state.clone()]);
        }
        Ok(())
    }

    /// [`commit_blocks`](Self::commit_blocks) right after an update at `(t, x)`, this very `t`,
    /// that evaluated every selected block (a sample; a switched step's last trial): the
    /// workspace holds their outputs already, so each selected block with a state only gathers
    /// its inputs and commits; a block without state has nothing to commit. The same states as
    /// `commit_blocks`, without evaluating again.
    pub fn commit_evaluated(
        &self,
        t: f64,
        x: &[f64],
        block_state: &mut [f64],
        which: BlockSelection<'_>,
        ws: &mut Workspace,
    ) {
        for &bi in &self.block_order {
            let b = &self.blocks[bi];
            if b.state.is_empty() || !which.includes(bi) {
                continue;
            }
            self.gather_block_inputs(bi, x, ws);
            b.block.commit(t, &ws.block_in[..b.inputs.len()], &mut block_state[b.state.clone()]);
        }
    }
}
