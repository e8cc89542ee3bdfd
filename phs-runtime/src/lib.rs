//! # A phs part as a controller on a robot
//!
//! The part file that was audited in simulation runs in the robot's control loop, tick for
//! tick the same: [`Part`] compiles it alone (its power ports and signal inputs become the
//! controller's inputs, the ports' conjugate variables and its signal outputs its outputs), and
//! [`Controller::tick`] advances its own states (the tank, stateful blocks) over one period at
//! a fixed rate, exactly as the sampled-data simulation of the closed loop ([`ClosedLoop`])
//! does, so that feeding it the measurements of a simulated run reproduces that run's commands
//! bit for bit.
//!
//! ## One tick
//!
//! At `t_k = k T` (`T = 1/rate`) the controller receives, in the order of
//! [`Part::inputs`], each power port's flow now and its integral since the start (a velocity
//! port: the velocity and the position `q_k` from the encoders), and each signal input now (a
//! desired position). It
//!
//! 1. steps its states over `[t_{k−1}, t_k]` with each port's flow held at its mean over the
//!    period, `(q_k − q_{k−1})/T` (the discrete gradient: the energy through the port over the
//!    period is the port's effort times its displacement, booked exactly: the zero-order-hold
//!    booking of the simulation);
//! 2. samples its blocks at `(t_k, x_k)` with the flows and signals now (the law of the energy
//!    tank: the stiffness, damping and force within the limits);
//! 3. returns the port efforts at `(t_k, x_k)` (the command to hold over the coming period)
//!    and its signal outputs.
//!
//! Nothing in a tick allocates, locks or panics (but the tick whose step fails: it keeps the
//! error, whose message names the element, once). Newton's iterations are capped
//! ([`ControllerOptions::max_iterations`]). A non-finite input gives zero on every output and
//! [`Faults::NON_FINITE_INPUT`] for that tick (the step takes a non-finite flow as zero, and
//! a non-finite signal keeps its last value); a step that fails (Newton, the model) or does not
//! balance gives zero outputs and latches [`Faults::STEP_FAILED`] until [`Controller::reset`];
//! a held command that did more work than the tank could pay is [`Faults::OVERDRAWN`].
//!
//! ```
//! use phs_runtime::{Part, ControllerOptions};
//! let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
//!     .join("../examples/models/parts/energy_tank_controller.toml");
//! let part = Part::from_file(&path)?;
//! assert_eq!(part.input_names(), ["plant.f", "plant.f.integral", "x_d"]);
//! let mut ctrl = part.controller(ControllerOptions::at(1000.0))?;
//! let mut out = vec![0.0; part.outputs().len()];
//! // at rest at x = 0, asked to go to 0.1 m: k_co · 0.1 = 10 N towards it, through the tank
//! let faults = ctrl.tick(&[0.0, 0.0, 0.1], &mut out);
//! assert!(faults.is_empty());
//! let force = out[part.output_index("plant.e").unwrap()];
//! assert!((force + 10.0).abs() < 1e-12, "{force}"); // power into the controller: −10 N
//! # Ok::<(), phs_runtime::RuntimeError>(())
//! ```
#![forbid(unsafe_code)]

mod closed_loop;
mod controller;
mod error;
mod part;

pub use closed_loop::{ClosedLoop, Connection, Recording};
pub use controller::{Budget, Controller, ControllerOptions, Faults, MAX_ITERATIONS};
pub use error::{RuntimeError, TickError};

/// The highest rate a controller ticks at (Hz): 1 GHz. Far faster, a tick's increment `h f`
/// of a state falls below the state's last digit, and the states stand still.
pub const MAX_RATE: f64 = 1e9;
pub use part::{Channel, ChannelKind, LAW_RATE, Part, sample_law_at};
