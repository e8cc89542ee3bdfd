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

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use phs::energy_tank::{Controller, RunOptions, Scenario, TankRun, run};
use phs::solvers::{Method, SignalMode};
use plotters::prelude::*;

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
    std::fs::create_dir_all(&args.out)?;
    let r = run(&args.opts)?;
    r.trace.write_csv(std::io::BufWriter::new(std::fs::File::create(args.out.join("trace.csv"))?))?;
    std::fs::write(args.out.join("summary.json"), serde_json::to_string_pretty(&r.summary.to_json())?)?;
    fig3(&r, &args.out.join("fig3_tracking.svg"))?;
    fig4(&r, &args.opts, &args.out.join("fig4_safety.svg"))?;
    print_summary(&r);
    println!("wrote {}/{{trace.csv, summary.json, fig3_tracking.svg, fig4_safety.svg}}", args.out.display());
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

fn col(r: &TankRun, name: &str) -> Vec<f64> {
    r.trace.column(name).unwrap_or_default()
}

type Res = Result<(), Box<dyn std::error::Error>>;

fn range(series: &[&[f64]]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &v in *s {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    let pad = 0.05 * (hi - lo).max(1e-9);
    (lo - pad, hi + pad)
}

/// One panel: several named series against time, with optional dashed limit lines.
fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    t: &[f64],
    series: &[(&str, &[f64], RGBColor)],
    limits: &[(&str, f64)],
) -> Res {
    let mut all: Vec<&[f64]> = series.iter().map(|s| s.1).collect();
    let lim: Vec<Vec<f64>> = limits.iter().map(|l| vec![l.1]).collect();
    all.extend(lim.iter().map(|v| v.as_slice()));
    let (lo, hi) = range(&all);
    let t_end = t.last().copied().unwrap_or(1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart.configure_mesh().x_desc("t [s]").y_desc(y_label).light_line_style(WHITE.mix(0.0)).draw()?;
    for (name, ys, color) in series {
        let c = *color;
        chart
            .draw_series(LineSeries::new(t.iter().copied().zip(ys.iter().copied()), c.stroke_width(2)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    for (name, v) in limits {
        let pts: Vec<(f64, f64)> = (0..=40).map(|k| (t_end * k as f64 / 40.0, *v)).collect();
        chart
            .draw_series(pts.chunks(2).map(|w| PathElement::new(w.to_vec(), RED.stroke_width(1))))?
            .label(*name)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 6, y), (x + 12, y)], RED.stroke_width(1)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    Ok(())
}

fn fig3(r: &TankRun, path: &Path) -> Res {
    let root = SVGBackend::new(path, (800, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let t = col(r, "t");
    let (xd, x, xe) = (col(r, "x_d"), col(r, "x"), col(r, "x_e"));
    panel(
        &root,
        "Fig. 3 — tracking: desired x_d, actual x, error x_e",
        "position [m]",
        &t,
        &[("x_d", &xd, BLUE), ("x", &x, BLACK), ("x_e", &xe, MAGENTA)],
        &[],
    )?;
    root.present()?;
    Ok(())
}

fn fig4(r: &TankRun, opts: &RunOptions, path: &Path) -> Res {
    let root = SVGBackend::new(path, (1000, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((3, 2));
    let t = col(r, "t");
    let p = &opts.params;
    panel(
        &areas[0],
        "E_tot (eq. 7)",
        "energy [J]",
        &t,
        &[("E_tot", &col(r, "E_tot"), BLUE)],
        &[("E_max", p.energy_limit)],
    )?;
    panel(&areas[1], "P_c (eq. 9)", "power [W]", &t, &[("P_c", &col(r, "P_c"), BLUE)], &[("P_cmax", p.power_limit)])?;
    panel(&areas[2], "stiffness k_c (eq. 8)", "k_c [N/m]", &t, &[("k_c", &col(r, "k_c"), BLUE)], &[])?;
    panel(&areas[3], "damping b (eq. 10)", "b [N·s/m]", &t, &[("b", &col(r, "b"), BLUE)], &[])?;
    panel(&areas[4], "force F_c (eq. 11)", "F_c [N]", &t, &[("F_c", &col(r, "F_c"), BLUE)], &[])?;
    panel(
        &areas[5],
        "energies",
        "energy [J]",
        &t,
        &[
            ("H_tank", &col(r, "H_tank"), BLUE),
            ("H_plant", &col(r, "H_plant"), GREEN),
            ("H_total", &col(r, "H_total"), BLACK),
        ],
        &[],
    )?;
    root.present()?;
    Ok(())
}
