//! [`Name`]: the names of elements, states, inputs and signals.
//!
//! A model of 10⁶ elements holds several million names: one per element in the graph, and in
//! the compiled system one per state, input, signal and element. As `String`s each is a heap
//! allocation, made while compiling and freed with the system; at that size those allocations
//! and their frees, scattered over gigabytes, cost more than the compiler's own work. A `Name`
//! of up to 23 bytes (`mass41592.p`, `ctrl.tank.s`) is stored inline, in the 24 bytes a
//! `String` takes; a longer one is shared (reference-counted), so copying any name never
//! allocates. Names are immutable.

use std::borrow::Borrow;
use std::fmt;
use std::ops::Deref;

use smol_str::SmolStr;

pub(crate) mod table;

/// An immutable name, stored inline up to 23 bytes and shared beyond (see the module docs).
/// It reads as a `&str` (through `Deref`) and compares equal to the strings it spells.
///
/// ```
/// use phs_core::Name;
/// let n = Name::new("mass.p");
/// assert_eq!(n, "mass.p");
/// assert_eq!(n.len(), 6);
/// assert_eq!(format!("{n}"), "mass.p");
/// assert_eq!(Name::join("ctrl", "tank"), "ctrl.tank");
/// ```
#[derive(Clone, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Name(SmolStr);

impl Name {
    /// The name spelt by `s`.
    pub fn new(s: impl AsRef<str>) -> Self {
        Self(SmolStr::new(s))
    }

    /// `prefix.suffix`, built in place (no temporary string when it fits inline).
    pub fn join(prefix: &str, suffix: &str) -> Self {
        Self::concat(&[prefix, ".", suffix])
    }

    /// The parts written one after the other, built in place.
    pub fn concat(parts: &[&str]) -> Self {
        let mut b = smol_str::SmolStrBuilder::new();
        for p in parts {
            b.push_str(p);
        }
        Self(b.finish())
    }

    /// The name as a string slice.
    pub fn as_str(&self) -> &str {
        self.0.as_str()
    }
}

impl Deref for Name {
    type Target = str;
    fn deref(&self) -> &str {
        self.0.as_str()
    }
}

impl AsRef<str> for Name {
    fn as_ref(&self) -> &str {
        self.0.as_str()
    }
}

impl Borrow<str> for Name {
    fn borrow(&self) -> &str {
        self.0.as_str()
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self.0.as_str(), f)
    }
}

impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.0.as_str(), f)
    }
}

impl From<&str> for Name {
    fn from(s: &str) -> Self {
        Self::new(s)
    }
}

impl From<&String> for Name {
    fn from(s: &String) -> Self {
        Self::new(s)
    }
}

impl From<String> for Name {
    fn from(s: String) -> Self {
        Self(SmolStr::from(s))
    }
}

impl From<&Name> for String {
    fn from(n: &Name) -> Self {
        n.as_str().to_owned()
    }
}

impl From<Name> for String {
    fn from(n: Name) -> Self {
        n.as_str().to_owned()
    }
}

impl PartialEq<str> for Name {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for Name {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl PartialEq<String> for Name {
    fn eq(&self, other: &String) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<Name> for str {
    fn eq(&self, other: &Name) -> bool {
        self == other.as_str()
    }
}

impl PartialEq<Name> for &str {
    fn eq(&self, other: &Name) -> bool {
        *self == other.as_str()
    }
}

impl PartialEq<Name> for String {
    fn eq(&self, other: &Name) -> bool {
        self == other.as_str()
    }
}

impl serde::Serialize for Name {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_and_long_names_read_back_and_compare_as_strings() {
        let long = "controller.energy_tank.storage_element.s";
        for s in ["", "x", "mass41592.p", "exactly_twenty_three_b.", long] {
            let n = Name::new(s);
            assert_eq!(n, s);
            assert_eq!(n.as_str(), s);
            assert_eq!(String::from(&n), s);
            assert_eq!(n.clone(), n);
            assert_eq!(format!("{n:?}"), format!("{s:?}"));
        }
        assert_eq!(Name::join("ctrl", "tank"), "ctrl.tank");
        assert_eq!(Name::concat(&[long, ".", long]).len(), 2 * long.len() + 1);
        assert!(Name::new("a") < Name::new("b"));
    }

    #[test]
    fn a_name_is_no_larger_than_a_string() {
        assert_eq!(std::mem::size_of::<Name>(), std::mem::size_of::<String>());
    }
}
