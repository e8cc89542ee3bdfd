//! `phs simulate`: rows streamed to stdout or a file, an optional plot, a failed run's rows kept.

use std::io::Write;
use std::path::{Path, PathBuf};

use phs_solvers::{Columns, CsvSink, JsonLinesSink, Simulation, Sink, SolverError, Tee, Thinned};

use crate::args::{Format, SimArgs};
use crate::error::{CliError, path_error};
use crate::files::OutputFile;
use crate::run::{Stop, drive, inputs_of, load_with_columns, options, setup_error, short_step_note};

/// Where `phs simulate` writes.
pub(crate) struct Outputs {
    pub(crate) csv: Option<PathBuf>,
    pub(crate) format: Option<Format>,
    pub(crate) plot: Option<PathBuf>,
}

pub(crate) fn simulate_cmd(
    path: &Path,
    a: &SimArgs,
    outputs: Outputs,
    columns: &[String],
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let (model, sys) = load_with_columns(path, a, columns)?;
    let opts = options(&model, a)?;
    let dt = opts.dt;
    let from_file: Vec<String> = model.simulation.as_ref().and_then(|s| s.columns.clone()).unwrap_or_default();
    let file_columns = columns.is_empty() && !from_file.is_empty();
    let columns = if columns.is_empty() { from_file } else { columns.to_vec() };
    let selection = if columns.is_empty() { Columns::All } else { Columns::Only(columns.clone()) };
    // every output path is checked before the run
    let mut named: Vec<(&str, &Path)> = Vec::new();
    if let Some(p) = &outputs.csv {
        named.push(("--out", p));
    }
    if let Some(p) = &outputs.plot {
        named.push(("--plot", p));
    }
    crate::files::check_outputs(&named, &inputs_of(&model, path)).map_err(CliError::Usage)?;
    let csv_file =
        outputs.csv.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--out", p, &e))).transpose()?;
    let plot_file =
        outputs.plot.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--plot", p, &e))).transpose()?;
    let format = outputs.format.unwrap_or(match &outputs.csv {
        Some(p) if p.extension().is_some_and(|e| e == "jsonl") => Format::Jsonl,
        _ => Format::Csv,
    });
    let writer: Box<dyn Write + '_> = match &csv_file {
        Some(f) => Box::new(f.writer().map_err(|e| path_error("--out", f.path(), &e))?),
        None => Box::new(&mut *out),
    };
    let rows: Box<dyn Sink + '_> = match format {
        Format::Csv => Box::new(CsvSink::new(writer)),
        Format::Jsonl => Box::new(JsonLinesSink::new(writer)),
    };
    let plotted: Vec<String> =
        if columns.is_empty() { sys.state_names() } else { columns.iter().filter(|c| *c != "t").cloned().collect() };
    let plotted: Vec<String> = plotted.into_iter().take(8).collect();
    let sink = Tee(rows, Thinned::new(plotted.clone(), 4000));
    let sim = Simulation::with_sink(&sys, &sys.initial_state(), opts, &selection, sink)
        .map_err(|(e, _)| setup_error(&model, file_columns, dt, e))?;
    if sim.schedule().has_short_last_step() {
        eprintln!("note: {}", short_step_note(sim.schedule()));
    }
    let (result, failure) = drive(sim);
    let Tee(rows, thinned) = result.trace;
    let n_rows = rows.rows();
    drop(rows);
    if let Some(Stop::Failed(SolverError::Output { kind: std::io::ErrorKind::BrokenPipe, .. })) = &failure
        && csv_file.is_none()
    {
        return Err(CliError::BrokenPipe);
    }
    let written_to = match &outputs.csv {
        Some(p) => p.display().to_string(),
        None => "stdout".to_owned(),
    };
    if let Some(f) = csv_file {
        f.commit().map_err(|e| path_error("--out", outputs.csv.as_deref().unwrap_or(path), &e))?;
    }
    if let Some(f) = plot_file {
        let trace = thinned.into_trace();
        let missing = |e: phs_solvers::MissingColumn| CliError::Failed(e.to_string());
        let t = trace.require_values(phs_solvers::columns::TIME).map_err(missing)?;
        let data: Vec<(String, Vec<f64>)> = trace
            .names()
            .iter()
            .skip(1)
            .map(|n| trace.require_values(n).map(|c| (n.clone(), c)))
            .collect::<Result<_, _>>()
            .map_err(missing)?;
        let panels: Vec<phs_draw::plot::Panel<'_>> = data
            .iter()
            .map(|(n, d)| phs_draw::plot::Panel {
                title: n,
                y_label: n,
                series: vec![phs_draw::plot::Series { name: n, values: d }],
                limits: vec![],
            })
            .collect();
        let grid_rows = panels.len().div_ceil(2).max(1);
        let svg = phs_draw::plot::render_svg((1000, 300 * grid_rows as u32), (grid_rows, 2), &t, &panels)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        let plot_path = f.path().to_owned();
        f.writer()
            .and_then(|mut w| w.write_all(svg.as_bytes()).and_then(|()| w.flush()))
            .and_then(|()| f.commit())
            .map_err(|e| path_error("--plot", &plot_path, &e))?;
    }
    match failure {
        None => Ok(()),
        Some(e) => {
            let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
            Err(CliError::Failed(format!(
                "{e}\nthe run stopped at t = {} s after {}; {} up to there {} written to {written_to} (partial)",
                result.final_time,
                plural(result.ledger.n_steps, "step", "steps"),
                plural(n_rows, "row", "rows"),
                if n_rows == 1 { "was" } else { "were" },
            )))
        }
    }
}
