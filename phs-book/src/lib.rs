//! # phs-book: every figure and generated table of the book, from real runs
//!
//! [`generate`] writes SVG figures into `DIR/figures/` and Markdown tables and command
//! transcripts into `DIR/generated/`; `cargo run --release --example book_figures -- book/src`
//! runs it for the book (nothing is written to the working directory). The book includes these
//! files; the book test (`tests/it/book.rs`) regenerates them into a temporary directory,
//! compares them with the committed ones and checks the claims the text makes about them
//! ([`Claims`]).
#![forbid(unsafe_code)]

mod arms;
mod cartesian;
mod constraints;
mod models;
mod numerics;
mod pages;
mod paper;
mod transcripts;

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use phs::core::compile;
use phs::model::Model;
use phs::solvers::{Method, SignalMode, SimulationOptions, simulate};
use phs_draw::plot::{Panel, Series};
use phs_scenarios::energy_tank::{RunOptions, Scenario, run};
use phs_scenarios::figure::write_svg;
use phs_testkit::reference::{self, ORDER_TEST_STEPS};

type Res<T> = Result<T, Box<dyn Error>>;

use arms::*;
use cartesian::*;
use constraints::*;
use models::*;
use numerics::*;
use pages::module_doc_section;
pub use pages::{element_reference, evaluation_order_doc, expression_doc, profile_kinds, trace_columns_doc};
use paper::*;
pub use transcripts::phs_transcript;
use transcripts::*;

/// The numbers the book's prose relies on; `tests/it/book.rs` asserts on them.
#[derive(Debug, Clone, Default)]
pub struct Claims {
    /// `H(t_end)/H(0)` of explicit Euler on the lossless oscillator (drift figure).
    pub euler_energy_ratio: f64,
    /// `(H(t_end) − H(0))/H(0)` of RK4 on the same run.
    pub rk4_relative_drift: f64,
    /// The largest `|H(t) − H(0)|/H(0)` of the discrete gradient on the same run.
    pub dg_max_relative_drift: f64,
    /// (method, nominal order, observed order) on the damped oscillator.
    pub orders: Vec<(Method, u32, f64)>,
    /// (method, nominal order, observed order) on the switched spring.
    pub switched_orders: Vec<(Method, u32, f64)>,
    /// The discrete gradient's largest relative step residual on the switched spring.
    pub switched_dg_residual: f64,
    /// (system, method, max relative step residual).
    pub residuals: Vec<(&'static str, Method, f64)>,
    /// (method, max |H − H(0)|/H(0) over the first half, over the second half, the signed
    /// (H(t_end) − H(0))/H(0)) of the long lossless hardening-spring run.
    pub long_run: Vec<(Method, f64, f64, f64)>,
    /// Scenario A: first time the power limit binds, first time the energy limit binds (s).
    pub limits_first: (f64, f64),
    /// Scenario A: max E_tot, max P_c, max |H_total − H_total(0)|.
    pub scenario_a: (f64, f64, f64),
    /// Damper lost: lowest tank energy (J) and `x(3 s) − x_d(3 s)` (m).
    pub damper_lost: (f64, f64),
    /// (rate in Hz or None for continuous, the largest power delivered over a sample, its
    /// excess over the P_c the law computed for that sample, F²T/2m for that sample).
    pub sampled: Vec<(Option<f64>, f64, f64, f64)>,
    /// Parts: (final `ctrl.position.q` of the plant, largest `|ctrl.F_c − ctrl.law.F|`,
    /// final `ctrl.position.q` with `--set ctrl.k=200`).
    pub parts: (f64, f64, f64),
    /// Experiments: (scenario, metric, tank, constant) for the metrics the chapter discusses.
    pub experiments: Vec<(Scenario, &'static str, f64, f64)>,
    /// Sweep: (number of rows of the whole table, whether the two shards concatenated are it).
    pub sweep: (usize, bool),
    /// The DC motor under the tank part: (energy the tank gave, copper losses, friction losses,
    /// energy stored in the inductor and the rotor at the end, max E_tot, max P_c, θ(t_end)).
    pub dc_motor: DcMotorClaims,
    /// Teaching examples: (model file, H(0), H(t_end), largest |H(t) − H(0)|) in J.
    pub teaching: Vec<(&'static str, f64, f64, f64)>,
    /// The first model's step response, read from its trace.
    pub first_model: FirstModelClaims,
}

/// The numbers of the chapter "A first model": the mass–spring–damper's step response as the
/// trace gives it, beside the second-order system's closed forms.
#[derive(Debug, Clone, Copy, Default)]
pub struct FirstModelClaims {
    /// Largest spring extension (m) and its time (s), from the trace.
    pub peak: (f64, f64),
    /// The same from the closed form: `F/k (1 + e^{−ζπ/√(1−ζ²)})` at `π/ω_d` (the response
    /// `F/k (1 − e^{−ζω₀t}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t))` there).
    pub peak_exact: (f64, f64),
    /// Extension at `t_end` (m): from the trace and from the closed form.
    pub final_q: (f64, f64),
    /// Energy supplied by the force, stored at the end, dissipated by the damper (J).
    pub supplied: f64,
    /// Stored at `t_end` (J).
    pub stored: f64,
    /// Dissipated by `t_end` (J).
    pub dissipated: f64,
}

/// The numbers of the DC-motor chapter, from the ledger of `tank_part_dc_motor.toml`'s run.
#[derive(Debug, Clone, Copy, Default)]
pub struct DcMotorClaims {
    /// `H_tank(0) − H_tank(t_end)` (J).
    pub given: f64,
    /// Energy dissipated in the armature resistance (J).
    pub copper: f64,
    /// Energy dissipated by the rotor's friction (J).
    pub friction: f64,
    /// Energy stored in the armature inductance and the rotor at `t_end`, less at `t = 0` (J).
    pub stored: f64,
    /// Largest `E_tot` (J) and `P_c` (W) over the run.
    pub max_e_tot: f64,
    /// Largest `P_c` (W).
    pub max_p_c: f64,
    /// Rotor angle at `t_end` (rad).
    pub theta_end: f64,
}

/// The repository root (the directory above this crate's).
pub fn root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().unwrap_or(here).to_path_buf()
}

/// Writes every figure into `dir/figures` and every table into `dir/generated`.
pub fn generate(dir: &Path) -> Res<Claims> {
    let (fig, gen_dir) = (dir.join("figures"), dir.join("generated"));
    std::fs::create_dir_all(&fig)?;
    std::fs::create_dir_all(&gen_dir)?;
    let mut c = Claims::default();
    drift(&fig, &gen_dir, &mut c)?;
    orders(&gen_dir, &mut c)?;
    switched_orders(&gen_dir, &mut c)?;
    residuals(&gen_dir, &mut c)?;
    long_run(&fig, &gen_dir, &mut c)?;
    scenario_a(&fig, &gen_dir, &mut c)?;
    sampled(&gen_dir, &mut c)?;
    transcripts(&gen_dir)?;
    troubleshooting(&gen_dir)?;
    bond_graphs(&fig)?;
    causality_steps(&fig)?;
    write(&gen_dir.join("trace_columns.md"), &trace_columns_doc()?)?;
    write(&gen_dir.join("element_reference.md"), &element_reference())?;
    write(&gen_dir.join("profile_kinds.md"), &profile_kinds())?;
    write(&gen_dir.join("types_mass.txt"), &phs_transcript(&["types", "mass"]))?;
    write(&gen_dir.join("types_arm.txt"), &phs_transcript(&["types", "arm"]))?;
    write(&gen_dir.join("expression_language.md"), &expression_doc()?)?;
    write(&gen_dir.join("evaluation_order.md"), &evaluation_order_doc()?)?;
    write(
        &gen_dir.join("experiment_scenarios.md"),
        &module_doc_section(
            "phs-scenarios/src/experiments/mod.rs",
            "| scenario | plant | controller | world | time |",
            None,
        )?,
    )?;
    write(
        &gen_dir.join("safety_metrics.md"),
        &module_doc_section("phs-scenarios/src/safety.rs", "| metric | definition | from |", None)?,
    )?;
    parts(&fig, &gen_dir, &mut c)?;
    experiments(&fig, &gen_dir, &mut c)?;
    sweep(&gen_dir, &mut c)?;
    dc_motor(&fig, &gen_dir, &mut c)?;
    teaching(&fig, &mut c)?;
    first_model(&fig, &gen_dir, &mut c)?;
    fields(&fig)?;
    arms(&fig)?;
    cartesian(&fig, &gen_dir)?;
    constraints(&fig, &gen_dir)?;
    Ok(c)
}

fn write(path: &Path, text: &str) -> Res<()> {
    phs_cli::files::write_atomic(path, text.as_bytes())?;
    Ok(())
}

fn column(r: &phs::solvers::SimulationResult, n: &str) -> Res<Vec<f64>> {
    Ok(r.trace.column(n).ok_or_else(|| format!("no column {n}"))?)
}

fn fold_max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}
