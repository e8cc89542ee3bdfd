//! The switches of a compiled system (see `crate::signal`'s module docs, *Switches*): where
//! their values live in the blocks' state, and their margins after a trial step.

use super::{BlockSelection, Gradient, Phs};
use crate::error::Result;
use crate::system::Workspace;

/// One switch: the block that has it and the index of its σ in the whole block state
/// ([`Phs::initial_block_state`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SwitchSlot {
    /// The block's index, in the order of [`Phs::block_names`].
    pub block: usize,
    /// The index of σ in the block state.
    pub slot: usize,
}

impl Phs {
    /// The switches, in the blocks' order.
    pub fn switch_slots(&self) -> Vec<SwitchSlot> {
        self.blocks
            .iter()
            .enumerate()
            .filter_map(|(block, b)| b.block.switch_slot().map(|k| SwitchSlot { block, slot: b.state.start + k }))
            .collect()
    }

    /// The name of block `block` (an index of [`Phs::block_names`]).
    pub fn block_name(&self, block: usize) -> Option<&str> {
        self.blocks.get(block).map(|b| b.name.as_str())
    }

    /// Evaluates at `(t, x)` (the end of a trial step; the blocks in `which`, the others keep
    /// their held outputs) and writes each switch's margin
    /// ([`SignalBlock::switch_margin`](crate::SignalBlock::switch_margin)) into `out`, in the
    /// order of [`switch_slots`](Self::switch_slots).
    pub fn switch_margins(
        &self,
        t: f64,
        x: &[f64],
        block_state: &[f64],
        which: BlockSelection<'_>,
        ws: &mut Workspace,
        out: &mut [f64],
    ) -> Result<()> {
        self.update_selected(t, x, block_state, which, Gradient::Compute, ws)?;
        let mut k = 0;
        for (bi, b) in self.blocks.iter().enumerate() {
            if b.block.switch_slot().is_some() {
                self.gather_block_inputs(bi, x, ws);
                out[k] = b.block.switch_margin(t, &ws.block_in[..b.inputs.len()], &block_state[b.state.clone()]);
                k += 1;
            }
        }
        Ok(())
    }
}
