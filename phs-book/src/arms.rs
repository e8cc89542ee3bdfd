//! The arms chapter: the 2-link arm's configuration over time as a stick figure, the energies
//! of the 2-link and the 7-DOF arm, and the impedance-held arm's bond graph.

use std::fmt::Write as _;

use super::*;

/// Stick figures of the vertical 2-link arm (`examples/models/arm2_vertical.toml`) every 0.1 s
/// over its first second, later ones darker; `arms_energy.svg`: its kinetic, potential and
/// total energy, and the 7-DOF arm's, from the trace's energy columns.
pub(crate) fn arms(fig: &Path) -> Res<()> {
    let r = Model::from_file(&root().join("examples/models/arm2_vertical.toml"))?.simulate()?;
    let (t, q1, q2) = (column(&r, "t")?, column(&r, "arm.body.q1")?, column(&r, "arm.body.q2")?);
    std::fs::write(fig.join("arms_stick.svg"), stick_figure(&t, &q1, &q2, 0.5, 0.5)?)?;
    let (kin, pot, h) = (column(&r, "arm.energy.kinetic")?, column(&r, "arm.energy.potential")?, column(&r, "H")?);
    let r7 = Model::from_file(&root().join("examples/models/arm7.toml"))?.simulate()?;
    let (k7, p7, h7) = (column(&r7, "arm.energy.kinetic")?, column(&r7, "arm.energy.potential")?, column(&r7, "H")?);
    let t7 = column(&r7, "t")?;
    if t7 != t {
        return Err("the two arms' runs have different time grids".into());
    }
    write_svg(
        &fig.join("arms_energy.svg"),
        (900, 380),
        (1, 2),
        &t,
        &[
            Panel {
                title: "2-link arm",
                y_label: "energy [J]",
                series: vec![
                    Series { name: "kinetic", values: &kin },
                    Series { name: "potential", values: &pot },
                    Series { name: "H", values: &h },
                ],
                limits: vec![],
            },
            Panel {
                title: "7-DOF arm",
                y_label: "energy [J]",
                series: vec![
                    Series { name: "kinetic", values: &k7 },
                    Series { name: "potential", values: &p7 },
                    Series { name: "H", values: &h7 },
                ],
                limits: vec![],
            },
        ],
    )?;
    Ok(())
}

/// An SVG of the planar 2-link arm (links `l1`, `l2`, `q2` relative) at every 0.1 s of the
/// first second of the trace, the base as a triangle, later poses darker.
fn stick_figure(t: &[f64], q1: &[f64], q2: &[f64], l1: f64, l2: f64) -> Res<String> {
    let (w, h) = (900.0, 450.0);
    // world box: x and y in [-1.05, 1.05] × [-1.05, 1.05] m, drawn square on the left
    let (ox, oy, s) = (230.0, 245.0, 180.0);
    let px = |x: f64| ox + s * x;
    let py = |y: f64| oy - s * y;
    let mut svg = String::new();
    writeln!(svg, r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#)?;
    writeln!(svg, r#"<rect width="{w}" height="{h}" fill="white"/>"#)?;
    writeln!(
        svg,
        r#"<text x="{ox}" y="24" font-family="sans-serif" font-size="18" text-anchor="middle">the arm every 0.1 s from t = 0 to 1 s</text>"#
    )?;
    // axes through the base
    for (x1, y1, x2, y2) in [(px(-1.05), py(0.0), px(1.05), py(0.0)), (px(0.0), py(-1.05), px(0.0), py(1.05))] {
        writeln!(
            svg,
            r##"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="#bbbbbb" stroke-width="1"/>"##
        )?;
    }
    writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="16">x [m]</text>"#,
        px(0.78),
        py(0.0) + 22.0
    )?;
    writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="16">y [m]</text>"#,
        px(0.0) + 8.0,
        py(0.95)
    )?;
    let frames: Vec<usize> = (0..=10)
        .map(|k| {
            let want = 0.1 * k as f64;
            t.iter().position(|&s| (s - want).abs() < 1e-9).ok_or(format!("no row at t = {want}"))
        })
        .collect::<Result<_, _>>()?;
    for (n, &k) in frames.iter().enumerate() {
        let (a, b) = (q1[k], q1[k] + q2[k]);
        let (ex, ey) = (l1 * a.cos(), l1 * a.sin());
        let (tx, ty) = (ex + l2 * b.cos(), ey + l2 * b.sin());
        // from light grey (t = 0) to dark blue (t = 1 s)
        let f = n as f64 / 10.0;
        let colour = format!(
            "rgb({},{},{})",
            (190.0 * (1.0 - f) + 20.0 * f) as u8,
            (190.0 * (1.0 - f) + 60.0 * f) as u8,
            (190.0 * (1.0 - f) + 160.0 * f) as u8
        );
        writeln!(
            svg,
            r#"<polyline points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="none" stroke="{colour}" stroke-width="3" stroke-linejoin="round"/>"#,
            px(0.0),
            py(0.0),
            px(ex),
            py(ey),
            px(tx),
            py(ty)
        )?;
        writeln!(svg, r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="{colour}"/>"#, px(ex), py(ey))?;
        if n == 0 || n == 10 {
            // t = 0 right of its tip, t = 1 s below its tip
            let (label, dx, dy) = if n == 0 { ("t = 0", 8.0, 5.0) } else { ("t = 1 s", -20.0, 26.0) };
            writeln!(
                svg,
                r#"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="16" fill="{colour}">{label}</text>"#,
                px(tx) + dx,
                py(ty) + dy
            )?;
        }
    }
    writeln!(
        svg,
        r#"<polygon points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="black"/>"#,
        px(0.0),
        py(0.0),
        px(0.0) - 9.0,
        py(0.0) + 14.0,
        px(0.0) + 9.0,
        py(0.0) + 14.0
    )?;
    // the legend of the conventions, on the right
    let notes = [
        "q1: link 1 from the x axis",
        "q2: link 2 relative to link 1",
        "links 1 kg, 0.5 m, released at rest",
        "from q = (0.3, 0.5) rad;",
        "gravity 9.81 m/s² down −y",
    ];
    for (i, line) in notes.iter().enumerate() {
        writeln!(svg, r#"<text x="520" y="{}" font-family="sans-serif" font-size="17">{line}</text>"#, 120 + 30 * i)?;
    }
    writeln!(svg, "</svg>")?;
    Ok(svg)
}
