//! Axis ranges, tick positions and tick labels.
//!
//! The rules that keep a figure honest and legible:
//! * a range never shrinks below a hundredth of the values' magnitude, so a conserved energy
//!   (6 J, constant to round-off) is drawn as the flat line it is, not as noise on an offset axis
//!   whose ticks all read 6.000;
//! * ticks sit on 1, 2, 2.5 and 5 times a power of ten, and there are at least two per axis;
//! * labels carry the decimals the step needs and no more, are all different, zero is written
//!   `0`, never `-0`, and a negative value has a true minus sign (U+2212), as the axis labels do.

/// A value range with its ticks and their labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The low end of the drawn range.
    pub lo: f64,
    /// The high end of the drawn range.
    pub hi: f64,
    /// Tick positions, increasing, inside `[lo, hi]`.
    pub ticks: Vec<f64>,
    /// One label per tick.
    pub labels: Vec<String>,
}

/// The range drawn for values between `lo` and `hi` (the finite extremes of the data): widened
/// to at least a hundredth of the magnitude (or to ±0.5 around zero), then padded by 5 % each
/// side.
pub fn data_range(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    let magnitude = lo.abs().max(hi.abs());
    let min_span = if magnitude > 0.0 { 1e-2 * magnitude } else { 1.0 };
    let (lo, hi) = if hi - lo < min_span {
        let c = 0.5 * (lo + hi);
        (c - 0.5 * min_span, c + 0.5 * min_span)
    } else {
        (lo, hi)
    };
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Ticks for `[lo, hi]`, about `target` of them (at least two), with their labels.
pub fn axis(lo: f64, hi: f64, target: usize) -> Axis {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && hi > lo { (lo, hi) } else { (0.0, 1.0) };
    let mut step = nice_step((hi - lo) / target.max(2) as f64);
    let mut ticks = ticks_of(lo, hi, step);
    while ticks.len() < 2 {
        step = nice_step(step / 2.1);
        ticks = ticks_of(lo, hi, step);
    }
    let labels = labels(&ticks, step);
    Axis { lo, hi, ticks, labels }
}

/// The smallest of 1, 2, 2.5, 5 and 10 times a power of ten that is at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    let m = [1.0, 2.0, 2.5, 5.0, 10.0].into_iter().find(|&m| r <= m * (1.0 + 1e-9)).unwrap_or(10.0);
    m * mag
}

fn ticks_of(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last.max(first - 1)).take(100).map(|k| snap(k as f64 * step, step)).collect()
}

/// `k·step` with the round-off of the product removed (0.1·3 is 0.30000000000000004).
fn snap(v: f64, step: f64) -> f64 {
    if v.abs() < 1e-9 * step {
        return 0.0;
    }
    let d = decimals(step) as i32;
    let s = 10f64.powi(d);
    let r = (v * s).round() / s;
    if r == 0.0 { 0.0 } else { r }
}

/// Decimals that write every multiple of `step` exactly (2.5 needs one, 0.25 two).
fn decimals(step: f64) -> usize {
    (0..=15)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() <= 1e-6 * s.abs().max(1.0)
        })
        .unwrap_or(15)
}

fn labels(ticks: &[f64], step: f64) -> Vec<String> {
    let magnitude = ticks.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    let scientific = magnitude >= 1e6 || step < 1e-4;
    let mut precision = if scientific { 0 } else { decimals(step) };
    loop {
        let out: Vec<String> = ticks.iter().map(|&t| label(t, precision, scientific)).collect();
        let distinct = out.iter().collect::<std::collections::BTreeSet<_>>().len() == out.len();
        if distinct || precision >= 15 {
            return out;
        }
        precision += 1;
    }
}

fn label(t: f64, precision: usize, scientific: bool) -> String {
    if t == 0.0 {
        return "0".into();
    }
    let s = if scientific { format!("{t:.precision$e}") } else { format!("{t:.precision$}") };
    // a value that rounds to zero at this precision is zero, without a sign
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        "0".into()
    } else {
        s.replace('-', "\u{2212}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_is_a_flat_line_with_distinct_ticks() {
        let (lo, hi) = data_range(6.0, 6.0 + 1e-12);
        let a = axis(lo, hi, 5);
        assert!(a.ticks.len() >= 2, "{a:?}");
        let set: std::collections::BTreeSet<_> = a.labels.iter().collect();
        assert_eq!(set.len(), a.labels.len(), "{a:?}");
        assert!(hi - lo >= 6e-2 * 0.99, "{lo} {hi}");
    }

    #[test]
    fn zero_is_unsigned_and_steps_are_nice() {
        let a = axis(-1.05, 1.05, 5);
        assert_eq!(a.labels, ["\u{2212}1.0", "\u{2212}0.5", "0", "0.5", "1.0"]);
        let a = axis(-0.3, 0.7, 4);
        assert!(a.labels.iter().all(|l| !l.starts_with('-') && l != "\u{2212}0"), "{a:?}");
        assert_eq!(axis(0.0, 100.0, 5).labels, ["0", "20", "40", "60", "80", "100"]);
        assert_eq!(axis(0.0, 0.0001, 3).labels[1], "5e\u{2212}5");
        assert_eq!(axis(0.0, 1.0, 4).labels, ["0", "0.25", "0.50", "0.75", "1.00"]);
    }

    #[test]
    fn all_zero_data_gets_a_unit_range() {
        let (lo, hi) = data_range(0.0, 0.0);
        assert!((lo + 0.55).abs() < 1e-12 && (hi - 0.55).abs() < 1e-12);
    }
}
