//! Figures written to files: [`phs_draw::plot`] renders the SVG text and
//! [`phs_cli::files::write_atomic`] writes it whole or not at all.

use std::path::Path;

use phs_draw::plot::{Panel, PlotError, render_svg};

/// Writes `panels` (against the common time axis `t`, in seconds) into an SVG file of `size`
/// pixels, in a grid of `rows × cols`; the file is written whole or not at all.
pub fn write_svg(
    path: &Path,
    size: (u32, u32),
    grid: (usize, usize),
    t: &[f64],
    panels: &[Panel<'_>],
) -> Result<(), PlotError> {
    let svg = render_svg(size, grid, t, panels)?;
    phs_cli::files::write_atomic(path, svg.as_bytes()).map_err(|e| PlotError(format!("{}: {e}", path.display())))
}
