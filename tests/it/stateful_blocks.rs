//! The blocks with state (integrator, low-pass, rate limiter, hysteresis latch,
//! sample-and-hold) against their closed forms, in model files; per-block rates (a 100 Hz and a
//! 1 kHz block in one run, held values changing exactly at their samples); the paper's
//! controller written from primitives with a sampled law, balanced to round-off and equal to
//! the built-in part in sampled mode; located errors for bad block fields and rates.

use phs::model::Model;
use phs::solvers::{SignalMode, SimulationResult, assert_power_balance};
use phs_scenarios::energy_tank::{RunOptions, Scenario, run};

/// A mass on a damper (the physics the blocks sit beside) and `blocks` (TOML).
fn model(blocks: &str, simulation: &str) -> Model {
    let src = format!(
        r#"
[[element]]
name = "v"
type = "1"

[[element]]
name = "mass"
type = "mass"
mass = 1.0
initial = 0.5

[[element]]
name = "damper"
type = "damper"
damping = 0.5

[[bond]]
from = "v"
to = "mass"

[[bond]]
from = "v"
to = "damper"
{blocks}
[simulation]
{simulation}
"#
    );
    Model::from_toml(&src, "blocks.toml").unwrap_or_else(|d| panic!("{d}"))
}

fn simulate(m: &Model) -> SimulationResult {
    m.simulate().unwrap_or_else(|e| panic!("{e}"))
}

fn col(r: &SimulationResult, name: &str) -> Vec<f64> {
    r.trace.column(name).unwrap_or_else(|| panic!("column {name}"))
}

const SOURCES: &str = include_str!("../fixtures/stateful_blocks_sources.toml");

/// Row `i` of a block sampled every `every` steps shows the value held over the step ending
/// there: the sample at step ⌊(i−1)/every⌋·every (row 0: the first evaluation).
fn sample_of_row(i: usize, every: usize) -> usize {
    i.saturating_sub(1) / every * every
}

#[test]
fn integrator_of_a_constant_and_of_a_ramp_is_exact() {
    for (mode, every) in [("", 1), ("mode = \"continuous\"", 1), ("rate = 100.0", 10)] {
        let m = model(
            &format!(
                "{SOURCES}
[[element]]
name = \"integ\"
type = \"integrator\"
initial = 1.0
{mode}

[[element]]
name = \"area\"
type = \"integrator\"
gain = 3.0
{mode}

[[link]]
from = \"two.value\"
to = \"integ.input\"

[[link]]
from = \"ramp.value\"
to = \"area.input\"
"
            ),
            "dt = 1e-3\nt_end = 0.5",
        );
        let r = simulate(&m);
        let (t, y, a) = (col(&r, "t"), col(&r, "integ.value"), col(&r, "area.value"));
        for i in 0..t.len() {
            let ts = if every == 1 { t[i] } else { sample_of_row(i, every) as f64 * 1e-3 };
            assert!((y[i] - (1.0 + 2.0 * ts)).abs() < 1e-12, "{mode}: row {i}: {} vs {}", y[i], 1.0 + 2.0 * ts);
            // ∫₀ᵗ 3τ dτ = 1.5 t² (the trapezoid rule is exact on a ramp)
            assert!((a[i] - 1.5 * ts * ts).abs() < 1e-12, "{mode}: row {i}: {} vs {}", a[i], 1.5 * ts * ts);
        }
    }
}

#[test]
fn low_pass_follows_a_step_and_a_ramp_exactly_at_its_sample_points() {
    // τ ẏ = u − y from rest: a unit step gives y = 1 − e^{−t/τ}, the ramp u = t gives
    // y = t − τ (1 − e^{−t/τ}); the block takes its input as linear between commits, so both are
    // exact (holding the mean of the two inputs would lag a ramp by about h x²/12 per step)
    let tau = 0.05;
    let step = |t: f64| 1.0 - (-t / tau).exp();
    let ramp = |t: f64| t - tau * (1.0 - (-t / tau).exp());
    let inputs: [(&str, &dyn Fn(f64) -> f64); 2] = [("one", &step), ("ramp", &ramp)];
    for (source, exact) in inputs {
        for (mode, every) in [("", 0usize), ("rate = 100.0", 10), ("rate = 1000.0", 1)] {
            let m = model(
                &format!(
                    "{SOURCES}
[[element]]
name = \"lp\"
type = \"low_pass\"
time_constant = {tau}
{mode}

[[link]]
from = \"{source}.value\"
to = \"lp.input\"
"
                ),
                "dt = 1e-3\nt_end = 0.3",
            );
            let r = simulate(&m);
            let y = col(&r, "lp.value");
            for (i, &yi) in y.iter().enumerate() {
                // continuous (0): the value at the row's time; sampled: at the row's sample
                let sample = if every == 0 { i } else { sample_of_row(i, every) };
                let want = exact(sample as f64 * 1e-3);
                assert!((yi - want).abs() < 1e-13, "{source} {mode}: row {i}: {yi} vs {want}");
            }
        }
    }
}

#[test]
fn rate_limiter_follows_steps_at_its_slope_each_way() {
    let m = model(include_str!("../fixtures/stateful_blocks_rate_limiter.toml"), "dt = 1e-3\nt_end = 1.6");
    let r = simulate(&m);
    let (t, y) = (col(&r, "t"), col(&r, "rl.value"));
    for i in 0..t.len() {
        let ti = t[i];
        // up at 4/s to 1 (reached at 0.25 s), down at 2/s from the commit at 0.401 s to −1
        let want = if ti < 0.4005 { (4.0 * ti).min(1.0) } else { (1.0 - 2.0 * (ti - 0.4)).max(-1.0) };
        assert!((y[i] - want).abs() < 1e-9, "row {i} (t = {ti}): {} vs {want}", y[i]);
    }
    // the slope between rows never exceeds the limits
    for w in y.windows(2) {
        let s = (w[1] - w[0]) / 1e-3;
        assert!((-2.0 - 1e-9..=4.0 + 1e-9).contains(&s), "slope {s}");
    }
    assert_eq!(y[y.len() - 1], -1.0);
}

#[test]
fn hysteresis_latch_switches_at_its_two_thresholds() {
    let m = model(include_str!("../fixtures/stateful_blocks_hysteresis.toml"), "dt = 1e-3\nt_end = 1.1");
    let r = simulate(&m);
    let (t, u, on) = (col(&r, "t"), col(&r, "wave.value"), col(&r, "latch.on"));
    let mut latched = false;
    let (mut held, mut switched_on, mut switched_off) = (0, 0, 0);
    for i in 0..t.len() {
        // on below −0.5; once on, off only at or above −0.5 + 0.8 = 0.3
        let want = if latched { u[i] < 0.3 } else { u[i] < -0.5 };
        assert_eq!(on[i] == 1.0, want, "row {i} (t = {}, u = {})", t[i], u[i]);
        if want && u[i] >= -0.5 {
            held += 1;
        }
        switched_on += usize::from(want && !latched);
        switched_off += usize::from(!want && latched);
        latched = want;
    }
    // two periods: on twice, off twice, and held on inside the band each time
    assert_eq!((switched_on, switched_off), (2, 2));
    assert!(held > 100, "{held} rows held on inside the hysteresis band");
}

#[test]
fn a_100_hz_and_a_1_khz_block_hold_their_samples_in_one_run() {
    let m = model(
        &format!(
            "{SOURCES}
[[element]]
name = \"slow\"
type = \"sample_hold\"
rate = 100.0

[[element]]
name = \"fast\"
type = \"sample_hold\"
rate = 1000.0

[[element]]
name = \"fast_gain\"
type = \"gain\"
gain = 2.0
mode = \"sampled\"
rate = 1000.0

[[link]]
from = \"ramp.value\"
to = \"slow.input\"

[[link]]
from = \"ramp.value\"
to = \"fast.input\"

[[link]]
from = \"slow.value\"
to = \"fast_gain.input\"
"
        ),
        // 0.1 ms steps: periods of 100 and 10 steps; the run's default stays continuous
        "dt = 1e-4\nt_end = 0.05",
    );
    let sys = m.compile().unwrap();
    let clock = m.block_clock(&sys, &m.simulation_options().unwrap()).unwrap();
    assert_eq!(clock.rate_groups(), [10, 100]);
    let r = simulate(&m);
    let (t, ramp) = (col(&r, "t"), col(&r, "ramp.value"));
    let (slow, fast, gained) = (col(&r, "slow.value"), col(&r, "fast.value"), col(&r, "fast_gain.value"));
    let (mut slow_changes, mut fast_changes) = (0, 0);
    for i in 1..t.len() {
        // the staircase: the ramp's value at the block's last sample, exactly
        let (s, f) = (sample_of_row(i, 100), sample_of_row(i, 10));
        assert_eq!(slow[i], ramp[s], "row {i}");
        assert_eq!(fast[i], ramp[f], "row {i}");
        // the 1 kHz gain reads the 100 Hz hold at its own samples: the value held then
        assert_eq!(gained[i], 2.0 * ramp[sample_of_row(f + 1, 100)], "row {i}");
        // a held value changes only over the step that starts at a sample instant
        if slow[i] != slow[i - 1] {
            assert_eq!((i - 1) % 100, 0, "slow changed at row {i}");
            slow_changes += 1;
        }
        if fast[i] != fast[i - 1] {
            assert_eq!((i - 1) % 10, 0, "fast changed at row {i}");
            fast_changes += 1;
        }
    }
    assert_eq!((slow_changes, fast_changes), (4, 49));
}

/// The paper's controller from primitives: the law (7)–(11) as an expression block sampled
/// at 100 Hz, the gate (14) as a hysteresis latch armed while power flows to the plant, and
/// the driver `u = −F/s` evaluated continuously (the force is held, not `u`).
const TANK_FROM_PRIMITIVES: &str = concat!(
    include_str!("../fixtures/stateful_blocks_tank_from_primitives_head.toml"),
    phs_testkit::tank_law_locals!(),
    "\n",
    phs_testkit::tank_law_outputs!(),
    include_str!("../fixtures/stateful_blocks_tank_from_primitives_tail.toml")
);

#[test]
fn the_paper_controller_from_primitives_matches_the_built_in_part_sampled() {
    let m = Model::from_toml(TANK_FROM_PRIMITIVES, "tank.toml").unwrap_or_else(|d| panic!("{d}"));
    let r = simulate(&m);
    // the sampled modulation keeps the ledger exact
    assert_power_balance(&r, 1e-12);
    let built_in = run(&RunOptions { mode: SignalMode::Sampled { rate: 100.0 }, ..RunOptions::new(Scenario::A) })
        .unwrap_or_else(|e| panic!("{e}"));
    let (x, xb) = (col(&r, "position.q"), built_in.trace.column("x").unwrap());
    let (fc, fcb) = (col(&r, "law.F_c"), built_in.trace.column("F_c").unwrap());
    assert_eq!(x.len(), xb.len());
    for i in 0..x.len() {
        assert!((x[i] - xb[i]).abs() < 1e-9, "row {i}: x {} vs {}", x[i], xb[i]);
        assert!((fc[i] - fcb[i]).abs() < 1e-7, "row {i}: F_c {} vs {}", fc[i], fcb[i]);
    }
    // the force is held between the 100 Hz samples, the ratio u = −F/s is not
    let u = col(&r, "driver.u");
    // (rows 101–110: the steps after the sample at t = 0.1 s)
    for i in 102..=110 {
        assert_eq!(fc[i], fc[101], "row {i}");
    }
    assert!(fc[101] != 0.0 && fc[111] != fc[110]);
    assert!(u[102] != u[101] && u[110] != u[102], "u follows s continuously: {} {} {}", u[101], u[102], u[110]);
}

#[test]
fn the_gate_latch_is_the_tank_drivers_gate() {
    use phs::core::{SignalBlock, SignalContext};
    use phs::elements::HysteresisLatch;
    use phs::elements::controllers::TankDriver;
    let driver = TankDriver { epsilon: 0.01, hysteresis: 0.05, width: 0.0, upper_bound: None };
    let latch = HysteresisLatch::new(0.01, 0.05).with_enable();
    let (mut ds, mut ls) = ([0.0, 1.0, f64::NAN, f64::NAN], [0.0]);
    let (mut closed, mut released_in_band) = (0, 0);
    for k in 0..4000 {
        let t = k as f64 * 1e-3;
        // a tank draining and refilling, the power towards the plant most of the time
        let h = 0.04 + 0.035 * (7.0 * t).cos();
        let s = (2.0 * h).sqrt();
        let (f, v) = (1.0, if (13.0 * t).sin() > -0.3 { 1.0 } else { -1.0 });
        let towards = f64::from(u8::from(f * v > 0.0));
        let mut d = [0.0; 3];
        driver.evaluate(&SignalContext { time: t, inputs: &[f, v, s], state: &ds }, &mut d).unwrap();
        let mut l = [0.0];
        latch.evaluate(&SignalContext { time: t, inputs: &[h, towards], state: &ls }, &mut l).unwrap();
        assert_eq!(d[1], l[0], "t = {t}");
        closed += usize::from(l[0] == 1.0);
        released_in_band += usize::from(l[0] == 1.0 && h >= 0.01);
        driver.commit(t, &[f, v, s], &mut ds);
        latch.commit(t, &[h, towards], &mut ls);
    }
    assert!(closed > 200 && closed < 3800 && released_in_band > 0, "{closed} {released_in_band}");
}

fn error_of(blocks: &str, simulation: &str) -> phs::model::Diagnostic {
    let src = format!(
        concat!(
            phs_testkit::mass_on_junction!(),
            "\n[[element]]\nname = \"c\"\ntype = \"constant\"\nvalue = 1.0\n\n\
             [[link]]\nfrom = \"c.value\"\nto = \"b.input\"\n\n{blocks}\n[simulation]\n{simulation}\n"
        ),
        blocks = blocks,
        simulation = simulation
    );
    let m = match Model::from_toml(&src, "bad.toml") {
        Ok(m) => m,
        Err(d) => return *d,
    };
    match m.simulate() {
        Ok(_) => panic!("no error for\n{src}"),
        Err(phs::model::ModelRunError::Model(d)) => *d,
        Err(e) => panic!("not a located error: {e}"),
    }
}

#[test]
fn bad_block_fields_and_rates_are_located() {
    let block = |kind: &str, fields: &str| format!("[[element]]\nname = \"b\"\ntype = \"{kind}\"\n{fields}\n");
    let cases = [
        (block("low_pass", "time_constant = -0.1"), "time_constant = -0.1", "time_constant"),
        (block("low_pass", "time_constant = 0.1\nmode = \"sampeld\""), "mode = \"sampeld\"", "unknown mode 'sampeld'"),
        (block("gain", "gain = 1.0\nrate = 0.0"), "rate = 0.0", "must be finite and > 0"),
        (block("gain", "gain = 1.0\nmode = \"sampled\""), "mode = \"sampled\"", "has no rate"),
        (block("gain", "gain = 1.0\nmode = \"continuous\"\nrate = 10.0"), "rate = 10.0", "is continuous"),
        (block("rate_limiter", "rising = 0.0"), "rising = 0.0", "rising"),
        (block("hysteresis_latch", "threshold = 1.0\nhysteresis = -1.0"), "hysteresis = -1.0", "hysteresis"),
        (block("hysteresis_latch", "threshold = 1.0\nenable = 1"), "enable = 1", "true or false"),
        (block("sample_hold", "rate = 100.0\nmode = \"continuous\""), "mode = \"continuous\"", "is sampled"),
        // 300 Hz with 1 ms steps: 3.33 steps per sample
        (block("sample_hold", "rate = 300.0"), "rate = 300.0", "block 'b': rate = 300.0 Hz"),
        (block("integrator", "rate = 300.0"), "rate = 300.0", "whole number"),
    ];
    for (blocks, line, message) in cases {
        let d = error_of(&blocks, "dt = 1e-3");
        assert_eq!(d.file, "bad.toml");
        assert_eq!(d.source_line, line, "{d}");
        assert!(d.message.contains(message), "{message:?} not in: {d}");
    }
    let d = error_of(&block("sample_hold", "rate = 300.0"), "dt = 1e-3");
    assert!(d.help.as_deref().unwrap_or_default().contains("333.3"), "{d}");
    // a block's mode is read with SignalMode's names, and a misspelling gets one of them
    let d = error_of(&block("low_pass", "time_constant = 0.1\nmode = \"sampeld\""), "dt = 1e-3");
    assert!(d.help.as_deref().unwrap_or_default().starts_with("did you mean 'sampled'?"), "{d}");
}
