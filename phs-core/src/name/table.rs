//! [`NameTable`]: name → entry lookups without a copy of the names, shared by the graph (its
//! element names) and the compiled system (its states, inputs, signals, ...).
//!
//! One array of 64-bit slots, each an entry (a position in the owner's own list) and 32 bits of
//! its name's hash, probed linearly from the hash: a lookup or an insertion reads one cache line
//! (two at a line's end), where a table of control bytes beside its slots reads two. At 10⁶
//! names the table is far larger than the caches, so each insertion waits for memory once
//! instead of twice. Names are compared through the owner's list (each name is stored once),
//! only when the 32 hash bits agree; growing rehashes from the stored bits, never reading a
//! name. The hash is foldhash's, seeded per process, so crafted names cannot force collisions;
//! the table is at most three-quarters full, which keeps linear probes short.
//!
//! A batch of names ([`NameTable::insert_all`], [`NameTable::build`]) is placed in one loop over
//! hashes computed beforehand: with nothing else between two insertions the processor overlaps
//! their waits for memory, so filling a table of 10⁶ names costs about what a small one costs
//! per name, where one insertion at a time between other work waits once for each.

use std::hash::BuildHasher;

#[derive(Clone, Default)]
pub(crate) struct NameTable {
    /// `hash << 32 | (entry + 1)`; 0 is an empty slot. A power of two long, or empty.
    slots: Vec<u64>,
    len: usize,
    hasher: foldhash::fast::RandomState,
}

/// 32 bits of a name's hash: the probe starts at its low bits, and a slot is a candidate when
/// all 32 agree.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) struct NameHash(u32);

/// Where [`NameTable::find_or_slot`] stopped: the entry of an equal name, or the empty slot
/// where the name goes.
pub(crate) enum Probe {
    Found(u32),
    Vacant(usize),
}

/// What [`NameTable::place_all`] does on meeting a name already present.
#[derive(Clone, Copy, PartialEq, Eq)]
enum OnRepeat {
    Stop,
    Skip,
}

impl NameTable {
    /// A table with room for `n` names before it grows.
    pub fn with_capacity(n: usize) -> Self {
        let mut t = Self::default();
        if n > 0 {
            t.slots = vec![0; Self::slots_for(n)];
        }
        t
    }

    /// The table of entries `0..n` under the names `key(entry)`; of equal names the first
    /// entry is kept, as a linear scan would find it.
    pub fn build<'a>(n: usize, key: impl Fn(u32) -> &'a str) -> Self {
        let mut t = Self::with_capacity(n);
        let n = u32::try_from(n).expect("fewer than 2³² names");
        // hashed in one pass over the names (read in order), placed in another
        let hashes: Vec<NameHash> = (0..n).map(|e| t.hash(key(e))).collect();
        let _ = t.place_all(&hashes, |k| k as u32, |o, k| key(o) == key(k as u32), OnRepeat::Skip);
        t
    }

    pub fn len(&self) -> usize {
        self.len
    }

    /// The smallest power of two that holds `n` names at most three-quarters full.
    fn slots_for(n: usize) -> usize {
        (n.saturating_mul(4) / 3 + 1).next_power_of_two().max(8)
    }

    pub fn hash(&self, name: &str) -> NameHash {
        let h = self.hasher.hash_one(name);
        NameHash((h ^ (h >> 32)) as u32)
    }

    /// The entry whose name `is_name` accepts, among those with hash `h`.
    pub fn find(&self, h: NameHash, is_name: impl Fn(u32) -> bool) -> Option<u32> {
        if self.slots.is_empty() {
            return None;
        }
        match self.probe(h, is_name) {
            Probe::Found(e) => Some(e),
            Probe::Vacant(_) => None,
        }
    }

    /// The entry called `name`, its name read through `key`.
    pub fn get<'a>(&self, name: &str, key: impl Fn(u32) -> &'a str) -> Option<u32> {
        self.find(self.hash(name), |e| key(e) == name)
    }

    /// Like [`find`](Self::find), or the slot where a name of hash `h` goes (after making room
    /// for one more name), for [`insert_at`](Self::insert_at).
    pub fn find_or_slot(&mut self, h: NameHash, is_name: impl Fn(u32) -> bool) -> Probe {
        self.reserve(self.len + 1);
        self.probe(h, is_name)
    }

    /// Puts the names of a batch into the table: the `k`-th has hash `hashes[k]` and is entry
    /// `entry(k)`; `same_name(e, k)` tells whether entry `e` has the `k`-th's name. Stops at the
    /// first name already present (in the table before, or earlier in the batch) and returns
    /// its batch position and the entry that holds it, with the batch's names before it in the
    /// table (see [`retain`](Self::retain)).
    pub fn insert_all(
        &mut self,
        hashes: &[NameHash],
        entry: impl Fn(usize) -> u32,
        same_name: impl Fn(u32, usize) -> bool,
    ) -> Result<(), (usize, u32)> {
        self.place_all(hashes, entry, same_name, OnRepeat::Stop)
    }

    fn place_all(
        &mut self,
        hashes: &[NameHash],
        entry: impl Fn(usize) -> u32,
        same_name: impl Fn(u32, usize) -> bool,
        on_repeat: OnRepeat,
    ) -> Result<(), (usize, u32)> {
        self.reserve(self.len + hashes.len());
        for (k, &h) in hashes.iter().enumerate() {
            match self.probe(h, |e| same_name(e, k)) {
                Probe::Found(e) if on_repeat == OnRepeat::Stop => return Err((k, e)),
                Probe::Found(_) => {}
                Probe::Vacant(at) => self.insert_at(at, h, entry(k)),
            }
        }
        Ok(())
    }

    /// Keeps only the entries `keep` accepts (rebuilding the table from the stored hashes: the
    /// path of an error, which undoes a batch).
    pub fn retain(&mut self, keep: impl Fn(u32) -> bool) {
        let kept: Vec<u64> = self.slots.iter().copied().filter(|&s| s != 0 && keep(Self::entry_of(s))).collect();
        self.slots.fill(0);
        self.len = kept.len();
        self.place(kept);
    }

    /// Makes room for `n` names in all, growing at least twofold when it grows at all.
    fn reserve(&mut self, n: usize) {
        if n * 4 > self.slots.len() * 3 {
            let size = Self::slots_for(n).max(2 * self.slots.len());
            let old = std::mem::replace(&mut self.slots, vec![0; size]);
            self.place(old.into_iter().filter(|&s| s != 0));
        }
    }

    /// Puts `entry` with hash `h` into the empty slot `at` from [`find_or_slot`](Self::find_or_slot).
    pub fn insert_at(&mut self, at: usize, h: NameHash, entry: u32) {
        debug_assert_eq!(self.slots[at], 0);
        self.slots[at] = (u64::from(h.0) << 32) | (u64::from(entry) + 1);
        self.len += 1;
    }

    fn probe(&self, h: NameHash, is_name: impl Fn(u32) -> bool) -> Probe {
        let mask = self.slots.len() - 1;
        let mut i = h.0 as usize & mask;
        loop {
            let s = self.slots[i];
            if s == 0 {
                return Probe::Vacant(i);
            }
            if (s >> 32) as u32 == h.0 {
                let e = Self::entry_of(s);
                if is_name(e) {
                    return Probe::Found(e);
                }
            }
            i = (i + 1) & mask;
        }
    }

    fn entry_of(slot: u64) -> u32 {
        (slot & 0xffff_ffff) as u32 - 1
    }

    /// Places entries into empty slots from their stored hashes, never reading a name.
    fn place(&mut self, entries: impl IntoIterator<Item = u64>) {
        let mask = self.slots.len() - 1;
        for s in entries {
            let mut i = (s >> 32) as usize & mask;
            while self.slots[i] != 0 {
                i = (i + 1) & mask;
            }
            self.slots[i] = s;
        }
    }
}

impl std::fmt::Debug for NameTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NameTable({} names)", self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::{NameHash, NameTable, Probe};

    /// Every name is found after the table has grown many times, none twice, and names whose 32
    /// hash bits collide (forced here) are told apart by comparing the names themselves.
    #[test]
    fn finds_every_name_through_growth_and_collisions() {
        let names: Vec<String> = (0..5000).map(|i| format!("n{i}")).collect();
        for forced in [false, true] {
            let mut t = NameTable::default();
            let hash = |t: &NameTable, s: &str| if forced { NameHash(7) } else { t.hash(s) };
            let count = if forced { 300 } else { names.len() };
            for (k, name) in names[..count].iter().enumerate() {
                let h = hash(&t, name);
                match t.find_or_slot(h, |e| names[e as usize] == *name) {
                    Probe::Vacant(at) => t.insert_at(at, h, k as u32),
                    Probe::Found(_) => panic!("{name} found before it was added"),
                }
            }
            assert_eq!(t.len(), count);
            for (k, name) in names[..count].iter().enumerate() {
                let h = hash(&t, name);
                assert_eq!(t.find(h, |e| names[e as usize] == *name), Some(k as u32), "{name}");
                assert!(
                    matches!(t.find_or_slot(h, |e| names[e as usize] == *name), Probe::Found(e) if e as usize == k)
                );
            }
            assert_eq!(t.find(hash(&t, "absent"), |e| names[e as usize] == "absent"), None);
            assert!(t.slots.len().is_power_of_two() && t.len() * 4 <= t.slots.len() * 3);
        }
        assert_eq!(NameTable::default().find(NameHash(0), |_| true), None);
    }

    /// A built table finds every name at its first entry, skips repeats, and finds nothing
    /// that is not in the list; an empty one finds nothing.
    #[test]
    fn build_keeps_the_first_of_equal_names() {
        let names = ["a", "b", "a", "c", "b", ""];
        let t = NameTable::build(names.len(), |e| names[e as usize]);
        assert_eq!(t.len(), 4);
        for (name, first) in [("a", 0), ("b", 1), ("c", 3), ("", 5)] {
            assert_eq!(t.get(name, |e| names[e as usize]), Some(first), "{name}");
        }
        assert_eq!(t.get("d", |e| names[e as usize]), None);
        assert_eq!(NameTable::build(0, |_| "").get("a", |_| "a"), None);
    }

    /// A batch stops at its first repeated name, reporting it and the entry that holds it.
    #[test]
    fn insert_all_stops_at_a_repeat() {
        let names = ["x", "y", "z", "y", "w"];
        let mut t = NameTable::default();
        let hashes: Vec<NameHash> = names.iter().map(|n| t.hash(n)).collect();
        let same = |e: u32, k: usize| names[e as usize] == names[k];
        assert_eq!(t.insert_all(&hashes, |k| k as u32, same), Err((3, 1)));
        assert_eq!(t.len(), 3);
        t.retain(|e| e < 1);
        assert_eq!(t.len(), 1);
        assert_eq!(t.get("x", |e| names[e as usize]), Some(0));
        assert_eq!(t.get("y", |e| names[e as usize]), None);
    }
}
