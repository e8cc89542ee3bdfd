//! # phs-solvers: integrators, simulation loop and energy ledger
//!
//! Structure-preserving integrators for compiled port-Hamiltonian systems are the subject of
//! the next milestone; this crate currently re-exports nothing but its name so that the
//! workspace layout is final.
#![warn(missing_docs)]
