//! Figures written to files: [`phs_draw::plot`] renders the SVG text and
//! [`phs_cli::files::write_atomic`] writes it whole or not at all.

use std::path::Path;

use phs_draw::plot::{Panel, PlotError, render_svg_keyed};

/// The colours every scenario figure gives first: the reference, the tank controller and the
/// constant one look the same in every figure of the experiments and the Cartesian case.
pub const FAMILY_KEYS: [&str; 3] = ["x_d", "tank", "constant"];

/// Writes `panels` (against the common time axis `t`, in seconds) into an SVG file of `size`
/// pixels, in a grid of `rows × cols`; the file is written whole or not at all.
pub fn write_svg(
    path: &Path,
    size: (u32, u32),
    grid: (usize, usize),
    t: &[f64],
    panels: &[Panel<'_>],
) -> Result<(), PlotError> {
    write_svg_keyed(path, size, grid, t, panels, &[])
}

/// [`write_svg`] with the first colours given to `keys` ([`phs_draw::plot::render_svg_keyed`]):
/// the scenarios pass [`FAMILY_KEYS`].
pub fn write_svg_keyed(
    path: &Path,
    size: (u32, u32),
    grid: (usize, usize),
    t: &[f64],
    panels: &[Panel<'_>],
    keys: &[&str],
) -> Result<(), PlotError> {
    let svg = render_svg_keyed(size, grid, t, panels, keys)?;
    phs_cli::files::write_atomic(path, svg.as_bytes()).map_err(|e| PlotError(format!("{}: {e}", path.display())))
}
