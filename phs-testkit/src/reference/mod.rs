//! Reference systems shared by tests, examples, benchmarks and the book.
//!
//! Each function builds a bond graph with the element names the docs and tests use (the
//! hand-derived matrices of the driven systems and of the chain are pinned in
//! `phs-core/tests/it/matrices.rs`). As diffsol keeps its test models, a system with a known analytic
//! solution sits in the same file as that solution:
//!
//! | system | file | analytic solution |
//! |---|---|---|
//! | [`damped_oscillator`] | `linear_oscillator.rs` | [`mass_spring_damper_solution`] (any damping) |
//! | [`lossless_oscillator`] | `linear_oscillator.rs` | [`mass_spring_damper_solution`] with `b = 0` |
//! | [`hardening_oscillator`], [`pendulum`] | `nonlinear_oscillators.rs` | none (compared with a fine Gauss 3 run) |
//! | [`mass_spring_damper`], [`series_rlc`], [`dc_motor`], [`modulated_lever`] | `driven.rs` | none |
//! | [`chain`], [`hardening_chain`], [`star`] (and their model files [`chain_file`], [`star_file`]) | `networks.rs` | none (scale and benchmarks) |
//!
//! [`ORDER_TEST_STEPS`], the steps at which every integrator shows its nominal order against
//! [`mass_spring_damper_solution`], sits with them in `linear_oscillator.rs`.
//!
//! ```
//! use phs_core::compile;
//! use phs_solvers::{Method, SimulationOptions, simulate};
//! use phs_testkit::reference::{damped_oscillator, lossless_oscillator, mass_spring_damper_solution};
//! let (m, k, q0, p0, t_end) = (1.0, 4.0, 1.0, 0.0, 2.0);
//! for (b, graph) in [(0.4, damped_oscillator(m, k, 0.4, q0, p0)?), (0.0, lossless_oscillator(m, k, q0, p0)?)] {
//!     let sys = compile(&graph)?;
//!     let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::Gauss3, 1e-2, t_end))?;
//!     let (q, p) = mass_spring_damper_solution(m, k, b, q0, p0, t_end);
//!     // states in order: mass.p, spring.q
//!     assert!((run.final_state[0] - p).abs() < 1e-9 && (run.final_state[1] - q).abs() < 1e-9);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod driven;
mod linear_oscillator;
mod networks;
mod nonlinear_oscillators;
mod pendulum_period;

pub use driven::{DcMotor, dc_motor, mass_spring_damper, modulated_lever, series_rlc};
pub use linear_oscillator::{ORDER_TEST_STEPS, damped_oscillator, lossless_oscillator, mass_spring_damper_solution};
pub use networks::{chain, chain_file, hardening_chain, star, star_file};
pub use nonlinear_oscillators::{hardening_oscillator, pendulum};
pub use pendulum_period::{crossing_period, elliptic_k, pendulum_period};
