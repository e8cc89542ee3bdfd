//! `phs replay`: a controller part ticked on a log of measurements gives, row by row, the
//! commands of the simulated run the log was recorded from, bit for bit (the 1-DOF tank part
//! on scenario A's mass, the Cartesian one on the 2-link arm), from a file, from standard
//! input and from a FIFO. Its bad inputs are in the hostile suite (`replay-*` cases).

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use phs_runtime::{ClosedLoop, Connection, ControllerOptions, Part, Recording};
use phs_solvers::Method;
use phs_testkit::joins::{CARTESIAN_ON_ARM2, Joins, TANK_ON_MASS};

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/models")
}

/// The closed loop of `joins` at `rate` for `seconds`, and its log as `phs replay` reads it.
fn record(joins: &Joins, rate: f64, substeps: usize, seconds: f64) -> (Part, Recording, Vec<u8>) {
    let part = Part::from_file_with(&models().join(joins.part), &[("law_rate", rate)]).unwrap();
    let plant = phs_model::Model::from_file(&models().join(joins.plant)).unwrap().compile().unwrap();
    let ctrl = part.controller(ControllerOptions::at(rate)).unwrap();
    let connections = Connection::all(joins.ports, joins.signals);
    let ticks = (seconds * rate).round() as usize;
    let cl =
        ClosedLoop::new(&plant, &plant.initial_state(), Method::DiscreteGradient, substeps, ctrl, &connections, ticks)
            .unwrap();
    let (rec, run) = cl.run();
    run.unwrap();
    let mut log = Vec::new();
    rec.write_inputs(&part, &mut log).unwrap();
    (part, rec, log)
}

/// Every row of `stdout` against the recording: each output bit for bit, no fault, the budget.
fn assert_rows(stdout: &str, part: &Part, rec: &Recording, what: &str) {
    let mut lines = stdout.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let names = part.output_names();
    assert_eq!(&header[1..=names.len()], &names[..], "{what}: the header {header:?}");
    let (faults, stored) = (names.len() + 1, names.len() + 2);
    assert_eq!((header[faults], header[stored]), ("faults", "budget.stored"), "{what}");
    let mut n = 0;
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{what}, row {k}");
        for (i, want) in rec.outputs[k].iter().enumerate() {
            let got: f64 = cells[i + 1].parse().unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "{what}, tick {k}, {}: {got} against {want}", names[i]);
        }
        assert_eq!(cells[faults], "0", "{what}, tick {k}");
        let s: f64 = cells[stored].parse().unwrap();
        assert_eq!(s.to_bits(), rec.budgets[k].stored.to_bits(), "{what}, tick {k}: the tank");
        n += 1;
    }
    assert_eq!(n, rec.outputs.len(), "{what}: rows");
}

fn phs() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phs"))
}

#[test]
fn a_replayed_log_gives_the_simulated_commands_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for (case, rate, substeps, seconds) in
        [(&TANK_ON_MASS, 1000.0, 1, 3.0), (&CARTESIAN_ON_ARM2, 1000.0, 1, 1.0), (&CARTESIAN_ON_ARM2, 100.0, 10, 3.0)]
    {
        let (part, rec, log) = record(case, rate, substeps, seconds);
        let path = dir.path().join("log.csv");
        std::fs::write(&path, &log).unwrap();
        let o = phs()
            .arg("replay")
            .arg(models().join(case.part))
            // the part's law_rate is the tick rate without a --set
            .args(["--rate", &rate.to_string(), "--inputs"])
            .arg(&path)
            .output()
            .unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert_eq!(o.status.code(), Some(0), "{}: {stderr}", case.part);
        assert!(stderr.is_empty(), "{stderr}");
        assert_rows(&stdout, &part, &rec, &format!("{} at {rate} Hz", case.part));
    }
}

#[test]
fn a_log_streams_from_standard_input_and_from_a_fifo() {
    let (part, rec, log) = record(&TANK_ON_MASS, 1000.0, 1, 0.5);
    let tank = models().join(TANK_ON_MASS.part);
    let args = ["--rate", "1000", "--inputs"];
    // standard input, written by this thread while phs reads it
    let mut child = phs()
        .arg("replay")
        .arg(&tank)
        .args(args)
        .arg("-")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&log).map(|()| log));
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
    let log = writer.join().unwrap().unwrap();
    assert_rows(&String::from_utf8_lossy(&o.stdout), &part, &rec, "from standard input");
    // a FIFO (a live robot's stream), in a directory of this test's own
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("measurements");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo here: the FIFO half skipped");
        return;
    }
    let child = phs()
        .arg("replay")
        .arg(&tank)
        .args(args)
        .arg(&fifo)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the writer's open waits for phs to open the FIFO: in a thread, so that a phs that exits
    // without opening it fails the test below instead of leaving it waiting
    let path = fifo.clone();
    let writer = std::thread::spawn(move || std::fs::OpenOptions::new().write(true).open(path)?.write_all(&log));
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
    writer.join().unwrap().unwrap();
    assert_rows(&String::from_utf8_lossy(&o.stdout), &part, &rec, "from a FIFO");
}
