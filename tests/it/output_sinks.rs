//! Output streams; memory is O(what is kept), never O(steps): rows go to a sink as they are
//! computed, the ledger aggregates, and nothing is reserved by step count. Runs that cannot be
//! counted or kept are refused before they start.

use phs_core::compile;
use phs_solvers::{
    Columns, CsvSink, Discard, JsonLinesSink, Method, Simulation, SimulationOptions, Sink, SolverError, Thinned,
    simulate, simulate_into,
};
use phs_testkit::reference;

fn oscillator() -> phs_core::Phs {
    compile(&reference::damped_oscillator(1.0, 4.0, 0.2, 1.0, 0.0).unwrap()).unwrap()
}

#[test]
fn streamed_csv_equals_the_in_memory_trace() {
    let sys = oscillator();
    let opts = SimulationOptions { decimation: 7, ..SimulationOptions::new(Method::DiscreteGradient, 1e-3, 1.0) };
    let kept = simulate(&sys, &sys.initial_state(), opts).unwrap();
    let streamed = simulate_into(&sys, &sys.initial_state(), opts, &Columns::All, CsvSink::new(Vec::new())).unwrap();
    assert_eq!(streamed.trace.rows(), kept.trace.len());
    assert_eq!(String::from_utf8(streamed.trace.into_inner()).unwrap(), kept.trace.to_csv_string());
    // decimation keeps every 7th step and the last
    let t = kept.trace.column("t").unwrap();
    assert_eq!(t.len(), 1000 / 7 + 2);
    assert_eq!(*t.last().unwrap(), 1.0);
    assert_eq!(streamed.ledger, kept.ledger);
}

#[test]
fn columns_are_selected_before_the_sink() {
    let sys = oscillator();
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-2, 0.1);
    let run = simulate_into(
        &sys,
        &sys.initial_state(),
        opts,
        &Columns::only(&["H", "mass.p"]),
        JsonLinesSink::new(Vec::new()),
    )
    .unwrap();
    let text = String::from_utf8(run.trace.into_inner()).unwrap();
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 11);
    let keys: Vec<&String> = lines[0].as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), 3);
    assert_eq!(lines[10]["t"], 0.1);
    assert!((lines[0]["H"].as_f64().unwrap() - 0.5 * 4.0).abs() < 1e-15);
    // an unknown column is refused before the run, naming the columns there are
    let err = Simulation::with_columns(&sys, &sys.initial_state(), opts, &Columns::only(&["mass.q"])).err().unwrap();
    match err {
        SolverError::UnknownColumn { name, columns } => {
            assert_eq!(name, "mass.q");
            assert!(columns.contains(&"mass.p".to_owned()));
        }
        e => panic!("{e}"),
    }
}

#[test]
fn the_ledger_aggregates_unless_steps_are_asked_for() {
    let sys = oscillator();
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 2.0);
    let run = simulate_into(&sys, &sys.initial_state(), opts, &Columns::All, Discard::default()).unwrap();
    assert_eq!(run.ledger.n_steps, 2000);
    assert!(run.ledger.steps.is_empty());
    assert_eq!(run.trace.rows(), 2001);
    let (k, worst) = run.ledger.worst_step().unwrap();
    let with_steps = SimulationOptions { ledger_steps: true, ..opts };
    let full = simulate(&sys, &sys.initial_state(), with_steps).unwrap();
    assert_eq!(full.ledger.steps.len(), 2000);
    let max = full.ledger.steps.iter().map(|s| s.residual.abs()).fold(0.0, f64::max);
    assert_eq!(max, worst.residual.abs());
    assert_eq!(full.ledger.steps[k], worst);
}

#[test]
fn step_counts_that_cannot_be_counted_are_refused() {
    let sys = oscillator();
    for (dt, t_end) in [(1e-30, 1e308), (1e-300, 1.0), (f64::MIN_POSITIVE, 1e10)] {
        let opts = SimulationOptions::new(Method::DiscreteGradient, dt, t_end);
        match simulate_into(&sys, &sys.initial_state(), opts, &Columns::All, Discard::default()) {
            Err(f) => match f.error {
                SolverError::InvalidOption { option, reason, .. } => {
                    assert_eq!(option, "dt");
                    assert!(reason.contains("2^53"), "{reason}");
                }
                e => panic!("{e}"),
            },
            Ok(_) => panic!("dt = {dt}, t_end = {t_end} ran"),
        }
    }
    for (dt, t_end) in [(0.0, 1.0), (-1.0, 1.0), (f64::NAN, 1.0), (1e-3, f64::INFINITY), (1e-3, 0.0), (1e-3, -2.0)] {
        let opts = SimulationOptions::new(Method::DiscreteGradient, dt, t_end);
        assert!(opts.schedule().is_err(), "dt = {dt}, t_end = {t_end}");
    }
}

#[test]
fn a_kept_trace_that_cannot_fit_is_refused_with_a_decimation_that_fits() {
    let opts = phs_scenarios::energy_tank::RunOptions::new(phs_scenarios::energy_tank::Scenario::A);
    let sys = compile(&phs_scenarios::energy_tank::closed_loop(&opts).unwrap()).unwrap();
    // 10⁹ steps of the tank model: 72 GB as an in-memory trace
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 1e6);
    match Simulation::new(&sys, &sys.initial_state(), opts) {
        Err(SolverError::TraceTooLarge { decimation, rows, .. }) => {
            assert!(rows > 1_000_000_000);
            let fits = SimulationOptions { decimation: decimation as usize, ..opts };
            // the suggested decimation is accepted (set-up only: nothing is reserved by step count)
            let sim = Simulation::new(&sys, &sys.initial_state(), fits).unwrap();
            assert_eq!(sim.schedule().steps, 1_000_000_000);
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a 72 GB trace was accepted"),
    }
    let msg = Simulation::new(&sys, &sys.initial_state(), opts).err().unwrap().to_string();
    assert!(msg.contains("dt = 0.001") && msg.contains("t_end = 1000000") && msg.contains("decimation"), "{msg}");
    // streaming the same run is fine: set-up takes what the states need
    let sim = Simulation::with_sink(&sys, &sys.initial_state(), opts, &Columns::All, Discard::default());
    assert!(sim.is_ok());
}

#[test]
fn a_thinned_sink_keeps_a_bounded_number_of_rows() {
    let mut s = Thinned::new(vec!["x".into()], 100);
    s.begin(&["t".into(), "x".into(), "y".into()]).unwrap();
    for k in 0..100_000 {
        s.row(&[k as f64, 2.0 * k as f64, 0.0]).unwrap();
    }
    assert_eq!(s.rows(), 100_000);
    let kept = s.into_trace();
    assert!(kept.len() <= 201 && kept.len() >= 100, "{}", kept.len());
    assert_eq!(kept.names(), ["t", "x"]);
    let t = kept.column("t").unwrap();
    assert_eq!(t[0], 0.0);
    assert_eq!(*t.last().unwrap(), 99_999.0, "the last row is always kept");
    // evenly spaced
    let d = t[1] - t[0];
    assert!(t.windows(2).take(t.len() - 2).all(|w| w[1] - w[0] == d));
}

#[test]
fn a_failing_sink_stops_the_run_and_keeps_what_was_written() {
    /// Accepts `n` rows, then fails like a closed pipe.
    struct Closes(usize, usize);
    impl Sink for Closes {
        fn begin(&mut self, _: &[String]) -> std::io::Result<()> {
            Ok(())
        }
        fn row(&mut self, _: &[f64]) -> std::io::Result<()> {
            if self.1 == self.0 {
                return Err(std::io::ErrorKind::BrokenPipe.into());
            }
            self.1 += 1;
            Ok(())
        }
        fn rows(&self) -> usize {
            self.1
        }
    }
    let sys = oscillator();
    let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-3, 10.0);
    let f = simulate_into(&sys, &sys.initial_state(), opts, &Columns::All, Closes(50, 0)).err().unwrap();
    assert!(
        matches!(f.error, SolverError::Output { kind: std::io::ErrorKind::BrokenPipe, step: 50, .. }),
        "{}",
        f.error
    );
    assert_eq!(f.partial.trace.rows(), 50);
    assert_eq!(f.partial.stats.steps, 50, "the run stopped at the failed write, not at t_end");
}

/// `{:?}` of a run (what `unwrap()` on a failed run prints) stays short however long the run:
/// the trace shows its columns, its row count and its last row, not every value.
#[test]
fn debug_output_of_a_long_run_is_short() {
    let sys = phs_core::compile(&phs_testkit::reference::chain(50, 1.0, 100.0, 0.5, &[0.1]).unwrap()).unwrap();
    let opts = phs_solvers::SimulationOptions::new(phs_solvers::Method::DiscreteGradient, 1e-3, 2.0);
    let run = phs_solvers::simulate(&sys, &sys.initial_state(), opts).unwrap();
    let text = format!("{run:?}");
    assert!(text.contains("rows: 2001"), "{text}");
    assert!(text.contains("more"), "long lists are cut: {text}");
    assert!(text.len() < 6000, "{} characters", text.len());
}
