//! The energy-tank impedance controller of Tadele, de Vries and Stramigioli (2014), eq. (12),
//! composed from library elements, reproducing the paper's simulation (Figs. 3 and 4) and its
//! experiments (Figs. 6–10) with a head impact.
//!
//! ```text
//! cargo run --release --example energy_tank -- --out out/
//!     [--scenario a|step|small-tank|damper-lost|exp1|exp1-friction|exp2|head]
//!     [--controller tank|constant] [--mode continuous|sampled] [--rate HZ] [--dt S]
//!     [--t-end S] [--integrator NAME]
//! ```
//!
//! Writes `trace.csv`, `summary.json`, `fig3_tracking.svg` and `fig4_safety.svg` (for the
//! chosen controller) into the output directory and prints a short summary. For the
//! experiments (`exp1`, `exp1-friction`, `exp2`, `head`) it also runs the other controller and
//! writes `comparison.csv`, `comparison.md` and the paper-style figures (`fig6_motion.svg`,
//! `fig7_safety.svg`, `fig8_error.svg`; `fig10_collision.svg`; `fig_head_impact.svg`), and
//! prints the comparison table; `summary.json` then holds the safety metrics too.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use phs::solvers::{Method, SignalMode};
use phs_scenarios::energy_tank::{Controller, RunOptions, Scenario, TankRun, run};
use phs_scenarios::experiments::compare;

/// The energy-tank impedance controller of Tadele, de Vries and Stramigioli (2014): runs a
/// scenario and writes trace.csv, summary.json, fig3_tracking.svg and fig4_safety.svg.
#[derive(Debug, Parser)]
#[command(name = "energy_tank")]
struct Args {
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Scenario: a, step, small-tank, damper-lost, exp1, exp1-friction, exp2, head.
    #[arg(long, default_value = "a")]
    scenario: Scenario,
    /// Controller: tank or constant.
    #[arg(long, default_value = "tank")]
    controller: Controller,
    /// Signal blocks: continuous or sampled (at --rate).
    #[arg(long, value_parser = phs_cli::NamedValue::mode(), default_value = "continuous")]
    mode: SignalMode,
    /// Controller rate in sampled mode (Hz).
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Step (s).
    #[arg(long, default_value_t = 1e-3)]
    dt: f64,
    /// End time (s); by default the scenario's (3 s; exp1: 4 s, exp2: 6 s, head: 2 s).
    #[arg(long)]
    t_end: Option<f64>,
    /// Integrator.
    #[arg(long, value_parser = phs_cli::NamedValue::method(), default_value = "discrete-gradient")]
    integrator: Method,
}

impl Args {
    fn options(&self) -> RunOptions {
        let mut opts = RunOptions::new(self.scenario);
        opts.controller = self.controller;
        opts.method = self.integrator;
        opts.dt = self.dt;
        if let Some(t) = self.t_end {
            opts.t_end = t;
        }
        opts.mode = match self.mode {
            SignalMode::Sampled { .. } => SignalMode::Sampled { rate: self.rate },
            continuous => continuous,
        };
        opts
    }
}

fn main() -> ExitCode {
    // --help and --version print and exit 0; bad usage prints the options and exits 2
    let args = Args::parse();
    match go(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn go(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let opts = args.options();
    if !opts.scenario.is_experiment() {
        let r = run(&opts)?;
        r.write_outputs(&args.out, &opts.params)?;
        print_summary(&r);
        println!("wrote trace.csv, summary.json, fig3_tracking.svg and fig4_safety.svg in {}", args.out.display());
        return Ok(());
    }
    let cmp = compare(&opts)?;
    let r = if opts.controller == Controller::Tank { &cmp.tank } else { &cmp.constant };
    r.write_outputs(&args.out, &opts.params)?;
    print_summary(r);
    let written = cmp.write_outputs(&args.out)?;
    println!();
    print!("{}", cmp.to_markdown());
    println!();
    println!(
        "wrote trace.csv, summary.json, fig3_tracking.svg, fig4_safety.svg, {} in {}",
        written.join(", "),
        args.out.display()
    );
    Ok(())
}

fn print_summary(r: &TankRun) {
    let s = &r.summary;
    let when = |limit: &str, x: Option<f64>| match x {
        Some(v) => format!("{limit} binds first at {v:.3} s"),
        None => format!("{limit} never binds"),
    };
    println!(
        "scenario {} · controller {} · {} · {}{} · dt = {} s",
        s.scenario,
        s.controller.name(),
        s.integrator,
        s.mode,
        s.rate.map_or(String::new(), |r| format!(" at {r} Hz")),
        s.dt
    );
    println!("  {}, {}", when("power limit", s.t_power_limit_first), when("energy limit", s.t_energy_limit_first));
    println!(
        "  max E_tot = {:.6} J, max P_c = {:.6} W, max delivered power = {:.6} W",
        s.max_e_tot, s.max_p_c, s.max_delivered_power
    );
    println!(
        "  min k_c = {:.3} N/m, max b = {:.3} N·s/m, gated steps = {}, min H_tank = {:.6} J",
        s.min_k_c, s.max_b, s.gated_steps, s.min_h_tank
    );
    println!("  final position error = {:.3e} m", s.final_position_error);
    println!(
        "  max |H_total − H_total(0)| = {:.3e} J, max step residual = {:.3e} J",
        s.max_h_total_drift, s.max_step_residual
    );
    if s.dissipated > 0.0 {
        println!("  dissipated by the controller's damper: {:.6} J", s.dissipated);
    }
    if s.supplied != 0.0 {
        println!("  supplied from outside: {:.6} J", s.supplied);
    }
}
