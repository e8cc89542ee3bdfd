//! The paper's energy-tank controller as a file part (`examples/models/parts/
//! energy_tank_controller.toml`, primitives only) against the built-in part, in continuous
//! mode, sampled at 100 Hz and 1 kHz, and with a small tank whose gate engages; and the same part reused on three plants (scenario A's mass, the paper's joint, a
//! DC motor driven through its armature) with their limits and energy balances.

use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::{BlockClock, SignalMode, SimulationResult, assert_power_balance};
use phs_scenarios::energy_tank::{RunOptions, Scenario, run};

fn file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models").join(name)
}

fn load(name: &str) -> Model {
    Model::from_file(&file(name)).unwrap_or_else(|d| panic!("{d}"))
}

fn simulate(m: &Model) -> SimulationResult {
    m.simulate().unwrap_or_else(|e| panic!("{e}"))
}

fn col(r: &SimulationResult, name: &str) -> Vec<f64> {
    r.trace.column(name).unwrap_or_else(|| panic!("no column {name}: {:?}", r.trace.names()))
}

/// Signals compared, file part ↔ built-in part (in the order they are computed).
const PAIRS: [(&str, &str); 8] = [
    ("ctrl.k_c", "ctrl.law.k_c"),
    ("ctrl.b", "ctrl.law.b"),
    ("ctrl.F_c", "ctrl.law.F_c"),
    ("ctrl.E_tot", "ctrl.law.E_tot"),
    ("ctrl.P_c", "ctrl.law.P_c"),
    ("ctrl.u", "ctrl.driver.u"),
    ("ctrl.position.q", "ctrl.position.q"),
    ("mass.p", "mass.p"),
];

/// Runs the file part (scenario A's mass, with `set` applied) and the built-in one (`opts`),
/// and returns the largest difference of positions and forces, and the error both runs ended
/// with, if any (then their partial traces are compared); panics at the first row where a
/// signal differs by more than `tol`, naming the first signal (in the order of computation)
/// that differs at all in that row.
fn agreement(set: &[(&str, f64)], opts: &RunOptions, tol: f64) -> (f64, f64, Option<String>) {
    let mut m = load("tank_part_mass.toml");
    for (k, v) in set {
        m.set(k, *v).unwrap_or_else(|e| panic!("{e}"));
    }
    let (r, file_error) = match m.simulate() {
        Ok(r) => (r, None),
        Err(phs::model::ModelRunError::Failed(f)) => (f.partial, Some(f.error.to_string())),
        Err(e) => panic!("{e}"),
    };
    let (b, built_in_error) = match run(opts) {
        Ok(r) => (r.result, None),
        Err(phs_scenarios::energy_tank::RunError::Simulation(f)) => (f.partial, Some(f.error.to_string())),
        Err(e) => panic!("{e}"),
    };
    assert_eq!(file_error, built_in_error, "{set:?}: the runs end alike");
    if let Some(gated) = b.trace.column("ctrl.driver.tank_gated") {
        let h = col(&b, "ctrl.tank.s").iter().map(|s| 0.5 * s * s).collect::<Vec<_>>();
        let rows = gated.iter().filter(|g| **g > 0.5).count();
        let in_band = gated.iter().zip(&h).filter(|(g, h)| **g > 0.5 && **h >= opts.params.epsilon).count();
        eprintln!("{set:?}: gate closed at {rows} rows, {in_band} of them with H_tank ≥ ε");
    }
    let cols: Vec<(Vec<f64>, Vec<f64>)> = PAIRS.iter().map(|(f, g)| (col(&r, f), col(&b, g))).collect();
    assert_eq!(cols[0].0.len(), cols[0].1.len());
    let t = col(&r, "t");
    let (mut dx, mut df) = (0.0f64, 0.0f64);
    for i in 0..t.len() {
        let d: Vec<f64> = cols.iter().map(|(a, b)| (a[i] - b[i]).abs()).collect();
        if d.iter().any(|d| *d > tol) {
            let first = d.iter().position(|d| *d > 0.0).unwrap_or(0);
            panic!(
                "{set:?}: row {i} (t = {}): {} = {} vs {} (first differing signal in the row); all: {:?}",
                t[i],
                PAIRS[first].0,
                cols[first].0[i],
                cols[first].1[i],
                PAIRS.iter().zip(&d).map(|(p, d)| (p.0, *d)).collect::<Vec<_>>()
            );
        }
        dx = dx.max(d[6]).max(d[7]);
        df = df.max(d[2]);
    }
    (dx, df, file_error)
}

fn built_in(mode: SignalMode, params: phs::elements::TankParams) -> RunOptions {
    RunOptions { mode, params, ..RunOptions::new(Scenario::A) }
}

#[test]
fn the_file_part_equals_the_built_in_part_continuous() {
    let (dx, df, _) = agreement(&[], &built_in(SignalMode::Continuous, Scenario::A.params()), 1e-12);
    eprintln!("continuous: |Δx|, |Δp| ≤ {dx:e}, |ΔF_c| ≤ {df:e}");
}

#[test]
fn the_file_part_equals_the_built_in_part_sampled_at_100_hz_and_1_khz() {
    for rate in [100.0, 1000.0] {
        let (dx, df, _) =
            agreement(&[("ctrl.law_rate", rate)], &built_in(SignalMode::Sampled { rate }, Scenario::A.params()), 1e-12);
        eprintln!("sampled at {rate} Hz: |Δx|, |Δp| ≤ {dx:e}, |ΔF_c| ≤ {df:e}");
    }
    // law_rate = 0 (the default) is continuous; a rate samples the law and nothing else
    let mut m = load("tank_part_mass.toml");
    let continuous = col(&simulate(&m), "ctrl.F_c");
    m.set("ctrl.law_rate", 100.0).unwrap();
    let sampled = simulate(&m);
    let f = col(&sampled, "ctrl.F_c");
    assert!(f != continuous);
    assert!((102..=110).all(|i| f[i] == f[101]) && f[111] != f[110], "held between the 100 Hz samples");
    let u = col(&sampled, "ctrl.u");
    assert!(u[102] != u[101], "the driver stays continuous");
    // the part's signal ports that copy the law's outputs are sampled with it (left out of
    // every evaluation between its samples, as the held values above show they may be); `u`
    // copies the continuous driver and stays continuous
    let sys = m.compile().unwrap_or_else(|d| panic!("{d}"));
    let opts = m.simulation_options().unwrap_or_else(|d| panic!("{d}"));
    let clock = BlockClock::new(&sys, opts.dt, opts.mode).unwrap();
    let period = |name: &str| {
        let b = sys.block_names().position(|n| n == name).unwrap_or_else(|| panic!("no block {name}"));
        clock.periods()[b]
    };
    assert_eq!(period("ctrl.law"), 10);
    for port in ["ctrl.k_c", "ctrl.b", "ctrl.F_c", "ctrl.P_c", "ctrl.E_tot"] {
        assert_eq!(period(port), 10, "{port}");
    }
    assert_eq!((period("ctrl.driver"), period("ctrl.u")), (0, 0));
}

/// The small tank of [`Scenario::SmallTank`] (`H_tank(0) = 0.3 J`, `ε = 0.05 J`) with the
/// default gate, the switch each step solves for (the scenario's smooth gate is not in the file
/// part), continuous and sampled: the gate engages, both parts take the same steps, and the
/// tank lands on `ε` and stays at or above it.
#[test]
fn the_file_part_equals_the_built_in_part_when_the_small_tank_gates() {
    for rate in [0.0, 100.0, 1000.0] {
        let mode = if rate == 0.0 { SignalMode::Continuous } else { SignalMode::Sampled { rate } };
        let set = [("ctrl.H0", 0.3), ("ctrl.epsilon", 0.05), ("ctrl.law_rate", rate)];
        let (dx, df, failed) = agreement(&set, &built_in(mode, params_small()), 1e-12);
        assert_eq!(failed, None, "law rate {rate} Hz: the run goes on");
        let r = run(&built_in(mode, params_small())).unwrap();
        let h: Vec<f64> = col(&r.result, "ctrl.tank.s").iter().map(|s| 0.5 * s * s).collect();
        let gated = col(&r.result, "ctrl.driver.tank_gated").iter().filter(|g| **g > 0.5).count();
        let lowest = h.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(gated > 10, "law rate {rate} Hz: the gate engages ({gated} rows)");
        assert!(lowest >= 0.05 * (1.0 - 1e-12), "law rate {rate} Hz: H_tank = {lowest} below ε");
        eprintln!(
            "small tank, law rate {rate} Hz: |Δx|, |Δp| ≤ {dx:e}, |ΔF_c| ≤ {df:e}; gated at {gated} rows, lowest H_tank {lowest}"
        );
    }
}

fn params_small() -> phs::elements::TankParams {
    phs::elements::TankParams { gate_width: 0.0, ..Scenario::SmallTank.params() }
}

/// Every row: `E_tot ≤ E_max` and `P_c ≤ P_cmax` (continuous mode), the run's power balance to
/// round-off; returns (max E_tot, max P_c, H_tank(end), lowest H_tank).
fn limits(r: &SimulationResult, e_max: f64, p_max: f64) -> (f64, f64, f64, f64) {
    assert_power_balance(r, 1e-12);
    let (e, p) = (col(r, "ctrl.E_tot"), col(r, "ctrl.P_c"));
    for i in 0..e.len() {
        assert!(e[i] <= e_max + 1e-12, "row {i}: E_tot = {} > E_max = {e_max}", e[i]);
        assert!(p[i] <= p_max + 1e-12, "row {i}: P_c = {} > P_cmax = {p_max}", p[i]);
    }
    let h: Vec<f64> = col(r, "ctrl.tank.s").iter().map(|s| 0.5 * s * s).collect();
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (max(&e), max(&p), h[h.len() - 1], h.iter().copied().fold(f64::INFINITY, f64::min))
}

fn storage(r: &SimulationResult, name: &str) -> (f64, f64) {
    let s = r.ledger.storage.iter().find(|s| s.element == name).unwrap_or_else(|| panic!("no storage {name}"));
    (s.initial, s.last)
}

fn dissipated(r: &SimulationResult, name: &str) -> f64 {
    r.ledger.dissipators.iter().find(|d| d.name == name).unwrap_or_else(|| panic!("no dissipator {name}")).energy
}

#[test]
fn scenario_a_mass_within_its_limits_and_lossless() {
    let r = simulate(&load("tank_part_mass.toml"));
    let (e, p, h_end, h_min) = limits(&r, 6.0, 4.0);
    let (t0, t1) = storage(&r, "ctrl.tank");
    let (m0, m1) = storage(&r, "mass");
    // the tank pays exactly the plant's energy: nothing is dissipated
    assert!(((t1 + m1) - (t0 + m0)).abs() < 1e-12, "tank + mass: {} → {}", t0 + m0, t1 + m1);
    let x = col(&r, "ctrl.position.q");
    eprintln!(
        "mass: max E_tot {e} J, max P_c {p} W, H_tank {t0} → {h_end} J (lowest {h_min}), x(3) = {}, drift {:e}",
        x[x.len() - 1],
        (t1 + m1) - (t0 + m0)
    );
    assert!((x[x.len() - 1] - 1.0).abs() < 1e-2);
}

#[test]
fn the_papers_joint_within_its_limits_and_lossless() {
    let r = simulate(&load("tank_part_joint.toml"));
    let (e, p, h_end, h_min) = limits(&r, 0.05, 0.1);
    let (t0, t1) = storage(&r, "ctrl.tank");
    let (j0, j1) = storage(&r, "joint");
    assert!(((t1 + j1) - (t0 + j0)).abs() < 1e-12, "tank + joint: {} → {}", t0 + j0, t1 + j1);
    let x = col(&r, "ctrl.position.q");
    eprintln!(
        "joint: max E_tot {e} J, max P_c {p} W, H_tank {t0} → {h_end} J (lowest {h_min}), θ(4) = {}, drift {:e}",
        x[x.len() - 1],
        (t1 + j1) - (t0 + j0)
    );
}

#[test]
fn a_dc_motor_driven_through_its_armature_pays_its_copper_losses_from_the_tank() {
    let r = simulate(&load("tank_part_dc_motor.toml"));
    let (e, p, h_end, h_min) = limits(&r, 0.05, 0.1);
    let (t0, t1) = storage(&r, "ctrl.tank");
    let (l0, l1) = storage(&r, "armature_l");
    let (r0, r1) = storage(&r, "rotor");
    let (copper, friction) = (dissipated(&r, "armature_r"), dissipated(&r, "friction"));
    let given = t0 - t1;
    let plant = (l1 - l0) + (r1 - r0);
    let x = col(&r, "angle.q");
    eprintln!(
        "dc motor: max E_tot {e} J, max P_c {p} W, H_tank {t0} → {h_end} J (lowest {h_min}), θ(4) = {}; \
         the tank gave {given} J = stored {plant} J + copper {copper} J + friction {friction} J (residual {:e})",
        x[x.len() - 1],
        given - plant - copper - friction
    );
    assert!((given - plant - copper - friction).abs() < 1e-12);
}
