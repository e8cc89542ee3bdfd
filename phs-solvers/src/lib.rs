//! # phs-solvers: structure-preserving integrators, simulation loop and energy ledger
//!
//! Integrates a compiled [`phs_core::Phs`] with integrators that keep its energy balance:
//!
//! | [`Method`] | scheme | order | per-step balance |
//! |---|---|---|---|
//! | `discrete-gradient` | `x' = x + h F(∇̄H(x, x'))`, `F` at the midpoint | 2 | exact (round-off) for any `H` |
//! | `midpoint` | implicit midpoint | 2 | exact for quadratic `H` |
//! | `gauss2`, `gauss3` | Gauss–Legendre collocation | 4, 6 | quadrature balance exact; `ΔH` exact for quadratic `H` |
//! | `rk4`, `euler` | explicit references | 4, 1 | none (drift; Euler creates energy) |
//!
//! A [`Simulation`] produces a [`Trace`] (time, states, discrete inputs and outputs, signals,
//! energies; CSV export) and a [`Ledger`] (energy stored, dissipated, supplied and routed per
//! element and subsystem, the per-step residual `ΔH + D − S`, an [`Audit`] with a passivity
//! verdict). [`assert_power_balance`] and [`assert_passive`] turn the audit into test
//! assertions. A failed run returns a [`SimulationFailure`] with the error (time, step,
//! residual, iterations) and the partial trace.
//!
//! [`simulate_adaptive`] bridges to diffsol (BDF, ESDIRK34, TR-BDF2 with error control), for
//! reference solutions and stiff models.
//!
//! Signal blocks are evaluated in [`SignalMode::Continuous`] (inside every evaluation of the
//! scheme) or [`SignalMode::Sampled`] (zero-order hold at a rate). Because the junction
//! structure is skew for *any* signal values, the discrete balance stays exact in both modes:
//! a held MTF ratio moves exactly the work done over the sample.
//!
//! ```
//! use phs_core::BondGraph;
//! use phs_elements::{Mass, Spring};
//! use phs_solvers::{Method, SimulationOptions, simulate};
//! let mut g = BondGraph::new();
//! let v = g.add_one("v")?;
//! let m = g.add("mass", Mass::new(1.0).with_initial(1.0))?;
//! let k = g.add("spring", Spring::new(1.0))?;
//! g.bond(v, m)?;
//! g.bond(v, k)?;
//! let sys = phs_core::compile(&g)?;
//! let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 0.1, 10.0)).unwrap();
//! let h = run.trace.column("H").unwrap();
//! assert!((h[h.len() - 1] - h[0]).abs() < 1e-14); // a lossless oscillator keeps its energy
//! # Ok::<(), phs_core::PhsError>(())
//! ```
#![forbid(unsafe_code)]

#[cfg(feature = "adaptive")]
mod adaptive;
mod banded;
mod clock;
mod consistency;
mod debug;
mod error;
mod gradient;
mod ledger;
mod linear;
mod method;
mod newton;
mod options;
mod output;
mod result;
mod simulation;
mod stepper;
mod sums;
mod trace;

#[cfg(feature = "adaptive")]
pub use adaptive::{AdaptiveMethod, AdaptiveOptions, AdaptiveResult, simulate_adaptive};
pub use clock::BlockClock;
pub use consistency::start_state;
pub use error::SolverError;
pub use gradient::QUOTIENT_THRESHOLD;
pub use ledger::{
    AUDIT_TOLERANCE, AUDIT_TOLERANCE_RANGE, Audit, Finding, FlowEntry, Ledger, PartEntry, PortFlowEntry, PortSetEntry,
    RoutedEntry, StepTotals, StorageEntry, SubsystemEntry, UnboundedStorage, assert_no_external_supply, assert_passive,
    assert_passive_wrt, assert_power_balance,
};
pub use linear::DENSE_LIMIT;
pub use method::{GradientKind, Method};
pub use options::{
    DEFAULT_MAX_TRACE_BYTES, MAX_STEPS, Schedule, SignalMode, SimulationOptions, StartMode, TRACE_RESERVE_BYTES,
};
pub use output::{
    Columns, Csv, CsvSink, Discard, JsonLines, JsonLinesSink, LineFormat, LineSink, Sink, Tee, csv_field, push_number,
};
pub use result::{SimulationFailure, SimulationResult, unsigned_zeros};
pub use simulation::{Simulation, simulate, simulate_into};
pub use stepper::{ROUND_OFF_MARGIN, SMALLEST_SCALE, Statistics};
pub use trace::{ColumnId, ColumnView, MissingColumn, Thinned, Trace, columns};
pub use trace::{trace_column_definitions, trace_columns};
