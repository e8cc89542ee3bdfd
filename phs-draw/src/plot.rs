//! SVG figures of time series: panels of named curves with optional limit lines, laid out in a
//! grid. Used by `phs simulate --plot`, by the figures of the energy-tank scenarios and
//! experiments (the workspace crate `phs-scenarios`: the paper's Figs. 3 and 4, 6–10) and by the
//! book.
//!
//! Written by hand rather than through a plotting crate, because what makes a figure legible is
//! exactly what such crates decide for you:
//! * **text size follows the width the figure is shown at.** The book's column is 750 px wide
//!   and its body text 16 px; an SVG wider than the column is scaled down to it, so the text is
//!   set at `16 · max(width, 750) / 750` units and reads at body size in the book;
//! * **legends sit above the plot**, never on the curves;
//! * **one colour means one thing across the panels of a figure**: a curve's colour is keyed by
//!   its name, or by the qualifier in parentheses when it has one, so `x (tank)` in one panel and
//!   `tank` in the next are the same colour; curves of one panel that share a colour differ by
//!   their dashes (`robot (tank)` solid, `head (tank)` dashed);
//! * **axes are never degenerate** ([`axis`]): a conserved quantity is a flat line, ticks are
//!   distinct and `0` is never `-0`.
//!
//! Tick labels carry `class="tick-x"` / `class="tick-y"` inside each `<g class="panel">`, so
//! [`lint`] (and the book's figure test) can check every figure for duplicate labels.

pub mod axis;

use crate::svg::xml;

use std::collections::BTreeMap;
use std::fmt::Write;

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

/// A plotting failure (a grid too small for the panels, a figure of no size).
#[derive(Debug)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plot: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

/// Colour-blind-safe colours (Okabe and Ito, then Tol's muted set), the limit lines' red kept
/// apart. A figure with more keys than colours cycles them with dashes, so no two keys look alike.
const COLORS: [&str; 10] =
    ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#000000", "#8C564B", "#332288", "#999933", "#44AA99"];
const LIMIT_COLOR: &str = "#C8102E";
const LIMIT_DASH: &str = "5 4";
const DASHES: [&str; 4] = ["", "7 4", "2 3", "9 3 2 3"];
/// The book's column width and body text size, in CSS pixels.
const COLUMN_PX: f64 = 750.0;
const BODY_PX: f64 = 16.0;

/// The text size, in SVG units, that reads as body text when the figure is shown in the book.
pub fn font_size(width: u32) -> f64 {
    BODY_PX * f64::from(width).max(COLUMN_PX) / COLUMN_PX
}

/// The key a curve's colour follows: the qualifier in its name's last parentheses, or the name.
fn colour_key(name: &str) -> &str {
    match (name.rfind('('), name.ends_with(')')) {
        (Some(open), true) => &name[open + 1..name.len() - 1],
        _ => name,
    }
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
    render_svg_keyed(size, grid, t, panels, &[])
}

/// [`render_svg`] with the first colours given to `keys`, in order, before the figure's own
/// curves take theirs: figures of one family (the experiments' `tank` and `constant`) then
/// share their colours even when a figure lacks some of the keys or meets them in another order.
pub fn render_svg_keyed(
    size: (u32, u32),
    grid: (usize, usize),
    t: &[f64],
    panels: &[Panel<'_>],
    keys: &[&str],
) -> Result<String, PlotError> {
    let (rows, cols) = grid;
    if size.0 == 0 || size.1 == 0 || rows == 0 || cols == 0 {
        return Err(PlotError(format!("a figure of {}×{} px in a {rows}×{cols} grid", size.0, size.1)));
    }
    if panels.len() > rows * cols {
        return Err(PlotError(format!("{} panels do not fit a {rows}×{cols} grid", panels.len())));
    }
    let f = font_size(size.0);
    let mut colours: BTreeMap<&str, Style> = BTreeMap::new();
    for key in keys.iter().copied().chain(panels.iter().flat_map(|p| &p.series).map(|s| colour_key(s.name))) {
        let n = colours.len();
        colours
            .entry(key)
            .or_insert(Style { colour: COLORS[n % COLORS.len()], dash: (n / COLORS.len()) % DASHES.len() });
    }
    let (w, h) = (f64::from(size.0), f64::from(size.1));
    let mut svg = format!(
        r#"<svg width="{}" height="{}" viewBox="0 0 {} {}" xmlns="http://www.w3.org/2000/svg" font-family="sans-serif" font-size="{f:.1}">"#,
        size.0, size.1, size.0, size.1
    );
    svg.push_str(&format!(r##"<rect x="0" y="0" width="{w}" height="{h}" fill="#FFFFFF"/>"##));
    svg.push('\n');
    let (cw, ch) = (w / cols as f64, h / rows as f64);
    let legends: Vec<Legend> = panels.iter().map(|p| Legend::new(p, &colours, cw, f)).collect();
    for (k, (panel, legend)) in panels.iter().zip(&legends).enumerate() {
        let cell = Cell { x: (k % cols) as f64 * cw, y: (k / cols) as f64 * ch, w: cw, h: ch };
        // the panels of a row keep their frames level: each reserves the legend rows of the
        // row's longest legend
        let row = k / cols;
        let lines =
            legends[row * cols..((row + 1) * cols).min(panels.len())].iter().map(|l| l.lines).max().unwrap_or(0);
        draw_panel(&mut svg, Place { index: k, cell, font: f, legend_lines: lines }, t, panel, legend);
    }
    svg.push_str("</svg>\n");
    Ok(svg)
}

#[derive(Debug, Clone, Copy)]
struct Cell {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
}

/// An estimate of the width of `text` at font size `f` (sans-serif: digits are 0.56 em).
fn text_width(text: &str, f: f64) -> f64 {
    text.chars().count() as f64 * 0.56 * f
}

/// ` stroke-dasharray="…"` for a dashed line, nothing for a solid one.
fn dash_attribute(dash: &str) -> String {
    if dash.is_empty() { String::new() } else { format!(r#" stroke-dasharray="{dash}""#) }
}

/// A key's colour and the dash pattern it starts from.
#[derive(Debug, Clone, Copy)]
struct Style {
    colour: &'static str,
    dash: usize,
}

struct Entry {
    name: String,
    colour: &'static str,
    dash: &'static str,
    limit: bool,
}

fn legend_entries(panel: &Panel<'_>, colours: &BTreeMap<&str, Style>) -> Vec<Entry> {
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    let mut out: Vec<Entry> = panel
        .series
        .iter()
        .map(|s| {
            let key = colour_key(s.name);
            let style = colours[key];
            let n = seen.entry(key).or_insert(0);
            let dash = DASHES[(style.dash + *n) % DASHES.len()];
            *n += 1;
            Entry { name: s.name.to_owned(), colour: style.colour, dash, limit: false }
        })
        .collect();
    out.extend(panel.limits.iter().map(|&(name, _)| Entry {
        name: name.to_owned(),
        colour: LIMIT_COLOR,
        dash: LIMIT_DASH,
        limit: true,
    }));
    out
}

/// A panel's legend: its entries, each one's `(row, x offset)` from `Legend::LEFT`, and its
/// number of rows.
struct Legend {
    entries: Vec<Entry>,
    places: Vec<(usize, f64)>,
    lines: usize,
}

impl Legend {
    /// Where the legend starts in its cell, in units of the text size: right of the rotated y
    /// label's column, which it would otherwise touch.
    const LEFT: f64 = 2.1;
    /// The room it leaves on the cell's right, as the frame does.
    const RIGHT: f64 = 1.0;

    /// The legend of `panel` laid out in rows that fit a cell `cell_w` wide at text size `f`.
    fn new(panel: &Panel<'_>, colours: &BTreeMap<&str, Style>, cell_w: f64, f: f64) -> Self {
        let entries = legend_entries(panel, colours);
        let width = cell_w - (Self::LEFT + Self::RIGHT) * f;
        let mut places = Vec::with_capacity(entries.len());
        let (mut row, mut x) = (0, 0.0);
        for e in &entries {
            let ew = 2.0 * f + text_width(&e.name, f) + 1.2 * f;
            if x > 0.0 && x + ew > width {
                row += 1;
                x = 0.0;
            }
            places.push((row, x));
            x += ew;
        }
        let lines = if entries.is_empty() { 0 } else { row + 1 };
        Legend { entries, places, lines }
    }
}

/// Where a panel goes: its index (for its clip path), its cell of the grid, the text size and
/// the legend rows its row reserves.
#[derive(Debug, Clone, Copy)]
struct Place {
    index: usize,
    cell: Cell,
    font: f64,
    legend_lines: usize,
}

fn draw_panel(svg: &mut String, at: Place, t: &[f64], panel: &Panel<'_>, legend: &Legend) {
    let Place { index, cell, font: f, legend_lines } = at;
    let line = 1.35 * f;
    // the y axis: its range from the curves and the limits
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in panel.series.iter().flat_map(|s| s.values.iter()).chain(panel.limits.iter().map(|l| &l.1)) {
        if v.is_finite() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    let (lo, hi) = axis::data_range(lo, hi);
    let (entries, places) = (&legend.entries, &legend.places);
    // the plot's frame: room for the title and the legend above, the ticks and labels around
    let legend_x = cell.x + Legend::LEFT * f;
    let right = cell.x + cell.w - Legend::RIGHT * f;
    let top = cell.y + 0.4 * f + line + legend_lines as f64 * line + 0.5 * f;
    let bottom = cell.y + cell.h - (0.4 * f + line + 1.5 * f);
    let y_axis = axis::axis(lo, hi, ((bottom - top) / (2.4 * f)).clamp(2.0, 6.0) as usize);
    let tick_w = y_axis.labels.iter().map(|l| text_width(l, f)).fold(0.0, f64::max);
    let left = cell.x + 0.5 * f + line + tick_w + 0.6 * f;
    let (pw, ph) = ((right - left).max(1.0), (bottom - top).max(1.0));
    let t0 = t.first().copied().filter(|v| v.is_finite()).unwrap_or(0.0);
    let t_end = t.last().copied().filter(|v| v.is_finite() && *v > t0).unwrap_or(t0 + 1.0);
    let x_axis = axis::axis(t0, t_end, (pw / (5.0 * f)).clamp(2.0, 8.0) as usize);
    let px = |tv: f64| left + (tv - t0) / (t_end - t0) * pw;
    let py = |v: f64| bottom - (v - y_axis.lo) / (y_axis.hi - y_axis.lo) * ph;

    let _ = writeln!(svg, r#"<g class="panel">"#);
    let _ = writeln!(
        svg,
        r#"<text class="title" x="{:.1}" y="{:.1}" text-anchor="middle" font-weight="bold">{}</text>"#,
        cell.x + cell.w / 2.0,
        cell.y + 0.4 * f + f,
        xml(panel.title)
    );
    // legend, above the frame
    for (e, &(row, dx)) in entries.iter().zip(places) {
        let (x, y) = (legend_x + dx, cell.y + 0.4 * f + line + row as f64 * line + 0.8 * f);
        let dash = dash_attribute(e.dash);
        let width = if e.limit { 1.5 } else { 2.5 };
        let _ = writeln!(
            svg,
            r#"<line x1="{x:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}" stroke-width="{width}"{dash}/><text class="legend" x="{:.1}" y="{:.1}">{}</text>"#,
            y - 0.3 * f,
            x + 1.6 * f,
            y - 0.3 * f,
            e.colour,
            x + 2.0 * f,
            y,
            xml(&e.name)
        );
    }
    // grid and ticks
    for (v, l) in y_axis.ticks.iter().zip(&y_axis.labels) {
        let y = py(*v);
        let _ = writeln!(
            svg,
            r##"<line x1="{left:.1}" y1="{y:.1}" x2="{right:.1}" y2="{y:.1}" stroke="#DDDDDD" stroke-width="1"/><text class="tick-y" x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            left - 0.4 * f,
            y + 0.35 * f,
            xml(l)
        );
    }
    for (v, l) in x_axis.ticks.iter().zip(&x_axis.labels) {
        let x = px(*v);
        let _ = writeln!(
            svg,
            r##"<line x1="{x:.1}" y1="{top:.1}" x2="{x:.1}" y2="{bottom:.1}" stroke="#DDDDDD" stroke-width="1"/><text class="tick-x" x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            bottom + 1.2 * f,
            xml(l)
        );
    }
    let _ = writeln!(
        svg,
        r##"<rect x="{left:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="#000000" stroke-width="1"/>"##
    );
    let _ = writeln!(
        svg,
        r#"<text class="axis-label" x="{:.1}" y="{:.1}" text-anchor="middle">t [s]</text>"#,
        left + pw / 2.0,
        bottom + 2.6 * f
    );
    let (lx, ly) = (cell.x + 0.5 * f + 0.8 * f, top + ph / 2.0);
    // a label longer than the frame is tall is set smaller, never past the frame
    let size = f * (0.95 * ph / text_width(panel.y_label, f)).min(1.0);
    let _ = writeln!(
        svg,
        r#"<text class="axis-label" x="{lx:.1}" y="{ly:.1}" text-anchor="middle" font-size="{size:.1}" transform="rotate(-90 {lx:.1} {ly:.1})">{}</text>"#,
        xml(panel.y_label)
    );
    // the curves, clipped to the frame
    let _ = writeln!(
        svg,
        r#"<clipPath id="plot{index}"><rect x="{left:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}"/></clipPath><g clip-path="url(#plot{index})" fill="none">"#
    );
    // earlier curves are drawn wider, so that a curve drawn over an equal one leaves it visible
    // around itself (a solution against its exact value)
    let n = panel.series.len();
    for (i, (s, e)) in panel.series.iter().zip(entries).enumerate() {
        let dash = dash_attribute(e.dash);
        let width = 2.0 + 1.5 * (n - 1 - i).min(2) as f64;
        for points in polylines(t, s.values, &px, &py, pw) {
            let _ = writeln!(
                svg,
                r#"<polyline stroke="{}" stroke-width="{width}"{dash} stroke-linejoin="round" points="{points}"/>"#,
                e.colour
            );
        }
    }
    for &(_, v) in &panel.limits {
        let y = py(v);
        let _ = writeln!(
            svg,
            r#"<line x1="{left:.1}" y1="{y:.1}" x2="{right:.1}" y2="{y:.1}" stroke="{LIMIT_COLOR}" stroke-width="1.5" stroke-dasharray="{LIMIT_DASH}"/>"#
        );
    }
    svg.push_str("</g>\n</g>\n");
}

/// The `points` of the curve's polylines (a non-finite value breaks the line). A curve with
/// more than four points per pixel column keeps, per column, its first, lowest, highest and
/// last point: the drawing is the same and the file stays small.
fn polylines(t: &[f64], v: &[f64], px: &dyn Fn(f64) -> f64, py: &dyn Fn(f64) -> f64, pw: f64) -> Vec<String> {
    let n = t.len().min(v.len());
    let dense = n as f64 > 4.0 * pw;
    let mut lines = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut flush = |current: &mut Vec<(f64, f64)>| {
        if current.len() >= 2 {
            let mut s = String::with_capacity(current.len() * 12);
            for (x, y) in current.iter() {
                let _ = write!(s, "{x:.1},{y:.1} ");
            }
            s.pop();
            lines.push(s);
        }
        current.clear();
    };
    let mut bucket: Vec<(f64, f64)> = Vec::new();
    let mut column = f64::NAN;
    let emit = |bucket: &mut Vec<(f64, f64)>, current: &mut Vec<(f64, f64)>| {
        if bucket.is_empty() {
            return;
        }
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in bucket.iter().enumerate() {
            if p.1 < bucket[lo].1 {
                lo = k;
            }
            if p.1 > bucket[hi].1 {
                hi = k;
            }
        }
        let mut keep = [0, lo, hi, bucket.len() - 1];
        keep.sort_unstable();
        for (i, &k) in keep.iter().enumerate() {
            if i == 0 || k != keep[i - 1] {
                current.push(bucket[k]);
            }
        }
        bucket.clear();
    };
    for k in 0..n {
        if !(t[k].is_finite() && v[k].is_finite()) {
            emit(&mut bucket, &mut current);
            flush(&mut current);
            column = f64::NAN;
            continue;
        }
        let p = (px(t[k]), py(v[k]));
        if dense {
            let c = p.0.floor();
            if c != column {
                emit(&mut bucket, &mut current);
                column = c;
            }
            bucket.push(p);
        } else {
            current.push(p);
        }
    }
    emit(&mut bucket, &mut current);
    flush(&mut current);
    lines
}

/// What makes a figure rendered by [`render_svg`] unreadable: per panel, an axis with fewer than
/// two tick labels, a tick label that repeats, or a `-0`. Empty when the figure is fine; SVGs
/// without panels (drawings) have nothing to check.
pub fn lint(svg: &str) -> Vec<String> {
    let mut problems = Vec::new();
    for (k, panel) in svg.split(r#"<g class="panel">"#).skip(1).enumerate() {
        let title = texts(panel, "title").into_iter().next().unwrap_or_default();
        for class in ["tick-x", "tick-y"] {
            let labels = texts(panel, class);
            let distinct: std::collections::BTreeSet<_> = labels.iter().collect();
            if labels.len() < 2 {
                problems.push(format!("panel {} ({title}): {class}: fewer than two ticks", k + 1));
            }
            if distinct.len() < labels.len() {
                problems.push(format!("panel {} ({title}): {class}: a repeated tick label in {labels:?}", k + 1));
            }
            let negative_zero = |l: &String| {
                let digits = l.strip_prefix('-').or_else(|| l.strip_prefix('\u{2212}'));
                digits.is_some_and(|d| d.chars().all(|c| c == '0' || c == '.'))
            };
            if labels.iter().any(negative_zero) {
                problems.push(format!("panel {} ({title}): {class}: a negative zero in {labels:?}", k + 1));
            }
        }
    }
    problems
}

/// The contents of the `<text class="CLASS" …>` elements of `svg`.
fn texts(svg: &str, class: &str) -> Vec<String> {
    let open = format!(r#"<text class="{class}""#);
    svg.split(&open)
        .skip(1)
        .filter_map(|rest| {
            let start = rest.find('>')? + 1;
            let end = rest[start..].find("</text>")? + start;
            Some(
                rest[start..end]
                    .replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .replace("&quot;", "\"")
                    .replace("&apos;", "'")
                    .replace("&amp;", "&"),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_conserved_energy_draws_and_lints_clean() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let h: Vec<f64> = (0..1000).map(|k| 6.0 + 1e-15 * (k % 7) as f64).collect();
        let x: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let panels = [
            Panel { title: "energy", y_label: "H [J]", series: vec![Series { name: "H", values: &h }], limits: vec![] },
            Panel {
                title: "motion",
                y_label: "x [m]",
                series: vec![Series { name: "x (tank)", values: &x }, Series { name: "tank", values: &x }],
                limits: vec![("x_max", 0.5)],
            },
        ];
        let svg = render_svg((900, 600), (2, 1), &t, &panels).unwrap();
        assert_eq!(lint(&svg), Vec::<String>::new());
        assert!(svg.contains(r#"font-size="19.2""#), "text set to read at 16 px in a 750 px column");
        // `x (tank)` and `tank` share a colour
        assert_eq!(svg.matches(r##"stroke="#E69F00""##).count(), 2 + 2, "{svg}");
    }

    #[test]
    fn lint_finds_repeated_and_signed_zero_ticks() {
        let svg = r#"<g class="panel"><text class="title" x="0">E</text><text class="tick-y" x="0">6.000</text><text class="tick-y" x="0">6.000</text><text class="tick-x" x="0">-0</text><text class="tick-x" x="0">1</text>"#;
        let p = lint(svg);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p.iter().any(|p| p.contains("tick-y: a repeated")), "{p:?}");
        assert!(p.iter().any(|p| p.contains("tick-x: a negative zero")), "{p:?}");
    }

    #[test]
    fn too_many_panels_is_an_error() {
        let panel = Panel { title: "a", y_label: "b", series: vec![], limits: vec![] };
        assert!(render_svg((100, 100), (1, 1), &[0.0, 1.0], &[panel.clone(), panel]).is_err());
    }
}
