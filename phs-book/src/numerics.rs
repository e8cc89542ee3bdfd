//! The integrators' chapter: energy drift, observed orders, per-step residuals, a long run.

use super::*;

/// Relative energy error `(H − H0)/H0` of a trace's `H` column.
pub(crate) fn relative(h: &[f64]) -> Vec<f64> {
    h.iter().map(|v| (v - h[0]) / h[0]).collect()
}

/// `v` times `factor` (for axis labels, which have one decimal).
pub(crate) fn scaled(v: &[f64], factor: f64) -> Vec<f64> {
    v.iter().map(|x| x * factor).collect()
}

pub(crate) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

// ANCHOR: drift
/// Chapter 1: the lossless oscillator (m = 1 kg, k = 1 N/m, q(0) = 1 m) over 100 s with a step
/// of 0.05 s, by explicit Euler, RK4 and the discrete gradient.
pub(crate) fn drift(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
pub(crate) fn orders(gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
pub(crate) fn switched_orders(gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
pub(crate) fn residuals(gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
pub(crate) fn long_run(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
        (900, 1000),
        (3, 1),
        &t,
        &[
            panel("midpoint: bounded", "max |ΔH|/H₀ [10⁻³]", vec![Series { name: "midpoint", values: &mid }]),
            panel("Gauss 2: bounded", "max |ΔH|/H₀ [10⁻⁶]", vec![Series { name: "gauss2", values: &g2 }]),
            panel(
                "RK4 drifts, the discrete gradient does not",
                "max |ΔH|/H₀ [10⁻³]",
                vec![Series { name: "rk4", values: &rk4 }, Series { name: "discrete-gradient", values: &dg }],
            ),
        ],
    )?;
    write(&gen_dir.join("long_run.md"), &table)
}
