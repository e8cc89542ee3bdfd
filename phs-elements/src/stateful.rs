//! Signal blocks with state: [`HysteresisLatch`], [`SampleHold`], [`SignalIntegrator`], [`LowPass`],
//! [`RateLimiter`], and the [`FloorGate`], a switch the step solves for.
//!
//! They follow the commit protocol of [`SignalBlock`]: [`evaluate`](SignalBlock::evaluate) is a
//! pure function of the time, the inputs and the state (the solvers call it at every evaluation
//! point, inside Newton iterations and stages), and [`commit`](SignalBlock::commit) updates the
//! state once per commit point: after every accepted step for a continuous block, at each
//! sample for a sampled one (see `phs_core::signal` for the order within a step). Nothing is
//! allocated after set-up.
//!
//! # Time
//!
//! The blocks that act over time (integrator, low-pass, rate limiter) keep the instant of their
//! last commit `t_c` and, evaluated at `t`, advance over `h = t − t_c`: for a continuous block
//! `h` is the step at the commit after it and `h/2` at the midpoint (the output is the block's
//! value at the evaluation point); for a sampled block `h` is its sample period. Over an interval
//! the input is taken as the mean `ū = (u(t_c) + u(t))/2` of its values at the two ends (the
//! trapezoid rule), exact for an input linear in time between commits. Before the first commit
//! (the initial row of a trace) `h = 0` and `ū = u`.
//!
//! The state vectors (`state_len`, in order) are documented per block; `NaN` marks "not yet
//! committed".

use crate::registry::{FieldError, MODE, NONE, RATE, TypeDecl, VALUE, add_timed, opt, req, shown};
use phs_core::{BlockTiming, ParameterViolation, SignalBlock, SignalContext, SignalError};

/// The [`SignalBlock`] of a one-input block that advances from its last commit: its state is
/// `[output at the last commit, input there, time there]`, it starts at its `initial` output,
/// evaluates `self.value(t, u, state)` and commits that value with the input and the time. The
/// type gives `initial`, `value` and `check` (its parameter validation).
macro_rules! held_input_block {
    ($t:ty) => {
        impl SignalBlock for $t {
            fn inputs(&self) -> Vec<String> {
                vec!["input".into()]
            }
            fn outputs(&self) -> Vec<String> {
                vec!["value".into()]
            }
            fn validate(&self) -> Result<(), ParameterViolation> {
                self.check()
            }
            fn state_len(&self) -> usize {
                3
            }
            fn init_state(&self, state: &mut [f64]) {
                state.copy_from_slice(&[self.initial, f64::NAN, f64::NAN]);
            }
            fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
                out[0] = self.value(ctx.time, ctx.inputs[0], ctx.state);
                Ok(())
            }
            fn commit(&self, time: f64, inputs: &[f64], state: &mut [f64]) {
                let y = self.value(time, inputs[0], state);
                state.copy_from_slice(&[y, inputs[0], time]);
            }
        }
    };
}

/// The time since `since` (a commit), 0 before the first (`since` NaN).
pub(crate) fn elapsed(t: f64, since: f64) -> f64 {
    if since.is_nan() { 0.0 } else { t - since }
}

fn mean(u: f64, previous: f64) -> f64 {
    if previous.is_nan() { u } else { 0.5 * (u + previous) }
}

/// The margin of a gate that keeps an energy at or above `floor`, after a trial step of length
/// `h` with the gate at `sigma`, from `e_start` to `e_end`:
/// `e_end − min(e_start, floor) − h·σ·max(outflow, 0)`, relative to `max(floor, e_start)`.
///
/// - A store above its floor may come down to it; one at or below it may not lose energy over
///   the step (eq. (14): no power from an empty tank).
/// - At the step's end it must also hold, above that level, the energy its outflow there
///   (`outflow`, the power the open gate would let out, negative when it flows in) would take
///   over one more step. This look-ahead is what brings a held load to rest: without it, a
///   step can keep the step's *mean* velocity at zero by flipping the plant's velocity every
///   step, the tank banking at one step what it pays at the next. As `h → 0` it reduces to
///   eq. (14) at the floor and to nothing above it.
///
/// The margin decreases as σ grows and is `≥ 0` at σ = 0 (a closed gate moves no energy).
/// Shared by the [`FloorGate`] and the tank controller's driver, so that the part written from
/// primitives and the built-in one take the same steps.
pub fn floor_margin(e_end: f64, e_start: f64, floor: f64, h: f64, sigma: f64, outflow: f64) -> f64 {
    let e_start = if e_start.is_nan() { e_end } else { e_start };
    let scale = floor.max(e_start.abs()).max(f64::MIN_POSITIVE);
    // a store that landed on its floor to the step's resolution is at it: what is left above is
    // round-off, not energy to spend (else every later step would search to spend it)
    let level = if e_start <= floor + FLOOR_BAND * scale { e_start } else { floor };
    (e_end - level - h * sigma * outflow.max(0.0)) / scale
}

/// How far above its floor (relative) a store counts as at it: above the step's margin
/// tolerance (1e-10), to which a landing on the floor is resolved.
const FLOOR_BAND: f64 = 1e-9;

/// A gate that keeps an energy at or above a floor (the energy tank's gate, eq. (14) of Tadele
/// et al. 2014, in its Filippov sense): its output `open` is a switch σ ∈ [0, 1] that each step
/// solves for (see `phs_core::signal`, *Switches*): 1 while the energy stays above `floor`, and
/// at the floor the largest σ that takes no energy from it. Scale the power it gates by `open`
/// (`u = −open·F/s` for a tank behind an MTF); closed (σ = 0) the gated element must move no
/// energy, which makes σ = 0 admissible.
///
/// Where the plant would pull energy out of the floored store, σ is what holds it: with a load
/// pulling back, the force `σ F` that keeps the plant at rest (zero power); where the power flows
/// back into the store, the gate is open. A regularised gate (a ramp of width `w` above the
/// floor) and the latch of the paper's eq. (14) both tend to this as `w → 0` and `dt → 0`.
///
/// - inputs: `energy` (the guarded energy, e.g. `½ s²` of a tank), `outflow` (the power the
///   open gate would let out of it, e.g. `F v` towards a plant; negative when it flows in);
///   outputs: `open` (σ);
/// - parameters: `floor` (J, finite, ≥ 0);
/// - state: `[σ, energy at the last commit, time there]`; continuous.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorGate {
    /// The floor (J).
    pub floor: f64,
}

impl SignalBlock for FloorGate {
    fn inputs(&self) -> Vec<String> {
        vec!["energy".into(), "outflow".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["open".into()]
    }
    fn continuous(&self) -> bool {
        true
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::non_negative("floor", self.floor).map_err(|v| v.with_field("floor"))
    }
    fn state_len(&self) -> usize {
        3
    }
    fn init_state(&self, state: &mut [f64]) {
        state.copy_from_slice(&[1.0, f64::NAN, f64::NAN]);
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = ctx.state[0];
        Ok(())
    }
    fn commit(&self, time: f64, inputs: &[f64], state: &mut [f64]) {
        state[1] = inputs[0];
        state[2] = time;
    }
    fn switch_slot(&self) -> Option<usize> {
        Some(0)
    }
    fn switch_margin(&self, time: f64, inputs: &[f64], state: &[f64]) -> f64 {
        floor_margin(inputs[0], state[1], self.floor, elapsed(time, state[2]), state[0], inputs[1])
    }
}

/// A latch with hysteresis: `on` while `input < threshold`, and once on, until
/// `input ≥ threshold + hysteresis`; an optional `enable` input (`> 0.5` is true) arms it,
/// and a disabled latch is off and forgets that it was on.
///
/// This is the empty-tank gate of the paper (eq. (14)) with hysteresis: `input` the tank
/// energy, `enable` "power flows towards the plant"; [`TankDriver`](crate::controllers::TankDriver)
/// uses the same logic ([`HysteresisLatch::is_on`]).
///
/// - inputs: `input`, and `enable` when made [`with_enable`](Self::with_enable);
/// - outputs: `on` (1 or 0);
/// - parameters: `threshold` (finite), `hysteresis` (≥ 0);
/// - state: `[latched]` (1 after a commit at which it was on, else 0; initially 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HysteresisLatch {
    /// The level below which the latch switches on.
    pub threshold: f64,
    /// How far above `threshold` the input must come back to switch it off (≥ 0).
    pub hysteresis: f64,
    /// True when the block has the `enable` input.
    pub enable_input: bool,
}

impl HysteresisLatch {
    /// A latch without an `enable` input.
    pub fn new(threshold: f64, hysteresis: f64) -> Self {
        Self { threshold, hysteresis, enable_input: false }
    }

    /// The same latch with an `enable` input.
    pub fn with_enable(self) -> Self {
        Self { enable_input: true, ..self }
    }

    /// The latch's logic: on at `value` when enabled and below the threshold (raised by the
    /// hysteresis while `latched`).
    pub fn is_on(&self, value: f64, enabled: bool, latched: bool) -> bool {
        let threshold = if latched { self.threshold + self.hysteresis } else { self.threshold };
        enabled && value < threshold
    }

    fn on(&self, ctx_inputs: &[f64], latched: bool) -> bool {
        let enabled = !self.enable_input || ctx_inputs[1] > 0.5;
        self.is_on(ctx_inputs[0], enabled, latched)
    }
}

impl SignalBlock for HysteresisLatch {
    fn inputs(&self) -> Vec<String> {
        if self.enable_input { vec!["input".into(), "enable".into()] } else { vec!["input".into()] }
    }
    fn outputs(&self) -> Vec<String> {
        vec!["on".into()]
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::finite("threshold", self.threshold).map_err(|v| v.with_field("threshold"))?;
        ParameterViolation::non_negative("hysteresis", self.hysteresis).map_err(|v| v.with_field("hysteresis"))
    }
    fn state_len(&self) -> usize {
        1
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = f64::from(u8::from(self.on(ctx.inputs, ctx.state[0] > 0.5)));
        Ok(())
    }
    fn commit(&self, _time: f64, inputs: &[f64], state: &mut [f64]) {
        state[0] = f64::from(u8::from(self.on(inputs, state[0] > 0.5)));
    }
}

/// A sample-and-hold: `value` is `input` sampled at `rate` Hz and held between samples (a
/// zero-order hold), whatever the run's mode.
///
/// It is the identity with [`BlockTiming::Sampled`]: the simulation loop evaluates it at its
/// sample instants and holds its output (the held value lives with the loop's signals, so it
/// needs no state of its own). Any other block sampled at a rate holds its outputs the same way.
///
/// - inputs: `input`; outputs: `value`; parameters: `rate` (Hz, > 0, its period a whole number of
///   steps); state: none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleHold {
    /// Sampling rate (Hz).
    pub rate: f64,
}

impl SampleHold {
    /// A sample-and-hold at `rate` Hz.
    pub fn new(rate: f64) -> Self {
        Self { rate }
    }
}

impl SignalBlock for SampleHold {
    fn inputs(&self) -> Vec<String> {
        vec!["input".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".into()]
    }
    fn timing(&self) -> BlockTiming {
        BlockTiming::Sampled { rate: self.rate }
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = ctx.inputs[0];
        Ok(())
    }
}

/// An integrator: `value = initial + gain · ∫ input dt`, by the trapezoid rule between commits
/// (exact for an input linear in time between them; see the [module docs](self#time)).
///
/// - inputs: `input`; outputs: `value`;
/// - parameters: `initial` (finite), `gain` (finite);
/// - state: `[integral at the last commit, input there, time there]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalIntegrator {
    /// The output before any time has passed.
    pub initial: f64,
    /// The gain on the input.
    pub gain: f64,
}

impl SignalIntegrator {
    /// `value = initial + ∫ input dt`.
    pub fn new(initial: f64) -> Self {
        Self { initial, gain: 1.0 }
    }

    fn value(&self, t: f64, u: f64, state: &[f64]) -> f64 {
        state[0] + self.gain * elapsed(t, state[2]) * mean(u, state[1])
    }
}

impl SignalIntegrator {
    fn check(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::finite("initial", self.initial).map_err(|v| v.with_field("initial"))?;
        ParameterViolation::finite("gain", self.gain).map_err(|v| v.with_field("gain"))
    }
}

held_input_block!(SignalIntegrator);

/// A first-order low-pass `τ ẏ = u − y`, solved exactly for an input linear in time between
/// commits (as the [module docs](self#time) say): over `h` since the last commit, from `u_c` to
/// `u` with `E = 1 − e^{−h/τ}`,
/// `y = y_c + (u_c − y_c) E + (u − u_c) (1 − τE/h)`.
/// A ramp is followed exactly at every commit point, a step that arrives at a commit exactly
/// too (`y(t) = u (1 − e^{−(t − t₀)/τ})` from rest).
///
/// - inputs: `input`; outputs: `value`;
/// - parameters: `time_constant` τ (s, > 0), `initial` (finite);
/// - state: `[output at the last commit, input there, time there]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    /// Time constant τ (s).
    pub time_constant: f64,
    /// The output before any time has passed.
    pub initial: f64,
}

impl LowPass {
    /// A low-pass with time constant `tau` (s), starting at 0.
    pub fn new(tau: f64) -> Self {
        Self { time_constant: tau, initial: 0.0 }
    }

    fn value(&self, t: f64, u: f64, state: &[f64]) -> f64 {
        let (y, h) = (state[0], elapsed(t, state[2]));
        let u_c = if state[1].is_nan() { u } else { state[1] };
        let x = h / self.time_constant;
        // E = 1 − e^{−x}, accurate for x ≪ 1
        let e = -(-x).exp_m1();
        // the ramp's weight 1 − E/x = x/2 − x²/6 + x³/24 − x⁴/120 + x⁵/720 − …, by its series
        // where the difference would cancel (relative error below 1e-13 either side of 0.01;
        // 0 at x = 0, before the first commit)
        let ramp = if x < 1e-2 {
            x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (1.0 / 120.0 - x / 720.0))))
        } else {
            1.0 - e / x
        };
        y + (u_c - y) * e + (u - u_c) * ramp
    }
}

impl LowPass {
    fn check(&self) -> Result<(), ParameterViolation> {
        ParameterViolation::positive("time_constant τ [s]", self.time_constant)
            .map_err(|v| v.with_field("time_constant"))?;
        ParameterViolation::finite("initial", self.initial).map_err(|v| v.with_field("initial"))
    }
}

held_input_block!(LowPass);

/// A rate limiter: `value` follows `input` with a slope of at most `rising` upwards and
/// `falling` downwards (units of the input per second): over `h` since the last commit,
/// `y = y_c + clamp(u − y_c, −falling·h, rising·h)`.
///
/// - inputs: `input`; outputs: `value`;
/// - parameters: `rising`, `falling` (> 0, may be infinite), `initial` (the output before the
///   first commit; `None`: the first input passes);
/// - state: `[output at the last commit (NaN before), time there]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimiter {
    /// Largest upward slope (per second, > 0).
    pub rising: f64,
    /// Largest downward slope (per second, > 0).
    pub falling: f64,
    /// The output before the first commit (`None`: the input).
    pub initial: Option<f64>,
}

impl RateLimiter {
    /// The same limit both ways, the first input passing.
    pub fn new(slope: f64) -> Self {
        Self { rising: slope, falling: slope, initial: None }
    }

    fn value(&self, t: f64, u: f64, state: &[f64]) -> f64 {
        let y = state[0];
        if y.is_nan() {
            return u;
        }
        let h = elapsed(t, state[1]);
        if h <= 0.0 {
            return y;
        }
        y + (u - y).max(-self.falling * h).min(self.rising * h)
    }
}

impl SignalBlock for RateLimiter {
    fn inputs(&self) -> Vec<String> {
        vec!["input".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["value".into()]
    }
    fn validate(&self) -> Result<(), ParameterViolation> {
        let slope = |p: &str, field: &str, v: f64| {
            if v > 0.0 {
                Ok(())
            } else {
                Err(ParameterViolation::new(p, v, "must be > 0 (may be infinite)").with_field(field))
            }
        };
        slope("rising [1/s]", "rising", self.rising)?;
        slope("falling [1/s]", "falling", self.falling)?;
        match self.initial {
            Some(v) => ParameterViolation::finite("initial", v).map_err(|v| v.with_field("initial")),
            None => Ok(()),
        }
    }
    fn state_len(&self) -> usize {
        2
    }
    fn init_state(&self, state: &mut [f64]) {
        state.copy_from_slice(&[self.initial.unwrap_or(f64::NAN), f64::NAN]);
    }
    fn evaluate(&self, ctx: &SignalContext<'_>, out: &mut [f64]) -> Result<(), SignalError> {
        out[0] = self.value(ctx.time, ctx.inputs[0], ctx.state);
        Ok(())
    }
    fn commit(&self, time: f64, inputs: &[f64], state: &mut [f64]) {
        let y = self.value(time, inputs[0], state);
        state.copy_from_slice(&[y, time]);
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// The stateful signal blocks of model files.
pub(crate) const TYPES: &[TypeDecl] = &[
    TypeDecl::new(
        "hysteresis_latch",
        "signal block: on = 1 once input < threshold, off again above threshold + hysteresis",
        |r, g| {
            let mut latch = HysteresisLatch::new(r.num("threshold")?, r.num_or("hysteresis", 0.0)?);
            if r.flag("enable")? {
                latch = latch.with_enable();
            }
            add_timed(g, r.name(), latch, r.timing()?)
        },
    )
    .fields(&[
        req("threshold", "", "the level below which it switches on"),
        opt("hysteresis", "", "0", "how far above the threshold it switches off again (≥ 0)"),
        opt("enable", "", "false", "true: a second input `enable` must be nonzero for it to switch on"),
        MODE,
        RATE,
    ])
    .inputs(&["input"])
    .outputs(&["on"])
    .states(&["(the latch)"])
    .example("threshold = 0.1"),
    TypeDecl::new(
        "floor_gate",
        "signal block: open = σ ∈ [0, 1], solved by each step so that `energy` stays at or above `floor`",
        |r, g| Ok(g.add_block(r.name(), FloorGate { floor: r.num("floor")? })?),
    )
    .fields(&[req("floor", "J", "the energy below which the gate lets none out (≥ 0)")])
    .inputs(&["energy", "outflow"])
    .outputs(&["open"])
    .states(&["(σ, the energy and the time at the last commit)"])
    .example("floor = 0.01"),
    TypeDecl::new("sample_hold", "signal block: samples its input at `rate` and holds it", |r, g| {
        // sampled by definition: `mode` may only say so
        if let Some(m) = r.text("mode")?
            && m != "sampled"
        {
            return Err(FieldError::invalid(
                "mode",
                format!("a sample_hold is sampled: mode = \"{}\" does not apply", shown(&m)),
            )
            .with_help("remove mode; for a continuous pass-through use a gain of 1"));
        }
        add_timed(g, r.name(), SampleHold::new(r.num("rate")?), r.timing()?)
    })
    .fields(&[req("rate", "Hz", "the sampling rate"), opt("mode", "", "\"sampled\"", "always sampled")])
    .inputs(&["input"])
    .outputs(VALUE)
    .states(NONE)
    .example("rate = 100.0"),
    TypeDecl::new(
        "integrator",
        "signal block: value = initial + gain ∫ input dt (trapezoid between commits)",
        |r, g| {
            let block = SignalIntegrator { initial: r.num_or("initial", 0.0)?, gain: r.num_or("gain", 1.0)? };
            add_timed(g, r.name(), block, r.timing()?)
        },
    )
    .fields(&[opt("initial", "", "0", "initial value"), opt("gain", "", "1", "gain"), MODE, RATE])
    .inputs(&["input"])
    .outputs(VALUE)
    .states(&["(the integral)"])
    .example(""),
    TypeDecl::new(
        "low_pass",
        "signal block: first-order low-pass, τ ẏ = u − y (exact for a linear input between commits)",
        |r, g| {
            let block = LowPass { time_constant: r.num("time_constant")?, initial: r.num_or("initial", 0.0)? };
            add_timed(g, r.name(), block, r.timing()?)
        },
    )
    .fields(&[
        req("time_constant", "s", "time constant τ (> 0)"),
        opt("initial", "", "0", "initial output"),
        MODE,
        RATE,
    ])
    .inputs(&["input"])
    .outputs(VALUE)
    .states(&["(the output)"])
    .example("time_constant = 0.1"),
    TypeDecl::new(
        "rate_limiter",
        "signal block: follows its input at most `rising` up and `falling` down per second",
        |r, g| {
            let rising = r.num("rising")?;
            let initial = r.opt_num("initial")?;
            let block = RateLimiter { rising, falling: r.num_or("falling", rising)?, initial };
            add_timed(g, r.name(), block, r.timing()?)
        },
    )
    .fields(&[
        req("rising", "1/s", "largest rate of rise (> 0)"),
        opt("falling", "1/s", "rising", "largest rate of fall (> 0)"),
        opt("initial", "", "the first input", "initial output"),
        MODE,
        RATE,
    ])
    .inputs(&["input"])
    .outputs(VALUE)
    .states(&["(the output)"])
    .example("rising = 2.0"),
];
