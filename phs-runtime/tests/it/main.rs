//! The runtime against the sampled-data simulation: replays bit for bit, the coupled model's
//! trajectory, faults, allocations.

mod cartesian;
mod faults;
mod replay;
mod stateful;
mod support;
