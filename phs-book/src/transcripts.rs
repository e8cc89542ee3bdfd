//! Transcripts of the `phs` command (run in-process), the bond-graph figures and the
//! troubleshooting examples.

use super::*;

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
pub(crate) fn absolute_model(arg: &str) -> String {
    if arg.ends_with(".toml") { root().join(arg).display().to_string() } else { arg.to_owned() }
}

/// Chapters 3, 7 and the arms chapter: `phs check` and `phs audit` as a reader would run them.
pub(crate) fn transcripts(gen_dir: &Path) -> Res<()> {
    let msd = "examples/models/mass_spring_damper.toml";
    let tank = "examples/models/energy_tank_a.toml";
    let runs: [(&str, Vec<&str>); 9] = [
        ("check_msd.txt", vec!["check", msd]),
        ("audit_msd.txt", vec!["audit", msd]),
        ("audit_msd_closed.txt", vec!["audit", "--closed", msd]),
        ("audit_tank_closed.txt", vec!["audit", "--closed", tank]),
        ("audit_msd_euler.txt", vec!["audit", "--integrator", "euler", msd]),
        ("audit_softening.txt", vec!["audit", "book/src/models/softening_spring.toml"]),
        ("audit_damped_step.txt", vec!["audit", "book/src/models/solutions/damped_step.toml"]),
        ("check_arm2_urdf.txt", vec!["check", "examples/models/arm2_vertical_urdf.toml"]),
        ("audit_arm_tip.txt", vec!["audit", "book/src/models/arms/tip_spring.toml"]),
    ];
    for (file, args) in runs {
        write(&gen_dir.join(file), &phs_transcript(&args))?;
    }
    // the chapter "by hand": what `phs check` derived, up to the simulation settings (the
    // mass–spring–damper's from its equations on, the DC motor's whole)
    let upto = |text: &str, from: &str| -> String {
        let lines: Vec<&str> =
            text.lines().skip_while(|l| !l.starts_with(from)).take_while(|l| !l.starts_with("simulation:")).collect();
        format!("{}\n", lines.join("\n"))
    };
    write(&gen_dir.join("check_msd_equations.txt"), &upto(&phs_transcript(&["check", msd]), "equations:"))?;
    let motor = phs_transcript(&["check", "examples/models/dc_motor.toml"]);
    write(&gen_dir.join("check_dc_motor.txt"), &upto(&motor, "$ phs check"))?;
    Ok(())
}

/// Chapter 2 and 3: bond-graph drawings, made by `phs graph --format svg` itself (the
/// command's own code, run in-process).
pub(crate) fn bond_graphs(fig: &Path) -> Res<()> {
    let drawings = [
        ("bg_msd.svg", "examples/models/mass_spring_damper.toml", &["--numbers"][..]),
        ("bg_dc_motor.svg", "examples/models/dc_motor.toml", &["--numbers"][..]),
        ("bg_rigid_masses.svg", "book/src/models/constraints/rigid_masses.toml", &[][..]),
        ("bg_arm_tip.svg", "book/src/models/arms/tip_spring.toml", &[][..]),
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

/// The chapter "Causality, J, R and G by hand": the sequential causality assignment drawn step
/// by step. Each step lists the elements whose bonds get their stroke in it; the strokes are the
/// compiler's own (`phs_core::causality`), revealed in the order the procedure assigns them, so
/// the last drawing is exactly what `phs graph` draws.
pub(crate) fn causality_steps(fig: &Path) -> Res<()> {
    let cases: [(&str, &str, &[&[&str]]); 2] = [
        ("scap_msd", "examples/models/mass_spring_damper.toml", &[&["force"], &["mass"], &["spring", "damper"]]),
        (
            "scap_dc_motor",
            "examples/models/dc_motor.toml",
            &[&["voltage"], &["armature_l"], &["armature_r", "motor"], &["rotor", "friction"]],
        ),
    ];
    for (stem, model, steps) in cases {
        let m = Model::from_file(&root().join(model))?;
        let g = m.graph()?;
        let full = phs::core::causality(&g)?;
        if !full.problems.is_empty() {
            return Err(format!("{model}: causal problems {:?}", full.problems).into());
        }
        let opts = phs_draw::DrawOptions { numbers: true, ..Default::default() }.with_types_of(&m, &g);
        let title = m.name.as_deref().unwrap_or("model");
        let mut shown: Vec<&str> = Vec::new();
        for (k, step) in steps.iter().enumerate() {
            shown.extend_from_slice(step);
            let mut partial = full.clone();
            for (b, info) in partial.bonds.iter_mut().zip(g.bonds()) {
                let ends = [g.name(info.from), g.name(info.to)];
                // a bond is drawn with its stroke once one of its elements (not a junction) is assigned
                if !ends.iter().any(|n| n.is_some_and(|n| shown.contains(&n))) {
                    b.stroke = None;
                }
            }
            if k + 1 == steps.len() && partial.bonds != full.bonds {
                return Err(format!("{model}: the last step leaves bonds without a stroke").into());
            }
            std::fs::write(fig.join(format!("{stem}_{}.svg", k + 1)), phs_draw::svg(title, &g, Some(&partial), &opts))?;
        }
    }
    Ok(())
}

/// Chapter 14: real messages for the failures that the golden file of model errors does not
/// cover (an algebraic loop of junctions, a Newton failure).
pub(crate) fn troubleshooting(gen_dir: &Path) -> Res<()> {
    let src = std::fs::read_to_string(root().join("book/src/models/broken/junction_loop.toml"))?;
    let msg = match Model::from_toml(&src, "junction_loop.toml").and_then(|m| m.compile().map(|_| ())) {
        Ok(()) => return Err("book/src/models/broken/junction_loop.toml compiled without an error".into()),
        Err(d) => d.to_string(),
    };
    write(&gen_dir.join("junction_loop.txt"), &format!("{msg}\n"))?;
    // the exercises' rigid gear: what `phs check` says about its constraint (the equations and
    // the constraints, up to the matrices)
    let check = phs_transcript(&["check", "book/src/models/constraints/geared_load.toml"]);
    let lines: Vec<&str> = check
        .lines()
        .skip_while(|l| !l.starts_with("equations:"))
        .take_while(|l| !l.starts_with("H(x0)"))
        .filter(|l| !l.starts_with("note: resistor"))
        .collect();
    if !lines.iter().any(|l| l.starts_with("constraints")) {
        return Err("phs check of the geared load printed no constraint".into());
    }
    write(&gen_dir.join("check_geared_load.txt"), &format!("{}\n", lines.join("\n")))?;
    // a very stiff quartic spring, a step far too long and Newton held to two iterations
    let sys = compile(&reference::hardening_oscillator(1.0, 4.0, 1e6, 0.0, 0.8)?)?;
    let opts = SimulationOptions { max_iterations: 2, ..SimulationOptions::new(Method::DiscreteGradient, 0.1, 1.0) };
    let msg = match simulate(&sys, &sys.initial_state(), opts) {
        Ok(_) => return Err("the stiff hardening spring did not fail".into()),
        Err(f) => format!(
            "error: {}\n(the partial trace holds {} row{}, up to t = {} s)\n",
            f.error,
            f.partial.trace.len(),
            if f.partial.trace.len() == 1 { "" } else { "s" },
            f.partial.final_time
        ),
    };
    write(&gen_dir.join("newton_failure.txt"), &msg)
}
