//! `phs sweep`: one row per run of a parameter grid, on all cores, or one shard of it.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use crate::args::SimArgs;
use crate::error::{CliError, io, path_error};
use crate::files::OutputFile;
use crate::run::{inputs_of, load, options};

/// The arguments of `phs sweep` besides the model and the simulation options.
pub(crate) struct SweepArgs {
    pub(crate) grids: Vec<String>,
    pub(crate) metrics: Vec<String>,
    pub(crate) path: Option<PathBuf>,
    pub(crate) shard: Option<String>,
    pub(crate) jobs: usize,
}

pub(crate) fn sweep(path: &Path, a: &SimArgs, s: SweepArgs, out: &mut dyn Write) -> Result<(), CliError> {
    use crate::sweep::{Grid, Metric, Shard, Sweep};
    let grids = s
        .grids
        .iter()
        .map(|g| Grid::parse(g).map_err(|e| CliError::Usage(format!("--grid {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let metrics = s
        .metrics
        .iter()
        .map(|m| Metric::parse(m).map_err(|e| CliError::Usage(format!("--metric {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let shard = s.shard.as_deref().map(|t| Shard::parse(t).map_err(|e| CliError::Usage(format!("--shard {e}"))));
    let shard = shard.transpose()?.unwrap_or(Shard { index: 0, count: 1 });
    let (model, _) = load(path, a)?;
    let options = options(&model, a)?;
    let sweep = Sweep { model, grids, metrics, options };
    sweep.check().map_err(CliError::Usage)?;
    let total = sweep.total().map_err(CliError::Usage)?;
    let range = shard.range(total);
    if let Some(p) = &s.path {
        crate::files::check_outputs(&[("--out", p)], &inputs_of(&sweep.model, path)).map_err(CliError::Usage)?;
    }
    let file = s.path.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--out", p, &e))).transpose()?;
    let n = range.len();
    let threads = crate::sweep::worker_count(s.jobs, n);
    if s.jobs > threads {
        // more threads than cores or runs would only contend: say what runs instead
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
        eprintln!("warning: --jobs {} capped at {threads} ({cores} cores, {n} runs)", s.jobs);
    }
    let show = std::io::stderr().is_terminal() && n > 1;
    let progress = |done: usize| {
        if show {
            eprint!(
                "
{done}/{n} runs"
            );
        }
    };
    // the rows go out as the runs finish (in index order), so that an interrupted or killed
    // sweep keeps the rows it finished
    let where_to = s.path.as_ref().map_or("standard output".to_owned(), |p| p.display().to_string());
    let written = {
        let mut sink: Box<dyn Write + '_> = match &file {
            Some(f) => Box::new(f.writer().map_err(|e| path_error("--out", f.path(), &e))?),
            None => Box::new(&mut *out),
        };
        if shard.index == 0 {
            sink.write_all(sweep.header().as_bytes()).and_then(|()| sink.write_all(b"\n")).map_err(io)?;
        }
        let rows = sweep.run(range, s.jobs, &progress, &mut |r| {
            sweep.write_rows(std::slice::from_ref(r), &mut sink).and_then(|()| sink.flush())
        });
        sink.flush().map_err(io)?;
        rows
    };
    if show {
        eprintln!();
    }
    if let Some(f) = file {
        let p = f.path().to_owned();
        f.commit().map_err(|e| path_error("--out", &p, &e))?;
    }
    let rows = written.map_err(|e| CliError::Failed(format!("writing the rows to {where_to}: {e}")))?;
    if crate::INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(CliError::Failed(format!(
            "interrupted: {} of {n} runs done; their rows are in {where_to}",
            rows.iter().filter(|r| !r.status.starts_with("interrupted")).count()
        )));
    }
    let bad: Vec<String> =
        rows.iter().filter(|r| r.status != "ok" || !r.passive || !r.balanced).map(|r| r.index.to_string()).collect();
    if bad.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "{} of {n} runs failed or did not pass the audit (index {})",
            bad.len(),
            bad.iter().take(20).cloned().collect::<Vec<_>>().join(", ")
        )))
    }
}
