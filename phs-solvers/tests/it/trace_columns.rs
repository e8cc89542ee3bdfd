//! Every number a trace holds means what its name says, checked as an outside reader would:
//! from the CSV text alone. Times are `t0 + k·dt` exactly, `H` is the energy of the recorded
//! state, and the balance rebuilds from the columns to round-off.

use phs_core::compile;
use phs_elements::Profile;
use phs_solvers::{Method, SimulationOptions, simulate};
use phs_testkit::reference;

/// Parses CSV text into a header and rows of numbers.
fn parse(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let names = lines.next().unwrap().split(',').map(str::to_owned).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect()).collect();
    (names, rows)
}

fn col(names: &[String], name: &str) -> usize {
    names.iter().position(|n| n == name).unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn an_outside_reader_rebuilds_the_energy_balance_from_the_csv() {
    let systems = [
        ("msd", reference::mass_spring_damper(1.0, 100.0, 2.0, Profile::sine(1.0, 3.0)).unwrap(), 100.0),
        ("rlc", reference::series_rlc(10.0, 0.1, 1e-3, Profile::step(0.0, 5.0)).unwrap(), f64::NAN),
    ];
    for (name, g, k) in systems {
        let sys = compile(&g).unwrap();
        for method in [Method::DiscreteGradient, Method::Midpoint] {
            let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(method, 1e-3, 0.5)).unwrap();
            let (names, rows) = parse(&run.trace.to_csv_string());
            let (h, d, s, r) =
                (col(&names, "H"), col(&names, "dissipated"), col(&names, "supplied"), col(&names, "residual"));
            let t = col(&names, "t");
            let inputs: Vec<(usize, usize)> =
                sys.inputs().iter().map(|i| (col(&names, &i.name), col(&names, &i.output))).collect();
            let scale = rows.iter().map(|row| row[h].abs()).fold(0.0, f64::max).max(1e-300);
            let mut worst = 0.0f64;
            for w in rows.windows(2) {
                let (a, b) = (&w[0], &w[1]);
                let dt = b[t] - a[t];
                // supplied energy of the step from the step-average input and output columns
                let supply: f64 = inputs.iter().map(|&(u, y)| b[u] * b[y]).sum::<f64>() * dt;
                let ds = b[s] - a[s];
                assert!((supply - ds).abs() <= 1e-9 * scale.max(ds.abs()), "{name}: supply {supply:e} vs {ds:e}");
                let residual = (b[h] - a[h]) + (b[d] - a[d]) - ds;
                assert!((residual - b[r]).abs() <= 1e-12 * scale, "{name}: residual column {} vs {residual:e}", b[r]);
                worst = worst.max(residual.abs() / scale);
            }
            assert!(worst < 1e-12, "{name} {method}: balance rebuilt from the CSV to {worst:e}");
            // H is the energy of the recorded state: for the msd, p²/2m + k q²/2 from the columns
            if name == "msd" {
                let (p, q) = (col(&names, "mass.p"), col(&names, "spring.q"));
                for row in &rows {
                    let hx = 0.5 * row[p] * row[p] + 0.5 * k * row[q] * row[q];
                    assert!((row[h] - hx).abs() <= 4.0 * f64::EPSILON * hx.max(1e-300), "H {} vs {hx}", row[h]);
                }
            }
        }
    }
}

#[test]
fn times_are_exact_multiples_of_dt() {
    let sys = compile(&reference::damped_oscillator(1.0, 4.0, 0.1, 1.0, 0.0).unwrap()).unwrap();
    for (dt, t_end) in [(1e-3, 2.0), (0.1, 1.0), (1e-4, 0.3)] {
        let run =
            simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, dt, t_end)).unwrap();
        let t = run.trace.column("t").unwrap();
        let n = (t_end / dt).round() as usize;
        assert_eq!(t.len(), n + 1);
        for (k, &tk) in t.iter().enumerate() {
            assert_eq!(tk, k as f64 * dt, "row {k} of dt = {dt}");
        }
        let plan = run.schedule.unwrap();
        assert!(!plan.has_short_last_step());
        assert_eq!(run.final_time, n as f64 * dt);
    }
}

#[test]
fn a_t_end_between_steps_gets_a_shorter_last_step_that_is_reported() {
    let sys = compile(&reference::lossless_oscillator(1.0, 1.0, 1.0, 0.0).unwrap()).unwrap();
    let run =
        simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 0.1, 1.05)).unwrap();
    let plan = run.schedule.unwrap();
    assert_eq!(plan.steps, 11);
    assert!(plan.has_short_last_step());
    assert!((plan.last_step - 0.05).abs() < 1e-15);
    let t = run.trace.column("t").unwrap();
    for (k, &tk) in t.iter().take(11).enumerate() {
        assert_eq!(tk, k as f64 * 0.1);
    }
    assert_eq!(*t.last().unwrap(), 1.05);
    assert_eq!(run.final_time, 1.05);
    // the lossless oscillator still keeps its energy over the short step
    let h = run.trace.column("H").unwrap();
    assert!((h[h.len() - 1] - h[0]).abs() < 1e-15);
    // the summary says so
    let json = run.summary_json();
    assert_eq!(json["schedule"]["steps"], 11);
    assert!((json["schedule"]["last_step"].as_f64().unwrap() - 0.05).abs() < 1e-15);
}

#[test]
fn the_summary_prints_no_negative_zero() {
    let sys = compile(&reference::lossless_oscillator(1.0, 1.0, 0.0, 0.0).unwrap()).unwrap();
    let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 0.1, 1.0)).unwrap();
    let text = run.summary_json().to_string();
    assert!(!text.contains("-0.0"), "{text}");
    let csv = run.trace.to_csv_string();
    assert!(!csv.split([',', '\n']).any(|f| f == "-0" || f == "-0.0"), "{csv}");
}
