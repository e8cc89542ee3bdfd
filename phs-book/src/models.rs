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
                series: vec![Series { name: "θ₁", values: &t1 }, Series { name: "θ₂", values: &t2 }],
                limits: vec![],
            },
            Panel {
                title: "angular velocities (the joints' flows)",
                y_label: "ω [rad/s]",
                series: vec![Series { name: "ω₁", values: &w1 }, Series { name: "ω₂", values: &w2 }],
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
