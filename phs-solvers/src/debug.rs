//! `Debug` output that stays short for large runs: a trace of 10⁷ rows, a ledger of 10⁶
//! elements or a final state of 2·10⁶ values print a few entries and a count, so that an
//! `unwrap()` on a failed simulation reports the error, not megabytes of numbers.

use std::fmt;

/// At most this many entries of a list are printed.
pub(crate) const SHOWN: usize = 8;

/// A slice printed as its first [`SHOWN`] entries and the count of the rest.
pub(crate) struct Abbrev<'a, T>(pub &'a [T]);

impl<T: fmt::Debug> fmt::Debug for Abbrev<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut l = f.debug_list();
        l.entries(self.0.iter().take(SHOWN));
        if self.0.len() > SHOWN {
            l.entry(&format_args!("… {} more", self.0.len() - SHOWN));
        }
        l.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::Abbrev;

    #[test]
    fn long_lists_are_cut_with_a_count() {
        let v: Vec<u32> = (0..20).collect();
        assert_eq!(format!("{:?}", Abbrev(&v)), "[0, 1, 2, 3, 4, 5, 6, 7, … 12 more]");
        assert_eq!(format!("{:?}", Abbrev(&v[..3])), "[0, 1, 2]");
    }
}
