//! The energy-tank impedance controller of Tadele, de Vries and Stramigioli (2014), eq. (12),
//! composed from library elements, reproducing the paper's simulation (Figs. 3 and 4).
//!
//! ```text
//! cargo run --release --example energy_tank -- --out out/
//!     [--scenario a|step|small-tank|damper-lost] [--controller tank|constant]
//!     [--mode continuous|sampled] [--rate HZ] [--dt S] [--t-end S] [--integrator NAME]
//! ```
//!
//! Writes `trace.csv`, `summary.json`, `fig3_tracking.svg` and `fig4_safety.svg` into the
//! output directory and prints a short summary.

use std::path::PathBuf;
use std::process::ExitCode;

use phs::energy_tank::{Controller, RunOptions, Scenario, TankRun, run};
use phs::solvers::{Method, SignalMode};

const USAGE: &str = "usage: energy_tank --out DIR [--scenario a|step|small-tank|damper-lost] \
[--controller tank|constant] [--mode continuous|sampled] [--rate HZ] [--dt S] [--t-end S] \
[--integrator discrete-gradient|midpoint|gauss2|gauss3|rk4|euler]";

struct Args {
    out: PathBuf,
    opts: RunOptions,
}

fn parse() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut out = None;
    let mut scenario = Scenario::A;
    let mut controller = Controller::Tank;
    let mut sampled = false;
    let mut rate = 1000.0;
    let mut dt = 1e-3;
    let mut t_end = 3.0;
    let mut method = Method::DiscreteGradient;
    while let Some(a) = it.next() {
        let mut val = || it.next().ok_or_else(|| format!("{a} needs a value\n{USAGE}"));
        let num = |v: String, what: &str| v.parse::<f64>().map_err(|_| format!("{what}: '{v}' is not a number"));
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(val()?)),
            "--scenario" => scenario = val()?.parse()?,
            "--controller" => controller = val()?.parse()?,
            "--mode" => {
                sampled = match val()?.as_str() {
                    "continuous" => false,
                    "sampled" => true,
                    other => return Err(format!("unknown mode '{other}'; expected continuous or sampled")),
                }
            }
            "--rate" => rate = num(val()?, "--rate")?,
            "--dt" => dt = num(val()?, "--dt")?,
            "--t-end" => t_end = num(val()?, "--t-end")?,
            "--integrator" => method = val()?.parse().map_err(|e: phs::solvers::SolverError| e.to_string())?,
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown option '{other}'\n{USAGE}")),
        }
    }
    let out = out.ok_or_else(|| format!("--out DIR is required\n{USAGE}"))?;
    let mut opts = RunOptions::new(scenario);
    opts.controller = controller;
    opts.method = method;
    opts.dt = dt;
    opts.t_end = t_end;
    opts.mode = if sampled { SignalMode::Sampled { rate } } else { SignalMode::Continuous };
    Ok(Args { out, opts })
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match go(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn go(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let r = run(&args.opts)?;
    r.write_outputs(&args.out, &args.opts.params)?;
    print_summary(&r);
    println!("wrote trace.csv, summary.json, fig3_tracking.svg and fig4_safety.svg in {}", args.out.display());
    Ok(())
}

fn print_summary(r: &TankRun) {
    let s = &r.summary;
    let t = |x: Option<f64>| x.map_or("never".to_owned(), |v| format!("{v:.3} s"));
    println!(
        "scenario {} · controller {:?} · {} · {}{} · dt = {} s",
        s.scenario,
        s.controller,
        s.integrator,
        s.mode,
        s.rate.map_or(String::new(), |r| format!(" at {r} Hz")),
        s.dt
    );
    println!(
        "  power limit binds first at {}, energy limit at {}",
        t(s.t_power_limit_first),
        t(s.t_energy_limit_first)
    );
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
