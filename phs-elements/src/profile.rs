//! Time functions for sources and references: constant, step, ramp, sine, minimum-jerk move,
//! half-sine pulse, piecewise-linear table. Their kinds and fields, with defaults, are declared
//! once in [`PROFILE_KINDS`](crate::profile_schema::PROFILE_KINDS); serde and model files read
//! profiles through it.

use phs_core::{ParameterViolation, TimeFunction};

/// A source profile `u(t)`. Serialized as `{ "kind": "ramp", "start": …, … }`; deserialized
/// through [`Profile::from_fields`] (left-out fields take the defaults of
/// [`PROFILE_KINDS`](crate::profile_schema::PROFILE_KINDS)).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Profile {
    /// `u = value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// `u = before` for `t < time`, `after` from then on.
    Step {
        /// Switching time (s).
        time: f64,
        /// Value before.
        before: f64,
        /// Value after.
        after: f64,
    },
    /// `u = initial` until `start`, then growing with `slope` per second.
    Ramp {
        /// Start time (s).
        start: f64,
        /// Slope (units/s).
        slope: f64,
        /// Value before the start.
        initial: f64,
    },
    /// `u = offset + amplitude · sin(2π frequency t + phase)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency (Hz).
        frequency: f64,
        /// Phase (rad).
        phase: f64,
        /// Offset.
        offset: f64,
    },
    /// Minimum-jerk move from `from` to `to` between `start` and `start + duration`:
    /// `from + (to − from)(10τ³ − 15τ⁴ + 6τ⁵)`, `τ = (t − start)/duration`, held after.
    MinimumJerk {
        /// Start time (s).
        start: f64,
        /// Duration (s), > 0.
        duration: f64,
        /// Start value.
        from: f64,
        /// End value.
        to: f64,
    },
    /// A half-sine pulse (an impact or a push): `amplitude · sin(π (t − start)/duration)` for
    /// `start ≤ t ≤ start + duration`, zero elsewhere. Continuous, with kinks at both ends; its
    /// integral is `2 · amplitude · duration / π`.
    HalfSine {
        /// Start time (s).
        start: f64,
        /// Duration (s), > 0.
        duration: f64,
        /// Peak value (signed).
        amplitude: f64,
    },
    /// Linear interpolation through `(t, u)` points sorted by time, held constant outside.
    PiecewiseLinear {
        /// The table.
        points: Vec<(f64, f64)>,
    },
}

impl Profile {
    /// A constant.
    pub fn constant(value: f64) -> Self {
        Profile::Constant { value }
    }
    /// A step from 0 to `after` at `time`.
    pub fn step(time: f64, after: f64) -> Self {
        Profile::Step { time, before: 0.0, after }
    }
    /// A sine `amplitude · sin(2π f t)`.
    pub fn sine(amplitude: f64, frequency: f64) -> Self {
        Profile::Sine { amplitude, frequency, phase: 0.0, offset: 0.0 }
    }
    /// A minimum-jerk move from `from` to `to` over `[0, duration]`.
    pub fn minimum_jerk(from: f64, to: f64, duration: f64) -> Self {
        Profile::MinimumJerk { start: 0.0, duration, from, to }
    }
    /// A half-sine pulse of `amplitude` from `start` lasting `duration`.
    pub fn half_sine(start: f64, duration: f64, amplitude: f64) -> Self {
        Profile::HalfSine { start, duration, amplitude }
    }
    /// First and second time derivatives `(u̇, ü)` where they exist (0 at steps and kinks).
    pub fn derivatives(&self, t: f64) -> (f64, f64) {
        match *self {
            Profile::Constant { .. } | Profile::Step { .. } => (0.0, 0.0),
            Profile::Ramp { start, slope, .. } => (if t >= start { slope } else { 0.0 }, 0.0),
            Profile::Sine { amplitude, frequency, phase, .. } => {
                let w = 2.0 * std::f64::consts::PI * frequency;
                (amplitude * w * (w * t + phase).cos(), -amplitude * w * w * (w * t + phase).sin())
            }
            Profile::MinimumJerk { start, duration, from, to } => {
                let tau = (t - start) / duration;
                if !(0.0..=1.0).contains(&tau) {
                    return (0.0, 0.0);
                }
                let d = to - from;
                let v = d * (30.0 * tau.powi(2) - 60.0 * tau.powi(3) + 30.0 * tau.powi(4)) / duration;
                let a = d * (60.0 * tau - 180.0 * tau.powi(2) + 120.0 * tau.powi(3)) / (duration * duration);
                (v, a)
            }
            Profile::HalfSine { start, duration, amplitude } => {
                let tau = (t - start) / duration;
                if !(0.0..=1.0).contains(&tau) {
                    return (0.0, 0.0);
                }
                let w = std::f64::consts::PI / duration;
                (amplitude * w * (w * (t - start)).cos(), -amplitude * w * w * (w * (t - start)).sin())
            }
            Profile::PiecewiseLinear { ref points } => {
                let k = points.windows(2).position(|w| t >= w[0].0 && t < w[1].0);
                match k {
                    Some(k) => {
                        let (a, b) = (points[k], points[k + 1]);
                        ((b.1 - a.1) / (b.0 - a.0), 0.0)
                    }
                    None => (0.0, 0.0),
                }
            }
        }
    }
}

impl TimeFunction for Profile {
    fn value(&self, t: f64) -> f64 {
        match *self {
            Profile::Constant { value } => value,
            Profile::Step { time, before, after } => {
                if t < time {
                    before
                } else {
                    after
                }
            }
            Profile::Ramp { start, slope, initial } => initial + slope * (t - start).max(0.0),
            Profile::Sine { amplitude, frequency, phase, offset } => {
                offset + amplitude * (2.0 * std::f64::consts::PI * frequency * t + phase).sin()
            }
            Profile::MinimumJerk { start, duration, from, to } => {
                let tau = ((t - start) / duration).clamp(0.0, 1.0);
                from + (to - from) * tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau)
            }
            Profile::HalfSine { start, duration, amplitude } => {
                let tau = (t - start) / duration;
                if (0.0..=1.0).contains(&tau) { amplitude * (std::f64::consts::PI * tau).sin() } else { 0.0 }
            }
            Profile::PiecewiseLinear { ref points } => {
                let Some(first) = points.first() else { return 0.0 };
                if t <= first.0 {
                    return first.1;
                }
                for w in points.windows(2) {
                    if t < w[1].0 {
                        let s = (t - w[0].0) / (w[1].0 - w[0].0);
                        return w[0].1 + s * (w[1].1 - w[0].1);
                    }
                }
                points[points.len() - 1].1
            }
        }
    }

    fn source(&self) -> Option<String> {
        use phs_core::rust_literal as l;
        Some(match *self {
            Profile::Constant { value } => l(value),
            Profile::Step { time, before, after } => {
                format!("if t < {} {{ {} }} else {{ {} }}", l(time), l(before), l(after))
            }
            Profile::Ramp { start, slope, initial } => {
                format!("{} + {} * (t - {}).max(0.0)", l(initial), l(slope), l(start))
            }
            Profile::Sine { amplitude, frequency, phase, offset } => format!(
                "{} + {} * (2.0 * core::f64::consts::PI * {} * t + {}).sin()",
                l(offset),
                l(amplitude),
                l(frequency),
                l(phase)
            ),
            Profile::MinimumJerk { start, duration, from, to } => format!(
                "{{ let tau = ((t - {}) / {}).clamp(0.0, 1.0); {} + ({} - {}) * tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau) }}",
                l(start),
                l(duration),
                l(from),
                l(to),
                l(from)
            ),
            Profile::HalfSine { start, duration, amplitude } => format!(
                "{{ let tau = (t - {}) / {}; if (0.0..=1.0).contains(&tau) {{ {} * (core::f64::consts::PI * tau).sin() }} else {{ 0.0 }} }}",
                l(start),
                l(duration),
                l(amplitude)
            ),
            Profile::PiecewiseLinear { ref points } => {
                let Some(first) = points.first() else { return Some("0.0".into()) };
                // the table's segments in order, as `value` walks them
                let mut out = format!("if t <= {} {{ {} }}", l(first.0), l(first.1));
                for w in points.windows(2) {
                    let ((t0, u0), (t1, u1)) = (w[0], w[1]);
                    out.push_str(&format!(
                        " else if t < {} {{ {} + (t - {}) / ({} - {}) * ({} - {}) }}",
                        l(t1),
                        l(u0),
                        l(t0),
                        l(t1),
                        l(t0),
                        l(u1),
                        l(u0)
                    ));
                }
                out.push_str(&format!(" else {{ {} }}", l(points[points.len() - 1].1)));
                out
            }
        })
    }

    fn validate(&self) -> Result<(), ParameterViolation> {
        let f = ParameterViolation::finite;
        match *self {
            Profile::Constant { value } => f("value", value),
            Profile::Step { time, before, after } => {
                f("time [s]", time).and(f("before", before)).and(f("after", after))
            }
            Profile::Ramp { start, slope, initial } => {
                f("start [s]", start).and(f("slope", slope)).and(f("initial", initial))
            }
            Profile::Sine { amplitude, frequency, phase, offset } => f("amplitude", amplitude)
                .and(f("frequency [Hz]", frequency))
                .and(f("phase [rad]", phase))
                .and(f("offset", offset)),
            Profile::MinimumJerk { start, duration, from, to } => f("start [s]", start)
                .and(ParameterViolation::positive("duration [s]", duration))
                .and(f("from", from))
                .and(f("to", to)),
            Profile::HalfSine { start, duration, amplitude } => f("start [s]", start)
                .and(ParameterViolation::positive("duration [s]", duration))
                .and(f("amplitude", amplitude)),
            Profile::PiecewiseLinear { ref points } => {
                if points.is_empty() {
                    return Err(ParameterViolation::new("points", 0.0, "the table needs at least one point"));
                }
                for (k, &(t, u)) in points.iter().enumerate() {
                    f(&format!("points[{k}].t"), t)?;
                    f(&format!("points[{k}].u"), u)?;
                    if k > 0 && t <= points[k - 1].0 {
                        return Err(ParameterViolation::new(
                            &format!("points[{k}].t"),
                            t,
                            "times must be strictly increasing",
                        ));
                    }
                }
                Ok(())
            }
        }
    }
}
