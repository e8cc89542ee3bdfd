//! `phs replay PART --rate HZ --inputs LOG`: a controller part ticked on recorded
//! measurements, row by row, as the robot's loop runs it (`phs::runtime`): one CSV row of its
//! outputs, faults and energy budget per row of the log; exit 1 when a tick faulted. Without
//! `--inputs`, the controller's inputs and outputs are listed (the log's header names the
//! inputs).

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use phs_model::Model;
use phs_runtime::{ChannelKind, Controller, ControllerOptions, Faults, LAW_RATE, Part, RuntimeError, sample_law_at};

use crate::INTERRUPTED;
use crate::error::{CliError, io, path_error};
use crate::files::{OutputFile, check_outputs, same_path};
use crate::measurements::MeasurementLog;
use crate::run::{apply_sets, inputs_of, setup_error};

/// The options of `phs replay` besides the part file.
pub(crate) struct ReplayArgs {
    /// Ticks per second (Hz).
    pub rate: f64,
    /// The log of measurements (`-`: standard input); none: list the channels.
    pub inputs: Option<PathBuf>,
    /// Where the rows go (none: `out`).
    pub out: Option<PathBuf>,
    /// `--set NAME=VALUE` on the part.
    pub set: Vec<String>,
    /// Newton's iteration cap per solve of a tick's step.
    pub max_iterations: Option<u32>,
}

/// The budget's columns after the outputs and the faults.
const BUDGET: [&str; 6] = [
    "budget.stored",
    "budget.supplied",
    "budget.dissipated",
    "budget.last_power",
    "budget.unbooked",
    "budget.iterations",
];

fn runtime_error(model: &Model, rate: f64, e: RuntimeError) -> CliError {
    match e {
        RuntimeError::Model(d) => CliError::Model(d),
        // (a block's rate that the ticks do not divide is already a located diagnostic)
        RuntimeError::Setup(e) => setup_error(model, true, 1.0 / rate, e),
        RuntimeError::Rate(_) => CliError::Usage(format!("--rate: {e}")),
        e => CliError::Usage(e.to_string()),
    }
}

/// The first tick that faulted, and how many did.
#[derive(Default)]
struct FaultLog {
    first: Option<String>,
    count: usize,
}

impl FaultLog {
    /// Books tick `k` (from 0, at `t = k/rate`), read from the log's line `line`.
    fn book(&mut self, faults: Faults, ctrl: &Controller, line: usize, k: usize, rate: f64) {
        if faults.is_empty() {
            return;
        }
        self.count += 1;
        if self.first.is_none() {
            let why = ctrl.latched_error().map_or(String::new(), |e| format!(": {e}"));
            let t = k as f64 / rate;
            self.first = Some(format!("tick {k} (t = {t:?} s, the log's line {line}): {faults}{why}"));
        }
    }
}

/// A part with one power port and an `x0` parameter (the 1-DOF tank part; its own position,
/// which the law's spring reads, starts there) against the log's first integral of that port:
/// the port's integral is used through its changes only, so a log that starts elsewhere has the
/// law see positions off by the difference, and push the wrong way. A note says so.
fn note_start_offset(model: &Model, part: &Part, first_row: &[f64], line: usize) {
    let Some(&x0) = model.parameters.get("x0") else { return };
    let mut integrals =
        part.inputs().iter().zip(first_row).filter(|(c, _)| matches!(c.kind, ChannelKind::PortIntegral { .. }));
    let (Some((channel, &q)), None) = (integrals.next(), integrals.next()) else { return };
    if q.is_finite() && (q - x0).abs() > 1e-12 * x0.abs().max(1.0) {
        eprintln!(
            "note: the log's first {} is {q:?} (line {line}) and the part's x0 is {x0:?}: the port's integral counts \
             through its changes, so the part's position would be off by {:?}; --set x0={q:?} starts it there",
            channel.name,
            q - x0
        );
    }
}

/// `n` and the word, with an `s` unless `n` is 1.
fn plural(n: usize, word: &str) -> String {
    if n == 1 { format!("1 {word}") } else { format!("{n} {word}s") }
}

fn ticks(n: usize) -> String {
    plural(n, "tick")
}

/// Whether `--set` gives `name` (the last one given wins, as in `phs simulate`).
fn sets(sets: &[String], name: &str) -> bool {
    sets.iter().any(|s| s.split('=').next().map(str::trim) == Some(name))
}

pub(crate) fn replay(path: &Path, a: ReplayArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let mut model = Model::from_file(path)?;
    // the energy-tank parts' convention: their law is sampled at the tick's rate, unless --set
    // says otherwise
    if !sets(&a.set, LAW_RATE) {
        sample_law_at(&mut model, a.rate).map_err(|e| CliError::Usage(format!("--rate {:?}: {e}", a.rate)))?;
    }
    apply_sets(&mut model, &a.set)?;
    let opts = ControllerOptions {
        max_iterations: a.max_iterations.map_or(ControllerOptions::at(a.rate).max_iterations, |n| n as usize),
        ..ControllerOptions::at(a.rate)
    };
    let mut ctrl = Controller::from_model(&model, opts).map_err(|e| runtime_error(&model, a.rate, e))?;
    let part = ctrl.part().clone();
    let Some(log_path) = a.inputs else {
        writeln!(out, "inputs:  {}", part.input_names().join(", ")).map_err(io)?;
        writeln!(out, "outputs: {}", part.output_names().join(", ")).map_err(io)?;
        // what a fault gives instead of the commands, when the part names it
        let safe: Vec<String> = part
            .output_names()
            .iter()
            .zip(part.safe_outputs())
            .filter(|(_, v)| **v != 0.0)
            .map(|(n, v)| format!("{n} = {v:?}"))
            .collect();
        if !safe.is_empty() {
            writeln!(out, "safe:    {} (the others 0)", safe.join(", ")).map_err(io)?;
        }
        return Ok(());
    };
    if let Some(&r) = model.parameters.get(LAW_RATE)
        && r != a.rate
    {
        eprintln!(
            "note: the part's law_rate is {r:?} Hz and the ticks' rate {:?} Hz: its law is {}",
            a.rate,
            if r == 0.0 { "continuous, not sampled at the ticks".to_owned() } else { format!("sampled at {r:?} Hz") }
        );
    }
    if let Some(p) = &a.out {
        check_outputs(&[("--out", p)], &inputs_of(&model, path)).map_err(CliError::Usage)?;
        if log_path.as_os_str() != "-" && same_path(p, &log_path) {
            return Err(CliError::Usage(format!(
                "--out {}: that is the log of measurements (--inputs); choose another output path",
                p.display()
            )));
        }
    }
    let mut log = MeasurementLog::open(&log_path, &part.input_names()).map_err(CliError::Usage)?;
    let file = a.out.as_ref().map(|p| OutputFile::create(p).map_err(|e| path_error("--out", p, &e))).transpose()?;
    let mut writer: Box<dyn Write + '_> = match &file {
        Some(f) => Box::new(f.writer().map_err(|e| path_error("--out", f.path(), &e))?),
        None => Box::new(&mut *out),
    };
    let streaming = file.as_ref().is_none_or(OutputFile::is_stream);
    let mut header: Vec<&str> = vec!["t"];
    header.extend(part.output_names());
    header.push("faults");
    header.extend(BUDGET);
    writeln!(writer, "{}", header.join(",")).map_err(io)?;
    let (mut inputs, mut outputs) = (vec![0.0; part.inputs().len()], vec![0.0; part.outputs().len()]);
    let mut faults = FaultLog::default();
    let mut line = String::new();
    let mut stopped = None;
    let mut rows = 0usize;
    let (mut last_time, mut clock_noted) = (None::<f64>, false);
    loop {
        if INTERRUPTED.load(Ordering::Relaxed) {
            stopped =
                Some(CliError::Failed(format!("interrupted after {} (the log's line {})", ticks(rows), log.line())));
            break;
        }
        match log.next_row(&mut inputs) {
            Ok(true) => {}
            Ok(false) => break,
            Err(m) => {
                stopped = Some(CliError::Usage(m));
                break;
            }
        }
        if rows == 0 {
            note_start_offset(&model, &part, &inputs, log.line());
        }
        let f = ctrl.tick(&inputs, &mut outputs);
        let k = rows;
        faults.book(f, &ctrl, log.line(), k, a.rate);
        rows += 1;
        let b = ctrl.budget();
        // a time column that does not advance by the period: the rate is not the log's
        if let Some(t) = log.time() {
            if let Some(t0) = last_time
                && !clock_noted
                && ((t - t0) * a.rate - 1.0).abs() > 1e-3
            {
                eprintln!(
                    "note: the log's time advances by {:?} s at its line {} where --rate {:?} ticks every {:?} s",
                    t - t0,
                    log.line(),
                    a.rate,
                    1.0 / a.rate
                );
                clock_noted = true;
            }
            last_time = Some(t);
        } else {
            last_time = None;
        }
        // every number in its shortest form that reads back to the same bits (`-0.0` too)
        line.clear();
        // the tick's time k/rate (k from 0), as the messages give it
        let _ = write!(line, "{:?}", k as f64 / a.rate);
        for v in &outputs {
            let _ = write!(line, ",{v:?}");
        }
        let _ = write!(line, ",{}", f.bits());
        for v in [b.stored, b.supplied, b.dissipated, b.last_power, b.unbooked] {
            let _ = write!(line, ",{v:?}");
        }
        let _ = write!(line, ",{}", b.last_iterations);
        writeln!(writer, "{line}").map_err(io)?;
        // a robot (or a pipe) reading the commands gets each tick's as it is made
        if streaming {
            writer.flush().map_err(io)?;
        }
    }
    writer.flush().map_err(io)?;
    drop(writer);
    let to = file.as_ref().map_or(String::new(), |f| format!(" to {}", f.path().display()));
    let written =
        format!("the {} before it {} written{to}", plural(rows, "row"), if rows == 1 { "was" } else { "were" });
    if let Some(f) = file {
        f.commit().map_err(|e| path_error("--out", a.out.as_deref().unwrap_or(path), &e))?;
    }
    // the faults before a stop are said with it
    let faulted = faults.first.as_ref().map_or(String::new(), |first| {
        format!("; before it {} of {} faulted, the first {first}", faults.count, ticks(rows))
    });
    if let Some(e) = stopped {
        return Err(match e {
            CliError::Usage(m) => CliError::Usage(format!("{m}\n{written}{faulted}")),
            CliError::Failed(m) => CliError::Failed(format!("{m}; {written}{faulted}")),
            e => e,
        });
    }
    if rows == 0 {
        eprintln!("note: the log has a header and no rows: no tick");
    }
    match faults.first {
        None => Ok(()),
        Some(first) => Err(CliError::Failed(format!(
            "{} of {} faulted; the first, {first} (every row was written: its faults column has the bits)",
            faults.count,
            ticks(rows)
        ))),
    }
}
