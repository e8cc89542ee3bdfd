//! [`FieldMap`]: an element's fields, a short list sorted by key.

use phs_core::Name;

use super::Value;

/// An element's fields (`mass = 1.0`, `value = { … }`) by key, in key order.
///
/// Most elements have one to three fields, so they are kept as one sorted list, found by
/// binary search: one small allocation per element where a search tree takes a node of room
/// for eleven (about 600 bytes per element in a large model file).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldMap<V = Value> {
    entries: Vec<(Name, V)>,
}

impl<V> Default for FieldMap<V> {
    fn default() -> Self {
        Self { entries: Vec::new() }
    }
}

impl<V> FieldMap<V> {
    /// No fields.
    pub fn new() -> Self {
        Self::default()
    }

    fn position(&self, key: &str) -> Result<usize, usize> {
        self.entries.binary_search_by(|(k, _)| k.as_str().cmp(key))
    }

    /// The value of `key`.
    pub fn get(&self, key: &str) -> Option<&V> {
        let i = self.position(key).ok()?;
        self.entries.get(i).map(|(_, v)| v)
    }

    /// Whether `key` is set.
    pub fn contains_key(&self, key: &str) -> bool {
        self.position(key).is_ok()
    }

    /// Sets `key`, returning the value it replaces.
    pub fn insert(&mut self, key: Name, value: V) -> Option<V> {
        match self.position(&key) {
            Ok(i) => self.entries.get_mut(i).map(|(_, v)| std::mem::replace(v, value)),
            Err(i) => {
                self.entries.insert(i, (key, value));
                None
            }
        }
    }

    /// The keys, in order.
    pub fn keys(&self) -> impl Iterator<Item = &Name> {
        self.entries.iter().map(|(k, _)| k)
    }

    /// The fields, in key order.
    pub fn iter(&self) -> impl Iterator<Item = (&Name, &V)> {
        self.into_iter()
    }

    /// How many fields there are.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// Collects fields; a key given twice keeps its last value (as inserting one after another
/// would).
impl<V> FromIterator<(Name, V)> for FieldMap<V> {
    fn from_iter<I: IntoIterator<Item = (Name, V)>>(iter: I) -> Self {
        let mut entries: Vec<(Name, V)> = iter.into_iter().collect();
        // stable: of equal keys the last one given is last, and is the one kept
        entries.sort_by(|a, b| a.0.as_str().cmp(b.0.as_str()));
        let mut kept: Vec<(Name, V)> = Vec::with_capacity(entries.len());
        for e in entries {
            match kept.last_mut() {
                Some(last) if last.0 == e.0 => *last = e,
                _ => kept.push(e),
            }
        }
        Self { entries: kept }
    }
}

impl<'a, V> IntoIterator for &'a FieldMap<V> {
    type Item = (&'a Name, &'a V);
    type IntoIter = std::iter::Map<std::slice::Iter<'a, (Name, V)>, fn(&'a (Name, V)) -> (&'a Name, &'a V)>;

    fn into_iter(self) -> Self::IntoIter {
        self.entries.iter().map(|(k, v)| (k, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorted_by_key_and_the_last_of_a_repeated_key_kept() {
        let mut m: FieldMap<i32> =
            [("b", 1), ("a", 2), ("c", 3), ("a", 4)].into_iter().map(|(k, v)| (Name::new(k), v)).collect();
        assert_eq!(m.keys().map(|k| k.as_str()).collect::<Vec<_>>(), ["a", "b", "c"]);
        assert_eq!((m.get("a"), m.get("z"), m.len()), (Some(&4), None, 3));
        assert_eq!(m.insert(Name::new("b"), 5), Some(1));
        assert_eq!(m.insert(Name::new("ab"), 6), None);
        let all: Vec<(&str, i32)> = (&m).into_iter().map(|(k, v)| (k.as_str(), *v)).collect();
        assert_eq!(all, [("a", 4), ("ab", 6), ("b", 5), ("c", 3)]);
        assert!(m.contains_key("ab") && !m.contains_key("d") && !m.is_empty());
        assert!(FieldMap::<i32>::new().is_empty());
    }
}
