//! Parameter sweeps: one model, every combination of some parameters, one summary row per run.
//!
//! A safety controller is verified over many conditions (limits, gains, speeds). A [`Sweep`]
//! takes grids (`ctrl.E_max=0.05:0.05:0.2` is 0.05, 0.1, 0.15, 0.2; `k=1,10,100` a list),
//! runs every combination — in parallel on the cores of one machine (rayon) — and writes one
//! CSV row per run: the parameter values, the run's energy figures and audit verdict, and the
//! chosen [`Metric`]s of trace columns (`ctrl.law.E_tot:max`). Each run streams its rows into
//! the metrics, so a sweep needs memory for its summaries, not for its traces.
//!
//! # On a cluster
//!
//! [`Shard`] `I/N` runs the `I`-th of `N` contiguous, disjoint slices of the same list of runs,
//! so an existing scheduler spreads a sweep over machines without anything of ours in between:
//! a Slurm array job (`phs sweep … --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`) or a
//! Kubernetes indexed Job (`--shard $JOB_COMPLETION_INDEX/N`). Shard 0 writes the CSV header
//! and the others do not, so `cat runs-0.csv runs-1.csv …` (in shard order) is byte for byte
//! the table one machine writes. Every row starts with the run's index in the full sweep.

use std::io::Write;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use phs_solvers::{AUDIT_TOLERANCE, Columns, Simulation, SimulationOptions, Sink};
use rayon::prelude::*;

use phs_model::Model;

/// The values one parameter takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The parameter (`k`, or `part.k` for an instance's).
    pub name: String,
    /// Its values, in order.
    pub values: Vec<f64>,
}

/// The most runs a sweep may have (a grid typed by hand can multiply out to billions).
pub const MAX_RUNS: usize = 10_000_000;

impl Grid {
    /// Parses `NAME=START:STEP:END` (inclusive, to a relative 1e-9 of the step) or
    /// `NAME=V1,V2,…`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (name, spec) =
            text.split_once('=').ok_or_else(|| format!("'{text}': write NAME=START:STEP:END or NAME=V1,V2,…"))?;
        let name = name.trim();
        if name.is_empty() {
            return Err(format!("'{text}': the parameter name is missing"));
        }
        let num = |s: &str| -> Result<f64, String> {
            let v: f64 = s.trim().parse().map_err(|_| format!("'{text}': '{}' is not a number", s.trim()))?;
            if v.is_finite() { Ok(v) } else { Err(format!("'{text}': {v} is not finite")) }
        };
        let values = if spec.contains(':') {
            let parts: Vec<&str> = spec.split(':').collect();
            let [a, step, b] = parts[..] else {
                return Err(format!("'{text}': a range is START:STEP:END"));
            };
            let (a, step, b) = (num(a)?, num(step)?, num(b)?);
            if step <= 0.0 || b < a {
                return Err(format!("'{text}': a range needs STEP > 0 and END ≥ START"));
            }
            let n = ((b - a) / step * (1.0 + 1e-9)).floor();
            if n >= MAX_RUNS as f64 {
                return Err(format!("'{text}': {n:e} values, more than {MAX_RUNS}"));
            }
            // computed, not accumulated: the k-th value is START + k·STEP
            (0..=n as usize).map(|k| a + k as f64 * step).collect()
        } else {
            spec.split(',').map(num).collect::<Result<Vec<_>, _>>()?
        };
        if values.is_empty() {
            return Err(format!("'{text}': no values"));
        }
        Ok(Self { name: name.to_owned(), values })
    }
}

/// How a trace column is summarised over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    /// Largest value.
    Max,
    /// Smallest value.
    Min,
    /// Largest absolute value.
    MaxAbs,
    /// Value on the last row.
    Final,
    /// Mean over the recorded rows.
    Mean,
}

/// A summary of a trace column: `column:max|min|maxabs|final|mean`.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// The trace column.
    pub column: String,
    /// How it is summarised.
    pub reduce: Reduce,
}

impl Metric {
    /// Parses `column:reduce` (`ctrl.law.E_tot:max`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let (column, how) =
            text.rsplit_once(':').ok_or_else(|| format!("'{text}': write COLUMN:max|min|maxabs|final|mean"))?;
        let reduce = match how {
            "max" => Reduce::Max,
            "min" => Reduce::Min,
            "maxabs" => Reduce::MaxAbs,
            "final" => Reduce::Final,
            "mean" => Reduce::Mean,
            other => return Err(format!("'{text}': '{other}' is not one of max, min, maxabs, final, mean")),
        };
        Ok(Self { column: column.to_owned(), reduce })
    }

    /// Its column's name in a sweep's table: `max(ctrl.law.E_tot)`.
    pub fn header(&self) -> String {
        let how = match self.reduce {
            Reduce::Max => "max",
            Reduce::Min => "min",
            Reduce::MaxAbs => "maxabs",
            Reduce::Final => "final",
            Reduce::Mean => "mean",
        };
        format!("{how}({})", self.column)
    }
}

/// `I/N`: the `I`-th (0-based) of `N` contiguous slices of the runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard (0-based).
    pub index: usize,
    /// The number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` with `0 ≤ I < N`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (i, n) = text.split_once('/').ok_or_else(|| format!("'{text}': write I/N (0 ≤ I < N)"))?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| format!("'{text}': '{i}' is not a whole number"))?,
            n.trim().parse().map_err(|_| format!("'{text}': '{n}' is not a whole number"))?,
        );
        if count == 0 || index >= count {
            return Err(format!("'{text}': needs 0 ≤ I < N"));
        }
        Ok(Self { index, count })
    }

    /// The runs of this shard among `total`.
    pub fn range(&self, total: usize) -> std::ops::Range<usize> {
        (self.index * total / self.count)..((self.index + 1) * total / self.count)
    }
}

/// A sweep: a model, its grids, the metrics to report, the simulation options.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The model (with `--set` values already applied).
    pub model: Model,
    /// The grids, outermost first (the last varies fastest).
    pub grids: Vec<Grid>,
    /// Trace summaries per run.
    pub metrics: Vec<Metric>,
    /// The simulation options of every run.
    pub options: SimulationOptions,
}

/// One run's row.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// Index in the full sweep.
    pub index: usize,
    /// The parameter values.
    pub values: Vec<f64>,
    /// `ok`, or what failed.
    pub status: String,
    /// Final time reached (s), steps, energies and the audit.
    pub figures: Vec<f64>,
    /// The verdict.
    pub passive: bool,
    /// The balance.
    pub balanced: bool,
    /// The metrics, in order.
    pub metrics: Vec<f64>,
}

/// The figures of every run's row, in order, after its status.
pub const FIGURES: [&str; 7] =
    ["final_time", "steps", "initial_energy", "final_energy", "supplied", "dissipated", "max_rel_residual"];

impl Sweep {
    /// The number of runs (the product of the grid sizes), or an error past [`MAX_RUNS`].
    pub fn total(&self) -> Result<usize, String> {
        self.grids.iter().try_fold(1usize, |acc, g| {
            acc.checked_mul(g.values.len()).filter(|&n| n <= MAX_RUNS).ok_or_else(|| {
                format!("the grids multiply out to more than {MAX_RUNS} runs: shard the sweep or coarsen a grid")
            })
        })
    }

    /// The parameter values of run `k` (row-major: the last grid varies fastest).
    pub fn values(&self, mut k: usize) -> Vec<f64> {
        let mut v = vec![0.0; self.grids.len()];
        for (slot, g) in v.iter_mut().zip(&self.grids).rev() {
            // a grid has at least one value (Grid::parse)
            let n = g.values.len().max(1);
            *slot = g.values.get(k % n).copied().unwrap_or(f64::NAN);
            k /= n;
        }
        v
    }

    /// Checks every grid name and metric column on the model before any run: a typo fails at
    /// once, not after an hour of runs.
    pub fn check(&self) -> Result<(), String> {
        for (k, g) in self.grids.iter().enumerate() {
            if self.grids.iter().take(k).any(|h| h.name == g.name) {
                return Err(format!(
                    "--grid {}: the parameter has two grids; give it one (NAME=V1,V2,… lists any values)",
                    g.name
                ));
            }
        }
        // the names are checked with the grids' first values; a first value the model refuses
        // (out of its bounds, a model that does not build with it) is that run's `invalid:`
        // row, as any later value's is, and the columns come from the model's own values
        let mut m = self.model.clone();
        let mut first_ok = true;
        for g in &self.grids {
            let first = g.values.first().copied().unwrap_or(f64::NAN);
            if let Err(e) = m.set(&g.name, first) {
                let known = self.model.param(&g.name).is_some_and(|v| self.model.clone().set(&g.name, v).is_ok());
                if !known {
                    return Err(format!("--grid {}: {e}", g.name));
                }
                first_ok = false;
            }
        }
        let sys = match m.compile() {
            Ok(sys) if first_ok => sys,
            _ => self.model.compile().map_err(|d| d.to_string())?,
        };
        let columns = phs_solvers::trace_columns(&sys);
        for metric in &self.metrics {
            if !columns.contains(&metric.column) {
                let hint = phs_model::did_you_mean(&metric.column, columns.iter().map(String::as_str));
                return Err(format!("--metric {}: no column '{}'{hint}", metric.header(), metric.column));
            }
        }
        self.options.schedule().map_err(|e| e.to_string())?;
        self.total().map(|_| ())
    }

    /// The CSV header.
    pub fn header(&self) -> String {
        let mut h = vec!["index".to_owned()];
        h.extend(self.grids.iter().map(|g| g.name.clone()));
        h.push("status".into());
        h.extend(FIGURES.iter().map(|s| (*s).to_owned()));
        h.extend(["balanced".to_owned(), "passive".to_owned()]);
        h.extend(self.metrics.iter().map(Metric::header));
        let mut line = String::new();
        for (k, n) in h.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            phs_solvers::csv_field(&mut line, n);
        }
        line
    }

    /// Runs number `k`.
    pub fn run_one(&self, k: usize) -> RunRow {
        self.run_one_until(k, &crate::INTERRUPTED)
    }

    /// [`run_one`](Self::run_one), stopped at its next step once `interrupt` is set (the row
    /// says so): a caller with its own interrupt (Python's Ctrl-C) passes its flag.
    pub fn run_one_until(&self, k: usize, interrupt: &AtomicBool) -> RunRow {
        let values = self.values(k);
        let mut row = RunRow {
            index: k,
            values: values.clone(),
            status: "ok".into(),
            figures: vec![f64::NAN; FIGURES.len()],
            passive: false,
            balanced: false,
            metrics: vec![f64::NAN; self.metrics.len()],
        };
        let mut m = self.model.clone();
        for (g, v) in self.grids.iter().zip(&values) {
            if let Err(e) = m.set(&g.name, *v) {
                row.status = format!("invalid: {e}");
                return row;
            }
        }
        let sys = match m.compile() {
            Ok(s) => s,
            Err(d) => {
                row.status = format!("invalid: {}", d.message);
                return row;
            }
        };
        let sink = Reducer::new(&self.metrics);
        let x0 = sys.initial_state();
        let mut sim = match Simulation::with_sink(&sys, &x0, self.options, &Columns::All, sink) {
            Ok(sim) => sim,
            Err((e, _)) => {
                row.status = format!("failed: {e}");
                return row;
            }
        };
        // step by step, so that Ctrl-C or SIGTERM stops a run in flight too
        let mut failure = None;
        while !sim.is_finished() {
            if interrupt.load(Ordering::Relaxed) {
                failure = Some(format!("interrupted at t = {} s", sim.time()));
                break;
            }
            if let Err(e) = sim.step() {
                failure = Some(format!("failed: {e}"));
                break;
            }
        }
        let run = match sim.try_finish() {
            Ok(r) => r,
            Err(f) => {
                failure.get_or_insert(format!("failed: {}", f.error));
                f.partial
            }
        };
        let failed = failure.is_some();
        if let Some(status) = failure {
            row.status = status;
        }
        let audit = run.ledger.audit(AUDIT_TOLERANCE);
        row.figures = vec![
            run.final_time,
            // the steps booked, as a single run counts them (a failed step is not one)
            run.ledger.n_steps as f64,
            run.ledger.initial_energy,
            run.ledger.final_energy(),
            run.ledger.total_supplied(),
            run.ledger.total_dissipated(),
            audit.max_rel_residual,
        ];
        // a run that failed or was stopped is certified neither way: its verdict would be of
        // the part it computed, and a table's `passive` column is read as the whole run's
        row.balanced = audit.balanced && !failed;
        row.passive = audit.passive && !failed;
        row.metrics = run.trace.values();
        row
    }

    /// Runs `runs` on `threads` threads (0: all cores; never more than the cores or the runs),
    /// calling `progress` after each, and hands each row to `emit` as it is done, in index
    /// order (a row waits only for the rows before it). After Ctrl-C or SIGTERM
    /// (the process's interrupt flag) no run starts, the runs in flight stop at their next
    /// step (their rows say so), and the rows done are emitted; so are they when `emit` fails,
    /// which stops the sweep and is returned. Returns the rows emitted.
    pub fn run(
        &self,
        runs: std::ops::Range<usize>,
        threads: usize,
        progress: &(dyn Fn(usize) + Sync),
        emit: &mut dyn FnMut(&RunRow) -> std::io::Result<()>,
    ) -> Result<Vec<RunRow>, String> {
        self.run_until(runs, threads, &crate::INTERRUPTED, progress, emit)
    }

    /// [`run`](Self::run) with `interrupt` in place of the process's interrupt flag.
    pub fn run_until(
        &self,
        runs: std::ops::Range<usize>,
        threads: usize,
        interrupt: &AtomicBool,
        progress: &(dyn Fn(usize) + Sync),
        emit: &mut dyn FnMut(&RunRow) -> std::io::Result<()>,
    ) -> Result<Vec<RunRow>, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(worker_count(threads, runs.len()))
            .build()
            .map_err(|e| e.to_string())?;
        let done = AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        let (tx, rx) = std::sync::mpsc::channel::<RunRow>();
        std::thread::scope(|scope| {
            let work = runs.clone();
            let (done, stop) = (&done, &stop);
            scope.spawn(move || {
                pool.install(|| {
                    work.into_par_iter().for_each_with(tx, |tx, k| {
                        if stop.load(Ordering::Relaxed) || interrupt.load(Ordering::Relaxed) {
                            return;
                        }
                        let r = self.run_one_until(k, interrupt);
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                        let _ = tx.send(r);
                    })
                })
            });
            let mut rows = Vec::new();
            let mut failed = None;
            let mut pending = std::collections::BTreeMap::new();
            let mut next = runs.start;
            let mut put = |r: RunRow, rows: &mut Vec<RunRow>| {
                if failed.is_none()
                    && let Err(e) = emit(&r)
                {
                    failed = Some(e.to_string());
                    stop.store(true, Ordering::Relaxed);
                }
                rows.push(r);
            };
            for r in rx {
                pending.insert(r.index, r);
                while let Some(r) = pending.remove(&next) {
                    put(r, &mut rows);
                    next += 1;
                }
            }
            // after a run that never started (an interrupt), the later rows that are done
            for (_, r) in std::mem::take(&mut pending) {
                put(r, &mut rows);
            }
            match failed {
                Some(e) => Err(e),
                None => Ok(rows),
            }
        })
    }

    /// Writes rows as CSV lines (no header).
    pub fn write_rows(&self, rows: &[RunRow], out: &mut dyn Write) -> std::io::Result<()> {
        let mut line = String::new();
        for r in rows {
            line.clear();
            line.push_str(&r.index.to_string());
            for v in &r.values {
                line.push(',');
                phs_solvers::push_number(&mut line, *v);
            }
            line.push(',');
            phs_solvers::csv_field(&mut line, &r.status);
            for (&figure, v) in FIGURES.iter().zip(&r.figures) {
                line.push(',');
                if figure == "steps" && v.is_finite() {
                    line.push_str(&(*v as u64).to_string());
                } else {
                    phs_solvers::push_number(&mut line, *v);
                }
            }
            line.push_str(if r.balanced { ",true" } else { ",false" });
            line.push_str(if r.passive { ",true" } else { ",false" });
            for v in &r.metrics {
                line.push(',');
                phs_solvers::push_number(&mut line, *v);
            }
            line.push('\n');
            out.write_all(line.as_bytes())?;
        }
        Ok(())
    }
}

/// The threads of a sweep: `asked` (0: all cores), but never more than the cores or the runs
/// (a 3-run grid with `--jobs 100000` starts 3 threads).
pub fn worker_count(asked: usize, runs: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let want = if asked == 0 { cores } else { asked.min(cores) };
    want.min(runs).max(1)
}

/// A sink that keeps only the chosen summaries of its columns.
struct Reducer {
    metrics: Vec<Metric>,
    idx: Vec<usize>,
    acc: Vec<f64>,
    rows: usize,
}

impl Reducer {
    fn new(metrics: &[Metric]) -> Self {
        Self { metrics: metrics.to_vec(), idx: Vec::new(), acc: Vec::new(), rows: 0 }
    }
    fn values(&self) -> Vec<f64> {
        self.metrics
            .iter()
            .zip(&self.acc)
            .map(|(m, &a)| if m.reduce == Reduce::Mean { a / self.rows.max(1) as f64 } else { a })
            .collect()
    }
}

impl Sink for Reducer {
    fn begin(&mut self, names: &[String]) -> std::io::Result<()> {
        // checked against the model before any run; a missing column is still an error, never
        // another column's values
        self.idx = self
            .metrics
            .iter()
            .map(|m| {
                names.iter().position(|n| *n == m.column).ok_or_else(|| {
                    std::io::Error::other(phs_solvers::MissingColumn { column: m.column.clone() }.to_string())
                })
            })
            .collect::<std::io::Result<_>>()?;
        self.acc = self
            .metrics
            .iter()
            .map(|m| match m.reduce {
                Reduce::Max => f64::NEG_INFINITY,
                Reduce::Min => f64::INFINITY,
                Reduce::MaxAbs | Reduce::Mean | Reduce::Final => 0.0,
            })
            .collect();
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        for ((m, &i), a) in self.metrics.iter().zip(&self.idx).zip(self.acc.iter_mut()) {
            let v = values.get(i).copied().unwrap_or(f64::NAN);
            *a = match m.reduce {
                Reduce::Max => a.max(v),
                Reduce::Min => a.min(v),
                Reduce::MaxAbs => a.max(v.abs()),
                Reduce::Final => v,
                Reduce::Mean => *a + v,
            };
        }
        self.rows += 1;
        Ok(())
    }
    fn rows(&self) -> usize {
        self.rows
    }
}
