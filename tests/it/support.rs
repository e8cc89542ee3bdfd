//! What the tests of fields and arms share: an example model run with a chosen method, a trace
//! column, a fine RK4 reference, and the rows at given times; the book's models, loaded and run,
//! which the exercise and chapter tests share; and the series RLC example's forced response,
//! which the model-file and the exercise tests both read.

use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{Method, SimulationResult};

/// The example model `examples/models/FILE` run with `method` at `dt` to `t_end`.
pub fn run(file: &str, method: Method, dt: f64, t_end: f64) -> SimulationResult {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models").join(file);
    let m = Model::from_file(&path).unwrap_or_else(|d| panic!("{d}"));
    let mut opts = m.simulation_options().unwrap();
    (opts.method, opts.dt, opts.t_end) = (method, dt, t_end);
    let sys = m.compile().unwrap_or_else(|d| panic!("{d}"));
    phs::solvers::simulate(&sys, &sys.initial_state(), opts).unwrap_or_else(|f| panic!("{}", f.error))
}

/// A trace column, by name.
pub fn col(r: &SimulationResult, name: &str) -> Vec<f64> {
    r.trace.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// A trace column's last value.
pub fn last(r: &SimulationResult, name: &str) -> f64 {
    let v = col(r, name);
    v[v.len() - 1]
}

/// The book's model `book/src/models/PATH`.
pub fn book_model(path: &str) -> Model {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("book/src/models").join(path);
    Model::from_file(&file).unwrap_or_else(|d| panic!("{d}"))
}

/// The book's model `book/src/models/PATH` run as its file says, its power balance checked.
pub fn run_book_model(path: &str) -> SimulationResult {
    let r = book_model(path).simulate().unwrap_or_else(|e| panic!("{path}: {e}"));
    phs::solvers::assert_power_balance(&r, 1e-12);
    r
}

/// RK4 from `x0` for `t_end` with `steps` steps of `f`; the states at the times `at` (each a
/// whole number of steps).
pub fn rk4<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    x0: [f64; N],
    t_end: f64,
    steps: usize,
    at: &[f64],
) -> Vec<[f64; N]> {
    let h = t_end / steps as f64;
    let mut x = x0;
    let mut out = Vec::new();
    let add = |a: &[f64; N], b: &[f64; N], s: f64| std::array::from_fn::<f64, N, _>(|i| a[i] + s * b[i]);
    let mut next = 0;
    for k in 1..=steps {
        let k1 = f(&x);
        let k2 = f(&add(&x, &k1, h / 2.0));
        let k3 = f(&add(&x, &k2, h / 2.0));
        let k4 = f(&add(&x, &k3, h));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        while next < at.len() && ((k as f64) * h - at[next]).abs() < 0.5 * h {
            out.push(x);
            next += 1;
        }
    }
    out
}

/// The columns `names` at the rows of `times`.
pub fn at_times(r: &SimulationResult, names: [&str; 2], times: &[f64]) -> Vec<[f64; 2]> {
    let t = col(r, "t");
    let (a, b) = (col(r, names[0]), col(r, names[1]));
    times
        .iter()
        .map(|&s| {
            let k = t.iter().position(|&u| (u - s).abs() < 1e-9).unwrap_or_else(|| panic!("no row at t = {s}"));
            [a[k], b[k]]
        })
        .collect()
}

/// The series RLC example (`examples/models/series_rlc.toml`, L = 0.1 H) driven at `frequency`
/// for 3 s: the current's amplitude (A) and the source's mean power (W) after 2 s.
pub fn rlc_current_and_power(frequency: f64) -> (f64, f64) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/series_rlc.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("frequency = 5.0"));
    let text = text.replace("frequency = 5.0", &format!("frequency = {frequency:?}"));
    let mut model = Model::from_toml(&text, "series_rlc.toml").unwrap();
    model.simulation.as_mut().unwrap().t_end = Some(3.0);
    let run = model.simulate().unwrap();
    let (t, p, e, f) = (col(&run, "t"), col(&run, "inductor.p"), col(&run, "source.e"), col(&run, "source.f"));
    let late: Vec<usize> = (0..t.len()).filter(|&k| t[k] > 2.0).collect();
    let amplitude = late.iter().map(|&k| (p[k] / 0.1).abs()).fold(0.0, f64::max);
    let power = late.iter().map(|&k| e[k] * f[k]).sum::<f64>() / late.len() as f64;
    (amplitude, power)
}
