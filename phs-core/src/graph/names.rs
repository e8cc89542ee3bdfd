//! The name → node table of a [`BondGraph`](super::BondGraph).
//!
//! One array of 64-bit slots, each a node's index and 32 bits of its name's hash, probed
//! linearly from the hash: a lookup or an insertion reads one cache line (two at a line's end),
//! where a table of control bytes beside its slots reads two. At 10⁶ elements the table is far
//! larger than the caches, so each insertion waits for memory once instead of twice. Names are
//! compared through the nodes' own names (each name is stored once, in its node), only when
//! the 32 hash bits agree; growing rehashes from the stored bits, never reading a name. The
//! hash is foldhash's, seeded per process, so crafted names cannot force collisions; the table
//! is at most three-quarters full, which keeps linear probes short.
//!
//! A batch of names ([`BondGraph::add_all`](super::BondGraph::add_all)) is placed in one loop
//! over hashes computed beforehand ([`NodeNames::insert_all`]): with nothing else between two
//! insertions the processor overlaps their waits for memory, so a 10⁶-element chain builds at
//! about the per-element cost of a small one, where one [`add`](super::BondGraph::add) per
//! element waits once for each.

use std::hash::BuildHasher;

use petgraph::stable_graph::NodeIndex;

#[derive(Clone, Default)]
pub(super) struct NodeNames {
    /// `hash << 32 | (node + 1)`; 0 is an empty slot. A power of two long, or empty.
    slots: Vec<u64>,
    len: usize,
    hasher: foldhash::fast::RandomState,
}

/// 32 bits of a name's hash: the probe starts at its low bits, and a slot is a candidate when
/// all 32 agree.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) struct NameHash(u32);

/// Where [`NodeNames::find_or_slot`] stopped: the node of an equal name, or the empty slot
/// where the name goes.
pub(super) enum Probe {
    Found(NodeIndex),
    Vacant(usize),
}

impl NodeNames {
    /// A table with room for `n` names before it grows.
    pub fn with_capacity(n: usize) -> Self {
        let mut t = Self::default();
        if n > 0 {
            t.slots = vec![0; Self::slots_for(n)];
        }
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

    /// The node whose name `is_name` accepts, among those with hash `h`.
    pub fn find(&self, h: NameHash, is_name: impl Fn(NodeIndex) -> bool) -> Option<NodeIndex> {
        if self.slots.is_empty() {
            return None;
        }
        match self.probe(h, is_name) {
            Probe::Found(n) => Some(n),
            Probe::Vacant(_) => None,
        }
    }

    /// Like [`find`](Self::find), or the slot where a name of hash `h` goes (after making room
    /// for one more name), for [`insert_at`](Self::insert_at).
    pub fn find_or_slot(&mut self, h: NameHash, is_name: impl Fn(NodeIndex) -> bool) -> Probe {
        self.reserve(self.len + 1);
        self.probe(h, is_name)
    }

    /// Puts the names of a batch into the table: the `k`-th has hash `hashes[k]` and is node
    /// `node(k)`; `same_name(n, k)` tells whether node `n` has the `k`-th's name. Stops at the
    /// first name already present (in the table before, or earlier in the batch) and returns
    /// its batch position and the node that holds it, with the batch's names before it in the
    /// table (see [`retain`](Self::retain)).
    ///
    /// Why a batch: at 10⁶ names the table is far larger than the caches and each insertion
    /// waits for memory. Placed one by one between other work ([`BondGraph::add`](super::BondGraph::add))
    /// those waits add up; in this loop, with the hashes computed beforehand, nothing else
    /// intervenes, so the processor overlaps the waits of several insertions.
    pub fn insert_all(
        &mut self,
        hashes: &[NameHash],
        node: impl Fn(usize) -> NodeIndex,
        same_name: impl Fn(NodeIndex, usize) -> bool,
    ) -> Result<(), (usize, NodeIndex)> {
        self.reserve(self.len + hashes.len());
        for (k, &h) in hashes.iter().enumerate() {
            match self.probe(h, |n| same_name(n, k)) {
                Probe::Found(n) => return Err((k, n)),
                Probe::Vacant(at) => self.insert_at(at, h, node(k)),
            }
        }
        Ok(())
    }

    /// Keeps only the nodes `keep` accepts (rebuilding the table from the stored hashes: the
    /// path of an error, which undoes a batch).
    pub fn retain(&mut self, keep: impl Fn(NodeIndex) -> bool) {
        let kept: Vec<u64> = self.slots.iter().copied().filter(|&s| s != 0 && keep(Self::node_of(s))).collect();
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

    /// Puts `node` with hash `h` into the empty slot `at` from [`find_or_slot`](Self::find_or_slot).
    pub fn insert_at(&mut self, at: usize, h: NameHash, node: NodeIndex) {
        debug_assert_eq!(self.slots[at], 0);
        self.slots[at] = Self::slot(h, node);
        self.len += 1;
    }

    fn slot(h: NameHash, node: NodeIndex) -> u64 {
        (u64::from(h.0) << 32) | (node.index() as u64 + 1)
    }

    fn probe(&self, h: NameHash, is_name: impl Fn(NodeIndex) -> bool) -> Probe {
        let mask = self.slots.len() - 1;
        let mut i = h.0 as usize & mask;
        loop {
            let s = self.slots[i];
            if s == 0 {
                return Probe::Vacant(i);
            }
            if (s >> 32) as u32 == h.0 {
                let node = Self::node_of(s);
                if is_name(node) {
                    return Probe::Found(node);
                }
            }
            i = (i + 1) & mask;
        }
    }

    fn node_of(slot: u64) -> NodeIndex {
        NodeIndex::new((slot & 0xffff_ffff) as usize - 1)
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

impl std::fmt::Debug for NodeNames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NodeNames({} names)", self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::{NodeNames, Probe};
    use petgraph::stable_graph::NodeIndex;

    /// Every name is found after the table has grown many times, none twice, and names whose 32
    /// hash bits collide (forced here) are told apart by comparing the names themselves.
    #[test]
    fn finds_every_name_through_growth_and_collisions() {
        let names: Vec<String> = (0..5000).map(|i| format!("n{i}")).collect();
        for forced in [false, true] {
            let mut t = NodeNames::default();
            let hash = |t: &NodeNames, s: &str| if forced { super::NameHash(7) } else { t.hash(s) };
            let count = if forced { 300 } else { names.len() };
            for (k, name) in names[..count].iter().enumerate() {
                let h = hash(&t, name);
                match t.find_or_slot(h, |n| names[n.index()] == *name) {
                    Probe::Vacant(at) => t.insert_at(at, h, NodeIndex::new(k)),
                    Probe::Found(_) => panic!("{name} found before it was added"),
                }
            }
            assert_eq!(t.len(), count);
            for (k, name) in names[..count].iter().enumerate() {
                let h = hash(&t, name);
                assert_eq!(t.find(h, |n| names[n.index()] == *name), Some(NodeIndex::new(k)), "{name}");
                assert!(matches!(t.find_or_slot(h, |n| names[n.index()] == *name), Probe::Found(n) if n.index() == k));
            }
            assert_eq!(t.find(hash(&t, "absent"), |n| names[n.index()] == "absent"), None);
            assert!(t.slots.len().is_power_of_two() && t.len() * 4 <= t.slots.len() * 3);
        }
        assert_eq!(NodeNames::default().find(super::NameHash(0), |_| true), None);
    }
}
