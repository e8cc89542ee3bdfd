//! The worked models: the DC motor with the tank part, the teaching models.

use super::*;

/// Porting the controller: the tank part on a DC motor driven through its armature; the
/// ledger's energies as a table, the rotor angle and the tank energy as a figure.
pub(crate) fn dc_motor(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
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
        (r"copper losses $R i^2$ in the armature [J]", format!("{:.6}", d.copper)),
        ("friction losses in the rotor bearing [J]", format!("{:.6}", d.friction)),
        ("stored in the inductance and the rotor at 4 s [J]", format!("{:.3e}", d.stored)),
        ("given − copper − friction − stored [J]", format!("{:.1e}", d.given - d.copper - d.friction - d.stored)),
        (r"max $E_{\mathrm{tot}}$ [J] ($E_{\mathrm{max}} = 0.05$)", format!("{:.6}", d.max_e_tot)),
        (r"max $P_c$ [W] ($P_{\mathrm{cmax}} = 0.1$)", format!("{:.6}", d.max_p_c)),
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
pub(crate) fn teaching(fig: &Path, c: &mut Claims) -> Res<()> {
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

/// The fields chapter: the double pendulum's angles and the coupled coils' currents.
pub(crate) fn fields(fig: &Path) -> Res<()> {
    let r = Model::from_file(&root().join("examples/models/double_pendulum.toml"))?.simulate()?;
    let (t1, t2) = (column(&r, "arm.theta1")?, column(&r, "arm.theta2")?);
    let (w1, w2) = (column(&r, "joint1.flow")?, column(&r, "joint2.flow")?);
    write_svg(
        &fig.join("fields_double_pendulum.svg"),
        (900, 380),
        (1, 2),
        &column(&r, "t")?,
        &[
            Panel {
                title: "angles from the downward vertical",
                y_label: "angle [rad]",
                series: vec![Series { name: "θ₁ (link 1)", values: &t1 }, Series { name: "θ₂ (link 2)", values: &t2 }],
                limits: vec![],
            },
            Panel {
                title: "angular velocities (the joints' flows)",
                y_label: "ω [rad/s]",
                series: vec![Series { name: "ω₁ (link 1)", values: &w1 }, Series { name: "ω₂ (link 2)", values: &w2 }],
                limits: vec![],
            },
        ],
    )?;
    let r = Model::from_file(&root().join("examples/models/coupled_coils.toml"))?.simulate()?;
    let (i1, i2) = (column(&r, "i1.flow")?, column(&r, "i2.flow")?);
    write_svg(
        &fig.join("fields_coils.svg"),
        (900, 380),
        (1, 2),
        &column(&r, "t")?,
        &[
            Panel {
                title: "loop 1, driven by the 1 V step",
                y_label: "i₁ [A]",
                series: vec![Series { name: "i₁", values: &i1 }],
                limits: vec![],
            },
            Panel {
                title: "loop 2, driven through the mutual inductance",
                y_label: "i₂ [A]",
                series: vec![Series { name: "i₂", values: &i2 }],
                limits: vec![],
            },
        ],
    )?;
    Ok(())
}

/// A first model: the mass–spring–damper's response to its 1 N step, as a figure and as numbers
/// read from the trace beside the closed forms of a damped second-order system.
pub(crate) fn first_model(fig: &Path, gen_dir: &Path, c: &mut Claims) -> Res<()> {
    let model = Model::from_file(&root().join("examples/models/mass_spring_damper.toml"))?;
    let p = |n: &str| model.parameters.get(n).copied().ok_or(format!("no parameter {n}"));
    let (m, k, b) = (p("m")?, p("k")?, p("b")?);
    let r = model.simulate()?;
    let (t, q) = (column(&r, "t")?, column(&r, "spring.q")?);
    let (h, dissipated, supplied) = (column(&r, "H")?, column(&r, "dissipated")?, column(&r, "supplied")?);
    let last = q.len() - 1;
    // the step's height, as the run applied it
    let force = column(&r, "force.e")?[last];
    let top = (0..q.len()).fold(0, |best, i| if q[i] > q[best] { i } else { best });
    // the underdamped step response from rest; its peak is at t = π/ω_d
    let (w0, zeta) = ((k / m).sqrt(), b / (2.0 * (k * m).sqrt()));
    let s = (1.0 - zeta * zeta).sqrt();
    let wd = w0 * s;
    let exact = |t: f64| force / k * (1.0 - (-zeta * w0 * t).exp() * ((wd * t).cos() + zeta / s * (wd * t).sin()));
    let t_peak = std::f64::consts::PI / wd;
    let f = FirstModelClaims {
        peak: (q[top], t[top]),
        peak_exact: (exact(t_peak), t_peak),
        final_q: (q[last], exact(t[last])),
        supplied: supplied[last],
        stored: h[last],
        dissipated: dissipated[last],
    };
    c.first_model = f;
    let mut table = String::from("| quantity | from the trace | closed form |\n|---|---|---|\n");
    let rows = [
        ("largest extension `spring.q` [m]", format!("{:.5}", f.peak.0), format!("{:.5}", f.peak_exact.0)),
        ("its time [s]", format!("{:.3}", f.peak.1), format!("{:.3}", f.peak_exact.1)),
        ("extension at t = 2 s [m]", format!("{:.5}", f.final_q.0), format!("{:.5}", f.final_q.1)),
        ("energy supplied by the force [J]", format!("{:.6}", f.supplied), String::new()),
        ("stored at t = 2 s [J]", format!("{:.6}", f.stored), String::new()),
        ("dissipated by the damper [J]", format!("{:.6}", f.dissipated), String::new()),
        ("supplied − stored − dissipated [J]", format!("{:.1e}", f.supplied - f.stored - f.dissipated), "0".into()),
    ];
    for (name, trace, exact) in rows {
        writeln!(table, "| {name} | {trace} | {exact} |")?;
    }
    write(&gen_dir.join("first_model_response.md"), &table)?;
    write_svg(
        &fig.join("first_model_response.svg"),
        (900, 400),
        (1, 2),
        &t,
        &[
            Panel {
                title: "the spring's extension",
                y_label: "spring.q [m]",
                series: vec![Series { name: "spring.q", values: &q }],
                limits: vec![("F/k", force / k)],
            },
            Panel {
                title: "where the force's energy goes",
                y_label: "energy [J]",
                series: vec![
                    Series { name: "supplied", values: &supplied },
                    Series { name: "H (stored)", values: &h },
                    Series { name: "dissipated", values: &dissipated },
                ],
                limits: vec![],
            },
        ],
    )?;
    Ok(())
}
