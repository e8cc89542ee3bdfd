//! The switches of a compiled system (see `crate::signal`'s module docs, *Switches*): where
//! their values live in the blocks' state, and their margins after a trial step.

use super::Phs;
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

    /// Each switch's margin ([`SignalBlock::switch_margin`](crate::SignalBlock::switch_margin))
    /// at time `t`, from the last update of `ws` (at the end of a trial step, at `x`) into
    /// `out`, in the order of [`switch_slots`](Self::switch_slots).
    pub fn switch_margins(&self, t: f64, x: &[f64], block_state: &[f64], ws: &mut Workspace, out: &mut [f64]) {
        let mut k = 0;
        for (bi, b) in self.blocks.iter().enumerate() {
            if b.block.switch_slot().is_some() {
                self.gather_block_inputs(bi, x, ws);
                out[k] = b.block.switch_margin(t, &ws.block_in[..b.inputs.len()], &block_state[b.state.clone()]);
                k += 1;
            }
        }
    }
}
