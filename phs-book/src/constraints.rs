//! The constraints chapter: the Cartesian pendulum against the exact period, the four
//! particles against their independent reference, the parallel capacitors kept, eliminated
//! and started apart, and what `phs check` says about each kind of constraint.

use super::*;

use phs::core::{ConstraintMode, compile_with};
use phs::solvers::{SimulationResult, StartMode};

/// The example model at `file` compiled with `mode` and run with its own options changed by
/// `change`.
fn run_example(
    file: &str,
    mode: ConstraintMode,
    change: impl FnOnce(&mut SimulationOptions, &mut Vec<f64>),
) -> Res<SimulationResult> {
    let m = Model::from_file(&root().join(file))?;
    let sys = compile_with(&m.graph()?, mode)?;
    let mut opts = m.simulation_options()?;
    let mut x0 = sys.initial_state();
    change(&mut opts, &mut x0);
    simulate(&sys, &x0, opts).map_err(|f| format!("{file}: {}", f.error).into())
}

/// `generated/constraints_pendulum.md`, `figures/constraints_pendulum.svg`,
/// `generated/constraints_four_particles.md`, `figures/constraints_capacitors.svg`,
/// `generated/constraints_capacitors.md`, `generated/check_constraints.txt`.
pub(crate) fn constraints(fig: &Path, gen_dir: &Path) -> Res<()> {
    pendulum(fig, gen_dir)?;
    two_ways(gen_dir)?;
    four_particles(gen_dir)?;
    capacitors(fig, gen_dir)?;
    // what `phs check` says about each kind
    let mut text = String::new();
    for file in ["examples/models/pendulum_cartesian.toml", "examples/models/parallel_capacitors.toml"] {
        let check = phs_transcript(&["check", file]);
        let mut lines = check.lines();
        let first = lines.next().unwrap_or_default().replace(&format!("{}/", root().display()), "");
        let cons: Vec<&str> = check
            .lines()
            .skip_while(|l| !l.starts_with("constraints ("))
            .take_while(|l| !l.starts_with("note:") && !l.starts_with("H(x0)"))
            .collect();
        let at: Vec<&str> = check
            .lines()
            .skip_while(|l| !l.starts_with("constraints at x0"))
            .take_while(|l| !l.starts_with("J at"))
            .collect();
        writeln!(text, "{first}\n…\n{}\n…\n{}", cons.join("\n"), at.join("\n"))?;
    }
    write(&gen_dir.join("check_constraints.txt"), &text)?;
    // the refusal of a start between capacitors at 1 V and 0 V
    let m = Model::from_file(&root().join("examples/models/parallel_capacitors.toml"))?;
    let sys = m.compile()?;
    let mut x0 = sys.initial_state();
    x0[0] = 1.0;
    let msg = match simulate(&sys, &x0, m.simulation_options()?) {
        Ok(_) => return Err("the capacitors started apart ran".into()),
        Err(f) => f.error.to_string(),
    };
    write(&gen_dir.join("inconsistent_start.txt"), &format!("error: {msg}\n"))
}

fn pendulum(fig: &Path, gen_dir: &Path) -> Res<()> {
    let exact = reference::pendulum_period(1.0, 9.81, std::f64::consts::FRAC_PI_2);
    let mut md = String::from(
        "| step | period | its error | largest \\|x² + y² − L²\\| | largest \\|H − H(0)\\|/H(0) | largest tension | Newton iterations a step |\n|---|---|---|---|---|---|---|\n",
    );
    let mut fine = None;
    for dt in [1e-2, 1e-3] {
        let r = run_example("examples/models/pendulum_cartesian.toml", ConstraintMode::Keep, |o, _| o.dt = dt)?;
        let (t, x, y, px) = (column(&r, "t")?, column(&r, "mass.x")?, column(&r, "mass.y")?, column(&r, "mass.px")?);
        let p = reference::crossing_period(&t, &x, &px).ok_or("the pendulum crossed the vertical fewer than twice")?;
        let rod = x.iter().zip(&y).map(|(a, b)| (a * a + b * b - 1.0).abs()).fold(0.0, f64::max);
        let h = column(&r, "H")?;
        let drift = h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max) / h[0];
        let tension = 2.0 * fold_max(&column(&r, "mass.rod.lambda")?);
        let per_step = r.stats.newton_iterations as f64 / r.stats.steps as f64;
        writeln!(
            md,
            "| {} ms | {p:.7} s | {:.2e} | {rod:.1e} | {drift:.1e} | {tension:.3} N | {per_step:.1} |",
            dt * 1e3,
            (p - exact) / exact
        )?;
        if dt == 1e-3 {
            fine = Some(r);
        }
    }
    writeln!(md, "\nExact: 4 √(L/g) K(sin²(θ₀/2)) = {exact:.7} s; the tension at the bottom, 3 m g = 29.43 N.")?;
    write(&gen_dir.join("constraints_pendulum.md"), &md)?;
    let r = fine.ok_or("no run at 1 ms")?;
    let t = column(&r, "t")?;
    let tension: Vec<f64> = column(&r, "mass.rod.lambda")?.iter().map(|l| 2.0 * l).collect();
    let g = column(&r, "mass.rod.g")?;
    let h = column(&r, "H")?;
    let dh: Vec<f64> = h.iter().map(|v| 1e15 * (v - h[0])).collect();
    let g15: Vec<f64> = g.iter().map(|v| 1e15 * v).collect();
    write_svg(
        &fig.join("constraints_pendulum.svg"),
        (900, 620),
        (2, 2),
        &t,
        &[
            Panel {
                title: "position",
                y_label: "m",
                series: vec![
                    Series { name: "x", values: &column(&r, "mass.x")? },
                    Series { name: "y", values: &column(&r, "mass.y")? },
                ],
                limits: vec![],
            },
            Panel {
                title: "the rod's tension 2λL",
                y_label: "N",
                series: vec![Series { name: "tension", values: &tension }],
                limits: vec![("3 m g", 3.0 * 9.81)],
            },
            Panel {
                title: "x² + y² − L² at the nodes",
                y_label: "10⁻¹⁵ m²",
                series: vec![Series { name: "g", values: &g15 }],
                limits: vec![],
            },
            Panel {
                title: "H − H(0)",
                y_label: "10⁻¹⁵ J",
                series: vec![Series { name: "H − H(0)", values: &dh }],
                limits: vec![],
            },
        ],
    )?;
    Ok(())
}

/// The double pendulum in Cartesian coordinates with two rods against the field of angles.
fn two_ways(gen_dir: &Path) -> Res<()> {
    let cart = run_example("examples/models/double_pendulum_cartesian.toml", ConstraintMode::Keep, |_, _| {})?;
    let field = run_example("examples/models/double_pendulum.toml", ConstraintMode::Keep, |_, _| {})?;
    let (x1, y1) = (column(&cart, "masses.x1")?, column(&cart, "masses.y1")?);
    let (x2, y2) = (column(&cart, "masses.x2")?, column(&cart, "masses.y2")?);
    let (t1, t2) = (column(&field, "arm.theta1")?, column(&field, "arm.theta2")?);
    let (mut d1, mut d2) = (0.0f64, 0.0f64);
    for k in 0..t1.len() {
        d1 = d1.max((x1[k].atan2(-y1[k]) - t1[k]).abs());
        d2 = d2.max(((x2[k] - x1[k]).atan2(-(y2[k] - y1[k])) - t2[k]).abs());
    }
    let rods = ["masses.rod1.g", "masses.rod2.g"]
        .iter()
        .map(|c| column(&cart, c).map(|v| v.iter().map(|g| g.abs()).fold(0.0, f64::max)))
        .collect::<Res<Vec<f64>>>()?;
    let md = format!(
        "Over the 2 s at 1 ms the angles of the Cartesian model differ from the field's by at most {d1:.1e} rad (θ₁) \
         and {d2:.1e} rad (θ₂), the rods hold to {:.1e} and {:.1e} m², and each model's largest step residual is \
         {:.1e} J and {:.1e} J.\n",
        rods[0],
        rods[1],
        column(&cart, "residual")?.iter().map(|v| v.abs()).fold(0.0, f64::max),
        column(&field, "residual")?.iter().map(|v| v.abs()).fold(0.0, f64::max),
    );
    write(&gen_dir.join("constraints_two_ways.md"), &md)
}

fn four_particles(gen_dir: &Path) -> Res<()> {
    let r = run_example("examples/models/four_particles.toml", ConstraintMode::Keep, |_, _| {})?;
    let text = std::fs::read_to_string(root().join("examples/reference/four_particles.json"))?;
    let reference: serde_json::Value = serde_json::from_str(&text)?;
    let samples = reference["samples"].as_array().ok_or("the reference has no samples")?;
    let (t, h) = (column(&r, "t")?, column(&r, "H")?);
    let mut md = String::from(
        "| t | H, phs (discrete gradient, 10 ms) | H, reference (RK4, 0.4 ms) | difference |\n|---|---|---|---|\n",
    );
    for s in samples.iter().step_by(2) {
        let ts = s["t"].as_f64().ok_or("a sample without t")?;
        let hs = s["H"].as_f64().ok_or("a sample without H")?;
        let k = t.iter().position(|&u| (u - ts).abs() < 1e-9).ok_or_else(|| format!("no row at t = {ts}"))?;
        writeln!(md, "| {ts} s | {:.7} J | {hs:.7} J | {:.1e} J |", h[k], h[k] - hs)?;
    }
    let names: Vec<String> = (0..4).flat_map(|i| ["x", "y", "z"].map(|a| format!("frame.q{i}{a}"))).collect();
    let q: Vec<Vec<f64>> = names.iter().map(|n| column(&r, n)).collect::<Res<_>>()?;
    let mut link = 0.0f64;
    for k in 0..t.len() {
        for (i, j) in [(0, 1), (2, 3)] {
            let d2: f64 = (0..3).map(|a| (q[3 * j + a][k] - q[3 * i + a][k]).powi(2)).sum();
            link = link.max((d2 - 1.0).abs());
        }
    }
    let residual = column(&r, "residual")?.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let damped: f64 = r.ledger.dissipators.iter().map(|d| d.energy).sum();
    writeln!(
        md,
        "\nLargest link residual \\|d² − 1\\| at the nodes {link:.1e} m²; largest step residual ΔH + D − S {residual:.1e} J; \
         the dampers took {damped:.7} J = H(0) − H(10 s) = {:.7} J.",
        h[0] - h[h.len() - 1]
    )?;
    write(&gen_dir.join("constraints_four_particles.md"), &md)
}

fn capacitors(fig: &Path, gen_dir: &Path) -> Res<()> {
    let file = "examples/models/parallel_capacitors.toml";
    let kept = run_example(file, ConstraintMode::Keep, |_, _| {})?;
    let solved = run_example(file, ConstraintMode::Eliminate, |_, _| {})?;
    let projected = run_example(file, ConstraintMode::Keep, |o, x| {
        o.start = StartMode::Project;
        x[0] = 1.0;
    })?;
    let t = column(&kept, "t")?;
    let exact: Vec<f64> = t.iter().map(|s| 1.0 - (-s / 3.0).exp()).collect();
    let v = |r: &SimulationResult, c: &str, cap: f64| -> Res<Vec<f64>> {
        Ok(column(r, c)?.iter().map(|q| q / cap).collect())
    };
    let err = |r: &SimulationResult| -> Res<f64> {
        Ok(v(r, "C1.q", 1.0)?.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
    };
    let impulse = projected.ledger.dissipators.iter().find(|d| d.name.contains("impulse")).ok_or("no impulse")?;
    let md = format!(
        "| run | largest \\|v − (1 − e^(−t/3))\\| | largest \\|v₁ − v₂\\| |\n|---|---|---|\n\
         | kept (a DAE, discrete gradient, 10 ms) | {:.1e} V | {:.1e} V |\n\
         | eliminated (an ODE, discrete gradient, 10 ms) | {:.1e} V | {:.1e} V |\n\n\
         Started at v₁ = 1 V, v₂ = 0 with `start = \"project\"`: after the jump v₁ = {:.16} V, v₂ = {:.16} V \
         (charge conservation: 1/3 V), and `{}` took {:.16} J (½·1·1² − ½·3·(1/3)² = 1/3 J).\n",
        err(&kept)?,
        gap(&kept)?,
        err(&solved)?,
        gap(&solved)?,
        v(&projected, "C1.q", 1.0)?[0],
        v(&projected, "C2.q", 2.0)?[0],
        impulse.name,
        impulse.energy
    );
    write(&gen_dir.join("constraints_capacitors.md"), &md)?;
    let (p1, p2) = (v(&projected, "C1.q", 1.0)?, v(&projected, "C2.q", 2.0)?);
    let lost = column(&projected, "dissipated")?;
    write_svg(
        &fig.join("constraints_capacitors.svg"),
        (900, 340),
        (1, 2),
        &t,
        &[
            Panel {
                title: "from rest: v₁ = v₂ against 1 − e^(−t/3)",
                y_label: "V",
                series: vec![
                    Series { name: "v₁ (kept)", values: &v(&kept, "C1.q", 1.0)? },
                    Series { name: "v₂ (eliminated)", values: &v(&solved, "C2.q", 2.0)? },
                    Series { name: "1 − e^(−t/3)", values: &exact },
                ],
                limits: vec![],
            },
            Panel {
                title: "started at 1 V and 0 V, projected",
                y_label: "V, J",
                series: vec![
                    Series { name: "v₁", values: &p1 },
                    Series { name: "v₂", values: &p2 },
                    Series { name: "dissipated", values: &lost },
                ],
                limits: vec![],
            },
        ],
    )?;
    Ok(())
}

/// The largest `|v₁ − v₂|` of a run.
fn gap(r: &SimulationResult) -> Res<f64> {
    let (q1, q2) = (column(r, "C1.q")?, column(r, "C2.q")?);
    Ok(q1.iter().zip(&q2).map(|(a, b)| (a - b / 2.0).abs()).fold(0.0, f64::max))
}
