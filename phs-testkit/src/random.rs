//! A small deterministic generator for tests that sample many points (the same seed gives the
//! same points on every machine and every run: no test depends on chance).

/// Marsaglia's xorshift64: `x ^= x << 13; x ^= x >> 7; x ^= x << 17`.
#[derive(Debug, Clone)]
pub struct Xorshift(u64);

impl Xorshift {
    /// A generator from a non-zero `seed` (zero would stay zero; it is replaced by a constant).
    pub fn new(seed: u64) -> Self {
        Self(if seed == 0 { 0x9E37_79B9_7F4A_7C15 } else { seed })
    }

    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// A number uniform in `[lo, hi)` (53 random bits).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The seed of the property tests (`proptest`): fixed, so that the README's test command runs
/// the same cases every time, unless `PROPTEST_RNG_SEED` names another (a u64) to explore with.
/// A failure prints the seed's cases' minimal input; the test file then gets it as a named test.
pub fn property_seed() -> u64 {
    std::env::var("PROPTEST_RNG_SEED").ok().and_then(|s| s.trim().parse().ok()).unwrap_or(0x0050_4853_2026)
}

/// The number of cases of a property test: `default`, unless `PROPTEST_CASES` asks for more
/// (or fewer) to explore with.
pub fn property_cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|s| s.trim().parse().ok()).unwrap_or(default)
}

#[cfg(test)]
mod tests {
    use super::Xorshift;

    #[test]
    fn uniform_numbers_stay_in_their_interval_and_spread_over_it() {
        let mut r = Xorshift::new(1);
        let v: Vec<f64> = (0..10_000).map(|_| r.uniform(-2.0, 3.0)).collect();
        assert!(v.iter().all(|x| (-2.0..3.0).contains(x)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean - 0.5).abs() < 0.05, "mean {mean}");
        assert_eq!(Xorshift::new(7).next_u64(), Xorshift::new(7).next_u64());
    }
}
