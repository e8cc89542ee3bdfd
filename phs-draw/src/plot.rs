//! SVG figures of time series: panels of named curves with optional limit lines, laid out in a
//! grid. Used by `phs simulate --plot`, by the figures of the energy-tank scenarios and
//! experiments (the workspace crate `phs-scenarios`: the paper's Figs. 3 and 4, 6–10) and by the
//! book.

use plotters::prelude::*;

/// A curve.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend entry.
    pub name: &'a str,
    /// Values, one per time point.
    pub values: &'a [f64],
}

/// One panel: a title, a y-axis label, curves, and dashed horizontal limits.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// Title.
    pub title: &'a str,
    /// y-axis label with its unit.
    pub y_label: &'a str,
    /// Curves.
    pub series: Vec<Series<'a>>,
    /// Horizontal limit lines (name, value).
    pub limits: Vec<(&'a str, f64)>,
}

/// A plotting failure (file, drawing).
#[derive(Debug)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plot: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

const COLORS: [RGBColor; 5] = [BLUE, BLACK, MAGENTA, GREEN, CYAN];

fn range<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// Renders `panels` (against the common time axis `t`, in seconds) as the text of an SVG
/// image of `size` pixels, in a grid of `rows × cols`. Writing it is the caller's: the `phs`
/// command and the scenarios write it whole or not at all (`phs_cli::files::write_atomic`).
pub fn render_svg(
    size: (u32, u32),
    grid: (usize, usize),
    t: &[f64],
    panels: &[Panel<'_>],
) -> Result<String, PlotError> {
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, size).into_drawing_area(), grid, t, panels)?;
    Ok(svg)
}

fn draw(
    root: DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    grid: (usize, usize),
    t: &[f64],
    panels: &[Panel<'_>],
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly(grid);
    let t0 = t.first().copied().filter(|v| v.is_finite()).unwrap_or(0.0);
    let t_end = t.last().copied().filter(|v| v.is_finite() && *v > t0).unwrap_or(t0 + 1.0);
    for (area, panel) in areas.iter().zip(panels) {
        let limits = panel.limits.iter().map(|l| &l.1);
        let (lo, hi) = range(panel.series.iter().flat_map(|s| s.values.iter()).chain(limits));
        let mut chart = ChartBuilder::on(area)
            .caption(panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(56)
            .build_cartesian_2d(t0..t_end, lo..hi)
            .map_err(err)?;
        chart.configure_mesh().x_desc("t [s]").y_desc(panel.y_label).draw().map_err(err)?;
        for (k, s) in panel.series.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            chart
                .draw_series(LineSeries::new(t.iter().copied().zip(s.values.iter().copied()), c.stroke_width(2)))
                .map_err(err)?
                .label(s.name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        }
        for &(name, v) in &panel.limits {
            let pts: Vec<(f64, f64)> = (0..=40).map(|k| (t0 + (t_end - t0) * k as f64 / 40.0, v)).collect();
            chart
                .draw_series(pts.chunks(2).map(|w| PathElement::new(w.to_vec(), RED.stroke_width(1))))
                .map_err(err)?
                .label(name)
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 6, y), (x + 12, y)], RED.stroke_width(1)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(err)?;
    }
    root.present().map_err(err)
}
