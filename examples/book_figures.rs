//! Every figure and generated table of the book, from real runs.
//!
//! ```text
//! cargo run --release --example book_figures -- book/src
//! ```
//!
//! Writes SVG figures into `DIR/figures/` and Markdown tables and command transcripts into
//! `DIR/generated/` (`DIR` is the one argument; nothing is written to the working directory).
//! The book includes these files; `tests/it/book.rs` regenerates them into a temporary directory,
//! compares them with the committed ones and checks the claims the text makes about them
//! ([`Claims`]).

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

fn main() -> Res<()> {
    let mut args = std::env::args_os().skip(1);
    let (Some(dir), None) = (args.next(), args.next()) else {
        eprintln!("usage: book_figures DIR   (for the book: book_figures book/src)");
        std::process::exit(2);
    };
    let claims = generate(Path::new(&dir))?;
    println!("wrote the book's figures and tables into {}", Path::new(&dir).display());
    println!("{claims:#?}");
    Ok(())
}

/// The repository root (the facade crate's manifest directory).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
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
    write(&gen_dir.join("trace_columns.md"), &trace_columns_doc()?)?;
    write(&gen_dir.join("element_reference.md"), &element_reference())?;
    write(&gen_dir.join("profile_kinds.md"), &profile_kinds())?;
    write(&gen_dir.join("types_mass.txt"), &phs_transcript(&["types", "mass"]))?;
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
    Ok(c)
}

fn write(path: &Path, text: &str) -> Res<()> {
    phs_cli::files::write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// Relative energy error `(H − H0)/H0` of a trace's `H` column.
fn relative(h: &[f64]) -> Vec<f64> {
    h.iter().map(|v| (v - h[0]) / h[0]).collect()
}

/// `v` times `factor` (for axis labels, which have one decimal).
fn scaled(v: &[f64], factor: f64) -> Vec<f64> {
    v.iter().map(|x| x * factor).collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

// ANCHOR: drift
/// Chapter 1: the lossless oscillator (m = 1 kg, k = 1 N/m, q(0) = 1 m) over 100 s with a step
/// of 0.05 s, by explicit Euler, RK4 and the discrete gradient.
fn drift(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let sys = compile(&reference::lossless_oscillator(1.0, 1.0, 1.0, 0.0)?)?;
    let mut table =
        String::from("| integrator | H(100 s) / H(0) − 1 | largest step residual / energy scale |\n|---|---|---|\n");
    let mut curves = Vec::new();
    for m in [Method::Euler, Method::Rk4, Method::DiscreteGradient] {
        let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(m, 0.05, 100.0))?;
        let h = run.trace.column("H").ok_or("no H column")?;
        let rel = relative(&h);
        let last = rel[rel.len() - 1];
        let audit = run.ledger.audit(1e-12);
        writeln!(table, "| {} | {:+.3e} | {:.1e} |", m.name(), last, audit.max_rel_residual)?;
        match m {
            Method::Euler => c.euler_energy_ratio = h[h.len() - 1] / h[0],
            Method::Rk4 => c.rk4_relative_drift = last,
            _ => c.dg_max_relative_drift = max_abs(&rel),
        }
        curves.push((run.trace.column("t").ok_or("no t column")?, h, rel));
    }
    let ratio: Vec<f64> = curves[0].1.iter().map(|v| v / curves[0].1[0]).collect();
    // the axis labels have one decimal: plot the small errors in units of 1e-7
    let (rk4, dg) = (scaled(&curves[1].2, 1e7), scaled(&curves[2].2, 1e7));
    write_svg(
        &fig.join("drift.svg"),
        (900, 420),
        (1, 2),
        &curves[0].0,
        &[
            Panel {
                title: "explicit Euler creates energy",
                y_label: "H(t) / H(0)",
                series: vec![Series { name: "euler", values: &ratio }],
                limits: vec![],
            },
            Panel {
                title: "RK4 leaks it, the discrete gradient keeps it",
                y_label: "(H(t) − H(0)) / H(0) × 10⁷",
                series: vec![Series { name: "rk4", values: &rk4 }, Series { name: "discrete-gradient", values: &dg }],
                limits: vec![],
            },
        ],
    )?;
    write(&gen_dir.join("drift.md"), &table)
}
// ANCHOR_END: drift

/// Chapter 6: observed orders on the damped oscillator against its exact solution.
fn orders(gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let (m, k, b, q0) = (1.0, 4.0, 0.4, 1.0);
    let sys = compile(&reference::damped_oscillator(m, k, b, q0, 0.0)?)?;
    let (q, p) = reference::mass_spring_damper_solution(m, k, b, q0, 0.0, 2.0);
    let err = |method: Method, h: f64| -> Res<f64> {
        let x = simulate(&sys, &sys.initial_state(), SimulationOptions::new(method, h, 2.0))?.final_state;
        Ok(((x[0] - p).powi(2) + (x[1] - q).powi(2)).sqrt())
    };
    let mut table = String::from(
        "| integrator | nominal order | h [s] | error at h | error at h/2 | observed order |\n|---|---|---|---|---|---|\n",
    );
    for (name, h) in ORDER_TEST_STEPS {
        let method: Method = name.parse()?;
        let (e1, e2) = (err(method, h)?, err(method, h / 2.0)?);
        let observed = (e1 / e2).log2();
        writeln!(table, "| {} | {} | {h} | {e1:.3e} | {e2:.3e} | {observed:.2} |", method.name(), method.order())?;
        c.orders.push((method, method.order(), observed));
    }
    write(&gen_dir.join("orders.md"), &table)
}

/// Chapter 6: observed orders on a switched law (the spring of `models/switched_spring.toml`,
/// whose second derivative jumps at q = 0), against the exact solution.
fn switched_orders(gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let model = phs::model::Model::from_file(&root().join("book/src/models/switched_spring.toml"))?;
    let sys = model.compile()?;
    let t_end = 5.0;
    let run = |method: Method, h: f64| -> Res<Vec<f64>> {
        Ok(simulate(&sys, &sys.initial_state(), SimulationOptions::new(method, h, t_end))?.final_state)
    };
    // exact: q = cos 2t until q = 0 (t = π/4), then q = −2 sin(t − π/4) for π, then back up in
    // π/4: the period is 3π/2, and t = 5 s falls on the first branch again
    let tau = t_end - 1.5 * std::f64::consts::PI;
    let exact = [-2.0 * (2.0 * tau).sin(), (2.0 * tau).cos()]; // [mass.p, spring.q]
    let err = |method: Method, h: f64| -> Res<f64> {
        let x = run(method, h)?;
        Ok(x.iter().zip(&exact).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt())
    };
    let mut table = String::from(
        "| integrator | nominal order | h [s] | error at h | error at h/2 | observed order |\n|---|---|---|---|---|---|\n",
    );
    for method in [Method::DiscreteGradient, Method::DiscreteGradient4, Method::Gauss2, Method::Rk4] {
        let h = 1e-2;
        let (e1, e2) = (err(method, h)?, err(method, h / 2.0)?);
        let observed = (e1 / e2).log2();
        writeln!(table, "| {} | {} | {h} | {e1:.3e} | {e2:.3e} | {observed:.2} |", method.name(), method.order())?;
        c.switched_orders.push((method, method.order(), observed));
    }
    let dg = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, t_end))?;
    c.switched_dg_residual = dg.ledger.audit(1e-12).max_rel_residual;
    write(&gen_dir.join("switched_orders.md"), &table)
}

/// Chapter 6: the largest per-step residual `|ΔH + D − S|` (relative to the energy scale) of
/// every integrator on quadratic and non-quadratic systems, 1000 steps each.
fn residuals(gen_dir: &Path, c: &mut Claims) -> Res<()> {
    use phs::elements::Profile;
    let systems: Vec<(&'static str, &str, phs::core::BondGraph, f64)> = vec![
        ("lossless oscillator", "quadratic", reference::lossless_oscillator(1.0, 4.0, 1.0, 0.0)?, 1e-2),
        ("driven RLC", "quadratic", reference::series_rlc(2.0, 0.1, 0.01, Profile::sine(5.0, 5.0))?, 1e-3),
        ("hardening spring", "quartic", reference::hardening_oscillator(1.0, 4.0, 50.0, 0.1, 0.8)?, 5e-3),
        ("pendulum", "cosine", reference::pendulum(0.5, 0.8, 9.81, 2.5)?, 1e-2),
    ];
    // one row per integrator, one column per system (fits the page)
    let mut table = String::from("| integrator |");
    let mut rule = String::from("|---|");
    for (name, kind, _, _) in &systems {
        write!(table, " {name} ({kind} H) |")?;
        rule.push_str("---|");
    }
    writeln!(table, "\n{rule}")?;
    let compiled: Vec<_> =
        systems.iter().map(|(_, _, g, dt)| compile(g).map(|s| (s, *dt))).collect::<Result<_, _>>()?;
    for m in Method::ALL {
        write!(table, "| {} |", m.name())?;
        for ((name, ..), (sys, dt)) in systems.iter().zip(&compiled) {
            let run = simulate(sys, &sys.initial_state(), SimulationOptions::new(m, *dt, 1000.0 * dt))?;
            let r = run.ledger.audit(1e-12).max_rel_residual;
            write!(table, " {r:.1e} |")?;
            c.residuals.push((name, m, r));
        }
        table.push('\n');
    }
    write(&gen_dir.join("residuals.md"), &table)
}

/// Chapter 6: a long run of the lossless hardening spring (H = 2q² + 12.5q⁴, q(0) = 0.8 m,
/// h = 0.02 s, 20 000 steps): bounded energy error for the symplectic collocation methods,
/// a steady leak for RK4, none for the discrete gradient.
fn long_run(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let sys = compile(&reference::hardening_oscillator(1.0, 4.0, 50.0, 0.0, 0.8)?)?;
    let mut table = String::from(
        "| integrator | max \\|H − H(0)\\| / H(0), t ≤ 200 s | max \\|H − H(0)\\| / H(0), 200 s < t ≤ 400 s |\n|---|---|---|\n",
    );
    let methods = [Method::DiscreteGradient, Method::Midpoint, Method::Gauss2, Method::Rk4];
    let mut t = Vec::new();
    let mut rels = Vec::new();
    for m in methods {
        let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(m, 0.02, 400.0))?;
        let rel = relative(&run.trace.column("H").ok_or("no H column")?);
        let half = rel.len() / 2;
        let (a, b) = (max_abs(&rel[..=half]), max_abs(&rel[half..]));
        writeln!(table, "| {} | {a:.2e} | {b:.2e} |", m.name())?;
        c.long_run.push((m, a, b, rel[rel.len() - 1]));
        t = run.trace.column("t").ok_or("no t column")?;
        rels.push(rel);
    }
    // the largest |error| in each window of 2 s (100 steps): an envelope that shows whether
    // the error stays bounded or grows, without aliasing the fast oscillation of the error
    let window = 100;
    // (row 0 is the initial state; the 20 000 steps after it make 200 whole windows)
    let envelope = |v: &[f64]| v[1..].chunks_exact(window).map(max_abs).collect::<Vec<f64>>();
    let t: Vec<f64> = t[1..].chunks_exact(window).map(|w| w[w.len() - 1]).collect();
    let rels: Vec<Vec<f64>> = rels.iter().map(|r| envelope(r)).collect();
    // each method's error at its own scale (the axis labels have one decimal)
    let (mid, g2, rk4, dg) =
        (scaled(&rels[1], 1e3), scaled(&rels[2], 1e6), scaled(&rels[3], 1e3), scaled(&rels[0], 1e3));
    let panel = |title, y_label, series| Panel { title, y_label, series, limits: vec![] };
    write_svg(
        &fig.join("long_run.svg"),
        (1200, 420),
        (1, 3),
        &t,
        &[
            panel("midpoint: bounded", "max |H − H(0)| / H(0) × 10³", vec![Series { name: "midpoint", values: &mid }]),
            panel("Gauss 2: bounded", "max |H − H(0)| / H(0) × 10⁶", vec![Series { name: "gauss2", values: &g2 }]),
            panel(
                "RK4 drifts, the discrete gradient does not",
                "max |H − H(0)| / H(0) × 10³",
                vec![Series { name: "rk4", values: &rk4 }, Series { name: "discrete-gradient", values: &dg }],
            ),
        ],
    )?;
    write(&gen_dir.join("long_run.md"), &table)
}

/// Chapter 10: scenario A (Figs. 3 and 4) and the damper-lost variant.
fn scenario_a(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let opts = RunOptions::new(Scenario::A);
    let r = run(&opts)?;
    let tmp = tempfile::tempdir()?;
    r.write_outputs(tmp.path(), &opts.params)?;
    for name in ["fig3_tracking.svg", "fig4_safety.svg"] {
        std::fs::copy(tmp.path().join(name), fig.join(name))?;
    }
    let s = &r.summary;
    let tp = s.t_power_limit_first.ok_or("the power limit never binds in scenario A")?;
    let te = s.t_energy_limit_first.ok_or("the energy limit never binds in scenario A")?;
    c.limits_first = (tp, te);
    c.scenario_a = (s.max_e_tot, s.max_p_c, s.max_h_total_drift);
    let lost = run(&RunOptions::new(Scenario::DamperLost))?;
    c.damper_lost = (lost.summary.min_h_tank, lost.summary.final_position_error);
    let mut table = String::from("| quantity | scenario A | damper lost |\n|---|---|---|\n");
    let l = &lost.summary;
    let when = |x: Option<f64>| x.map_or("never".to_owned(), |v| format!("{v:.3} s"));
    let rows: [(&str, String, String); 10] = [
        ("power limit binds first at", when(s.t_power_limit_first), when(l.t_power_limit_first)),
        ("energy limit binds first at", when(s.t_energy_limit_first), when(l.t_energy_limit_first)),
        ("max E_tot [J]", format!("{:.6}", s.max_e_tot), format!("{:.6}", l.max_e_tot)),
        ("max P_c [W]", format!("{:.6}", s.max_p_c), format!("{:.6}", l.max_p_c)),
        ("min k_c [N/m]", format!("{:.3}", s.min_k_c), format!("{:.3}", l.min_k_c)),
        ("max b [N·s/m]", format!("{:.3}", s.max_b), format!("{:.3}", l.max_b)),
        ("min H_tank [J]", format!("{:.6}", s.min_h_tank), format!("{:.6}", l.min_h_tank)),
        ("energy dissipated by the damper [J]", format!("{:.6}", s.dissipated), format!("{:.6}", l.dissipated)),
        ("x(3 s) − x_d(3 s) [m]", format!("{:.3e}", s.final_position_error), format!("{:.3e}", l.final_position_error)),
        (
            "max \\|H_total − H_total(0)\\| [J]",
            format!("{:.1e}", s.max_h_total_drift),
            format!("{:.1e}", l.max_h_total_drift),
        ),
    ];
    for (q, a, b) in rows {
        writeln!(table, "| {q} | {a} | {b} |")?;
    }
    write(&gen_dir.join("scenario_a.md"), &table)?;
    let col = |tr: &phs::solvers::Trace, n: &str| tr.column(n).ok_or_else(|| format!("no column {n}"));
    let t = col(&r.trace, "t")?;
    let (xa, xl, xd) = (col(&r.trace, "x")?, col(&lost.trace, "x")?, col(&r.trace, "x_d")?);
    let (ha, hl) = (col(&r.trace, "H_tank")?, col(&lost.trace, "H_tank")?);
    write_svg(
        &fig.join("damper_lost.svg"),
        (900, 420),
        (1, 2),
        &t,
        &[
            Panel {
                title: "position",
                y_label: "x [m]",
                series: vec![
                    Series { name: "x_d", values: &xd },
                    Series { name: "x, damper energy returned", values: &xa },
                    Series { name: "x, damper energy lost", values: &xl },
                ],
                limits: vec![],
            },
            Panel {
                title: "tank energy",
                y_label: "H_tank [J]",
                series: vec![Series { name: "returned", values: &ha }, Series { name: "lost", values: &hl }],
                limits: vec![("ε", lost.summary.min_h_tank.min(opts.params.epsilon))],
            },
        ],
    )?;
    let mut cols = String::from("| column | meaning |\n|---|---|\n");
    for name in phs_scenarios::energy_tank::COLUMNS {
        writeln!(cols, "| `{name}` | {} |", paper_column(name)?)?;
    }
    write(&gen_dir.join("paper_columns.md"), &cols)
}

/// What each column of the paper trace (`phs_scenarios::energy_tank::COLUMNS`) means; an
/// unknown column is an error, so a new column cannot reach the book undescribed.
fn paper_column(name: &str) -> Res<&'static str> {
    Ok(match name {
        "t" => "time (s)",
        "x" => "plant position (m): the controller's `position` state, ∫ẋ dt",
        "v" => "plant velocity ẋ = p/m (m/s)",
        "x_d" => "desired position, the minimum-jerk reference (m)",
        "x_e" => "position error x_d − x (m)",
        "E_tot" => "eq. (7): ½ k_c x_e² + ½ m ẋ² (J), the virtual energy the limit E_max bounds",
        "P_c" => "eq. (9): F_c ẋ (W), the commanded power towards the plant, limited by P_cmax",
        "k_c" => "eq. (8): the stiffness in force (N/m)",
        "b" => "eq. (10): the damping in force (N·s/m)",
        "F_c" => "eq. (11): k_c x_e − b ẋ (N)",
        "u" => "eqs. (13)–(14): the MTF ratio −F_c/s, or 0 while the gate is closed",
        "s" => "tank state (√J); H_tank = s²/2",
        "H_tank" => "tank energy s²/2 (J)",
        "H_plant" => "kinetic energy of the mass p²/2m (J)",
        "H_total" => "H_tank + H_plant (J): constant for the lossless loop",
        "residual" => "the step's ΔH + D − S (J)",
        "energy_limited" => "1 while eq. (8) lowers k_c below k_co",
        "power_limited" => "1 while eq. (10) raises b above b_o",
        "tank_gated" => "1 while the empty-tank gate (14) reduces or stops the power",
        other => return Err(format!("paper trace column '{other}' has no description in book_figures").into()),
    })
}

/// Chapter 8: continuous evaluation against sampled controllers (zero-order hold) at three
/// rates. The power actually delivered to the mass, averaged over each sample period `T`
/// (`ΔH_plant/T`; over each step in continuous mode), against `P_cmax` and against
/// `F_c² T / 2m`, the excess a force held over `T` adds to `P_c` (F_c at the sample instant).
fn sampled(gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let mut table = String::from(
        "| mode | max delivered over a sample [W] | minus P_cmax [W] | P_c at that sample [W] | delivered − P_c [W] | F_c² T / 2m [W] |\n|---|---|---|---|---|---|\n",
    );
    for rate in [None, Some(1000.0), Some(250.0), Some(100.0)] {
        let mut opts = RunOptions::new(Scenario::A);
        if let Some(rate) = rate {
            opts.mode = SignalMode::Sampled { rate };
        }
        let r = run(&opts)?;
        let col = |n: &str| r.trace.column(n).ok_or_else(|| format!("no column {n}"));
        let (hp, fc, pc) = (col("H_plant")?, col("F_c")?, col("P_c")?);
        let period = rate.map_or(opts.dt, |r| 1.0 / r);
        let steps = (period / opts.dt).round() as usize;
        // the sample with the largest average delivered power; the force held over it (and the
        // P_c the law computed with it) is what the rows inside the sample record (a sampled
        // signal column holds the value of the last sample; continuous: the step's start)
        let (mut k_max, mut p_max) = (0, f64::NEG_INFINITY);
        for k in (0..hp.len() - steps).step_by(steps) {
            let p = (hp[k + steps] - hp[k]) / period;
            if p > p_max {
                (k_max, p_max) = (k, p);
            }
        }
        let held = if rate.is_some() { k_max + 1 } else { k_max };
        let estimate =
            if rate.is_some() { fc[k_max + 1].powi(2) * period / (2.0 * opts.params.plant_inertia) } else { 0.0 };
        let mode = rate.map_or("continuous".to_owned(), |r| format!("sampled, {r} Hz"));
        writeln!(
            table,
            "| {mode} | {p_max:.6} | {:+.2e} | {:.6} | {:.3e} | {estimate:.3e} |",
            p_max - opts.params.power_limit,
            pc[held],
            p_max - pc[held],
        )?;
        c.sampled.push((rate, p_max, p_max - pc[held], estimate));
    }
    write(&gen_dir.join("sampled.md"), &table)
}

/// Runs the `phs` command in-process and returns a terminal transcript: the command line, what
/// it printed, and, on failure, its error message and exit code.
pub fn phs_transcript(args: &[&str]) -> String {
    let full: Vec<String> = std::iter::once("phs".to_owned()).chain(args.iter().map(|a| absolute_model(a))).collect();
    let mut out = Vec::new();
    let r = phs_cli::run(full, &mut out);
    let mut text = format!("$ phs {}\n{}", args.join(" "), String::from_utf8_lossy(&out));
    if let Err(e) = r {
        writeln!(text, "{e}").expect("string");
        writeln!(text, "(exit code {})", e.code()).expect("string");
    }
    text
}

/// Model paths are given relative to the repository root; the generator does not depend on
/// the working directory.
fn absolute_model(arg: &str) -> String {
    if arg.ends_with(".toml") { root().join(arg).display().to_string() } else { arg.to_owned() }
}

/// Chapters 3 and 7: `phs check` and `phs audit` as a reader would run them.
fn transcripts(gen_dir: &Path) -> Res<()> {
    let msd = "examples/models/mass_spring_damper.toml";
    let tank = "examples/models/energy_tank_a.toml";
    let runs: [(&str, Vec<&str>); 7] = [
        ("check_msd.txt", vec!["check", msd]),
        ("audit_msd.txt", vec!["audit", msd]),
        ("audit_msd_closed.txt", vec!["audit", "--closed", msd]),
        ("audit_tank_closed.txt", vec!["audit", "--closed", tank]),
        ("audit_msd_euler.txt", vec!["audit", "--integrator", "euler", msd]),
        ("audit_softening.txt", vec!["audit", "book/src/models/softening_spring.toml"]),
        ("audit_damped_step.txt", vec!["audit", "book/src/models/solutions/damped_step.toml"]),
    ];
    for (file, args) in runs {
        write(&gen_dir.join(file), &phs_transcript(&args))?;
    }
    Ok(())
}

/// Chapter 2 and 3: bond-graph drawings, made by `phs graph --format svg` itself (the
/// command's own code, run in-process).
fn bond_graphs(fig: &Path) -> Res<()> {
    let drawings = [
        ("bg_msd.svg", "examples/models/mass_spring_damper.toml", &["--numbers"][..]),
        ("bg_dc_motor.svg", "examples/models/dc_motor.toml", &["--numbers"][..]),
        ("bg_rigid_masses.svg", "book/src/models/broken/rigid_masses.toml", &[][..]),
    ];
    for (file, model, extra) in drawings {
        let mut args = vec!["phs".to_owned(), "graph".to_owned(), absolute_model(model)];
        args.extend(["--format", "svg"].iter().chain(extra).map(|s| (*s).to_owned()));
        let mut out = Vec::new();
        phs_cli::run(args, &mut out).map_err(|e| format!("phs graph {model}: {e}"))?;
        std::fs::write(fig.join(file), out)?;
    }
    Ok(())
}

/// Chapter 14: real messages for the failures that the golden file of model errors does not
/// cover (an algebraic loop of junctions, a Newton failure).
fn troubleshooting(gen_dir: &Path) -> Res<()> {
    let src = std::fs::read_to_string(root().join("book/src/models/broken/junction_loop.toml"))?;
    let msg = match Model::from_toml(&src, "junction_loop.toml").and_then(|m| m.compile().map(|_| ())) {
        Ok(()) => return Err("book/src/models/broken/junction_loop.toml compiled without an error".into()),
        Err(d) => d.to_string(),
    };
    write(&gen_dir.join("junction_loop.txt"), &format!("{msg}\n"))?;
    // the exercises' derivative-causality mistake (named relative to the repository, so the
    // message does not depend on where it is checked out)
    let geared = "book/src/models/broken/geared_load.toml";
    let msg = match Model::from_toml(&std::fs::read_to_string(root().join(geared))?, geared)
        .and_then(|m| m.compile().map(|_| ()))
    {
        Ok(()) => return Err(format!("{geared} compiled without an error").into()),
        Err(d) => d.to_string(),
    };
    write(&gen_dir.join("check_geared_load.txt"), &format!("{msg}\n"))?;
    // a very stiff quartic spring, a step far too long and Newton held to two iterations
    let sys = compile(&reference::hardening_oscillator(1.0, 4.0, 1e6, 0.0, 0.8)?)?;
    let opts = SimulationOptions { max_iterations: 2, ..SimulationOptions::new(Method::DiscreteGradient, 0.1, 1.0) };
    let msg = match simulate(&sys, &sys.initial_state(), opts) {
        Ok(_) => return Err("the stiff hardening spring did not fail".into()),
        Err(f) => format!(
            "error: {}\n(the partial trace holds {} rows, up to t = {} s)\n",
            f.error,
            f.partial.trace.len(),
            f.partial.final_time
        ),
    };
    write(&gen_dir.join("newton_failure.txt"), &msg)
}

/// The `# Columns` section of the docs of `phs_solvers::Trace`, as Markdown: the one
/// definition of the trace columns, copied out of `phs-solvers/src/trace.rs`.
pub fn trace_columns_doc() -> Res<String> {
    let src = std::fs::read_to_string(root().join("phs-solvers/src/trace.rs"))?;
    let mut lines = src.lines().skip_while(|l| l.trim() != "/// # Columns").skip(1);
    let mut out = String::from(
        "<!-- generated by examples/book_figures.rs from the docs of phs_solvers::Trace \
         (phs-solvers/src/trace.rs); do not edit -->\n",
    );
    for l in lines.by_ref() {
        let Some(doc) = l.trim_start().strip_prefix("///") else { break };
        let doc = doc.strip_prefix(' ').unwrap_or(doc);
        // rustdoc links have no target in the book
        out.push_str(&doc.replace("[`CsvSink`]", "`CsvSink`"));
        out.push('\n');
    }
    if !out.contains("| `t` |") {
        return Err("the docs of Trace have no column table under '# Columns'".into());
    }
    Ok(out)
}

/// The element reference: one section per type of `phs::model::types::all()`, the declaration the
/// parser checks files against and `phs types` prints.
pub fn element_reference() -> String {
    let cell = |s: &str| s.replace('|', "\\|");
    let mut out = String::from(
        "<!-- generated by examples/book_figures.rs from phs_elements::registry (each type declared beside its element); do not edit -->\n",
    );
    let list = |v: &[&str]| match v {
        [] => "none".to_owned(),
        ["*"] => "its own declaration".to_owned(),
        v => v.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", "),
    };
    for t in phs::model::types::all() {
        let _ = writeln!(out, "\n## `{}`\n\n{}.\n", t.name, cell(t.summary));
        if t.fields.is_empty() {
            out.push_str("No fields.\n\n");
        } else {
            out.push_str("| field | unit | default | meaning |\n|---|---|---|---|\n");
            for f in t.fields {
                let default = f.default.map_or("required".to_owned(), |d| format!("`{}`", d.replace('`', "")));
                let unit = if f.unit.is_empty() { "—".to_owned() } else { cell(f.unit) };
                let _ = writeln!(out, "| `{}` | {unit} | {} | {} |", f.name, cell(&default), cell(&f.doc_text()));
            }
            out.push('\n');
        }
        let _ = writeln!(
            out,
            "Power ports: {}. Signal inputs: {}. Signal outputs: {}. States: {}.",
            list(t.ports),
            list(t.inputs),
            list(t.outputs),
            list(t.states)
        );
    }
    out
}

/// The profile kinds and their fields, from the schema model files and serde read profiles with
/// (`phs::elements::profile_schema::PROFILE_KINDS`).
pub fn profile_kinds() -> String {
    use phs::elements::profile_schema::{FieldShape, PROFILE_KINDS};
    let mut out = String::from(
        "<!-- generated by examples/book_figures.rs from phs_elements::profile_schema::PROFILE_KINDS; do not edit \
         -->\n| kind | fields |\n|---|---|\n",
    );
    for k in PROFILE_KINDS {
        let fields: Vec<String> = k
            .fields
            .iter()
            .map(|f| {
                let notes: Vec<String> = f
                    .default
                    .map(|d| d.to_string())
                    .into_iter()
                    .chain((!f.unit.is_empty()).then(|| f.unit.to_owned()))
                    .collect();
                match (f.shape, notes.is_empty()) {
                    (FieldShape::Points, _) => format!("`{} = [[t, u], …]`", f.name),
                    (FieldShape::Number, true) => format!("`{}`", f.name),
                    (FieldShape::Number, false) => format!("`{}` ({})", f.name, notes.join(", ")),
                }
            })
            .collect();
        let _ = writeln!(out, "| `{}` | {} |", k.name, fields.join(", "));
    }
    out
}

/// Rustdoc links have no target in the book: `[`X`](path)` and `[`X`]` become `` `X` ``,
/// `[text](path::to)` becomes `text`; web links stay.
fn strip_doc_links(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(k) = rest.find('[') {
        out.push_str(&rest[..k]);
        let tail = &rest[k + 1..];
        let Some(close) = tail.find(']') else {
            out.push_str(&rest[k..]);
            return out;
        };
        let inner = &tail[..close];
        let after = &tail[close + 1..];
        if let Some(target) = after.strip_prefix('(').and_then(|a| a.find(')').map(|e| &a[..e])) {
            if target.contains("://") {
                out.push_str(&rest[k..k + 1 + close + 1 + target.len() + 2]);
            } else {
                out.push_str(inner);
            }
            rest = &after[target.len() + 2..];
        } else {
            if inner.starts_with('`') {
                out.push_str(inner);
            } else {
                out.push('[');
                out.push_str(inner);
                out.push(']');
            }
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

/// A table row with the `|` inside code spans escaped (rustdoc reads `` `|a|` `` in a cell
/// as code; mdbook's Markdown parser splits the cell there unless the pipe is escaped).
fn escape_pipes_in_code(row: &str) -> String {
    let mut out = String::new();
    let mut code = false;
    for ch in row.chars() {
        match ch {
            '`' => code = !code,
            '|' if code => out.push('\\'),
            _ => {}
        }
        out.push(ch);
    }
    out
}

/// The `//!` lines of `file` from the heading `from` up to (not including) the heading
/// `until` (or the end of the module docs), headings one level down, links stripped.
fn module_doc_section(file: &str, from: &str, until: Option<&str>) -> Res<String> {
    let src = std::fs::read_to_string(root().join(file))?;
    let mut out =
        format!("<!-- generated by examples/book_figures.rs from the module docs of {file}; do not edit -->\n");
    let mut on = false;
    for l in src.lines() {
        let Some(doc) = l.strip_prefix("//!") else { break };
        let doc = doc.strip_prefix(' ').unwrap_or(doc);
        if doc == from {
            on = true;
        } else if until.is_some_and(|u| doc == u) {
            break;
        }
        if on {
            let line = if doc.starts_with('#') {
                format!("#{doc}")
            } else if doc.starts_with('|') {
                escape_pipes_in_code(doc)
            } else {
                doc.to_owned()
            };
            out.push_str(&strip_doc_links(&line));
            out.push('\n');
        }
    }
    if !on {
        return Err(format!("{file}: no '{from}' in its module docs").into());
    }
    Ok(out)
}

/// The grammar, functions, truth values and derivatives of the expression language, from the
/// module docs of `phs-elements/src/expression/mod.rs`.
pub fn expression_doc() -> Res<String> {
    module_doc_section("phs-elements/src/expression/mod.rs", "# Grammar", None)
}

/// The evaluation order of signal blocks within a step, from the module docs of
/// `phs-core/src/signal.rs`.
pub fn evaluation_order_doc() -> Res<String> {
    module_doc_section("phs-core/src/signal.rs", "# Evaluation order within a step", None)
}

/// Parts and parameters: the impedance-controller part and the plant using it, drawn with
/// `phs graph --expand`, checked, audited with `--set`, and run through `Model::simulate`.
fn parts(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let plant = "book/src/models/parts/plant.toml";
    let svg = fig.join("parts_plant.svg");
    let svg_arg = svg.display().to_string();
    let mut out = Vec::new();
    phs_cli::run(["phs", "graph", &absolute_model(plant), "--out", &svg_arg, "--expand"].map(String::from), &mut out)
        .map_err(|e| format!("phs graph {plant}: {e}"))?;
    let runs: [(&str, Vec<&str>); 3] = [
        ("parts_check.txt", vec!["check", plant]),
        ("parts_alone.txt", vec!["check", "book/src/models/parts/impedance.toml"]),
        ("parts_set.txt", vec!["audit", plant, "--set", "k_plant=80", "--set", "ctrl.b=10", "--set", "mass.mass=2"]),
    ];
    for (file, args) in runs {
        write(&gen_dir.join(file), &phs_transcript(&args))?;
    }
    let col = |r: &phs::solvers::SimulationResult, n: &str| r.trace.column(n).ok_or_else(|| format!("no column {n}"));
    // ANCHOR: simulate
    let mut model = Model::from_file(&root().join(plant))?;
    let run = model.simulate()?; // the file's [simulation], every column in memory
    let (q, fc, law) = (col(&run, "ctrl.position.q")?, col(&run, "ctrl.F_c")?, col(&run, "ctrl.law.F")?);
    let gap = fc.iter().zip(&law).fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    model.set("ctrl.k", 200.0)?;
    let stiff = model.simulate()?;
    let q2 = col(&stiff, "ctrl.position.q")?;
    // ANCHOR_END: simulate
    c.parts = (q[q.len() - 1], gap, q2[q2.len() - 1]);
    let mut table = String::from("| run | ctrl.position.q at 3 s [m] | max ctrl.F_c [N] |\n|---|---|---|\n");
    for (name, q, f) in
        [("the file (k = k_plant = 50)", &q, &fc), ("`set(\"ctrl.k\", 200.0)`", &q2, &col(&stiff, "ctrl.F_c")?)]
    {
        writeln!(
            table,
            "| {name} | {:.6} | {:.3} |",
            q[q.len() - 1],
            f.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v))
        )?;
    }
    write(&gen_dir.join("parts_run.md"), &table)
}

/// The paper's experiments: `exp1` and `head`, tank against constant, with one figure each.
fn experiments(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    for (scenario, file, figure, keep) in [
        (Scenario::Exp1, "experiment_exp1.md", "fig7_safety.svg", &["max_E_tot", "max_P_c", "max_tracking_error"][..]),
        (
            Scenario::Head,
            "experiment_head.md",
            "fig_head_impact.svg",
            &["peak_contact_force", "HIC15", "work_on_head"][..],
        ),
    ] {
        let cmp = phs_scenarios::experiments::compare(&RunOptions::new(scenario))?;
        write(&gen_dir.join(file), &cmp.to_markdown())?;
        let tmp = tempfile::tempdir()?;
        cmp.write_outputs(tmp.path())?;
        std::fs::copy(tmp.path().join(figure), fig.join(figure))?;
        for r in cmp.rows() {
            if keep.contains(&r.metric) {
                c.experiments.push((scenario, r.metric, r.tank, r.constant));
            }
        }
    }
    Ok(())
}

/// Sweeps: a small grid over the mass–spring–damper, whole and in two shards.
fn sweep(gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let msd = "examples/models/mass_spring_damper.toml";
    let base = [
        "sweep",
        msd,
        "--t-end",
        "1.0",
        "--grid",
        "k=50,100,200",
        "--grid",
        "b=1:1:2",
        "--metric",
        "mass.p:maxabs",
        "--metric",
        "spring.q:final",
        "--jobs",
        "1",
    ];
    let whole = phs_transcript(&base);
    write(&gen_dir.join("sweep_msd.txt"), &whole)?;
    let mut shards = String::new();
    for i in 0..2 {
        let shard = format!("{i}/2");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard]);
        let t = phs_transcript(&args);
        shards.push_str(t.split_once('\n').map_or("", |(_, rest)| rest));
    }
    let table = whole.split_once('\n').map_or("", |(_, rest)| rest);
    c.sweep = (table.lines().count(), shards == table);
    Ok(())
}

fn column(r: &phs::solvers::SimulationResult, n: &str) -> Res<Vec<f64>> {
    Ok(r.trace.column(n).ok_or_else(|| format!("no column {n}"))?)
}

fn fold_max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Porting the controller: the tank part on a DC motor driven through its armature; the
/// ledger's energies as a table, the rotor angle and the tank energy as a figure.
fn dc_motor(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let r = Model::from_file(&root().join("examples/models/tank_part_dc_motor.toml"))?.simulate()?;
    let storage = |n: &str| {
        r.ledger.storage.iter().find(|s| s.element == n).map(|s| (s.initial, s.last)).ok_or(format!("no storage {n}"))
    };
    let lost = |n: &str| {
        r.ledger.dissipators.iter().find(|d| d.name == n).map(|d| d.energy).ok_or(format!("no dissipator {n}"))
    };
    let (t0, t1) = storage("ctrl.tank")?;
    let (l0, l1) = storage("armature_l")?;
    let (r0, r1) = storage("rotor")?;
    let theta = column(&r, "angle.q")?;
    let d = DcMotorClaims {
        given: t0 - t1,
        copper: lost("armature_r")?,
        friction: lost("friction")?,
        stored: (l1 - l0) + (r1 - r0),
        max_e_tot: fold_max(&column(&r, "ctrl.E_tot")?),
        max_p_c: fold_max(&column(&r, "ctrl.P_c")?),
        theta_end: theta[theta.len() - 1],
    };
    c.dc_motor = d;
    let mut table = String::from("| quantity | value |\n|---|---|\n");
    let rows = [
        ("tank energy at t = 0 [J]", format!("{t0:.6}")),
        ("tank energy at t = 4 s [J]", format!("{t1:.6}")),
        ("energy the tank gave [J]", format!("{:.6}", d.given)),
        ("copper losses R i² in the armature [J]", format!("{:.6}", d.copper)),
        ("friction losses in the rotor bearing [J]", format!("{:.6}", d.friction)),
        ("stored in the inductance and the rotor at 4 s [J]", format!("{:.3e}", d.stored)),
        ("given − copper − friction − stored [J]", format!("{:.1e}", d.given - d.copper - d.friction - d.stored)),
        ("max E_tot [J] (E_max = 0.05)", format!("{:.6}", d.max_e_tot)),
        ("max P_c [W] (P_cmax = 0.1)", format!("{:.6}", d.max_p_c)),
        ("rotor angle at 4 s [rad]", format!("{:.4}", d.theta_end)),
    ];
    for (q, v) in rows {
        writeln!(table, "| {q} | {v} |")?;
    }
    write(&gen_dir.join("dc_motor_ledger.md"), &table)?;
    let h: Vec<f64> = column(&r, "ctrl.tank.s")?.iter().map(|s| 0.5 * s * s * 1e3).collect();
    let x_d = column(&r, "reference.value")?;
    write_svg(
        &fig.join("dc_motor_tank.svg"),
        (900, 420),
        (1, 2),
        &column(&r, "t")?,
        &[
            Panel {
                title: "the rotor follows the reference",
                y_label: "angle [rad]",
                series: vec![Series { name: "reference", values: &x_d }, Series { name: "rotor", values: &theta }],
                limits: vec![],
            },
            Panel {
                title: "the tank pays the move and the copper losses",
                y_label: "H_tank [mJ]",
                series: vec![Series { name: "H_tank", values: &h }],
                limits: vec![],
            },
        ],
    )?;
    Ok(())
}

/// Teaching examples: one figure per model file, a state and H over time.
fn teaching(fig: &Path, c: &mut Claims) -> Res<()> {
    let cases: [(&'static str, &str, &str, &str); 4] = [
        ("book/src/models/teaching/pendulum.toml", "gravity.q", "angle θ [rad]", "teaching_pendulum.svg"),
        ("examples/models/series_rlc.toml", "capacitor.q", "capacitor charge [C]", "teaching_rlc.svg"),
        ("book/src/models/teaching/chain.toml", "mass2.p", "momentum of mass2 [kg·m/s]", "teaching_chain.svg"),
        ("examples/models/hardening_spring.toml", "spring.q", "spring extension [m]", "teaching_hardening.svg"),
    ];
    for (file, state, label, svg) in cases {
        let r = Model::from_file(&root().join(file))?.simulate()?;
        let (x, h) = (column(&r, state)?, column(&r, "H")?);
        let dev = h.iter().fold(0.0_f64, |m, v| m.max((v - h[0]).abs()));
        c.teaching.push((file, h[0], h[h.len() - 1], dev));
        write_svg(
            &fig.join(svg),
            (900, 360),
            (1, 2),
            &column(&r, "t")?,
            &[
                Panel {
                    title: state,
                    y_label: label,
                    series: vec![Series { name: state, values: &x }],
                    limits: vec![],
                },
                Panel {
                    title: "stored energy",
                    y_label: "H [J]",
                    series: vec![Series { name: "H", values: &h }],
                    limits: vec![],
                },
            ],
        )?;
    }
    Ok(())
}
