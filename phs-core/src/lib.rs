//! # phs-core: bond graphs, port-Hamiltonian systems and their compilation
//!
//! `phs-core` holds the model graph ([`BondGraph`]), the interfaces that elements implement
//! ([`StorageLaw`], [`ResistiveLaw`], [`TimeFunction`], [`SignalBlock`]), PHS written directly
//! ([`DirectPhs`]), the compiler ([`compile`]) and the compiled system ([`Phs`]):
//!
//! ```text
//! ẋ = (J(x,m) − R(x,m)) ∇H(x) + G(x,m) u,     y = G(x,m)ᵀ ∇H(x),     J = −Jᵀ,  R = Rᵀ ⪰ 0
//! ```
//!
//! The element library with physical parameters lives in `phs-elements`; the integrators in
//! `phs-solvers`. Most users depend on the facade crate `phs`.
//!
//! ## Quick start: a PHS written directly
//!
//! ```
//! use phs_core::{DirectPhs, Matrix, QuadraticEnergy, Variable};
//! // mass–spring–damper: x = (q, p), H = k q²/2 + p²/2m, force input on the mass
//! let (m, k, b) = (1.0, 100.0, 20.0);
//! let msd = DirectPhs::builder(&["q", "p"], QuadraticEnergy::diagonal(&[k, 1.0 / m]))
//!     .interconnection(Matrix::from_rows(&[&[0.0, 1.0], &[-1.0, 0.0]]))
//!     .dissipation(Matrix::from_rows(&[&[0.0, 0.0], &[0.0, b]]))
//!     .port("force", Variable::Effort, &[0.0, 1.0])
//!     .build("msd")?;
//! let sys = msd.compile("msd")?;
//! let mats = sys.matrices_at_initial()?;
//! assert_eq!(mats.interconnection.to_rows(), vec![vec![0.0, 1.0], vec![-1.0, 0.0]]);
//! assert_eq!(mats.dissipation.get(1, 1), 20.0);
//! assert_eq!(sys.state_names(), ["msd.q", "msd.p"]);
//! # Ok::<(), phs_core::PhsError>(())
//! ```
//!
//! ## Sign and naming conventions
//!
//! * A bond carries an effort `e` and a flow `f`; power `e·f` flows in the bond's direction
//!   (from [`bond`](BondGraph::bond)'s first argument to its second).
//! * Every element's port variables count power *into* the element: for a storage `e·f = dH/dt`,
//!   for a resistor `e·f ≥ 0` is lost. Sources count power *out*: `u·y` is the power they supply.
//! * C-type storage (spring, capacitor): state `q`, effort `e = H'(q)`, `q̇ = f`.
//!   I-type storage (mass, inductor): state `p`, flow `f = H'(p)`, `ṗ = e`.
//! * Mechanical: effort = force (N), flow = velocity (m/s); rotational: torque (N·m), angular
//!   velocity (rad/s); electrical: voltage (V), current (A).
//! * TF: `e₁ = n e₂`, `f₂ = n f₁`; GY: `e₁ = r f₂`, `e₂ = r f₁` (bond into port 0, out of port 1).
//! * Names are hierarchical with `.`: states `mass.p`, `controller.tank.s`; inputs `force.e`
//!   with conjugate output `force.f`; signals `law.k_c`. The same names become trace columns.
//!
//! ## Principal types
//!
//! | type | role |
//! |---|---|
//! | [`BondGraph`] | builder: elements, junctions, bonds, signal links, subsystems |
//! | [`Element`], [`ElementKind`] | what a node is (the library builds these) |
//! | [`DirectPhs`], [`Matrix`] | a PHS written as matrices |
//! | [`Interconnection`] | joins systems through their ports |
//! | [`compile`] | graph → [`Phs`] |
//! | [`causality`], [`CausalityReport`] | the causal stroke of every bond and the causal problems (for drawings) |
//! | [`Phs`], [`Workspace`] | the compiled system and its allocation-free evaluation |
//! | [`StateId`], [`SignalId`], [`InputId`], … | typed ids: a name resolved once ([`Phs::state_id`], [`Phs::signal_id`]) |
//! | [`Subsystem`] | an embedded instance and the states, storages, dissipators, inputs, signals and ports that came from it ([`Phs::subsystems`]) |
//! | [`PhsMatrices`], [`SparseMatrix`] | `J`, `R`, `G` at a point |
//! | [`DenseLu`] | the one dense LU (resistive loops, small Newton matrices) |
//! | [`PhsError`] | every error, with the culprit's name |
#![forbid(unsafe_code)]

mod compile;
pub mod constraint;
mod direct;
mod element;
mod error;
mod graph;
mod interconnect;
mod laws;
mod linalg;
mod name;
pub mod signal;
mod system;

pub use compile::{
    BondCausality, BondEnd, CausalityProblem, CausalityReport, ConstraintMode, causality, compile, compile_with,
};
pub use constraint::{Constraint, ConstraintKind, SystemConstraint};
pub use direct::{DirectPhs, DirectPhsBuilder, DirectPort, FillFn, Matrix, QuadraticEnergy};
pub use element::{
    Dissipator, Drive, Element, ElementKind, IntoElement, JunctionKind, PortCount, Ratio, Source, Storage, StorageKind,
    Variable,
};
pub use error::{PhsError, Result};
pub use graph::{BondGraph, BondId, BondInfo, ElementId, LinkInfo, Measure, PortRef, Quantity};
pub use interconnect::{Interconnection, Part};
pub use laws::{
    Hamiltonian, LawSource, ParameterViolation, ResistiveLaw, StorageLaw, TimeFunction, invert_monotone,
    quadratic_energy, rust_literal,
};
pub use linalg::DenseLu;
pub use name::Name;
pub use signal::{
    BlockTiming, Probe, SignalBlock, SignalContext, SignalDirection, SignalError, SignalRelay, probe_block_name,
    probe_column,
};
pub use system::{
    BlockSelection, EnergyBlock, EnergyLaw, Gradient, InputDrive, InputPort, Phs, PhsMatrices, ResistiveForm,
    ResistivePort, SparseMatrix, StateInfo, SwitchSlot, Workspace,
};
pub use system::{DIAGONAL_PROBE_STATES, FlowJacobian, PowerBalance, SignalCoupling, UnboundedEnergy};
pub use system::{DissipatorId, EnergyBlockId, InputId, PortId, SignalId, StateId, Subsystem, SubsystemId};
pub use system::{EnergyLayout, QuadraticBlock, ScalarBlock};
