//! Sums over every state or element of a large model, formed in four lanes.
//!
//! One running total is a chain of additions, each waiting for the last: at 10⁵ states and
//! more the step's energy sums cost more for that chain than for their arithmetic. Four lanes
//! (term `i` into lane `i mod 4`, then `(l₀ + l₁) + (l₂ + l₃)`) break the chain and, as a
//! side effect, bound the rounding error by about `n/4` terms instead of `n`. Below
//! [`LANES_FROM`] terms a sum is formed in order, one term after another, so that the energies
//! of small models are the very numbers a plain loop gives.

/// Sums of fewer terms than this are formed in order.
pub(crate) const LANES_FROM: usize = 16;

/// `[Σ t₀(i), …, Σ t_{N−1}(i)]` over `i < n`, for `term(i) = [t₀(i), …]`, each from `start`.
#[inline(always)]
pub(crate) fn sum_n<const N: usize>(n: usize, start: f64, mut term: impl FnMut(usize) -> [f64; N]) -> [f64; N] {
    if n < LANES_FROM {
        let mut acc = [start; N];
        for i in 0..n {
            let t = term(i);
            for j in 0..N {
                acc[j] += t[j];
            }
        }
        return acc;
    }
    let mut lanes = [[start; N]; 4];
    let mut i = 0;
    while i + 4 <= n {
        for (l, lane) in lanes.iter_mut().enumerate() {
            let t = term(i + l);
            for j in 0..N {
                lane[j] += t[j];
            }
        }
        i += 4;
    }
    for (l, lane) in lanes.iter_mut().enumerate().take(n - i) {
        let t = term(i + l);
        for j in 0..N {
            lane[j] += t[j];
        }
    }
    std::array::from_fn(|j| (lanes[0][j] + lanes[1][j]) + (lanes[2][j] + lanes[3][j]))
}

/// `(Σ a(i), Σ b(i))` over `i < n`, for `term(i) = (a(i), b(i))`, each from `start`.
#[inline(always)]
pub(crate) fn sum2(n: usize, start: f64, mut term: impl FnMut(usize) -> (f64, f64)) -> (f64, f64) {
    let [a, b] = sum_n(n, start, |i| {
        let (a, b) = term(i);
        [a, b]
    });
    (a, b)
}

/// `Σ term(i)` over `i < n`, from `start` (see [`sum2`]).
#[inline(always)]
pub(crate) fn sum(n: usize, start: f64, mut term: impl FnMut(usize) -> f64) -> f64 {
    sum2(n, start, |i| (term(i), 0.0)).0
}

#[cfg(test)]
mod tests {
    use super::{LANES_FROM, sum, sum2};

    /// Small sums are the plain loop's, bit for bit; large ones are within the plain loop's
    /// rounding of the exact value (here: of a sum whose exact value is known).
    #[test]
    fn small_sums_in_order_and_large_ones_in_lanes() {
        let terms: Vec<f64> = (0..1000).map(|i| 0.1 * (i as f64).sin() + 1e-3 * i as f64).collect();
        for n in 0..LANES_FROM {
            let plain = terms[..n].iter().fold(0.0, |a, b| a + b);
            assert_eq!(sum(n, 0.0, |i| terms[i]).to_bits(), plain.to_bits(), "n = {n}");
        }
        // −0.0 stays −0.0 (as `Iterator::sum` starts), in lanes too
        assert!(sum(0, -0.0, |_| 0.0).is_sign_negative());
        assert!(sum(40, -0.0, |_| -0.0).is_sign_negative());
        // 0.1·k for k < n, exactly 0.05 n (n − 1) up to the terms' own rounding
        for n in [LANES_FROM, 17, 18, 19, 1000, 100_003] {
            let (a, b) = sum2(n, 0.0, |i| (0.1 * i as f64, 1.0));
            let exact = 0.05 * n as f64 * (n - 1) as f64;
            assert!((a - exact).abs() <= 1e-15 * n as f64 * exact, "n = {n}: {a} against {exact}");
            assert_eq!(b, n as f64);
        }
    }
}
