//! What drives the inputs of a compiled system: the outside (a time profile, an external input)
//! or the model's own state (a modulated source fed back from what it measures).

use super::{BlockSource, InputDrive, Phs};

impl Phs {
    /// For each input (in the order of [`inputs`](Self::inputs)), whether it is driven by the
    /// model's own state: a modulated source whose signal is computed, through any chain of
    /// blocks, from a state or a measured effort or flow. Such an input is an element inside
    /// the model (positive velocity feedback is an active element), not a port through which
    /// the outside supplies energy; an input driven by a time profile, by an external input or
    /// by blocks that read only the time is a port.
    pub fn inputs_driven_by_state(&self) -> Vec<bool> {
        let mut from_state = vec![false; self.signal_names.len()];
        for &bi in &self.block_order {
            let b = &self.blocks[bi];
            let reads_state = b.inputs.iter().any(|src| match *src {
                BlockSource::State(_) | BlockSource::Measure(_) => true,
                BlockSource::Signal(s) => from_state.get(s).copied().unwrap_or(false),
            });
            // a block with state remembers what it read; its inputs decide as above
            for s in b.outputs.clone() {
                from_state[s] = reads_state;
            }
        }
        self.inputs
            .iter()
            .map(|i| match i.drive {
                InputDrive::Signal(s) => from_state.get(s).copied().unwrap_or(false),
                InputDrive::Time(_) | InputDrive::External => false,
                // a constraint's force, inside the model (its supply vanishes at every step)
                InputDrive::Multiplier => true,
            })
            .collect()
    }
}
