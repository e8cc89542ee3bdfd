//! The storage laws laid out for the loops that run every Newton iteration.
//!
//! An [`EnergyBlock`] describes a storage for people and reports: its element's name, its
//! states, its law. A step's loops need three of those things for a one-state block and
//! nothing else, and on a model of 10⁵ storages walking the 80-byte blocks made the load of each
//! block's law tag the costliest instruction of the discrete gradient (the blocks do not stay
//! in the cache between passes). [`EnergyLayout`] keeps the same blocks split by kind, in
//! 16- and 24-byte entries, so that each loop streams only what it reads and branches on
//! nothing per block.

use std::sync::Arc;

use super::program::index32;
use super::{EnergyBlock, EnergyLaw};
use crate::laws::StorageLaw;

/// A one-state block with `H = k x²/2`.
#[derive(Debug, Clone, Copy)]
pub struct QuadraticBlock {
    /// Position in [`Phs::energy_blocks`](super::Phs::energy_blocks).
    pub block: u32,
    /// Its state.
    pub state: u32,
    /// Its stiffness (or inverse mass, capacitance, ...).
    pub k: f64,
}

/// A one-state block with any other law.
#[derive(Debug, Clone)]
pub struct ScalarBlock {
    /// Position in [`Phs::energy_blocks`](super::Phs::energy_blocks).
    pub block: u32,
    /// Its state.
    pub state: u32,
    /// Its law (the same `Arc` as the block's).
    pub law: Arc<dyn StorageLaw>,
}

/// The energy blocks of a compiled system split by kind, each list in block order
/// ([`Phs::energy_layout`](super::Phs::energy_layout)).
#[derive(Debug, Clone, Default)]
pub struct EnergyLayout {
    /// One-state quadratic blocks.
    pub quadratic: Vec<QuadraticBlock>,
    /// Other one-state blocks.
    pub scalar: Vec<ScalarBlock>,
    /// Positions of the blocks with several states (direct PHS elements).
    pub vector: Vec<u32>,
}

impl EnergyLayout {
    /// The layout of `blocks` (built once, after the laws have been relocated).
    pub(crate) fn new(blocks: &[EnergyBlock]) -> Self {
        let mut layout = Self::default();
        for (i, b) in blocks.iter().enumerate() {
            let (block, state) = (index32(i), index32(b.start));
            match (&b.law, b.quadratic) {
                (EnergyLaw::Scalar(_), Some(k)) => layout.quadratic.push(QuadraticBlock { block, state, k }),
                (EnergyLaw::Scalar(law), None) => layout.scalar.push(ScalarBlock { block, state, law: law.clone() }),
                (EnergyLaw::Vector(_), _) => layout.vector.push(block),
            }
        }
        layout
    }
}
