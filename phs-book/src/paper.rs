//! The paper's chapter and its neighbours: scenario A, the sampled controller, parts, the
//! experiments, sweeps.

use super::*;
use phs_scenarios::experiments::fixed6;

/// Chapter 10: scenario A (Figs. 3 and 4) and the damper-lost variant.
pub(crate) fn scenario_a(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
        ("energy dissipated by the damper [J]", fixed6(s.dissipated), fixed6(l.dissipated)),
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
                    Series { name: "x (returned)", values: &xa },
                    Series { name: "x (lost)", values: &xl },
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
pub(crate) fn paper_column(name: &str) -> Res<&'static str> {
    Ok(match name {
        "t" => "time (s)",
        "x" => r"plant position (m): the controller's `position` state, $\int \dot x\, dt$",
        "v" => r"plant velocity $\dot x = p/m$ (m/s)",
        "x_d" => "desired position, the minimum-jerk reference (m)",
        "x_e" => r"position error $x_d - x$ (m)",
        "E_tot" => {
            r"eq. (7): $\tfrac12 k_c x_e^2 + \tfrac12 m \dot x^2$ (J), the virtual energy the limit $E_{\mathrm{max}}$ bounds"
        }
        "P_c" => r"eq. (9): $F_c \dot x$ (W), the commanded power towards the plant, limited by $P_{\mathrm{cmax}}$",
        "k_c" => "eq. (8): the stiffness in force (N/m)",
        "b" => "eq. (10): the damping in force (N·s/m)",
        "F_c" => r"eq. (11): $k_c x_e - b \dot x$ (N)",
        "u" => r"eqs. (13)–(14): the MTF ratio $-F_c/s$, or 0 while the gate is closed",
        "s" => r"tank state ($\sqrt{\mathrm{J}}$); $H_{\mathrm{tank}} = s^2/2$",
        "H_tank" => r"tank energy $s^2/2$ (J)",
        "H_plant" => r"kinetic energy of the mass $p^2/2m$ (J)",
        "H_total" => r"$H_{\mathrm{tank}} + H_{\mathrm{plant}}$ (J): constant for the lossless loop",
        "residual" => r"the step's $\Delta H + D - S$ (J)",
        "energy_limited" => r"1 while eq. (8) lowers $k_c$ below $k_{\mathrm{co}}$",
        "power_limited" => r"1 while eq. (10) raises $b$ above $b_o$",
        "tank_gated" => "1 while the empty-tank gate (14) reduces or stops the power",
        other => return Err(format!("paper trace column '{other}' has no description in book_figures").into()),
    })
}

/// Chapter 8: continuous evaluation against sampled controllers (zero-order hold) at three
/// rates. The power actually delivered to the mass, averaged over each sample period `T`
/// (`ΔH_plant/T`; over each step in continuous mode), against `P_cmax` and against
/// `F_c² T / 2m`, the excess a force held over `T` adds to `P_c` (F_c at the sample instant).
pub(crate) fn sampled(gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let mut table = String::from(
        "| mode | max delivered over a sample [W] | minus $P_{\\mathrm{cmax}}$ [W] | $P_c$ at that sample [W] | delivered − $P_c$ [W] | $F_c^2 T / 2m$ [W] |\n|---|---|---|---|---|---|\n",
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

/// Parts and parameters: the impedance-controller part and the plant using it, drawn with
/// `phs graph --expand`, checked, audited with `--set`, and run through `Model::simulate`.
pub(crate) fn parts(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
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

/// The paper's experiments: `exp1`, `exp2` and `head`, tank against constant, with one figure each.
pub(crate) fn experiments(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    for (scenario, file, figure, keep) in [
        (Scenario::Exp1, "experiment_exp1.md", "fig7_safety.svg", &["max_E_tot", "max_P_c", "max_tracking_error"][..]),
        (
            Scenario::Exp2,
            "experiment_exp2.md",
            "fig10_collision.svg",
            &["max_E_tot", "max_P_c", "energy_into_obstacle", "energy_from_human", "peak_contact_force"][..],
        ),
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
pub(crate) fn sweep(gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
